/* csv.c - CSV records in (see csv.h). */
#include "csv.h"
#include "numfmt.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>
#if defined(__SSE2__)
#include <emmintrin.h>
#endif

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

/* A field in double quotes (RFC 4180): commas and blanks inside are kept, "" is one quote.
 * Unquotes in place from q (the opening quote); *end gets the text after the closing quote.
 * Returns the field, or NULL if the closing quote is missing. */
static char *unquote(char *q, char **end, size_t *len)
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
    *len = (size_t)(out - q);
    return q;
}

size_t csv_split(char *line, char **field, size_t *length, size_t cap, size_t *count,
                 const char **error)
{
    size_t n = 0, len = 0;
    for (char *p = line;; n++) {
        while (is_blank(*p))
            p++;
        char *f, *rest;
        int quoted = *p == '"';
        if (quoted) {
            f = unquote(p, &rest, &len);
            if (!f) {
                *error = "no closing quote (a quoted field must end on its line)";
                *count = n + 1;
                return n + 1;
            }
            while (is_blank(*rest))
                rest++;
            if (*rest != ',' && *rest != '\0') {
                *error = "text after the closing quote";
                *count = n + 1;
                return n + 1;
            }
        } else {
            f = p;
            rest = p;
            while (*rest != ',' && *rest != '\0')
                rest++;
        }
        int last = *rest == '\0';
        if (!quoted) {
            /* a quoted field keeps its blanks; others lose the trailing ones */
            char *e = rest;
            while (e > p && is_blank(e[-1]))
                e--;
            *e = '\0';
            len = (size_t)(e - p);
        }
        if (n < cap) {
            field[n] = f;
            if (length)
                length[n] = len;
        }
        if (last) {
            *count = n + 1;
            return 0;
        }
        *rest = '\0';
        p = rest + 1;
    }
}

int csv_next_line(csv_reader *r, char **line, size_t *len)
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
        if (r->line == 1 && n >= 3 && (unsigned char)s[0] == 0xEF &&
            (unsigned char)s[1] == 0xBB && (unsigned char)s[2] == 0xBF) {
            s += 3;
            n -= 3;
        }
        char *first = s;
        while (is_blank(*first))
            first++;
        if (*first == '\0' || *first == '#')
            continue;
        *line = s;
        *len = (size_t)n;
        return 1;
    }
}

int csv_next(csv_reader *r)
{
    char *line;
    size_t len;
    int k = csv_next_line(r, &line, &len);
    if (k != 1)
        return k;
    /* at most one field more than commas */
    size_t need = 1;
    for (const char *c = line; (c = strchr(c, ',')) != NULL; c++)
        need++;
    if (need > r->cap_field) {
        char **p = realloc(r->field, need * sizeof *p);
        if (!p)
            return -2;
        r->field = p;
        r->cap_field = need;
    }
    const char *error = NULL;
    size_t bad = csv_split(line, r->field, NULL, r->cap_field, &r->nfield, &error);
    if (bad) {
        fprintf(stderr, "%s:%ld: field %zu: %s\n", r->name, r->line, bad, error);
        return -1;
    }
    return 1;
}

/* The bits set in a 16-bit mask. */
static inline unsigned bits_set16(unsigned m)
{
    m = m - ((m >> 1) & 0x5555u);
    m = (m & 0x3333u) + ((m >> 2) & 0x3333u);
    m = (m + (m >> 4)) & 0x0F0Fu;
    return (m + (m >> 8)) & 0x1Fu;
}

/* 16 bytes at a time where the vector instructions are there */
const char *csv_nth_comma(const char *p, const char *end, size_t k, size_t *found)
{
    size_t left = k;
#if defined(__SSE2__)
    const __m128i comma = _mm_set1_epi8(',');
    while (end - p >= 16) {
        unsigned m = (unsigned)_mm_movemask_epi8(
            _mm_cmpeq_epi8(_mm_loadu_si128((const __m128i *)(const void *)p), comma));
        unsigned c = bits_set16(m);
        if (c >= left) {
            while (--left)
                m &= m - 1;
            return p + __builtin_ctz(m);
        }
        left -= c;
        p += 16;
    }
#endif
    for (; p < end; p++)
        if (*p == ',' && --left == 0)
            return p;
    *found = k - left;
    return NULL;
}

size_t csv_count_commas(const char *p, const char *end)
{
    size_t n = 0;
#if defined(__SSE2__)
    /* each comma lane subtracts -1 from a byte counter, summed before 255 steps fill it */
    const __m128i comma = _mm_set1_epi8(','), zero = _mm_setzero_si128();
    while (end - p >= 16) {
        __m128i acc = zero;
        for (int i = 0; i < 255 && end - p >= 16; i++, p += 16)
            acc = _mm_sub_epi8(acc, _mm_cmpeq_epi8(
                                        _mm_loadu_si128((const __m128i *)(const void *)p), comma));
        __m128i s = _mm_sad_epu8(acc, zero);
        n += (size_t)_mm_cvtsi128_si32(s) + (size_t)_mm_cvtsi128_si32(_mm_unpackhi_epi64(s, s));
    }
#endif
    for (; p < end; p++)
        n += *p == ',';
    return n;
}

int csv_parse_double(const char *s, double *x)
{
    return num_parse(s, strlen(s), x);
}
