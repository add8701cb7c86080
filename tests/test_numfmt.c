/*
 * test_numfmt.c - the mbd tool's number conversions (libmbd/cli/numfmt.c) against the C
 * library's strtod and printf, which are exact: every double written reads back to the
 * same bits (through strtod and through num_parse), in no more digits than the shortest
 * correctly rounded printf output that reads back; num_parse gives strtod's bits for
 * random decimal texts, ties, subnormals and the edges of the range; num_parse_prefix
 * reads a number inside a line (the tool's fast path) as num_parse reads it alone, and the
 * CSV reader's field skipping finds the commas a plain scan finds.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../libmbd/cli/csv.h"
#include "../libmbd/cli/numfmt.h"

/* The random sweeps' lengths; MBD_TEST_SHORT (set by `make valgrind`, where every call
 * is some 30 times slower) takes a twentieth of each */
static long sweep(long n)
{
    return getenv("MBD_TEST_SHORT") ? n / 20 : n;
}

static uint64_t rng = 0x9E3779B97F4A7C15ull;

static uint64_t next_u64(void)
{
    /* xorshift64* */
    rng ^= rng >> 12;
    rng ^= rng << 25;
    rng ^= rng >> 27;
    return rng * 2685821657736338717ull;
}

static double from_bits(uint64_t b)
{
    double x;
    memcpy(&x, &b, sizeof x);
    return x;
}

