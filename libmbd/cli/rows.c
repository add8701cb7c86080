/*
 * rows.c - mbd id, mass and fd: one result row per input row of a CSV trajectory.
 *
 * The input goes in chunks of whole lines. Every worker (the main thread is one) takes the
 * next chunk from the reader in turn, splits and parses its lines, runs the library's batch
 * function on them a batch of rows at a time with a workspace of its own and formats the
 * results into a text buffer of its own. Then it writes its text if every chunk before it
 * has been written, else it parks the chunk for the worker that writes the one before, and
 * goes on: the output keeps the input's order, and no worker waits for another unless it
 * is a few chunks ahead. An error stops the run at the first bad row in input order, after
 * the rows before it. With --derivatives, mbd id also writes dtau/dq and dtau/dqd,
 * computed row by row in the same workers.
 */
#include "cli.h"
#include "names.h"
#include "numfmt.h"

#include "mbd_derivatives.h"

#include <errno.h>
#include <fcntl.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#if defined(__SSE2__) && defined(__x86_64__)
#include <emmintrin.h>
#endif

enum {
    MAX_WORKERS = 256,
    CHUNK_BYTES = 1 << 18,       /* input a worker takes at a time */
    MAX_BATCH_ROWS = 256,        /* rows per library call */
    MESSAGE_MAX = 1024,
    MIRROR_COPY = 32             /* >= num_format's longest text, <= NUM_FORMAT_MAX */
};

_Static_assert(MIRROR_COPY <= NUM_FORMAT_MAX && MIRROR_COPY >= 25,
               "a mirrored entry's copy covers its text and stays in its room");

/* the input groups: values of group g for DOF i go to the g-th input array */
static const char *const group_prefix[][3] = {
    [CMD_ID] = {"q.", "qd.", "qdd."},
    [CMD_MASS] = {"q.", NULL, NULL},
    [CMD_FD] = {"q.", "qd.", "tau."},
};

struct rows_job;

enum { COL_SKIP = -1, COL_T = -2 };

/* A chunk of input and its output: a worker's current one, or one processed and parked
 * until the chunks before it are written. */
typedef struct chunk_slot {
    char *buf;                 /* the chunk: whole lines, and one spare byte */
    size_t buf_len, buf_cap;
    long chunk;                /* its place in input order, -1 for a free parking slot */
    long nlines;               /* the chunk's lines, comments and blank ones too */
    int read_errno;            /* a read error right after the chunk, 0 if none */
    char *text;                /* the chunk's formatted rows */
    size_t len, cap;
    int failed;                /* the chunk has an error: message, at fail_line */
    long fail_line;            /* line in the chunk (1-based), 0: a message without a line */
    char message[MESSAGE_MAX];
} chunk_slot;

/* One worker: its chunk, and a batch of that chunk's rows. */
typedef struct worker {
    struct rows_job *J;
    mbd_data *data;
    chunk_slot c;
    int nrows;                 /* the batch */
    long *row_line;            /* each batch row's line in the chunk (1-based) */
    double *in[3];             /* batch rows x nq (q) or nv */
    double *out, *wrench;      /* batch rows x nout (id: nv) and x 6 */
    double *deriv;             /* id --derivatives: batch rows x 2 nv^2 (dtau/dq, dtau/dqd) */
    const char **t;            /* the t field of each row, as written */
    size_t *tlen;
    char **field;              /* ncol field pointers */
    size_t *flen;              /* and their lengths */
    size_t *mark, *mark_len;   /* mass: where each entry of the row's text is */
} worker;

typedef struct rows_job {
    const cli_options *opt;
    mbd_model *model;
    int nq, nv, ngroups, nout;  /* nout: the numbers of an output row */
    size_t nderiv;             /* 2 nv^2 with --derivatives, else 0 */
    int *qidx;                 /* q index of DOF i (q columns are named after DOFs) */
    int *src;                  /* header column of input g * nv + i */
    signed char *col_group;    /* per header column: its input group, COL_T or COL_SKIP */
    int *col_at;               /* and where its value goes in the group's row (for a
                                * skipped one: the skipped columns from it on in a row) */
    int *col_run;              /* for an input column: the columns from it on in a row
                                * whose values go to its group's next places in turn */
    size_t ncol;               /* header fields */
    int tcol;
    mbd_wrench_frame frame;
    int batch_rows;            /* rows per library call */
    const char *input_name;
    /* shared between the workers, under lock */
    pthread_mutex_t lock;
    pthread_cond_t turn;       /* next_write moved */
    FILE *in;
    int eof;                   /* nothing more to read */
    char *carry;               /* the start of a line read with the previous chunk */
    size_t carry_len, carry_cap;
    long next_chunk, next_write;
    long line_base;            /* the line before the next chunk to be written */
    out_file *out;
    chunk_slot *park;          /* processed chunks waiting for their turn (chunk >= 0) */
    int npark;
    int stop;                  /* an error was reported or a write failed */
    int bad;                   /* a row or read error was reported */
    worker w[MAX_WORKERS];
    int nworkers;
} rows_job;

