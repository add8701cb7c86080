/*
 * test_toolkit_docs.c - the programs of docs/api.md's toolkit sections (Frames, Jacobians,
 * Joint friction, Motors and transmissions) compile against the library with the project's
 * warnings as errors, run, and print exactly the output the document shows.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "testutil.h"

/* a sanitizer build's library needs the programs linked with the same runtime */
#if defined(__SANITIZE_ADDRESS__)
#define SANITIZE_FLAGS " -fsanitize=address,undefined"
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SANITIZE_FLAGS " -fsanitize=address,undefined"
#endif
#endif
#ifndef MBD_BUILD_DIR
#define MBD_BUILD_DIR "build"
#endif
#ifndef SANITIZE_FLAGS
#define SANITIZE_FLAGS ""
#endif

static char *read_all(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    fseek(f, 0, SEEK_END);
    long n = ftell(f);
    fseek(f, 0, SEEK_SET);
    char *s = malloc((size_t)n + 1);
    if (s && fread(s, 1, (size_t)n, f) != (size_t)n) {
        free(s);
        s = NULL;
    }
    if (s)
        s[n] = '\0';
    fclose(f);
    return s;
}

/* the text of the first fenced block opened by fence after from, or NULL; *end after it */
static char *fenced(const char *from, const char *fence, const char **end)
{
    const char *a = strstr(from, fence);
    if (!a)
        return NULL;
    a = strchr(a, '\n');
    if (!a)
        return NULL;
    a++;
    const char *b = strstr(a, "\n```");
    if (!b)
        return NULL;
    size_t n = (size_t)(b - a) + 1;
    char *s = malloc(n + 1);
    assert_non_null(s);
    memcpy(s, a, n);
    s[n] = '\0';
    *end = b + 4;
    return s;
}

static void check_section(const char *doc, const char *heading, const char *name)
{
    const char *sec = strstr(doc, heading);
    if (!sec)
        printf("docs/api.md has no section '%s'\n", heading);
    assert_non_null(sec);
    const char *after;
    char *code = fenced(sec, "```c", &after);
    assert_non_null(code);
    const char *out_at = strstr(after, "Output:");
    assert_non_null(out_at);
    char *expect = fenced(out_at, "```", &after);
    assert_non_null(expect);

    /* the build folder this test was compiled in: MBD_BUILD may name a folder of wrappers
       (make valgrind), which holds neither the library nor a tests/ folder */
    const char *build = MBD_BUILD_DIR;
    char src[256], bin[256], cmd[1024], outp[256];
    snprintf(src, sizeof src, "%s/tests/doc_%s.c", build, name);
    snprintf(bin, sizeof bin, "%s/tests/doc_%s", build, name);
    snprintf(outp, sizeof outp, "%s/tests/doc_%s.out", build, name);
    FILE *f = fopen(src, "w");
    assert_non_null(f);
    fputs(code, f);
    assert_int_equal(fclose(f), 0);
    const char *cc = getenv("CC");
    snprintf(cmd, sizeof cmd,
             "%s -std=c11 -Wall -Wextra -Werror -pedantic%s -Ilibmbd/include %s %s/libmbd.a "
             "-lexpat -lspqr -lcholmod -lm -o %s",
             cc && *cc ? cc : "cc", SANITIZE_FLAGS, src, build, bin);
    int rc = system(cmd);
    if (rc != 0)
        printf("%s: does not compile: %s\n", heading, cmd);
    assert_int_equal(rc, 0);
    snprintf(cmd, sizeof cmd, "%s > %s", bin, outp);
    assert_int_equal(system(cmd), 0);
    char *got = read_all(outp);
    assert_non_null(got);
    if (strcmp(got, expect) != 0)
        printf("%s: the program prints\n%s\nthe document shows\n%s\n", heading, got, expect);
    assert_string_equal(got, expect);
    remove(src);
    remove(bin);
    remove(outp);
    free(got);
    free(code);
    free(expect);
}

static void test_api_examples(void **state)
{
    (void)state;
    char *doc = read_all("docs/api.md");
    assert_non_null(doc);
    check_section(doc, "## Frames (`mbd_toolkit.h`)", "frames");
    check_section(doc, "## Jacobians (`mbd_toolkit.h`)", "jacobians");
    check_section(doc, "## Joint friction (`mbd_toolkit.h`)", "friction");
    check_section(doc, "## Motors and transmissions (`mbd_toolkit.h`)", "motors");
    check_section(doc, "## Derivatives, regressor and identification (`mbd_derivatives.h`)",
                  "derivatives");
    free(doc);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_api_examples),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
