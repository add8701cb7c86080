/*
 * csv.h - the small CSV reader of the mbd tool.
 *
 * The dialect: comma-separated fields, the first record is the header, blank lines and
 * lines whose first non-blank character is '#' are skipped, spaces and tabs around a field
 * are ignored, a trailing '\r' (DOS line ends) is dropped, and so is a UTF-8 byte-order
 * mark at the start of the file. A field may be quoted ("a,b", "say ""x""": RFC 4180) but
 * must end on its line. Lines of any length.
 */
#ifndef MBD_CLI_CSV_H
#define MBD_CLI_CSV_H

#include <stddef.h>
#include <stdio.h>

typedef struct csv_reader {
    FILE *fp;
    const char *path;     /* as given; "-" is standard input */
    const char *name;     /* for messages: the path, or "<stdin>" */
    long line;            /* line number of the current record (1-based) */
    char *buf;            /* the current line, split in place */
    size_t cap;
    char **field;         /* the current record's fields (pointers into buf) */
    size_t nfield, cap_field;
} csv_reader;

/* Opens path ("-": standard input). Returns 0, or -1 with errno set. */
int csv_open(csv_reader *r, const char *path);
/* Reads the next record into r->field / r->nfield.
 * Returns 1 for a record, 0 at the end of the file, -1 on a read error, an embedded NUL
 * byte or a malformed quoted field (reported on stderr as NAME:LINE: message), -2 when
 * out of memory. */
int csv_next(csv_reader *r);
/* Reads the next record's line without splitting it: *line (in r->buf, NUL-terminated,
 * without its line end or a byte-order mark) and *len. Returns as csv_next. */
int csv_next_line(csv_reader *r, char **line, size_t *len);
void csv_close(csv_reader *r);

/* Splits line at commas in place. The first min(count, cap) fields go to field (and their
 * lengths to length, unless it is NULL); the count of fields to *count. Returns 0, or for a malformed quoted field 1 + its index (0-based)
 * with *error saying what is wrong. Reentrant: threads split lines of their own. */
size_t csv_split(char *line, char **field, size_t *length, size_t cap, size_t *count,
                 const char **error);

/* The k-th comma (k >= 1) in [p, end), or NULL with *found the commas there: the end of
 * k fields from p, for a line known to have no quotes. */
const char *csv_nth_comma(const char *p, const char *end, size_t k, size_t *found);

/* The commas in [p, end). */
size_t csv_count_commas(const char *p, const char *end);

/* Parses a whole field as a finite number: 0, or -1 if it is empty, has trailing text,
 * overflows or is NaN/Inf. */
int csv_parse_double(const char *s, double *x);

#endif /* MBD_CLI_CSV_H */
