/*
 * fuzz_csv.c - libFuzzer harness for the mbd tool's CSV reader (libmbd/cli/csv.c, linked
 * with this file).
 *
 * The input is read as a file (fmemopen) record by record; every field goes through
 * csv_parse_double. Contract checked (abort = finding): csv_next returns 1, 0, -1 or -2;
 * a record has at least one field; fields lie inside the line buffer and, unless the input
 * has a quote, have no surrounding blanks and no comma; the record's line number grows; a
 * parsed number is finite; the reader ends (no more records than input lines). The fields
 * of a record without quotes, joined again by commas, also go through num_parse_list (the
 * tool's fast path for a run of columns): each number it takes must be num_parse's, to the
 * bit, and it must stop at a comma or at the end.
 */
#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../libmbd/cli/csv.h"
#include "../../libmbd/cli/numfmt.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* a broken contract: say which, then abort (libFuzzer saves the input) */
static void csv_fail(int line, const char *what)
{
    fprintf(stderr, "fuzz_csv.c:%d: contract broken: %s\n", line, what);
    abort();
}
#define csv_check(ok) ((ok) ? (void)0 : csv_fail(__LINE__, #ok))

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size == 0)
        return 0;   /* fmemopen needs a buffer */
    /* a private copy: fmemopen's buffer is writable memory */
    char *copy = malloc(size);
    if (!copy)
        return 0;
    memcpy(copy, data, size);
    csv_reader r;
    memset(&r, 0, sizeof r);
    r.fp = fmemopen(copy, size, "r");
    if (!r.fp) {
        free(copy);
        return 0;
    }
    r.path = r.name = "<fuzz>";
    size_t lines = 1;
    for (size_t i = 0; i < size; i++)
        lines += data[i] == '\n';
    int quoted = memchr(data, '"', size) != NULL;
    long last_line = 0;
    size_t records = 0;
    int rc;
    char *line = malloc(size + 1);   /* a record's fields joined by commas */
    double *list = malloc((size + 1) * sizeof *list);
    if (!line || !list) {
        free(line);
        free(list);
        csv_close(&r);
        free(copy);
        return 0;
    }
    while ((rc = csv_next(&r)) == 1) {
        records++;
        csv_check(records <= lines);
        csv_check(r.line > last_line && (size_t)r.line <= lines);
        last_line = r.line;
        csv_check(r.nfield >= 1 && r.nfield <= size + 1);
        for (size_t k = 0; k < r.nfield; k++) {
            const char *f = r.field[k];
            csv_check(f >= r.buf && f < r.buf + r.cap);
            size_t n = strlen(f);
            /* a quoted field may hold commas and keeps its blanks */
            if (!quoted)
                csv_check(!strchr(f, ','));
            if (n > 0 && !quoted)
                csv_check(f[0] != ' ' && f[0] != '\t' && f[n - 1] != ' ' && f[n - 1] != '\t');
            double x = 12345.0;
            if (csv_parse_double(f, &x) == 0)
                csv_check(isfinite(x));
            else
                csv_check(x == 12345.0);   /* untouched on failure */
        }
        size_t len = 0;
        for (size_t k = 0; k < r.nfield && !quoted; k++) {
            size_t n = strlen(r.field[k]);
            if (len + n + (k > 0) > size)
                break;
            if (k > 0)
                line[len++] = ',';
            memcpy(line + len, r.field[k], n);
            len += n;
        }
        if (!quoted && len <= size) {
            const char *stop = NULL;
            size_t got = num_parse_list(line, line + len, list, r.nfield, &stop);
            csv_check(got <= r.nfield);
            csv_check(got == 0 ? stop == line : (stop == line + len || *stop == ','));
            for (size_t k = 0; k < got; k++) {
                double y = 0.0;
                csv_check(num_parse(r.field[k], strlen(r.field[k]), &y) == 0);
                csv_check(memcmp(&y, &list[k], sizeof y) == 0);
            }
        }
    }
    free(list);
    csv_check(rc == 0 || rc == -1 || rc == -2);
    free(line);
    csv_close(&r);   /* closes the memory stream */
    free(copy);
    return 0;
}
