/*
 * numfmt.c - exact decimal conversions (see numfmt.h).
 *
 * Both directions scale by a power of ten taken from pow10_table.h, where 10^q is the
 * 128-bit integer T = floor(10^q / 2^e) times 2^e. A 64-bit integer times T is computed
 * exactly (192 bits); since T is rounded down by less than one unit, the true product lies
 * in [P, P + a) for a multiplier a < 2^64, an interval far narrower than the units the
 * decisions below look at. Where an interval still straddles a decision (a rounding tie,
 * a boundary of the rounding interval), the slow exact path decides: strtod for parsing,
 * a parse of the candidate for formatting.
 */
#include "numfmt.h"
#include "pow10_table.h"

#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- 64 x 64 and 64 x 128 bit products ---- */

static inline uint64_t mul64(uint64_t a, uint64_t b, uint64_t *hi)
{
#if defined(__SIZEOF_INT128__)
    __extension__ typedef unsigned __int128 u128;
    u128 p = (u128)a * b;
    *hi = (uint64_t)(p >> 64);
    return (uint64_t)p;
#else
    uint64_t a0 = (uint32_t)a, a1 = a >> 32, b0 = (uint32_t)b, b1 = b >> 32;
    uint64_t p00 = a0 * b0, p01 = a0 * b1, p10 = a1 * b0, p11 = a1 * b1;
    uint64_t mid = (p00 >> 32) + (uint32_t)p01 + (uint32_t)p10;
    *hi = p11 + (p01 >> 32) + (p10 >> 32) + (mid >> 32);
    return (mid << 32) | (uint32_t)p00;
#endif
}

/* a times the table entry's T: the 192-bit product p[2]:p[1]:p[0] */
static inline void mul_pow10(uint64_t a, const struct pow10_entry *t, uint64_t p[3])
{
    uint64_t h0, h1;
    uint64_t l0 = mul64(a, t->lo, &h0);
    uint64_t l1 = mul64(a, t->hi, &h1);
    p[0] = l0;
    p[1] = l1 + h0;
    p[2] = h1 + (p[1] < l1);
}

static inline int clz64(uint64_t x)
{
#if defined(__GNUC__)
    return __builtin_clzll(x);
#else
    int n = 0;
    while (!(x & (1ull << 63))) {
        x <<= 1;
        n++;
    }
    return n;
#endif
}

/* ---- parsing ---- */

/* exactly representable powers of ten */
static const double exact_pow10[23] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                       1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                       1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* strtod on a private NUL-terminated copy: every case the fast path leaves */
static int parse_slow(const char *s, size_t len, double *x)
{
    char buf[512], *heap = NULL;
    const char *p = buf;
    if (len < sizeof buf) {
        memcpy(buf, s, len);
        buf[len] = '\0';
    } else {
        heap = malloc(len + 1);
        if (!heap)
            return -1;
        memcpy(heap, s, len);
        heap[len] = '\0';
        p = heap;
    }
    char *end;
    errno = 0;
    double v = strtod(p, &end);
    /* ERANGE on underflow still gives the right (subnormal or zero) value; overflow is Inf */
    int ok = end == p + len && isfinite(v);
    free(heap);
    if (!ok)
        return -1;
    *x = v;
    return 0;
}

static inline int is_digit(char c)
{
    return (unsigned)(c - '0') < 10u;
}

/* Whether the 8 bytes at p are all digits, and their value (SWAR: the bytes as one
 * little- or big-endian word are combined pairwise into 2-, 4- and 8-digit numbers). */
static inline int eight_digits(const char *p, uint64_t *value)
{
    uint64_t v;
    memcpy(&v, p, 8);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    v = __builtin_bswap64(v);
#endif
    if (((v & 0xF0F0F0F0F0F0F0F0ull) | (((v + 0x0606060606060606ull) & 0xF0F0F0F0F0F0F0F0ull) >> 4)) !=
        0x3333333333333333ull)
        return 0;
    v -= 0x3030303030303030ull;
    v = (v * 10 + (v >> 8)) & 0x00FF00FF00FF00FFull;
    v = (v * 100 + (v >> 16)) & 0x0000FFFF0000FFFFull;
    v = (v * 10000 + (v >> 32)) & 0x00000000FFFFFFFFull;
    *value = v;
    return 1;
}