static uint64_t bits_of(double x)
{
    uint64_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

/* significant digits of a decimal text */
static int sig_digits(const char *s)
{
    int n = 0, started = 0, trailing = 0;
    for (; *s && *s != 'e' && *s != 'E'; s++) {
        if (*s < '0' || *s > '9')
            continue;
        if (*s != '0')
            started = 1;
        if (started) {
            n++;
            trailing = *s == '0' ? trailing + 1 : 0;
        }
    }
    return n - trailing;
}

/* the fewest digits of a correctly rounded %.*e that read back to x */
static int shortest_printf(double x)
{
    char buf[64];
    for (int p = 1; p <= 17; p++) {
        snprintf(buf, sizeof buf, "%.*e", p - 1, x);
        if (strtod(buf, NULL) == x)
            return p;
    }
    return 17;
}

/* x written, then read back by strtod and by num_parse: the same bits */
static void check_round_trip(double x, int compare_length)
{
    char out[NUM_FORMAT_MAX + 8];
    memset(out, 'X', sizeof out);
    size_t n = num_format(x, out);
    assert_true(n < NUM_FORMAT_MAX);
    assert_int_equal(strlen(out), n);
    double back = strtod(out, NULL), mine = 0.0;
    if (bits_of(back) != bits_of(x))
        fprintf(stderr, "%a (%.17g) written as '%s' reads back as %a\n", x, x, out, back);
    assert_true(bits_of(back) == bits_of(x));
    assert_int_equal(num_parse(out, n, &mine), 0);
    assert_true(bits_of(mine) == bits_of(x));
    if (compare_length && x != 0) {
        int ref = shortest_printf(x), got = sig_digits(out);
        if (got > ref)
            fprintf(stderr, "%.17g: '%s' has %d digits, %d suffice\n", x, out, got, ref);
        assert_true(got <= ref);
    }
}

static void test_format_random_bits(void **state)
{
    (void)state;
    /* every exponent, subnormals included (NaN and Inf patterns are skipped) */
    for (long k = 0; k < sweep(2000000); k++) {
        double x = from_bits(next_u64());
        if (!isfinite(x))
            continue;
        check_round_trip(x, k < 20000);
    }
    /* subnormals and the smallest normals, densely */
    for (long k = 0; k < sweep(300000); k++) {
        double x = from_bits(next_u64() % (1ull << 53));
        check_round_trip(x, k < 5000);
        check_round_trip(-x, 0);
    }
    /* powers of two (the rounding interval is lopsided) and their neighbours */
    for (int e = -1074; e <= 1023; e++) {
        double x = ldexp(1.0, e);
        check_round_trip(x, 1);
        check_round_trip(nextafter(x, 0), 1);
        check_round_trip(nextafter(x, INFINITY), 1);
    }
    /* short decimals and integers */
    for (int k = 0; k < 20000; k++) {
        char buf[64];
        snprintf(buf, sizeof buf, "%de%d", (int)(next_u64() % 100000),
                 (int)(next_u64() % 600) - 300);
        check_round_trip(strtod(buf, NULL), 1);
        check_round_trip((double)(int64_t)(next_u64() >> (next_u64() % 64)), 1);
    }
}

/* A decimal text as its significant digits (no leading or trailing zeros) and the
 * decimal exponent of the first one. */
static void decimal_of(const char *s, char *digits, int *nd, int *exp10)
{
    int n = 0, before_point = -1, lz = 0, started = 0;
    const char *c = s;
    for (; *c && *c != 'e' && *c != 'E'; c++) {
        if (*c == '.') {
            before_point = n + lz;
        } else if (*c >= '0' && *c <= '9') {
            if (*c == '0' && !started) {
                lz++;
            } else {
                started = 1;
                digits[n++] = *c;
            }
        }
    }
    if (before_point < 0)
        before_point = n + lz;
    while (n > 1 && digits[n - 1] == '0')
        n--;
    *nd = n;
    *exp10 = before_point - 1 - lz + (*c ? atoi(c + 1) : 0);
}

/* The correctly rounded shortest decimal that reads back, as printf writes it, against
 * num_format's text: the same digits and exponent (which num_format must pick: it is the
 * nearest to x of the shortest ones), whatever the layout. */
static void check_nearest(double x)
{
    char ref[64], out[NUM_FORMAT_MAX + 8], dr[40], dm[40];
    snprintf(ref, sizeof ref, "%.*e", shortest_printf(x) - 1, x);
    num_format(x, out);
    int nr, xr, nm, xm;
    decimal_of(ref, dr, &nr, &xr);
    decimal_of(out, dm, &nm, &xm);
    int same = nr == nm && memcmp(dr, dm, (size_t)nr) == 0 && xr == xm &&
               (x < 0) == (out[0] == '-');
    if (!same)
        fprintf(stderr, "%a: '%s', printf's shortest '%s'\n", x, out, ref);
    assert_true(same);
}

static void test_format_nearest_and_layouts(void **state)
{
    (void)state;
    /* random bit patterns over every exponent */
    for (long k = 0; k < sweep(100000); k++) {
        double x = from_bits(next_u64());
        if (isfinite(x) && x != 0)
            check_nearest(x);
    }
    /* random doubles of the size results have: every layout, from 0.00000ddd (exponent
     * -6) through ddd.ddd and 16-digit integers to d.ddde+16 */
    for (long k = 0; k < sweep(200000); k++) {
        double m = (double)(next_u64() >> 11) / 9007199254740992.0 + 0.1;
        double x = m * pow(10.0, (double)((int)(next_u64() % 26) - 8));
        check_round_trip(x, 0);
        check_nearest(k & 1 ? x : -x);
    }
    /* decimals of exactly 15, 16 and 17 significant digits read in: the formatter must
     * find them again (15 always survive; 16 and 17 give the shortest that does) */
    char buf[64];
    for (long k = 0; k < sweep(100000); k++) {
        int digits = 15 + (int)(k % 3);
        uint64_t lo = 1, span;
        for (int d = 1; d < digits; d++)
            lo *= 10;
        span = 9 * lo;
        snprintf(buf, sizeof buf, "%llue%d", (unsigned long long)(lo + next_u64() % span),
                 (int)(next_u64() % 60) - 30 - digits);
        double x = strtod(buf, NULL);
        check_round_trip(x, 0);
        check_nearest(x);
        if (digits == 15) {
            char out[NUM_FORMAT_MAX];
            num_format(x, out);
            assert_true(sig_digits(out) <= 15);
        }
    }
    /* integers up to 2^53 and the layouts' edges */
    for (long k = 0; k < sweep(50000); k++) {
        double x = (double)(next_u64() >> (11 + next_u64() % 50));
        if (x != 0)
            check_nearest(x);
    }
    static const double edges[] = {
        1e-5, 9.999999999999999e-6, 1.0000000000000001e-5, 0.000012345678901234567,
        1e15, 999999999999999.9, 9999999999999998, 1e16, 1.2345678901234567e15,
        123456789012345.67, 1.7976931348623157e308, 4.9406564584124654e-324,
        2.2250738585072009e-308, 0.1, 0.7, 5e-324, 1e23, 8.41e21, 5.0e-5,
    };
    for (size_t k = 0; k < sizeof edges / sizeof edges[0]; k++) {
        check_round_trip(edges[k], 1);
        check_nearest(edges[k]);
        check_nearest(-edges[k]);
    }
}

/* The text num_format must write for x, byte for byte, built from printf's shortest
 * digits: plain for decimal exponents -5..15 (0.000ddd, ddd000, ddd.ddd), else d.ddde+XX
 * with at least two exponent digits. */
static void expected_text(double x, char *out)
{
    char ref[64], d[40];
    int nd, e;
    snprintf(ref, sizeof ref, "%.*e", shortest_printf(x) - 1, x);
    decimal_of(ref, d, &nd, &e);
    char *p = out;
    if (x < 0)
        *p++ = '-';
    if (e >= -5 && e <= 15) {
        if (e < 0) {
            p += sprintf(p, "0.");
            for (int i = 0; i < -e - 1; i++)
                *p++ = '0';
            memcpy(p, d, (size_t)nd);
            p += nd;
        } else if (nd <= e + 1) {
            memcpy(p, d, (size_t)nd);
            p += nd;
            for (int i = nd; i < e + 1; i++)
                *p++ = '0';
        } else {
            memcpy(p, d, (size_t)e + 1);
            p += e + 1;
            *p++ = '.';
            memcpy(p, d + e + 1, (size_t)(nd - e - 1));
            p += nd - e - 1;
        }
    } else {
        *p++ = d[0];
        if (nd > 1) {
            *p++ = '.';
            memcpy(p, d + 1, (size_t)nd - 1);
            p += nd - 1;
        }
        p += sprintf(p, "e%c%02d", e < 0 ? '-' : '+', e < 0 ? -e : e);
    }
    *p = '\0';
}

static void check_exact_text(double x)
{
    char want[64], out[NUM_FORMAT_MAX + 8];
    memset(out, 'X', sizeof out);
    expected_text(x, want);
    size_t n = num_format(x, out);
    if (strcmp(out, want) != 0 || n != strlen(want))
        fprintf(stderr, "%a: '%s', expected '%s'\n", x, out, want);
    assert_string_equal(out, want);
    assert_int_equal(n, strlen(want));
}

/* Every layout byte for byte: each count of digits before the point (1..16, the point
 * falling in the first or the second 8 digits) with each count after it, the 0.000ddd and
 * exponent forms, subnormals (the digit count taken from the digits themselves) and
 * multiples of ten (the shorter candidate of the rounding interval). */
static void test_format_exact_layouts(void **state)
{
    (void)state;
    for (int nd = 1; nd <= 17; nd++) {
        for (int e = -8; e <= 18; e++) {
            for (int r = 0; r < 40; r++) {
                char buf[64];
                uint64_t lo = 1;
                for (int i = 1; i < nd; i++)
                    lo *= 10;
                uint64_t digits = lo + next_u64() % (9 * lo);
                snprintf(buf, sizeof buf, "%llue%d", (unsigned long long)digits, e - nd + 1);
                double x = strtod(buf, NULL);
                check_exact_text(x);
                check_exact_text(-x);
                check_exact_text(nextafter(x, 0));
            }
        }
    }
    for (long k = 0; k < sweep(100000); k++) {
        double x = from_bits(next_u64());
        if (isfinite(x) && x != 0)
            check_exact_text(x);
        check_exact_text(from_bits(1 + next_u64() % ((1ull << 52) - 1)));   /* subnormal */
        double m = (double)(next_u64() >> 11) / 9007199254740992.0 + 0.1;
        check_exact_text(m * pow(10.0, (double)((int)(next_u64() % 26) - 8)));
    }
}

static void test_format_cases(void **state)
{
    (void)state;
    static const struct {
        double x;
        const char *text;
    } cases[] = {
        {0.0, "0"}, {1.0, "1"}, {-2.5, "-2.5"}, {0.1, "0.1"}, {0.3, "0.3"},
        {100.0, "100"}, {1e15, "1000000000000000"}, {1e16, "1e+16"}, {1e23, "1e+23"},
        {1e-5, "0.00001"}, {1.5e-6, "1.5e-06"}, {123456.789, "123456.789"},
        {DBL_MAX, "1.7976931348623157e+308"}, {DBL_MIN, "2.2250738585072014e-308"},
        {4.9406564584124654e-324, "5e-324"}, {1.0 / 3.0, "0.3333333333333333"},
        {9007199254740993.0, "9007199254740992"}, {0.003, "0.003"},
    };
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char out[NUM_FORMAT_MAX];
        num_format(cases[k].x, out);
        if (strcmp(out, cases[k].text) != 0)
            fprintf(stderr, "%.17g: '%s', expected '%s'\n", cases[k].x, out, cases[k].text);
        assert_string_equal(out, cases[k].text);
    }
    char out[NUM_FORMAT_MAX];
    num_format(-0.0, out);
    assert_string_equal(out, "-0");
    num_format(INFINITY, out);
    assert_string_equal(out, "inf");
    num_format(-INFINITY, out);
    assert_string_equal(out, "-inf");
    num_format(NAN, out);
    assert_string_equal(out, "nan");
    double z = 1.0;
    assert_int_equal(num_parse("-0", 2, &z), 0);
    assert_true(bits_of(z) == bits_of(-0.0));
}

