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

static inline int ctz64(uint64_t x)
{
#if defined(__GNUC__)
    return __builtin_ctzll(x);
#else
    int n = 0;
    while (!(x & 1)) {
        x >>= 1;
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

/* The run of digits at the start of the 8 bytes at p (0 to 8 of them) and its value: a
 * byte is a digit when its high nibble is 3 and adding 6 keeps it 3 (a carry out of a
 * byte comes only from a non-digit and lands after it, where nothing is used); the run is
 * moved to the top of the word, so that the bytes after it become leading zeros, and
 * combined pairwise into 2-, 4- and 8-digit numbers. */
static inline int digit_run(const char *p, uint64_t *value)
{
    uint64_t v;
    memcpy(&v, p, 8);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    v = __builtin_bswap64(v);
#endif
    const uint64_t hi = 0xF0F0F0F0F0F0F0F0ull, three = 0x3030303030303030ull;
    uint64_t bad = ((v & hi) ^ three) | (((v + 0x0606060606060606ull) & hi) ^ three);
    int n = bad ? ctz64(bad) >> 3 : 8;
    if (n == 0) {
        *value = 0;
        return 0;
    }
    uint64_t d = (v - three) << (8 * (8 - n));
    d = (d * 10 + (d >> 8)) & 0x00FF00FF00FF00FFull;
    d = (d * 100 + (d >> 16)) & 0x0000FFFF0000FFFFull;
    d = (d * 10000 + (d >> 32)) & 0x00000000FFFFFFFFull;
    *value = d;
    return n;
}

static const uint64_t pow10_small[9] = {1,      10,      100,      1000,     10000,
                                        100000, 1000000, 10000000, 100000000};

/* Appends the digits at p (up to end) to *w, 8 at a time while 8 bytes remain; returns
 * the first non-digit. */
static inline const char *digits_into(const char *p, const char *end, uint64_t *w)
{
    uint64_t acc = *w, run;
    while (end - p >= 8) {
        int n = digit_run(p, &run);
        acc = acc * pow10_small[n] + run;
        p += n;
        if (n < 8) {
            *w = acc;
            return p;
        }
    }
    for (; p < end && is_digit(*p); p++)
        acc = 10 * acc + (uint64_t)(*p - '0');
    *w = acc;
    return p;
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
    /* every digit goes into w, leading zeros too (they add nothing); more than 19
     * significant ones overflow it and are left to the slow path */
    uint64_t w = 0;
    const char *int_start = p;
    p = digits_into(p, end, &w);
    const char *int_end = p, *frac_start = p;
    if (p < end && *p == '.') {
        frac_start = ++p;
        p = digits_into(p, end, &w);
    }
    long long exp10 = -(long long)(p - frac_start);
    size_t ndigits = (size_t)(int_end - int_start) + (size_t)(p - frac_start);
    int any = ndigits > 0;
    if (ndigits > 19) {
        /* the significant digits start at the first nonzero one */
        const char *q = int_start;
        while (q < int_end && *q == '0')
            q++;
        size_t sig = (size_t)(int_end - q) + (size_t)(p - frac_start);
        if (q == int_end) {
            for (q = frac_start; q < p && *q == '0'; q++)
                sig--;
        }
        if (sig > 19)
            return 0;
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

/* T 2^k as a 192-bit number, 0 <= k <= 63 (no branch: k varies from value to value) */
static inline void shifted_pow10(const struct pow10_entry *t, int k, uint64_t p[3])
{
    p[0] = t->lo << k;
    p[1] = (t->hi << k) | ((t->lo >> 1) >> (63 - k));
    p[2] = (t->hi >> 1) >> (63 - k);
}

static inline void add192(uint64_t a[3], const uint64_t b[3])
{
    uint64_t s0 = a[0] + b[0], c0 = s0 < a[0];
    uint64_t s1 = a[1] + b[1], c1 = s1 < a[1];
    uint64_t s1c = s1 + c0;
    c1 |= s1c < s1;
    a[0] = s0;
    a[1] = s1c;
    a[2] += b[2] + c1;
}

static inline void sub192(uint64_t a[3], const uint64_t b[3])
{
    uint64_t d0 = a[0] - b[0], w0 = a[0] < b[0];
    uint64_t d1 = a[1] - b[1], w1 = a[1] < b[1];
    uint64_t d1w = d1 - w0;
    w1 |= d1 < w0;
    a[0] = d0;
    a[1] = d1w;
    a[2] -= b[2] + w1;
}

static const char digit_pairs[201] =
    "0001020304050607080910111213141516171819"
    "2021222324252627282930313233343536373839"
    "4041424344454647484950515253545556575859"
    "6061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* The 8 digits of v < 10^8, leading zeros included, at d: split into 4-digit halves in
 * 32-bit lanes, then pairs in 16-bit lanes, then digits in bytes, each step a division by
 * a constant done as a multiply-shift that is exact for the lane's range (/100 as
 * x 10486 >> 20 for x < 43699, /10 as x 103 >> 10 for x < 179). */
static inline uint64_t eight_digits_word(uint32_t v)
{
    uint64_t halves = (uint64_t)(v / 10000) | ((uint64_t)(v % 10000) << 32);
    uint64_t high = ((halves * 10486) >> 20) & 0x0000007F0000007Full;
    uint64_t pairs = high | ((halves - high * 100) << 16);
    uint64_t tens = ((pairs * 103) >> 10) & 0x000F000F000F000Full;
    uint64_t digits = tens | ((pairs - tens * 10) << 8);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    digits = __builtin_bswap64(digits);
#endif
    return digits + 0x3030303030303030ull;
}

static inline void eight_digits_out(uint32_t v, char *d)
{
    uint64_t w = eight_digits_word(v);
    memcpy(d, &w, 8);
}

static const char zeros[24] = "000000000000000000000000";

/* Writes N (nd digits, 1 <= nd <= 20; trailing zeros are dropped here) with the decimal
 * exponent x of its first digit. The digits are laid out with copies of fixed length,
 * which may write past the text's end: out needs NUM_FORMAT_MAX bytes. */
static size_t write_decimal(char *out, int neg, uint64_t N, int nd, int x)
{
    /* N's 20 digits with leading zeros at d[0..20), then '0' padding for the copies */
    char d[64];
    memcpy(d + 16, zeros, 24);
    memcpy(d + 40, zeros, 24);
    uint64_t top = N / 10000000000000000ull, low = N % 10000000000000000ull;
    memcpy(d, digit_pairs + 2 * (top / 100), 2);
    memcpy(d + 2, digit_pairs + 2 * (top % 100), 2);
    eight_digits_out((uint32_t)(low / 100000000u), d + 4);
    eight_digits_out((uint32_t)(low % 100000000u), d + 12);
    const char *s = d + 20 - nd;
    /* drop the trailing zeros, 8 at a time then one by one (N > 0: a nonzero digit) */
    int n = nd;
    while (n > 8) {
        uint64_t w;
        memcpy(&w, s + n - 8, 8);
        if (w != 0x3030303030303030ull)
            break;
        n -= 8;
    }
    while (s[n - 1] == '0')
        n--;
    char *p = out;
    *p = '-';
    p += neg;
    if (x >= -5 && x <= 15) {
        if (x < 0) {
            /* 0.000ddd */
            memcpy(p, "0.00000", 8);
            p += 1 - x;
            memcpy(p, s, 24);
            p += n;
        } else if (n <= x + 1) {
            /* an integer: ddd000 */
            memcpy(p, s, 16);
            memcpy(p + n, zeros, 16);
            p += x + 1;
        } else {
            /* ddd.ddd */
            memcpy(p, s, 16);
            p[x + 1] = '.';
            memcpy(p + x + 2, s + x + 1, 24);
            p += n + 1;
        }
    } else {
        p[0] = s[0];
        p[1] = '.';
        memcpy(p + 2, s + 1, 24);
        p += n > 1 ? n + 1 : 1;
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

static const uint64_t pow10_u64[20] = {1ull,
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
                                       1000000000000000000ull,
                                       10000000000000000000ull};

#if defined(__SIZEOF_INT128__) && defined(__BYTE_ORDER__) && \
    __BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__
/* write_decimal for nd <= 17 with the digits kept in registers and only stored: padded
 * with zeros to 17 digits, they are two words of 8 ASCII digits (digit i in byte i) and one
 * more, and each layout is a few overlapping stores (a store that a later one overlaps
 * holds the right bytes where the later one does not reach) */
static size_t write_decimal_17(char *out, int neg, uint64_t N, int nd, int x)
{
    __extension__ typedef unsigned __int128 u128;
    uint64_t M = N * pow10_u64[17 - nd];   /* 10^16 <= M < 10^17 */
    uint64_t A = M / 1000000000u, R = M % 1000000000u;
    uint64_t wa = eight_digits_word((uint32_t)A), wb = eight_digits_word((uint32_t)(R / 10));
    uint64_t c = '0' + R % 10;
    const uint64_t z = 0x3030303030303030ull;
    /* the digits without the trailing zeros: the last nonzero byte is the highest */
    int n = c != '0' ? 17 : wb != z ? 16 - clz64(wb ^ z) / 8 : 8 - clz64(wa ^ z) / 8;
    u128 L = ((u128)wb << 64) | wa;   /* digits 0..15 */
    char *p = out;
    *p = '-';
    p += neg;
    if (x >= -5 && x <= 15) {
        if (x < 0) {
            /* 0.000ddd */
            memcpy(p, "0.00000", 8);
            p += 1 - x;
            memcpy(p, &L, 16);
            p[16] = (char)c;
            p += n;
        } else {
            int k = x + 1;   /* digits before the point, 1..16 */
            memcpy(p, &L, 16);
            if (n > k) {
                /* ddd.ddd: the digits from k on, moved up by one for the point */
                u128 F = ((L >> (8 * k - 8)) >> 8) | ((u128)c << (128 - 8 * k));
                p[k] = '.';
                memcpy(p + k + 1, &F, 16);
                p += n + 1;
            } else {
                p += k;   /* an integer: the padding zeros end it */
            }
        }
    } else {
        /* d.ddde+XX */
        u128 F = (L >> 8) | ((u128)c << 120);
        p[0] = (char)wa;
        p[1] = '.';
        memcpy(p + 2, &F, 16);
        p += n > 1 ? n + 1 : 1;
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
#else
static size_t write_decimal_17(char *out, int neg, uint64_t N, int nd, int x)
{
    return write_decimal(out, neg, N, nd, x);
}
#endif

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

/* the digits of N > 0 */
static inline int digit_count(uint64_t N)
{
    int nd = 1;
    while (nd < 20 && N >= pow10_u64[nd])
        nd++;
    return nd;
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
    /* |v| = m 2^e2 with m's top bit at 52 (a subnormal's m shifted up by s) */
    uint64_t m = bexp ? fracbits | (1ull << 52) : fracbits;
    int s = bexp ? 0 : clz64(m) - 11;
    int e2 = (bexp ? bexp - 1075 : -1074) - s;
    m <<= s;
    int k10 = floor_log10_pow2(e2 + 52);   /* floor(log10 v) or one less */
    const struct pow10_entry *t = &pow10_table[16 - k10 - POW10_QMIN];
    /* S(x) = x 10^(16 - k10), 10^16 <= S(v) < 10^18, is c T 2^-128 for x = c 2^(e2-2-b):
     * b in 0..3 (the table's exponents make it so) puts the integer part in the top word */
    int b = 128 - (2 - e2 - t->e);
    /* the reals that round to v: (L, U), closed when m is even; v - L is a quarter unit
     * of m, not a half, just above a power of two */
    int lower_quarter = fracbits == 0 && bexp > 1;
    uint64_t P[3], D[3], PL[3], PU[3];
    mul_pow10((4 * m) << b, t, P);
    shifted_pow10(t, 1 + s + b, D);
    memcpy(PU, P, sizeof P);
    add192(PU, D);
    shifted_pow10(t, 1 + s + b - lower_quarter, D);
    memcpy(PL, P, sizeof P);
    sub192(PL, D);
    uint64_t iv = P[2], fv = P[1], il = PL[2], fl = PL[1], iu = PU[2], fu = PU[1];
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
        if (N >= pow10_u64[nd])
            nd++;
        while (nd > 1 && N < pow10_u64[nd - 1])
            nd--;
        int x = k10 - 16 + j + nd - 1;
        return nd <= 17 ? write_decimal_17(out, neg, N, nd, x) : write_decimal(out, neg, N, nd, x);
    }
    /* near a bound: the candidates, shortest first, each checked by reading it back */
    for (; j >= 0; j--) {
        uint64_t N = nearest_multiple(iv, fv, j, lo, hi);
        int nd = digit_count(N);
        size_t n = write_decimal(out, neg, N, nd, k10 - 16 + j + nd - 1);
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