int num_parse_prefix(const char *s, const char *end, double *x, const char **stop)
{
    const char *p = s;
    int neg = 0;
    if (*p == '-' || *p == '+') {
        neg = *p == '-';
        p++;
    }
    if (end - p >= 2 && p[0] == '0' && (p[1] == 'x' || p[1] == 'X'))
        return 0;   /* hexadecimal */
    uint64_t w = 0;                     /* the first 19 significant digits */
    int digits = 0, any = 0;
    long long exp10 = 0;
    while (p < end && *p == '0') {
        p++;
        any = 1;
    }
    uint64_t eight;
    while (digits <= 11 && end - p >= 8 && eight_digits(p, &eight)) {
        w = w * 100000000u + eight;
        digits += 8;
        p += 8;
        any = 1;
    }
    for (; p < end && is_digit(*p); p++, any = 1) {
        if (digits == 19)
            return 0;
        w = 10 * w + (uint64_t)(*p - '0');
        digits++;
    }
    if (p < end && *p == '.') {
        p++;
        if (digits == 0)
            for (; p < end && *p == '0'; p++, any = 1)
                exp10--;
        while (digits <= 11 && end - p >= 8 && eight_digits(p, &eight)) {
            w = w * 100000000u + eight;
            digits += 8;
            exp10 -= 8;
            p += 8;
            any = 1;
        }
        for (; p < end && is_digit(*p); p++, any = 1) {
            if (digits == 19)
                return 0;
            w = 10 * w + (uint64_t)(*p - '0');
            digits++;
            exp10--;
        }
    }
    if (!any)
        return 0;   /* inf, nan, blanks, junk: strtod's rules */
    if (p < end && (*p == 'e' || *p == 'E')) {
        const char *e_at = p;
        p++;
        int eneg = 0;
        if (p < end && (*p == '-' || *p == '+')) {
            eneg = *p == '-';
            p++;
        }
        if (p == end || !is_digit(*p)) {
            *stop = e_at;   /* not an exponent: the number ends before it */
            return 0;
        }
        long long e = 0;
        for (; p < end && is_digit(*p); p++)
            if (e < 100000)
                e = 10 * e + (*p - '0');
        exp10 += eneg ? -e : e;
    }
    *stop = p;
    if (w == 0) {
        *x = neg ? -0.0 : 0.0;
        return 1;
    }
    /* both w and 10^|exp10| exact: one correctly rounded operation */
    if (w <= (1ull << 53) && exp10 >= -22 && exp10 <= 22) {
        double v = (double)w;
        v = exp10 < 0 ? v / exact_pow10[-exp10] : v * exact_pow10[exp10];
        *x = neg ? -v : v;
        return 1;
    }
    if (exp10 < POW10_QMIN || exp10 > 308)
        return 0;
    int lz = clz64(w);
    const struct pow10_entry *t = &pow10_table[exp10 - POW10_QMIN];
    uint64_t P[3];
    mul_pow10(w << lz, t, P);
    /* value = P 2^(e - lz), P's top bit at 191 or 190; the true P lies in [P, P + 2^64) */
    int top = (int)(P[2] >> 63);
    int below = 10 + top;               /* bits of P[2] under the 53-bit significand */
    uint64_t mant = P[2] >> below;
    uint64_t rem = P[2] & ((1ull << below) - 1), half = 1ull << (below - 1);
    int up;
    if (rem > half || (rem == half && (P[1] | P[0]) != 0))
        up = 1;
    else if (rem + 1 < half || (rem + 1 == half && P[1] != UINT64_MAX))
        up = 0;
    else
        return 0;   /* within the error of a tie */
    mant += (uint64_t)up;
    long long e2 = 138 + top + (long long)t->e - lz;   /* value = mant 2^e2 */
    if (mant == (1ull << 53)) {
        mant >>= 1;
        e2++;
    }
    long long field = e2 + 52 + 1023;
    if (field <= 0 || field >= 2047)
        return 0;   /* subnormal or overflow */
    uint64_t bits = ((uint64_t)field << 52) | (mant & ((1ull << 52) - 1)) |
                    ((uint64_t)neg << 63);
    memcpy(x, &bits, sizeof bits);
    return 1;
}

int num_parse(const char *s, size_t len, double *x)
{
    if (len == 0)
        return -1;
    const char *stop = s;
    double v;
    if (num_parse_prefix(s, s + len, &v, &stop) == 1) {
        if (stop != s + len)
            return -1;   /* trailing text */
        *x = v;
        return 0;
    }
    return parse_slow(s, len, x);
}

/* ---- formatting ---- */

/* floor(log10(2^k)) for |k| <= 1650 */
static inline int floor_log10_pow2(int k)
{
    return (k * 78913) >> 18;
}