/* num_parse and strtod agree on a text, also on rejecting it */
static void check_parse(const char *s)
{
    size_t n = strlen(s);
    char *end;
    double ref = strtod(s, &end), got = 12345.0;
    int ok = n > 0 && end == s + n && isfinite(ref);
    int rc = num_parse(s, n, &got);
    if (rc != (ok ? 0 : -1) || (ok && bits_of(got) != bits_of(ref)))
        fprintf(stderr, "'%s': num_parse %d %a, strtod %a\n", s, rc, got, ref);
    assert_int_equal(rc, ok ? 0 : -1);
    if (ok)
        assert_true(bits_of(got) == bits_of(ref));
    else
        assert_true(got == 12345.0);   /* untouched */
}

static void test_parse_random_texts(void **state)
{
    (void)state;
    char buf[128];
    for (long k = 0; k < sweep(300000); k++) {
        /* 1 to 20 digits, a point somewhere, an exponent over the whole range */
        int nd = 1 + (int)(next_u64() % 20), point = (int)(next_u64() % (uint64_t)(nd + 1));
        char *p = buf;
        if (next_u64() & 1)
            *p++ = '-';
        for (int d = 0; d < nd; d++) {
            if (d == point && (k & 2))
                *p++ = '.';
            *p++ = (char)('0' + next_u64() % 10);
        }
        int e = (int)(next_u64() % 700) - 350;
        sprintf(p, "e%d", e);
        check_parse(buf);
    }
    /* the tool's own output of random doubles, and that output one digit off */
    for (long k = 0; k < sweep(300000); k++) {
        double x = from_bits(next_u64());
        if (!isfinite(x))
            continue;
        snprintf(buf, sizeof buf, "%.17g", x);
        check_parse(buf);
        snprintf(buf, sizeof buf, "%.*e", (int)(next_u64() % 20), x);
        check_parse(buf);
    }
}

