/*
 * test_exports.c - libmbd.so exports exactly the public API: every function the headers in
 * libmbd/include declare (each marked MBD_API), and nothing else (no internal mbd__
 * function, no helper that lost its `static`).
 *
 * The exported names come from `nm -D --defined-only` on the shared library the Makefile
 * built (MBD_SHARED_LIB); the declared ones from the headers, read from the source tree
 * (the tests run in the repository's root): comments and preprocessor lines removed, a
 * declaration is an identifier mbd_NAME followed by '(' at file level.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <ctype.h>
#include <glob.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "testutil.h"

#ifndef MBD_SHARED_LIB
#define MBD_SHARED_LIB "build/libmbd.so"
#endif

#define MAX_NAMES 2048
#define NAME_LEN 128

typedef struct name_set {
    int n;
    char name[MAX_NAMES][NAME_LEN];
} name_set;

static int set_has(const name_set *s, const char *name)
{
    for (int i = 0; i < s->n; i++)
        if (strcmp(s->name[i], name) == 0)
            return 1;
    return 0;
}

static void set_add(name_set *s, const char *name, size_t len)
{
    assert_true(len > 0 && len < NAME_LEN);
    char buf[NAME_LEN];
    memcpy(buf, name, len);
    buf[len] = '\0';
    if (set_has(s, buf))
        return;
    assert_true(s->n < MAX_NAMES);
    memcpy(s->name[s->n++], buf, len + 1);
}

/* Blanks comments and preprocessor lines (with their continuations) in place, so that what
 * is left is declarations. String literals do not occur outside comments in the headers. */
static void strip(char *s)
{
    int line_start = 1;
    for (char *p = s; *p;) {
        if (p[0] == '/' && p[1] == '*') {
            char *end = strstr(p + 2, "*/");
            char *stop = end ? end + 2 : p + strlen(p);
            for (; p < stop; p++)
                if (*p != '\n')
                    *p = ' ';
            continue;
        }
        if (p[0] == '/' && p[1] == '/') {
            for (; *p && *p != '\n'; p++)
                *p = ' ';
            continue;
        }
        if (line_start) {
            char *q = p;
            while (*q == ' ' || *q == '\t')
                q++;
            if (*q == '#') {
                for (; *p; p++) {
                    if (*p == '\n' && p[-1] != '\\')
                        break;
                    if (*p != '\n')
                        *p = ' ';
                }
                continue;
            }
        }
        line_start = *p == '\n';
        p++;
    }
}

/* The functions a header declares; fails if one of them is not marked MBD_API. */
static void header_declarations(const char *path, name_set *declared)
{
    char *text = tu_read_file(path, NULL);
    strip(text);
    const char *decl_start = text;   /* after the last ';', '{' or '}' */
    for (const char *p = text; *p; p++) {
        if (*p == ';' || *p == '{' || *p == '}') {
            decl_start = p + 1;
            continue;
        }
        if (strncmp(p, "mbd_", 4) != 0 || (p > text && (isalnum((unsigned char)p[-1]) ||
                                                        p[-1] == '_')))
            continue;
        size_t len = 0;
        while (isalnum((unsigned char)p[len]) || p[len] == '_')
            len++;
        const char *after = p + len;
        while (isspace((unsigned char)*after))
            after++;
        if (*after == '(') {
            /* a function declaration: its text from decl_start must carry MBD_API */
            int marked = 0;
            for (const char *m = decl_start; m < p; m++)
                if (strncmp(m, "MBD_API", 7) == 0)
                    marked = 1;
            if (!marked)
                printf("%s: %.*s is declared without MBD_API\n", path, (int)len, p);
            assert_true(marked);
            set_add(declared, p, len);
        }
        p += len - 1;
    }
    free(text);
}

static void declared_functions(name_set *declared)
{
    glob_t g;
    assert_int_equal(glob("libmbd/include/*.h", 0, NULL, &g), 0);
    assert_true(g.gl_pathc >= 1);
    for (size_t i = 0; i < g.gl_pathc; i++)
        header_declarations(g.gl_pathv[i], declared);
    globfree(&g);
}

static void exported_symbols(name_set *exported)
{
    FILE *p = popen("nm -D --defined-only " MBD_SHARED_LIB, "r");
    assert_non_null(p);
    char line[512];
    while (fgets(line, sizeof line, p)) {
        /* "ADDRESS TYPE NAME[@VERSION]" */
        char addr[64], type[8], name[NAME_LEN + 64];
        if (sscanf(line, "%63s %7s %191s", addr, type, name) != 3)
            continue;
        name[strcspn(name, "@")] = '\0';
        set_add(exported, name, strlen(name));
    }
    assert_int_equal(pclose(p), 0);
}

static name_set g_declared, g_exported;

static void test_headers_declare_the_api(void **state)
{
    (void)state;
    g_declared.n = 0;
    declared_functions(&g_declared);
    /* the headers hold the whole API: a lower bound against a parser that finds nothing */
    assert_true(g_declared.n >= 80);
    for (int i = 0; i < g_declared.n; i++) {
        if (strncmp(g_declared.name[i], "mbd__", 5) == 0)
            printf("public header declares the internal function %s\n", g_declared.name[i]);
        assert_true(strncmp(g_declared.name[i], "mbd__", 5) != 0);
    }
}

static void test_exports_are_the_declared_api(void **state)
{
    (void)state;
    g_declared.n = 0;
    declared_functions(&g_declared);
    exported_symbols(&g_exported);
    int bad = 0;
    for (int i = 0; i < g_exported.n; i++)
        if (!set_has(&g_declared, g_exported.name[i])) {
            printf("%s exports %s, which no public header declares\n", MBD_SHARED_LIB,
                   g_exported.name[i]);
            bad++;
        }
    for (int i = 0; i < g_declared.n; i++)
        if (!set_has(&g_exported, g_declared.name[i])) {
            printf("%s does not export %s (declared in libmbd/include)\n", MBD_SHARED_LIB,
                   g_declared.name[i]);
            bad++;
        }
    printf("%d functions declared, %d symbols exported\n", g_declared.n, g_exported.n);
    assert_int_equal(bad, 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_headers_declare_the_api),
        cmocka_unit_test(test_exports_are_the_declared_api),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