/* P 2^-sh for 64 <= sh < 192, as the integer part and the top 64 bits of the fraction */
static inline void split_fixed(const uint64_t P[3], int sh, uint64_t *ip, uint64_t *frac)
{
    if (sh == 128) {
        *ip = P[2];
        *frac = P[1];
    } else if (sh > 128) {
        *ip = P[2] >> (sh - 128);
        *frac = (P[2] << (192 - sh)) | (P[1] >> (sh - 128));
    } else if (sh == 64) {
        *ip = P[1];
        *frac = P[0];
    } else {
        *ip = (P[2] << (128 - sh)) | (P[1] >> (sh - 64));
        *frac = (P[1] << (128 - sh)) | (P[0] >> (sh - 64));
    }
}

static const char digit_pairs[201] =
    "0001020304050607080910111213141516171819"
    "2021222324252627282930313233343536373839"
    "4041424344454647484950515253545556575859"
    "6061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* Writes N (no trailing zeros) with the decimal exponent x of its first digit. */
static size_t write_decimal(char *out, int neg, uint64_t N, int x)
{
    char buf[24];
    char *e = buf + sizeof buf, *d = e;
    while (N >= 100) {
        d -= 2;
        memcpy(d, digit_pairs + 2 * (N % 100), 2);
        N /= 100;
    }
    if (N >= 10) {
        d -= 2;
        memcpy(d, digit_pairs + 2 * N, 2);
    } else {
        *--d = (char)('0' + N);
    }
    int n = (int)(e - d);
    char *p = out;
    if (neg)
        *p++ = '-';
    if (x >= -5 && x <= 15) {
        if (x < 0) {
            /* 0.000ddd */
            *p++ = '0';
            *p++ = '.';
            memset(p, '0', (size_t)(-x - 1));
            p += -x - 1;
            memcpy(p, d, (size_t)n);
            p += n;
        } else if (n <= x + 1) {
            /* an integer: ddd000 */
            memcpy(p, d, (size_t)n);
            p += n;
            memset(p, '0', (size_t)(x + 1 - n));
            p += x + 1 - n;
        } else {
            /* ddd.ddd */
            memcpy(p, d, (size_t)(x + 1));
            p += x + 1;
            *p++ = '.';
            memcpy(p, d + x + 1, (size_t)(n - x - 1));
            p += n - x - 1;
        }
    } else {
        *p++ = d[0];
        if (n > 1) {
            *p++ = '.';
            memcpy(p, d + 1, (size_t)(n - 1));
            p += n - 1;
        }
        *p++ = 'e';
        *p++ = x < 0 ? '-' : '+';
        int ax = x < 0 ? -x : x;
        if (ax >= 100)
            *p++ = (char)('0' + ax / 100);
        memcpy(p, digit_pairs + 2 * (ax % 100), 2);
        p += 2;
    }
    *p = '\0';
    return (size_t)(p - out);
}

static const uint64_t pow10_u64[19] = {1ull,
                                       10ull,
                                       100ull,
                                       1000ull,
                                       10000ull,
                                       100000ull,
                                       1000000ull,
                                       10000000ull,
                                       100000000ull,
                                       1000000000ull,
                                       10000000000ull,
                                       100000000000ull,
                                       1000000000000ull,
                                       10000000000000ull,
                                       100000000000000ull,
                                       1000000000000000ull,
                                       10000000000000000ull,
                                       100000000000000000ull,
                                       1000000000000000000ull};

/* The multiple of 10^j nearest S (integer part iv, fraction fv), kept inside [lo, hi]. */
static uint64_t nearest_multiple(uint64_t iv, uint64_t fv, int j, uint64_t lo, uint64_t hi)
{
    uint64_t pw = pow10_u64[j], r = iv / pw, rem = iv % pw;
    /* up when rem + f > pw / 2 */
    int up = 2 * rem > pw || (2 * rem == pw && fv > 0) ||
             (2 * rem + 1 == pw && fv > (1ull << 63)) ||
             (2 * rem + 1 == pw && fv == (1ull << 63) && (r & 1));
    uint64_t N = r + (uint64_t)up;
    if (N * pw < lo)
        N = (lo + pw - 1) / pw;
    if (N * pw > hi)
        N = hi / pw;
    return N;
}