static void test_parse_ties_and_edges(void **state)
{
    (void)state;
    char buf[128];
    /* exact midpoints between neighbouring doubles above 2^53: odd integers */
    for (int k = 0; k < 50000; k++) {
        uint64_t w = (1ull << 53) + (next_u64() % (1ull << 53));
        snprintf(buf, sizeof buf, "%llu", (unsigned long long)(w | 1));
        check_parse(buf);
        snprintf(buf, sizeof buf, "%llu", (unsigned long long)((w << (next_u64() % 11)) | 1));
        check_parse(buf);
    }
    /* midpoints of small doubles, written exactly (x + ulp/2 has few enough digits) */
    for (int k = 0; k < 20000; k++) {
        double x = (double)(next_u64() % 100000) / 1024.0;
        long double mid = ((long double)x + (long double)nextafter(x, INFINITY)) / 2;
        snprintf(buf, sizeof buf, "%.40Lg", mid);
        check_parse(buf);
    }
    static const char *const texts[] = {
        "0", "-0", "+1", "00012", "1.", ".5", "-.5", "1e5", "1E-5", "1e+05", "0.000e10",
        "4.9406564584124654e-324", "2.4703282292062327e-324", "2.4703282292062328e-324",
        "2.2250738585072011e-308", "2.2250738585072014e-308", "1.7976931348623157e308",
        "1.7976931348623158e308", "1.7976931348623159e308", "1e309", "1e-400", "9e-325",
        "123456789012345678901234567890", "0.1234567890123456789012", "1e99999999999",
        "1e-99999999999", "0x1p3", "-0x1.8p-1", "inf", "-inf", "nan", "infinity", "",
        "-", "+", ".", "e5", "1e", "1e+", "1x", "--1", "1 ", " 1", "1.2.3", "1e5.5",
        "9007199254740993", "9007199254740992.5", "18446744073709551615",
        "18446744073709551616", "1844674407370955161.5",
    };
    for (size_t k = 0; k < sizeof texts / sizeof texts[0]; k++)
        check_parse(texts[k]);
    /* a field need not be NUL-terminated */
    double x;
    assert_int_equal(num_parse("2.5,7", 3, &x), 0);
    assert_true(x == 2.5);
    assert_int_equal(num_parse("2.5,7", 4, &x), -1);
}

