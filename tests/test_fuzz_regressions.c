/*
 * test_fuzz_regressions.c - replays the fuzzers' seed corpora and the regression inputs
 * (crashes and interesting cases the fuzzers found) through the same harness code that
 * `make fuzz` builds, compiled here without libFuzzer. A harness aborts on any contract
 * violation, so a regression makes this test die with the input's name on stdout.
 * Inputs: tests/fuzz/corpus_NAME/ and tests/fuzz/regressions/NAME/, NAME = urdf, csv, build.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* the three harnesses, linked in with each entry point under its own name (see the
 * Makefile), and the CSV harness with the mbd tool's reader */
int fuzz_urdf_one(const uint8_t *data, size_t size);
int fuzz_csv_one(const uint8_t *data, size_t size);
int fuzz_build_one(const uint8_t *data, size_t size);

typedef int (*harness)(const uint8_t *data, size_t size);

static int name_cmp(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* feeds every regular file of dir to h, in name order; returns how many */
static int replay_dir(const char *dir, harness h)
{
    DIR *d = opendir(dir);
    if (!d)
        return 0;   /* an empty regression folder may be absent */
    char *names[4096];
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL && n < 4096)
        if (e->d_name[0] != '.')
            names[n++] = strdup(e->d_name);
    closedir(d);
    qsort(names, (size_t)n, sizeof names[0], name_cmp);
    int fed = 0;
    for (int i = 0; i < n; i++) {
        char path[4096];
        snprintf(path, sizeof path, "%s/%s", dir, names[i]);
        FILE *f = fopen(path, "rb");
        if (f) {
            size_t cap = 1 << 16, len = 0, got;
            uint8_t *buf = malloc(cap);
            assert_non_null(buf);
            while ((got = fread(buf + len, 1, cap - len, f)) > 0) {
                len += got;
                if (len == cap) {
                    cap *= 2;
                    buf = realloc(buf, cap);
                    assert_non_null(buf);
                }
            }
            fclose(f);
            /* named first, so that an abort in the harness says which input it was */
            printf("  %s (%zu bytes)\n", path, len);
            fflush(stdout);
            h(buf, len);
            free(buf);
            fed++;
        }
        free(names[i]);
    }
    return fed;
}

static void replay(const char *name, harness h)
{
    char dir[256];
    snprintf(dir, sizeof dir, "tests/fuzz/corpus_%s", name);
    int seeds = replay_dir(dir, h);
    snprintf(dir, sizeof dir, "tests/fuzz/regressions/%s", name);
    int regressions = replay_dir(dir, h);
    printf("  %s: %d seeds, %d regression inputs replayed\n", name, seeds, regressions);
    assert_true(seeds > 0);
}

static void test_urdf_inputs(void **state)
{
    (void)state;
    replay("urdf", fuzz_urdf_one);
}

static void test_csv_inputs(void **state)
{
    (void)state;
    replay("csv", fuzz_csv_one);
}

static void test_build_inputs(void **state)
{
    (void)state;
    replay("build", fuzz_build_one);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_urdf_inputs),
        cmocka_unit_test(test_csv_inputs),
        cmocka_unit_test(test_build_inputs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