size_t num_format(double v, char *out)
{
    uint64_t bits;
    memcpy(&bits, &v, sizeof bits);
    int neg = (int)(bits >> 63), bexp = (int)((bits >> 52) & 0x7FF);
    uint64_t fracbits = bits & ((1ull << 52) - 1);
    if (bexp == 0x7FF) {
        const char *t = fracbits ? "nan" : neg ? "-inf" : "inf";
        size_t n = strlen(t);
        memcpy(out, t, n + 1);
        return n;
    }
    if (bexp == 0 && fracbits == 0) {
        memcpy(out, neg ? "-0" : "0", 3u - (unsigned)!neg);
        return neg ? 2 : 1;
    }
    uint64_t m = bexp ? fracbits | (1ull << 52) : fracbits;
    int e2 = bexp ? bexp - 1075 : -1074;   /* |v| = m 2^e2 */
    /* the reals that round to v: (L, U) at the scale 2^(e2-2), closed when m is even */
    uint64_t cl = 4 * m - (fracbits == 0 && bexp > 1 ? 1 : 2), cv = 4 * m, cu = 4 * m + 2;
    int k10 = floor_log10_pow2(e2 + 63 - clz64(m));   /* floor(log10 v) or one less */
    const struct pow10_entry *t = &pow10_table[16 - k10 - POW10_QMIN];
    int sh = 2 - e2 - t->e;   /* S(x) = x 10^(16 - k10) = c T 2^-sh, 10^16 <= S(v) < 10^18 */
    uint64_t P[3], il, fl, iv, fv, iu, fu;
    mul_pow10(cl, t, P);
    split_fixed(P, sh, &il, &fl);
    mul_pow10(cv, t, P);
    split_fixed(P, sh, &iv, &fv);
    mul_pow10(cu, t, P);
    split_fixed(P, sh, &iu, &fu);
    /* the computed S are low by less than one unit of the fraction; a fraction within
     * `margin` of an integer may be that integer exactly, where the bound's openness
     * decides: such a candidate is checked by parsing it */
    const uint64_t margin = 4;
    int doubtful = fl <= margin || fl >= UINT64_MAX - margin || fu <= margin ||
                   fu >= UINT64_MAX - margin;
    uint64_t lo = fl <= margin ? il : il + 1;            /* integers in the interval */
    uint64_t hi = fu >= UINT64_MAX - margin ? iu + 1 : iu;
    /* the most trailing digits that can go: j such that [lo, hi] holds a multiple of
     * 10^j, found by dividing by 10 (which compiles to a multiplication); below is the
     * integer part of S(v) / 10^j, with the last digit dropped and whether any before it
     * was nonzero, for rounding to the nearest */
    uint64_t H = hi, Lm = lo - 1, V = iv;
    int j = 0, last = 0, rest = fv != 0;
    while (H / 10 > Lm / 10) {
        rest |= last != 0;
        last = (int)(V % 10);
        H /= 10;
        Lm /= 10;
        V /= 10;
        j++;
    }
    if (!doubtful) {
        /* nearest to S(v) / 10^j; an exact half goes to the even neighbour */
        int up = j == 0 ? fv > (1ull << 63) || (fv == (1ull << 63) && (V & 1))
                        : last > 5 || (last == 5 && (rest || (V & 1)));
        uint64_t N = V + (uint64_t)up;
        N = N > H ? H : N <= Lm ? Lm + 1 : N;
        /* N has about as many digits as S(v) (17 or 18) less j; rounding and the clamp
         * move that by at most one */
        int nd = (iv >= pow10_u64[17] ? 18 : 17) - j;
        if (nd < 19 && N >= pow10_u64[nd])
            nd++;
        while (nd > 1 && N < pow10_u64[nd - 1])
            nd--;
        while (N % 10 == 0)
            N /= 10;
        return write_decimal(out, neg, N, k10 - 16 + j + nd - 1);
    }
    /* near a bound: the candidates, shortest first, each checked by reading it back */
    for (; j >= 0; j--) {
        uint64_t N = nearest_multiple(iv, fv, j, lo, hi);
        /* the decimal exponent of N's first digit, then N without trailing zeros */
        int nd = 1;
        while (nd < 19 && N >= pow10_u64[nd])
            nd++;
        while (N % 10 == 0)
            N /= 10;
        size_t n = write_decimal(out, neg, N, k10 - 16 + j + nd - 1);
        double back;
        if (num_parse(out, n, &back) == 0 && memcmp(&back, &v, sizeof v) == 0)
            return n;
    }
    return (size_t)snprintf(out, NUM_FORMAT_MAX, "%.17g", v);
}

size_t num_format_digits(double x, int digits, char *out)
{
    return (size_t)snprintf(out, NUM_FORMAT_MAX, "%.*g", digits, x);
}