/* Numbers followed by the rest of a line, as the tool reads its rows: every length of
 * fraction (the fast path reads 16 bytes at a time, and digits after the number's end must
 * not leak into it), integer parts around the 1000 where the fast path stops, exponents. */
static void test_parse_prefix_in_lines(void **state)
{
    (void)state;
    char line[256], num[64];
    for (long k = 0; k < sweep(400000); k++) {
        uint64_t r = next_u64();
        int ip = (int)(r % 5), nf = (int)((r >> 3) % 24), form = (int)((r >> 8) % 4);
        char *p = num;
        if (r & (1ull << 12))
            *p++ = '-';
        static const char *const ints[5] = {"0", "7", "999", "1000", "123456789"};
        p += sprintf(p, "%s", ints[ip]);
        if (form != 3) {
            *p++ = '.';
            for (int d = 0; d < nf; d++)
                *p++ = (char)('0' + next_u64() % 10);
        }
        if (form == 1)
            p += sprintf(p, "e%d", (int)(next_u64() % 80) - 40);
        *p = '\0';
        if (form == 2) {
            /* the tool's own text of a random double */
            double x = from_bits(next_u64());
            if (!isfinite(x))
                continue;
            num_format(x, num);
        }
        /* then a comma and digits (or the line's end) */
        size_t n = strlen(num);
        int tail = (int)(next_u64() % 3);
        snprintf(line, sizeof line, "%s%s", num,
                 tail == 0 ? "" : tail == 1 ? ",12345678901234567890" : ",9,8");
        double ref = strtod(num, NULL), got = 0;
        const char *stop = NULL;
        int rc = num_parse_prefix(line, line + strlen(line), &got, &stop);
        if (rc == 1) {
            if (stop != line + n || bits_of(got) != bits_of(ref))
                fprintf(stderr, "'%s': %a, stop at %d; strtod %a\n", line, got,
                        (int)(stop - line), ref);
            assert_true(stop == line + n);
            assert_true(bits_of(got) == bits_of(ref));
        }
        /* and the whole field */
        assert_int_equal(num_parse(line, n, &got), 0);
        assert_true(bits_of(got) == bits_of(ref));
    }
    /* the forms the tool writes take the fast path (a 0 return is only for the slow cases) */
    static const char *const fast[] = {
        "0.5255388021469116,1", "-0.27367401123046875,2", "1.5e-06,3", "123456.789,4",
        "0.000012345678901234567,5", "-0,6", "4.9406564584124654e-300,7",
    };
    for (size_t k = 0; k < sizeof fast / sizeof fast[0]; k++) {
        double got;
        const char *stop;
        assert_int_equal(num_parse_prefix(fast[k], fast[k] + strlen(fast[k]), &got, &stop), 1);
        assert_true(*stop == ',');
        assert_true(bits_of(got) == bits_of(strtod(fast[k], NULL)));
    }
}