static void set_message(worker *W, long line, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

/* The chunk's first error: written after the rows before it, with the file's line number
 * put in front once the lines of the chunks before are known. */
static void set_message(worker *W, long line, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(W->c.message, sizeof W->c.message, fmt, ap);
    va_end(ap);
    W->c.failed = 1;
    W->c.fail_line = line;
}

/* The common line (no quotes; fields need no trimming) parsed in one pass, without
 * splitting it: 1 when done, 0 when the line needs the general path (which then also
 * finds and reports any error). */
static int parse_line_fast(worker *W, const char *line, size_t len, int k)
{
    rows_job *J = W->J;
    if (memchr(line, '"', len))
        return 0;
    double *row[3];
    for (int g = 0; g < J->ngroups; g++)
        row[g] = W->in[g] + (size_t)k * (size_t)(g == 0 ? J->nq : J->nv);
    const char *p = line, *end = line + len;
    for (size_t j = 0; j < J->ncol; j++) {
        int g = J->col_group[j];
        if (g == COL_SKIP) {
            /* the columns skipped in a row, at once */
            size_t run = (size_t)J->col_at[j], found = 0;
            if (j + run == J->ncol)   /* the line's last fields: only their count matters */
                return csv_count_commas(p, end) + 1 == run;
            const char *comma = csv_nth_comma(p, end, run, &found);
            if (!comma)
                return j + found + 1 == J->ncol;
            p = comma;
            j += run - 1;
        } else if (g >= 0) {
            /* the columns whose values follow on in the group's row, at once, in place */
            size_t run = (size_t)J->col_run[j];
            if (num_parse_list(p, end, row[g] + J->col_at[j], run, &p) != run)
                return 0;
            j += run - 1;
        } else {
            /* the number's own end must be the field's */
            const char *f = p;
            double v;
            if (num_parse_prefix(f, end, &v, &p) != 1 || (p != end && *p != ','))
                return 0;
            W->t[k] = f;
            W->tlen[k] = (size_t)(p - f);
        }
        if (p == end)
            return j + 1 == J->ncol;
        p++;
    }
    return 0;   /* more fields than the header */
}

/* Parses one line (NUL-terminated, len long) into batch row k. Returns 0, or -1 after
 * set_message. */
static int parse_row(worker *W, char *line, size_t len, int k, long at)
{
    rows_job *J = W->J;
    int nv = J->nv, nq = J->nq;
    if (parse_line_fast(W, line, len, k))
        return 0;
    size_t count = 0;
    const char *err = NULL;
    size_t bad = csv_split(line, W->field, W->flen, J->ncol, &count, &err);
    if (bad) {
        set_message(W, at, "field %zu: %s", bad, err);
        return -1;
    }
    if (count != J->ncol) {
        set_message(W, at, "%zu fields, but the header has %zu", count, J->ncol);
        return -1;
    }
    for (int g = 0; g < J->ngroups; g++) {
        double *dst = W->in[g] + (size_t)k * (size_t)(g == 0 ? nq : nv);
        const int *src = J->src + g * nv;
        for (int i = 0; i < nv; i++) {
            const char *f = W->field[src[i]];
            if (num_parse(f, W->flen[src[i]], g == 0 ? &dst[J->qidx[i]] : &dst[i]) != 0) {
                set_message(W, at, "column '%s%s': '%s' is not a finite number",
                            group_prefix[J->opt->cmd][g], mbd_model_dof_name(J->model, i), f);
                return -1;
            }
        }
    }
    if (J->tcol >= 0) {
        const char *f = W->field[J->tcol];
        double t;
        if (num_parse(f, W->flen[J->tcol], &t) != 0) {
            set_message(W, at, "column 't': '%s' is not a finite number", f);
            return -1;
        }
        W->t[k] = f;
        W->tlen[k] = W->flen[J->tcol];
    }
    return 0;
}

static const char *what_of(command cmd)
{
    return cmd == CMD_ID ? "inverse dynamics" : cmd == CMD_MASS ? "mass matrix"
                                                                : "forward dynamics";
}

/* Whether none of x[0..n) is Inf or NaN, without a branch per number: the exponent field
 * plus one in its lowest bit carries into the sign bit only when it is all ones. */
static int all_finite(const double *x, size_t n)
{
    uint64_t carry = 0;
    size_t i = 0;
#if defined(__SSE2__) && defined(__x86_64__)
    const __m128i field = _mm_set1_epi64x(0x7FF0000000000000ll);
    const __m128i one = _mm_set1_epi64x(0x0010000000000000ll);
    __m128i c2 = _mm_setzero_si128();
    for (; i + 2 <= n; i += 2) {
        __m128i b = _mm_loadu_si128((const __m128i *)(const void *)(x + i));
        c2 = _mm_or_si128(c2, _mm_add_epi64(_mm_and_si128(b, field), one));
    }
    carry = (uint64_t)_mm_cvtsi128_si64(_mm_or_si128(c2, _mm_unpackhi_epi64(c2, c2)));
#endif
    for (; i < n; i++) {
        uint64_t b;
        memcpy(&b, &x[i], sizeof b);
        carry |= (b & 0x7FF0000000000000ull) + 0x0010000000000000ull;
    }
    return (carry >> 63) == 0;
}

/* Runs the batch function on the batch's rows [0, n); returns the rows with a result. */
static int compute_rows(worker *W, int n)
{
    rows_job *J = W->J;
    if (n <= 0)
        return 0;
    mbd_batch b = {1, &W->data, -1, NULL};
    int st = MBD_OK;
    switch (J->opt->cmd) {
    case CMD_ID:
        st = mbd_base_wrench_batch(J->model, &b, n, W->in[0], W->in[1], W->in[2], NULL, 0,
                                   &J->frame, W->out, W->wrench);
        break;
    case CMD_MASS:
        st = mbd_mass_matrix_batch(J->model, &b, n, W->in[0], W->out);
        break;
    case CMD_FD:
        st = mbd_forward_dynamics_batch(J->model, &b, n, W->in[0], W->in[1], W->in[2], NULL,
                                        0, W->out);
        break;
    case CMD_INFO:
    case CMD_SIMULATE:
    case CMD_IDENTIFY:
        break;
    }
    int done = n;
    if (st < 0 && b.failed >= 0) {
        /* the batch's message is "state K: why" */
        const char *msg = mbd_last_message(), *why = strstr(msg, ": ");
        why = why ? why + 2 : msg;
        set_message(W, W->row_line[b.failed], "%s failed: %s", what_of(J->opt->cmd),
                    *why ? why : mbd_status_name(st));
        done = b.failed;
    } else if (st < 0) {
        set_message(W, W->row_line[0], "%s failed: %s", what_of(J->opt->cmd),
                    mbd_last_message());
        done = 0;
    }
    for (int k = 0; k < done && J->nderiv; k++) {
        size_t nv = (size_t)J->nv, nq = (size_t)J->nq;
        double *dq = W->deriv + (size_t)k * J->nderiv;
        st = mbd_inverse_dynamics_derivatives(J->model, W->data, W->in[0] + (size_t)k * nq,
                                              W->in[1] + (size_t)k * nv,
                                              W->in[2] + (size_t)k * nv, NULL, 0, dq,
                                              dq + nv * nv);
        if (st < 0) {
            set_message(W, W->row_line[k], "inverse dynamics derivatives failed: %s",
                        mbd_last_message());
            done = k;
        }
    }
    /* a result that overflowed is an error of its row, not a number to write */
    int nout = J->opt->cmd == CMD_ID ? J->nv : J->nout;
    for (int k = 0; k < done; k++) {
        int ok = all_finite(W->out + (size_t)k * (size_t)nout, (size_t)nout) &&
                 (J->opt->cmd != CMD_ID || all_finite(W->wrench + 6 * (size_t)k, 6)) &&
                 all_finite(W->deriv + (size_t)k * J->nderiv, J->nderiv);
        if (!ok) {
            set_message(W, W->row_line[k], "%s gave a non-finite result",
                        what_of(J->opt->cmd));
            return k;
        }
    }
    return done;
}

static int reserve(worker *W, size_t more)
{
    if (W->c.len + more <= W->c.cap)
        return 0;
    size_t cap = W->c.cap ? W->c.cap : 1 << 16;
    while (cap < W->c.len + more)
        cap *= 2;
    char *p = realloc(W->c.text, cap);
    if (!p)
        return -1;
    W->c.text = p;
    W->c.cap = cap;
    return 0;
}

/* x's text at out (no NUL); zero, common in mass matrices, is written at once (it is "0" in
 * both formats) */
static inline size_t format(double x, int precision, char *out)
{
    uint64_t bits;
    memcpy(&bits, &x, sizeof bits);
    if (bits == 0) {
        *out = '0';
        return 1;
    }
    return precision ? num_format_digits(x, precision, out) : num_format(x, out);
}

/* Appends the batch's rows [0, n) to W->c.text; returns -1 when out of memory. */
static int format_rows(worker *W, int n)
{
    rows_job *J = W->J;
    int prec = J->opt->precision, id = J->opt->cmd == CMD_ID;
    int nout = id ? J->nv : J->nout;
    for (int r = 0; r < n; r++) {
        size_t k = (size_t)r;
        size_t tlen = J->tcol >= 0 ? W->tlen[k] : 0;
        if (reserve(W, tlen + 2 + ((size_t)J->nout + J->nderiv) * (NUM_FORMAT_MAX + 1)) != 0)
            return -1;
        char *row = W->c.text + W->c.len, *p = row;
        const char *sep = "";
        if (J->tcol >= 0) {
            memcpy(p, W->t[k], tlen);   /* t passes through as written */
            p += tlen;
            sep = ",";
        }
        const double *o = W->out + k * (size_t)nout;
        if (J->opt->cmd == CMD_MASS) {
            /* M is symmetric: an entry below the diagonal with the same bits as its mirror
             * above gets the mirror's text, written earlier in the row; every entry but a
             * first one (no t) has a comma before it */
            size_t nv = (size_t)J->nv;
            int comma = *sep != '\0';
            for (size_t i = 0; i < nv; i++) {
                const double *oi = o + i * nv;
                for (size_t j = 0; j < i; j++) {
                    size_t mirror = j * nv + i;
                    *p++ = ',';
                    if (memcmp(&oi[j], &o[mirror], sizeof oi[j]) == 0) {
                        /* a copy of fixed length (the text is shorter, and the row's
                         * room has NUM_FORMAT_MAX bytes per entry) */
                        char text[MIRROR_COPY];
                        memcpy(text, row + W->mark[mirror], MIRROR_COPY);
                        memcpy(p, text, MIRROR_COPY);
                        p += W->mark_len[mirror];
                    } else {
                        p += format(oi[j], prec, p);
                    }
                }
                for (size_t j = i; j < nv; j++) {
                    *p = ',';
                    p += comma;
                    comma = 1;
                    W->mark[i * nv + j] = (size_t)(p - row);
                    size_t len = format(oi[j], prec, p);
                    W->mark_len[i * nv + j] = len;
                    p += len;
                }
            }
        } else {
            for (int i = 0; i < nout; i++) {
                if (*sep)
                    *p++ = ',';
                p += format(o[i], prec, p);
                sep = ",";
            }
        }
        for (int i = 0; id && i < 6; i++) {
            *p++ = ',';
            p += format(W->wrench[6 * k + (size_t)i], prec, p);
        }
        for (size_t i = 0; i < J->nderiv; i++) {
            *p++ = ',';
            p += format(W->deriv[k * J->nderiv + i], prec, p);
        }
        *p++ = '\n';
        W->c.len = (size_t)(p - W->c.text);
    }
    return 0;
}

static int is_blank(char c)
{
    return c == ' ' || c == '\t';
}

static void out_of_memory(worker *W)
{
    set_message(W, 0, "mbd %s: out of memory", cli_command_name(W->J->opt->cmd));
}

/* Parses, computes and formats the chunk's rows, a batch at a time, up to the first
 * error. */
static void process_chunk(worker *W)
{
    rows_job *J = W->J;
    char *p = W->c.buf, *end = W->c.buf + W->c.buf_len;
    long line = 0;
    W->c.len = 0;
    W->c.failed = 0;
    while (p < end && !W->c.failed) {
        int n = 0;
        while (n < J->batch_rows && p < end) {
            char *nl = memchr(p, '\n', (size_t)(end - p));
            char *e = nl ? nl : end, *next = nl ? nl + 1 : end;
            line++;
            size_t len = (size_t)(e - p);
            if (len > 0 && p[len - 1] == '\r')
                len--;
            p[len] = '\0';   /* the line end, or the chunk's spare byte */
            char *s = p;
            p = next;
            if (memchr(s, '\0', len)) {
                set_message(W, line, "NUL byte in the line (not a text file?)");
                break;
            }
            const char *first = s;
            while (is_blank(*first))
                first++;
            if (*first == '\0' || *first == '#')
                continue;
            W->row_line[n] = line;
            if (parse_row(W, s, len, n, line) != 0)
                break;
            n++;
        }
        int done = compute_rows(W, n);
        if (format_rows(W, done) != 0) {
            out_of_memory(W);
            W->c.len = 0;
            return;
        }
    }
    W->c.nlines = line;
}

/* Finds the last line end in buf[from, len). */
static char *last_newline(char *buf, size_t from, size_t len)
{
    for (size_t k = len; k > from; k--)
        if (buf[k - 1] == '\n')
            return buf + k - 1;
    return NULL;
}

/* Reads the next chunk into W->c.buf: the line start carried over from the chunk before,
 * then whole lines up to about CHUNK_BYTES (more for a longer line). Called under lock. */
static void read_chunk(rows_job *J, worker *W)
{
    W->c.buf_len = 0;
    W->c.len = 0;
    W->c.read_errno = 0;
    W->c.failed = 0;
    size_t want = J->carry_len + CHUNK_BYTES + 1;
    if (W->c.buf_cap < want) {
        char *b = realloc(W->c.buf, want);
        if (!b) {
            out_of_memory(W);
            J->eof = 1;
            return;
        }
        W->c.buf = b;
        W->c.buf_cap = want;
    }
    if (J->carry_len)   /* the carry is NULL until a chunk has ended mid-line */
        memcpy(W->c.buf, J->carry, J->carry_len);
    W->c.buf_len = J->carry_len;
    J->carry_len = 0;
    for (;;) {
        size_t from = W->c.buf_len, room = W->c.buf_cap - 1 - W->c.buf_len;
        errno = 0;
        size_t got = fread(W->c.buf + W->c.buf_len, 1, room, J->in);
        W->c.buf_len += got;
        if (got < room) {
            if (ferror(J->in))
                W->c.read_errno = errno ? errno : EIO;
            J->eof = 1;
            return;   /* the last line needs no line end */
        }
        char *nl = last_newline(W->c.buf, from, W->c.buf_len);
        if (nl) {
            size_t keep = (size_t)(nl + 1 - W->c.buf), rest = W->c.buf_len - keep;
            if (rest > J->carry_cap) {
                char *c = realloc(J->carry, rest);
                if (!c) {
                    out_of_memory(W);
                    J->eof = 1;
                    return;
                }
                J->carry = c;
                J->carry_cap = rest;
            }
            memcpy(J->carry, W->c.buf + keep, rest);
            J->carry_len = rest;
            W->c.buf_len = keep;
            return;
        }
        /* a line longer than the buffer: a bigger one */
        char *b = realloc(W->c.buf, 2 * W->c.buf_cap);
        if (!b) {
            out_of_memory(W);
            J->eof = 1;
            return;
        }
        W->c.buf = b;
        W->c.buf_cap *= 2;
    }
}

/* Writes the chunk's rows and its error, in input order. Called under lock. */
static void write_chunk(rows_job *J, const chunk_slot *c)
{
    if (J->stop)
        return;
    if (c->len > 0)
        fwrite(c->text, 1, c->len, J->out->fp);
    if (out_failed(J->out)) {
        J->stop = 1;   /* out_commit reports it */
        return;
    }
    if (c->failed && c->fail_line == 0) {
        fprintf(stderr, "%s\n", c->message);
    } else if (c->failed) {
        fprintf(stderr, "%s:%ld: %s\n", J->input_name, J->line_base + c->fail_line,
                c->message);
    } else if (c->read_errno) {
        fprintf(stderr, "%s:%ld: read error: %s\n", J->input_name,
                J->line_base + c->nlines + 1, strerror(c->read_errno));
    } else {
        J->line_base += c->nlines;
        return;
    }
    J->stop = 1;
    J->bad = 1;
}

/* Writes W's chunk, whose turn it is, then the parked chunks that follow it. Under lock. */
static void write_in_turn(rows_job *J, worker *W)
{
    write_chunk(J, &W->c);
    J->next_write++;
    for (int found = 1; found;) {
        found = 0;
        for (int k = 0; k < J->npark; k++) {
            chunk_slot *s = &J->park[k];
            if (s->chunk == J->next_write) {
                write_chunk(J, s);
                s->chunk = -1;
                J->next_write++;
                found = 1;
            }
        }
    }
    pthread_cond_broadcast(&J->turn);
}

/* A worker's loop: take the next chunk, process it, and write it if the chunks before it
 * are written, else park it (the one that writes the chunk before writes it too) and go
 * on; wait only when every parking slot is taken. */
static void *run_worker(void *arg)
{
    worker *W = arg;
    rows_job *J = W->J;
    pthread_mutex_lock(&J->lock);
    for (;;) {
        if (J->stop || J->eof) {
            pthread_mutex_unlock(&J->lock);
            return NULL;
        }
        W->c.chunk = J->next_chunk++;
        read_chunk(J, W);
        pthread_mutex_unlock(&J->lock);
        if (!W->c.failed)
            process_chunk(W);
        pthread_mutex_lock(&J->lock);
        for (;;) {
            if (J->next_write == W->c.chunk) {
                write_in_turn(J, W);
                break;
            }
            int k = 0;
            while (k < J->npark && J->park[k].chunk >= 0)
                k++;
            if (k < J->npark) {
                /* the slot's buffers become W's for the next chunk */
                chunk_slot free_slot = J->park[k];
                J->park[k] = W->c;
                W->c = free_slot;
                break;
            }
            pthread_cond_wait(&J->turn, &J->lock);
        }
    }
}

static void job_free(rows_job *J)
{
    for (int t = 0; t < J->nworkers; t++) {
        worker *W = &J->w[t];
        for (int g = 0; g < 3; g++)
            free(W->in[g]);
        free(W->out);
        free(W->wrench);
        free(W->deriv);
        free(W->t);
        free(W->tlen);
        free(W->field);
        free(W->flen);
        free(W->c.text);
        free(W->mark);
        free(W->mark_len);
        free(W->c.buf);
        free(W->row_line);
        mbd_data_free(W->data);
    }
    for (int k = 0; k < J->npark; k++) {
        free(J->park[k].buf);
        free(J->park[k].text);
    }
    free(J->park);
    free(J->qidx);
    free(J->src);
    free(J->carry);
    free(J->col_group);
    free(J->col_at);
    free(J->col_run);
    mbd_model_free(J->model);
    memset(J, 0, sizeof *J);
}

/* Loads the model and maps DOFs to coordinates. Returns 0 or the exit code. */
static int job_init(rows_job *J, const cli_options *o)
{
    memset(J, 0, sizeof *J);
    J->opt = o;
    int rc = cli_load_model(o, &J->model);
    if (rc)
        return rc;
    const char *cmd = cli_command_name(o->cmd);
    mbd_model *m = J->model;
    J->nq = mbd_model_nq(m);
    J->nv = mbd_model_nv(m);
    int nv = J->nv, nb = mbd_model_body_count(m);
    J->ngroups = o->cmd == CMD_MASS ? 1 : 3;
    J->nout = o->cmd == CMD_ID ? nv + 6 : o->cmd == CMD_MASS ? nv * nv : nv;
    if ((o->cmd == CMD_MASS && nv > 46340) || (o->derivatives && nv > 16384)) {
        fprintf(stderr, "mbd %s: '%s': %d DOFs, %s too large to write\n", cmd, o->model, nv,
                o->cmd == CMD_MASS ? "a mass matrix" : "derivatives");
        job_free(J);
        return EXIT_INPUT;
    }
    J->nderiv = o->derivatives ? 2 * (size_t)nv * (size_t)nv : 0;
    J->qidx = malloc((size_t)(nv > 0 ? nv : 1) * sizeof *J->qidx);
    J->src = malloc((size_t)(3 * nv + 1) * sizeof *J->src);
    if (!J->qidx || !J->src) {
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
        job_free(J);
        return EXIT_INPUT;
    }
    /* q columns carry DOF names, which needs one coordinate per DOF in every joint */
    int ok = J->nq == nv, root = -1;
    for (int i = 0; i < nv; i++)
        J->qidx[i] = -1;
    for (int b = 0; b < nb && ok; b++) {
        if (mbd_body_parent(m, b) == MBD_WORLD && root < 0)
            root = b;
        int a = mbd_body_dof_address(m, b), n = mbd_body_dof_count(m, b);
        int qa = mbd_body_q_address(m, b);
        for (int k = 0; k < n && ok; k++) {
            ok = a + k < nv && qa + k < J->nq && J->qidx[a + k] < 0;
            if (ok)
                J->qidx[a + k] = qa + k;
        }
    }
    for (int i = 0; i < nv && ok; i++)
        ok = J->qidx[i] >= 0;
    if (!ok || root < 0) {
        fprintf(stderr, "mbd %s: '%s': %s\n", cmd, o->model,
                root < 0 ? "the model has no body attached to the world"
                         : "the model's coordinates do not map one to one to its DOFs");
        job_free(J);
        return EXIT_INPUT;
    }
    /* the base wrench: the point's frame and the axes (mbd id --help) */
    int axes = o->wrench_axes == WRENCH_ROOT ? root : MBD_WORLD;
    J->frame.axes_body = axes;
    J->frame.point_body = o->wrench_point == WRENCH_ROOT    ? root
                          : o->wrench_point == WRENCH_GIVEN ? axes
                                                            : MBD_WORLD;
    J->frame.point = o->wrench_point == WRENCH_GIVEN ? o->wrench_xyz : NULL;
    return 0;
}

/* Matches the header against the needed columns, in time linear in their number. Returns
 * 0 or -1 after reporting. */
static int read_header(rows_job *J, const csv_reader *r)
{
    const mbd_model *m = J->model;
    int nv = J->nv, rc = -1;
    name_table cols = {0}, dofs = {0};
    char *name = NULL;
    if (names_init(&cols, r->nfield) != 0 || names_init(&dofs, (size_t)nv) != 0) {
        fprintf(stderr, "mbd %s: out of memory\n", cli_command_name(J->opt->cmd));
        goto done;
    }
    J->tcol = -1;
    for (size_t j = 0; j < r->nfield; j++) {
        const char *f = r->field[j];
        if (*f == '\0') {
            cli_report(r, "column %zu of the header has no name", j + 1);
            goto done;
        }
        long had = names_add(&cols, f, strlen(f), (int)j);
        if (had > 0) {
            cli_report(r, "column '%s' appears twice (columns %ld and %zu)", f, had, j + 1);
            goto done;
        }
        if (strcmp(f, "t") == 0)
            J->tcol = (int)j;
    }
    size_t longest = 0;
    for (int i = 0; i < nv; i++) {
        const char *d = mbd_model_dof_name(m, i);
        size_t n = strlen(d);
        longest = n > longest ? n : longest;
        names_add(&dofs, d, n, i);
    }
    if (cli_check_unmatched(r, &dofs, &dofs, J->opt) != 0)
        goto done;
    name = malloc(longest + 8);
    if (!name) {
        fprintf(stderr, "mbd %s: out of memory\n", cli_command_name(J->opt->cmd));
        goto done;
    }
    int missing = 0;
    for (int g = 0; g < J->ngroups; g++) {
        const char *prefix = group_prefix[J->opt->cmd][g];
        size_t lp = strlen(prefix);
        memcpy(name, prefix, lp);
        for (int i = 0; i < nv; i++) {
            const char *d = mbd_model_dof_name(m, i);
            size_t n = strlen(d);
            memcpy(name + lp, d, n + 1);
            int col = names_find(&cols, name, lp + n);
            J->src[g * nv + i] = col;
            if (col < 0 && missing++ < 8)
                cli_report(r, "missing column '%s'", name);
        }
    }
    if (missing > 8)
        cli_report(r, "... %d missing columns in all", missing);
    J->ncol = r->nfield;
    J->col_group = malloc(r->nfield + 1);
    J->col_at = malloc((r->nfield + 1) * sizeof *J->col_at);
    J->col_run = malloc((r->nfield + 1) * sizeof *J->col_run);
    if (!J->col_group || !J->col_at || !J->col_run) {
        fprintf(stderr, "mbd %s: out of memory\n", cli_command_name(J->opt->cmd));
        goto done;
    }
    for (size_t j = 0; j < r->nfield; j++)
        J->col_group[j] = (signed char)((int)j == J->tcol ? COL_T : COL_SKIP);
    for (int g = 0; g < J->ngroups && !missing; g++)
        for (int i = 0; i < nv; i++) {
            int col = J->src[g * nv + i];
            J->col_group[col] = (signed char)g;
            J->col_at[col] = g == 0 ? J->qidx[i] : i;
        }
    for (size_t j = r->nfield, run = 0; j-- > 0;) {
        int g = J->col_group[j];
        int follows = j + 1 < r->nfield && g >= 0 && J->col_group[j + 1] == g &&
                      J->col_at[j + 1] == J->col_at[j] + 1;
        J->col_run[j] = g < 0 ? 0 : follows ? J->col_run[j + 1] + 1 : 1;
        run = g == COL_SKIP ? run + 1 : 0;
        if (run)
            J->col_at[j] = (int)run;
    }
    rc = missing ? -1 : 0;
done:
    free(name);
    names_free(&cols);
    names_free(&dofs);
    return rc;
}

static void write_header(FILE *fp, const rows_job *J)
{
    const char *sep = "";
    if (J->tcol >= 0) {
        fputs("t", fp);
        sep = ",";
    }
    int nv = J->nv;
    switch (J->opt->cmd) {
    case CMD_ID: {
        static const char *const base[6] = {"base.tx", "base.ty", "base.tz",
                                            "base.fx", "base.fy", "base.fz"};
        for (int i = 0; i < nv; i++, sep = ",")
            fprintf(fp, "%stau.%s", sep, mbd_model_dof_name(J->model, i));
        for (int k = 0; k < 6; k++, sep = ",")
            fprintf(fp, "%s%s", sep, base[k]);
        for (int g = 0; g < 2 && J->nderiv; g++)
            for (int i = 0; i < nv; i++)
                for (int j = 0; j < nv; j++)
                    fprintf(fp, ",%s.%s.%s", g == 0 ? "dtau_dq" : "dtau_dqd",
                            mbd_model_dof_name(J->model, i), mbd_model_dof_name(J->model, j));
        break;
    }
    case CMD_MASS:
        for (int i = 0; i < nv; i++)
            for (int j = 0; j < nv; j++, sep = ",")
                fprintf(fp, "%sM.%d.%d", sep, i, j);
        break;
    case CMD_FD:
        for (int i = 0; i < nv; i++, sep = ",")
            fprintf(fp, "%sqdd.%s", sep, mbd_model_dof_name(J->model, i));
        break;
    case CMD_INFO:
    case CMD_SIMULATE:
    case CMD_IDENTIFY:
        break;
    }
    fputc('\n', fp);
}

/* The workers and their buffers for batches of J->batch_rows rows. Returns 0 or -1 (out
 * of memory). */
static int workers_init(rows_job *J)
{
    size_t ncol = J->ncol, nout = (size_t)J->nout, nv = (size_t)J->nv;
    nout += J->nderiv;
    size_t big = ncol > nout ? ncol : nout;
    size_t rows = ((size_t)1 << 16) / (big + 1);
    rows = rows < 1 ? 1 : rows > MAX_BATCH_ROWS ? MAX_BATCH_ROWS : rows;
    int threads = J->opt->threads;
    if (threads <= 0) {
        long cpus = sysconf(_SC_NPROCESSORS_ONLN);
        threads = cpus < 1 ? 1 : cpus > MAX_WORKERS ? MAX_WORKERS : (int)cpus;
    }
    J->batch_rows = (int)rows;
    J->nworkers = threads;
    /* two chunks ahead per worker: a worker that finished early goes on */
    J->npark = 2 * threads;
    J->park = calloc((size_t)J->npark, sizeof *J->park);
    if (!J->park)
        return -1;
    for (int k = 0; k < J->npark; k++)
        J->park[k].chunk = -1;
    for (int t = 0; t < threads; t++) {
        worker *W = &J->w[t];
        W->J = J;
        W->data = mbd_data_create(J->model);
        for (int g = 0; g < J->ngroups; g++)
            W->in[g] = calloc(rows * (g == 0 ? (size_t)J->nq : nv) + 1, sizeof(double));
        W->out = calloc(rows * (J->opt->cmd == CMD_ID ? nv : nout) + 1, sizeof(double));
        W->wrench = calloc(rows * 6, sizeof(double));
        if (J->nderiv) {
            W->deriv = calloc(rows * J->nderiv, sizeof(double));
            if (!W->deriv)
                return -1;
        }
        W->row_line = calloc(rows, sizeof *W->row_line);
        W->t = calloc(rows, sizeof *W->t);
        W->tlen = calloc(rows, sizeof *W->tlen);
        W->field = calloc(ncol + 1, sizeof *W->field);
        W->flen = calloc(ncol + 1, sizeof *W->flen);
        if (J->opt->cmd == CMD_MASS) {
            W->mark = calloc(nout + 1, sizeof *W->mark);
            W->mark_len = calloc(nout + 1, sizeof *W->mark_len);
            if (!W->mark || !W->mark_len)
                return -1;
        }
        if (!W->data || !W->in[0] || (J->ngroups == 3 && (!W->in[1] || !W->in[2])) ||
            !W->out || !W->wrench || !W->row_line || !W->t || !W->tlen || !W->field ||
            !W->flen)
            return -1;
    }
    return 0;
}

/* Runs the workers on the rest of the input: every worker thread and this one take chunks
 * in turn. Returns 0, or -1 after a reported bad row or read error. */
static int run_rows(rows_job *J, csv_reader *r, out_file *out)
{
    J->in = r->fp;
    /* read front to back once: a larger read-ahead (a pipe or a terminal ignores it) */
    (void)posix_fadvise(fileno(r->fp), 0, 0, POSIX_FADV_SEQUENTIAL);
    J->out = out;
    J->line_base = r->line;
    pthread_mutex_init(&J->lock, NULL);
    pthread_cond_init(&J->turn, NULL);
    pthread_t thread[MAX_WORKERS];
    int started = 1;
    for (; started < J->nworkers; started++)
        if (pthread_create(&thread[started], NULL, run_worker, &J->w[started]) != 0)
            break;   /* fewer threads do the same work */
    run_worker(&J->w[0]);
    for (int t = 1; t < started; t++)
        pthread_join(thread[t], NULL);
    pthread_cond_destroy(&J->turn);
    pthread_mutex_destroy(&J->lock);
    return J->bad ? -1 : 0;
}

int cmd_rows(const cli_options *o)
{
    const char *cmd = cli_command_name(o->cmd);
    rows_job *J = malloc(sizeof *J);
    if (!J) {
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
        return EXIT_INPUT;
    }
    int rc = job_init(J, o);
    if (rc) {
        free(J);
        return rc;
    }
    csv_reader r;
    if (csv_open(&r, o->input) != 0) {
        fprintf(stderr, "mbd %s: cannot open '%s': %s\n", cmd, o->input, strerror(errno));
        job_free(J);
        free(J);
        return EXIT_INPUT;
    }
    J->input_name = r.name;
    out_file out = {0};
    int opened = 0;
    rc = EXIT_INPUT;
    int k = csv_next(&r);
    if (k == 0) {
        fprintf(stderr, "%s: no header line (the file is empty)\n", r.name);
        goto done;
    }
    if (k == -2)
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
    if (k < 0 || read_header(J, &r) != 0)
        goto done;
    if (workers_init(J) != 0) {
        fprintf(stderr, "mbd %s: out of memory\n", cmd);
        goto done;
    }
    if (out_open(&out, o->output) != 0)
        goto done;
    opened = 1;
    write_header(out.fp, J);
    if (run_rows(J, &r, &out) == 0)
        rc = EXIT_OK;
done:
    if (opened) {
        if (rc == EXIT_OK) {
            if (out_commit(&out) != 0)
                rc = EXIT_INPUT;
        } else {
            out_abort(&out);
        }
    }
    csv_close(&r);
    job_free(J);
    free(J);
    return rc;
}
