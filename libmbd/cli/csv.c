/* csv.c - CSV records in (see csv.h). */
#include "csv.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

int csv_open(csv_reader *r, const char *path)
{
    memset(r, 0, sizeof *r);
    r->path = path;
    if (strcmp(path, "-") == 0) {
        r->fp = stdin;
        r->name = "<stdin>";
        return 0;
    }
    r->name = path;
    r->fp = fopen(path, "r");
    if (!r->fp)
        return -1;
    /* a directory opens fine on Linux and fails only at the first read: catch it here */
    struct stat st;
    if (fstat(fileno(r->fp), &st) == 0 && S_ISDIR(st.st_mode)) {
        fclose(r->fp);
        r->fp = NULL;
        errno = EISDIR;
        return -1;
    }
    return 0;
}

void csv_close(csv_reader *r)
{
    if (r->fp && r->fp != stdin)
        fclose(r->fp);
    free(r->buf);
    free(r->field);
    memset(r, 0, sizeof *r);
}

static int is_blank(char c)
{
    return c == ' ' || c == '\t';
}

/* strips spaces and tabs at both ends, in place */
static char *trim(char *s)
{
    while (is_blank(*s))
        s++;
    char *e = s + strlen(s);
    while (e > s && is_blank(e[-1]))
        e--;
    *e = '\0';
    return s;
}

static int push_field(csv_reader *r, char *f)
{
    if (r->nfield == r->cap_field) {
        size_t cap = r->cap_field ? 2 * r->cap_field : 16;
        char **p = realloc(r->field, cap * sizeof *p);
        if (!p)
            return -1;
        r->field = p;
        r->cap_field = cap;
    }
    r->field[r->nfield++] = f;
    return 0;
}

/* A field in double quotes (RFC 4180): commas and blanks inside are kept, "" is one quote.
 * Unquotes in place from q (the opening quote); *end gets the text after the closing quote.
 * Returns the field, or NULL if the closing quote is missing. */
static char *unquote(char *q, char **end)
{
    char *out = q, *in = q + 1;
    for (;;) {
        if (*in == '\0')
            return NULL;
        if (*in == '"') {
            if (in[1] != '"')
                break;
            in++;
        }
        *out++ = *in++;
    }
    *end = in + 1;
    *out = '\0';
    return q;
}

/* Splits the line at commas into r->field, in place. Returns 1, -1 after reporting a
 * malformed quoted field, -2 when out of memory. */
static int split_record(csv_reader *r, char *line)
{
    for (char *f = line;;) {
        char *p = f;
        while (is_blank(*p))
            p++;
        char *field, *rest;
        if (*p == '"') {
            long col = (long)r->nfield + 1;
            field = unquote(p, &rest);
            if (!field) {
                fprintf(stderr, "%s:%ld: field %ld: no closing quote (a quoted field must end "
                        "on its line)\n", r->name, r->line, col);
                return -1;
            }
            while (is_blank(*rest))
                rest++;
            if (*rest != ',' && *rest != '\0') {
                fprintf(stderr, "%s:%ld: field %ld: text after the closing quote\n", r->name,
                        r->line, col);
                return -1;
            }
        } else {
            rest = strchr(p, ',');
            if (!rest)
                rest = p + strlen(p);
            field = p;
        }
        int last = *rest == '\0';
        *rest = '\0';
        if (field == p)
            field = trim(p);   /* a quoted field keeps its blanks */
        if (push_field(r, field) != 0)
            return -2;
        if (last)
            return 1;
        f = rest + 1;
    }
}

int csv_next(csv_reader *r)
{
    for (;;) {
        errno = 0;
        ssize_t n = getline(&r->buf, &r->cap, r->fp);
        if (n < 0) {
            if (ferror(r->fp)) {
                fprintf(stderr, "%s:%ld: read error: %s\n", r->name, r->line + 1,
                        strerror(errno ? errno : EIO));
                return -1;
            }
            if (errno == ENOMEM)
                return -2;
            return 0;
        }
        r->line++;
        if (memchr(r->buf, '\0', (size_t)n)) {
            fprintf(stderr, "%s:%ld: NUL byte in the line (not a text file?)\n", r->name,
                    r->line);
            return -1;
        }
        if (n > 0 && r->buf[n - 1] == '\n')
            r->buf[--n] = '\0';
        if (n > 0 && r->buf[n - 1] == '\r')
            r->buf[--n] = '\0';
        char *s = r->buf;
        /* a UTF-8 byte-order mark (spreadsheets write one) is not part of the first field */
        if (r->line == 1 && (unsigned char)s[0] == 0xEF && (unsigned char)s[1] == 0xBB &&
            (unsigned char)s[2] == 0xBF)
            s += 3;
        char *start = s;
        while (is_blank(*s))
            s++;
        if (*s == '\0' || *s == '#')
            continue;
        r->nfield = 0;
        return split_record(r, start);
    }
}

int csv_parse_double(const char *s, double *x)
{
    if (*s == '\0')
        return -1;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end != '\0')
        return -1;
    /* ERANGE on underflow still gives a usable (subnormal or zero) value; overflow is Inf */
    if (!isfinite(v))
        return -1;
    *x = v;
    return 0;
}