/* The other shapes the tool writes and reads back, inside lines, against strtod: integer
 * parts of 1 to 17 digits, fractions of 0 to 26 digits after runs of leading zeros (as in
 * -0.000ddd), exponents of 1 to 4 digits with or without a sign, and lines that end at
 * every distance from the number (the straight-line paths read ahead of it). */
static void test_parse_shapes_in_lines(void **state)
{
    (void)state;
    char line[256], num[96];
    static const char *const tails[] = {"", ",", ",1", ",-0.5", ",12345", ",e5,1",
                                        ",123456789012345678901234567890"};
    long fast = 0;
    for (long k = 0; k < sweep(600000); k++) {
        uint64_t r = next_u64();
        int ni = 1 + (int)(r % 17), nz = (int)((r >> 5) % 8), nf = (int)((r >> 8) % 27);
        int form = (int)((r >> 13) % 4), point = form != 3 || ((r >> 15) & 1);
        char *p = num;
        if ((r >> 16) & 1)
            *p++ = '-';
        else if (((r >> 17) & 7) == 0)
            *p++ = '+';
        if (((r >> 20) & 3) == 0)
            ni = 1, *p++ = '0';   /* 0.ddd */
        else
            for (int d = 0; d < ni; d++)
                *p++ = (char)((d == 0 ? '1' : '0') + next_u64() % (d == 0 ? 9 : 10));
        if (point) {
            *p++ = '.';
            for (int d = 0; d < nf; d++)
                *p++ = d < nz ? '0' : (char)('0' + next_u64() % 10);
        }
        if (form >= 2) {
            int e = (int)(next_u64() % 700) - 350, sign = (int)(next_u64() % 3);
            int width = 1 + (int)(next_u64() % 4);
            p += sprintf(p, "%c%s%0*d", (r >> 22) & 1 ? 'e' : 'E',
                         e < 0 ? "-" : sign == 0 ? "+" : "", width, e < 0 ? -e : e);
        }
        *p = '\0';
        size_t n = strlen(num);
        const char *tail = tails[(r >> 24) % (sizeof tails / sizeof tails[0])];
        snprintf(line, sizeof line, "%s%s", num, tail);
        size_t len = strlen(line);
        /* the line may also end anywhere in the tail */
        if (len > n && ((r >> 28) & 1))
            len = n + (size_t)(next_u64() % (len - n + 1));
        char *endp;
        double ref = strtod(num, &endp), got = 0;
        const char *stop = NULL;
        int rc = num_parse_prefix(line, line + len, &got, &stop);
        if (rc == 1) {
            if (stop != line + n || bits_of(got) != bits_of(ref))
                fprintf(stderr, "'%.*s': %a, stop at %d; strtod %a\n", (int)len, line, got,
                        (int)(stop - line), ref);
            assert_true(stop == line + n);
            assert_true(bits_of(got) == bits_of(ref));
            fast++;
        }
        if (isfinite(ref) && endp == num + n) {
            assert_int_equal(num_parse(line, n, &got), 0);
            assert_true(bits_of(got) == bits_of(ref));
        }
    }
    assert_true(fast > sweep(600000) / 2);
    /* the tool's shapes take the fast paths (0 is only for the slow cases) */
    static const char *const shapes[] = {
        "-25.382781119083287,1", "657.4377012496207,2", "-2513.2024472255835,3",
        "-0.00012345678901234567,4", "1.2345678901234567e-06,5", "-9.87654321e+123,6",
        "5e-06,7", "123456789012345.6,8", "42,9", "0.000012345678901234567e-300,10",
    };
    for (size_t k = 0; k < sizeof shapes / sizeof shapes[0]; k++) {
        double got;
        const char *stop;
        assert_int_equal(num_parse_prefix(shapes[k], shapes[k] + strlen(shapes[k]), &got, &stop),
                         1);
        assert_true(*stop == ',');
        assert_true(bits_of(got) == bits_of(strtod(shapes[k], NULL)));
    }
}

/* csv_nth_comma against a scan one byte at a time, on lines of short and long fields */
/* One random number of num_parse_list's common shape, [-]d.d and 0 to 16 more digits (the
 * first digit often 0, as in the tool's output for values under 1), of [-]0.000ddd, or
 * of another shape at times (more digits, an exponent, an integer) that takes
 * num_parse_prefix. */
static void random_list_number(char *num)
{
    uint64_t r = next_u64();
    char *p = num;
    if (r & 1)
        *p++ = '-';
    int form = (int)((r >> 1) % 16);
    if (form == 0) {
        sprintf(p, "%d.%de%d", (int)((r >> 8) % 100), (int)((r >> 20) % 1000),
                (int)((r >> 32) % 40) - 20);
        return;
    }
    if (form == 1) {
        sprintf(p, "%d", (int)((r >> 8) % 100000));
        return;
    }
    if (form == 3) {
        /* 0.000ddd: 1 to 16 zeros, then 1 to 19 digits from a nonzero one */
        p += sprintf(p, "0.%.*s%d", 1 + (int)((r >> 8) % 16), "0000000000000000",
                     1 + (int)((r >> 16) % 9));
        for (int d = (int)((r >> 24) % 19); d > 0; d--)
            *p++ = (char)('0' + next_u64() % 10);
        *p = '\0';
        return;
    }
    *p++ = (char)('0' + ((r >> 5) & 1 ? (r >> 8) % 10 : 0));
    *p++ = '.';
    int more = form == 2 ? 17 + (int)((r >> 12) % 4) : (int)((r >> 12) % 18);
    for (int d = 0; d <= more; d++)
        *p++ = (char)('0' + next_u64() % 10);
    *p = '\0';
}

/* The numbers of a line, read at once, against strtod on each: random texts of the common
 * shape and of others mixed, the tool's own texts of doubles up to 10 in magnitude, and
 * decimals of 17 digits next to the midpoints between doubles (where the one product the
 * common shape uses may not decide: those must come back exact too). */
static void test_parse_list(void **state)
{
    (void)state;
    enum { MAXN = 12 };
    char line[MAXN * 40], num[MAXN][48];
    for (long k = 0; k < sweep(100000); k++) {
        int n = 1 + (int)(next_u64() % MAXN), kind = (int)(k % 3);
        char *p = line;
        for (int i = 0; i < n; i++) {
            if (kind == 0) {
                random_list_number(num[i]);
            } else {
                /* a random double below 10 in magnitude: its own text, or a 17-digit
                 * decimal a hair from the midpoint above it */
                double x = from_bits((next_u64() & 0x801FFFFFFFFFFFFFull) | 0x3E00000000000000ull);
                while (fabs(x) >= 10)
                    x /= 16;
                if (kind == 1) {
                    num_format(x, num[i]);
                } else {
                    long double mid = ((long double)x + (long double)nextafter(x, 2 * x)) / 2;
                    snprintf(num[i], sizeof num[i], "%.16Lf", mid);
                }
            }
            p += sprintf(p, "%s%s", i ? "," : "", num[i]);
        }
        /* sometimes more fields after the n to read */
        int extra = (int)(next_u64() % 3) == 0;
        if (extra)
            p += sprintf(p, ",0.5");
        const char *end = line + strlen(line), *stop = NULL;
        double got[MAXN + 1];
        size_t m = num_parse_list(line, end, got, (size_t)n, &stop);
        assert_true(m <= (size_t)n);
        /* every one parsed is strtod's; the count stops only before a text it leaves */
        const char *at = line;
        for (size_t i = 0; i < m; i++) {
            double ref = strtod(num[i], NULL);
            if (bits_of(got[i]) != bits_of(ref))
                fprintf(stderr, "'%s': %a, strtod %a\n", num[i], got[i], ref);
            assert_true(bits_of(got[i]) == bits_of(ref));
            at += strlen(num[i]) + (i + 1 < m);
        }
        if (m > 0)
            assert_ptr_equal(stop, at);
        else
            assert_ptr_equal(stop, line);
        if (m < (size_t)n) {
            /* a text num_parse_prefix leaves to num_parse (more than 19 digits) */
            const char *f = m ? stop + 1 : line, *q;
            double v;
            int rc = num_parse_prefix(f, end, &v, &q);
            assert_true(rc == 0 || (q != end && *q != ','));
        }
    }
    /* the line's end, empty fields, fewer fields than asked for */
    const char *stop;
    double x[4];
    const char *l1 = "0.25,-1.5";
    assert_int_equal(num_parse_list(l1, l1 + 9, x, 4, &stop), 2);
    assert_ptr_equal(stop, l1 + 9);
    assert_true(x[0] == 0.25 && x[1] == -1.5);
    const char *l2 = "0.12345678901234567,,3";
    assert_int_equal(num_parse_list(l2, l2 + strlen(l2), x, 3, &stop), 1);
    assert_ptr_equal(stop, l2 + 19);
    assert_true(bits_of(x[0]) == bits_of(strtod(l2, NULL)));
    const char *l3 = "-0.00000000000000000,0.1x,7";
    assert_int_equal(num_parse_list(l3, l3 + strlen(l3), x, 3, &stop), 1);
    assert_true(bits_of(x[0]) == bits_of(-0.0));
    assert_int_equal(num_parse_list(l3, l3, x, 3, &stop), 0);
    assert_ptr_equal(stop, l3);
}

static void test_csv_nth_comma(void **state)
{
    (void)state;
    char line[600];
    for (long k = 0; k < sweep(100000); k++) {
        size_t n = 0;
        while (n < 500) {
            size_t f = next_u64() % 4 ? next_u64() % 4 : next_u64() % 40;
            for (size_t i = 0; i < f && n < 500; i++)
                line[n++] = (char)('0' + next_u64() % 10);
            if (n < 500)
                line[n++] = ',';
        }
        size_t len = (size_t)(next_u64() % 500), from = (size_t)(next_u64() % (len + 1));
        size_t want = 1 + (size_t)(next_u64() % 40), left = want, found = 999;
        const char *ref = NULL;
        for (size_t i = from; i < len && !ref; i++)
            if (line[i] == ',' && --left == 0)
                ref = line + i;
        const char *got = csv_nth_comma(line + from, line + len, want, &found);
        assert_ptr_equal(got, ref);
        if (!ref)
            assert_int_equal(found, want - left);
    }
    /* the comma count, also over more than 255 vector steps (a byte counter's limit) */
    static char big[9000];
    for (long k = 0; k < sweep(2000); k++) {
        size_t len = (size_t)(next_u64() % sizeof big), from = (size_t)(next_u64() % 40), n = 0;
        int dense = (int)(next_u64() % 3);
        for (size_t i = 0; i < len; i++)
            big[i] = dense == 2 || next_u64() % (dense ? 2 : 17) == 0 ? ',' : '7';
        from = from < len ? from : len;
        for (size_t i = from; i < len; i++)
            n += big[i] == ',';
        assert_int_equal(csv_count_commas(big + from, big + len), n);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_format_cases),
        cmocka_unit_test(test_format_random_bits),
        cmocka_unit_test(test_format_nearest_and_layouts),
        cmocka_unit_test(test_format_exact_layouts),
        cmocka_unit_test(test_parse_random_texts),
        cmocka_unit_test(test_parse_ties_and_edges),
        cmocka_unit_test(test_parse_prefix_in_lines),
        cmocka_unit_test(test_parse_shapes_in_lines),
        cmocka_unit_test(test_parse_list),
        cmocka_unit_test(test_csv_nth_comma),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
