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
#if defined(__SSE2__) && defined(__x86_64__)
#include <emmintrin.h>
#endif
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__)
#define NUMFMT_NOINLINE __attribute__((noinline))
#define NUMFMT_INLINE inline __attribute__((always_inline))
#else
#define NUMFMT_NOINLINE
#define NUMFMT_INLINE inline
#endif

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

static const uint64_t ascii_zeros = 0x3030303030303030ull;

/* The 8 bytes at p as a word, the first byte lowest. */
static inline uint64_t load8(const char *p)
{
    uint64_t v;
    memcpy(&v, p, 8);
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
    v = __builtin_bswap64(v);
#endif
    return v;
}

/* Nonzero high nibbles in the bytes of v that are not digits (and maybe above them): a
 * byte is a digit when its high nibble is 3 and adding 6 keeps it 3 (a carry out of a
 * byte comes only from a non-digit and lands after it, where nothing is used). */
static inline uint64_t nondigit_bytes(uint64_t v)
{
    const uint64_t hi = 0xF0F0F0F0F0F0F0F0ull;
    return ((v & hi) ^ ascii_zeros) | (((v + 0x0606060606060606ull) & hi) ^ ascii_zeros);
}

/* The value of 8 digit bytes (the first byte the most significant digit), combined
 * pairwise into 2-, 4- and 8-digit numbers; leading zero bytes (below the first digit)
 * count as zeros. */
static inline uint64_t eight_digits_value(uint64_t d)
{
    d = (d * 10 + (d >> 8)) & 0x00FF00FF00FF00FFull;
    d = (d * 100 + (d >> 16)) & 0x0000FFFF0000FFFFull;
    return (d * 10000 + (d >> 32)) & 0x00000000FFFFFFFFull;
}

/* The run of digits at the start of the 8 bytes at p (0 to 8 of them) and its value: the
 * run is moved to the top of the word, so that the bytes after it become leading zeros. */
static inline int digit_run(const char *p, uint64_t *value)
{
    uint64_t v = load8(p), bad = nondigit_bytes(v);
    int n = bad ? ctz64(bad) >> 3 : 8;
    if (n == 0) {
        *value = 0;
        return 0;
    }
    *value = eight_digits_value((v - ascii_zeros) << (8 * (8 - n)));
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

#if defined(__SSE2__) && defined(__x86_64__)
#define HAVE_DIGITS16 1
/* The digit run at the start of the 16 bytes at p (0 to 16 digits) and its value as a
 * 16-digit number, the bytes from the run's end on read as zeros (so that the value is the
 * run's times 10^(16 - n)). The digits are paired in 16-bit lanes, then in 32-bit ones:
 * 10 a + b, 100 a + b, 10^4 a + b, each step a multiply-add of neighbouring lanes. */
/* n bytes of ones, then zeros */
static const unsigned char run_mask[32] = {
    0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF,
    0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF};

/* digits16 of the 16 bytes in v */
static inline int digits16_of(__m128i v, uint64_t *value)
{
    __m128i d = _mm_sub_epi8(v, _mm_set1_epi8('0'));
    const __m128i nine = _mm_set1_epi8(9);
    unsigned digit_bits = (unsigned)_mm_movemask_epi8(_mm_cmpeq_epi8(_mm_max_epu8(d, nine), nine));
    int n = ctz64(~(uint64_t)digit_bits);
    d = _mm_and_si128(d, _mm_loadu_si128((const __m128i *)(const void *)(run_mask + 16 - n)));
    const __m128i zero = _mm_setzero_si128();
    const __m128i by10 = _mm_setr_epi16(10, 1, 10, 1, 10, 1, 10, 1);
    const __m128i by100 = _mm_setr_epi16(100, 1, 100, 1, 100, 1, 100, 1);
    const __m128i by10000 = _mm_setr_epi16(10000, 1, 10000, 1, 10000, 1, 10000, 1);
    __m128i pairs = _mm_packs_epi32(_mm_madd_epi16(_mm_unpacklo_epi8(d, zero), by10),
                                    _mm_madd_epi16(_mm_unpackhi_epi8(d, zero), by10));
    __m128i fours = _mm_madd_epi16(pairs, by100);
    __m128i eights = _mm_madd_epi16(_mm_packs_epi32(fours, fours), by10000);
    uint64_t two = (uint64_t)_mm_cvtsi128_si64(eights);
    *value = (two & 0xFFFFFFFFu) * 100000000u + (two >> 32);
    return n;
}

static inline int digits16(const char *p, uint64_t *value)
{
    return digits16_of(_mm_loadu_si128((const __m128i *)(const void *)p), value);
}
#endif

/* w 10^exp10 (w < 2^64), its sign neg, rounded to the nearest double: 1 with *x, or 0 when
 * that needs the exact slow path (a tie within the error, a subnormal, an overflow). */
static NUMFMT_INLINE int decimal_to_double(uint64_t w, long long exp10, int neg, double *x)
{
    uint64_t sign = (uint64_t)neg << 63, bits;
    if (w == 0) {
        memcpy(x, &sign, sizeof sign);
        return 1;
    }
    /* both w and 10^|exp10| exact: one correctly rounded operation */
    if (w <= (1ull << 53) && exp10 >= -22 && exp10 <= 22) {
        double v = (double)w;
        v = exp10 < 0 ? v / exact_pow10[-exp10] : v * exact_pow10[exp10];
        memcpy(&bits, &v, sizeof bits);
        bits |= sign;
        memcpy(x, &bits, sizeof bits);
        return 1;
    }
    if (exp10 >= POW10_QMIN && exp10 <= 308) {
        int lz = clz64(w);
        const struct pow10_entry *t = &pow10_table[exp10 - POW10_QMIN];
        uint64_t P[3];
        mul_pow10(w << lz, t, P);
        /* value = P 2^(e - lz), P's top bit at 191 or 190; the true P lies in
         * [P, P + 2^64); rounded up or down without a branch (the direction is random) */
        int top = (int)(P[2] >> 63);
        int below = 10 + top;   /* bits of P[2] under the 53-bit significand */
        uint64_t mant = P[2] >> below;
        uint64_t rem = P[2] & ((1ull << below) - 1), half = 1ull << (below - 1);
        uint64_t up = (rem > half) | ((rem == half) & ((P[1] | P[0]) != 0));
        uint64_t down = (rem + 1 < half) | ((rem + 1 == half) & (P[1] != UINT64_MAX));
        mant += up;
        long long e2 = 138 + top + (long long)t->e - lz;   /* value = mant 2^e2 */
        uint64_t carry = mant >> 53;                      /* rounded up to 2^53 */
        mant >>= carry;
        long long field = e2 + (long long)carry + 52 + 1023;
        /* else within the error of a tie, subnormal or overflowing */
        if ((up | down) && field > 0 && field < 2047) {
            bits = ((uint64_t)field << 52) | (mant & ((1ull << 52) - 1)) | sign;
            memcpy(x, &bits, sizeof bits);
            return 1;
        }
    }
    return 0;
}

/* decimal_to_double out of line, for the general path (the fast one has it inline) */
NUMFMT_NOINLINE static int decimal_to_double_call(uint64_t w, long long exp10, int neg,
                                                  double *x)
{
    return decimal_to_double(w, exp10, neg, x);
}

static int parse_general(const char *s, const char *end, double *x, const char **stop);

#if HAVE_DIGITS16
/* the digit at *q, if it is one, appended to w (w < 10^16 holds a 17th) without a branch:
 * whether there is one varies from number to number */
static inline void append_17th_digit(uint64_t *w, const char **q, long long *exp10)
{
    uint64_t d = (uint64_t)(unsigned char)**q - '0', more = d < 10;
    uint64_t keep = more - 1;   /* all ones when there is no 17th digit */
    *w = (*w & keep) | ((10 * *w + d) & ~keep);
    *q += more;
    *exp10 -= (long long)more;
}

/* The first 16 bytes of the text at p with the first point taken out (the bytes after it
 * moved down by one): the digits of an integer part up to 15 long and its fraction's in
 * one run. *point is the point's offset, 16 when there is none in the first 16 bytes. */
static inline __m128i without_point(const char *p, int *point)
{
    __m128i a = _mm_loadu_si128((const __m128i *)(const void *)p);
    __m128i b = _mm_loadu_si128((const __m128i *)(const void *)(p + 1));
    unsigned dots = (unsigned)_mm_movemask_epi8(_mm_cmpeq_epi8(a, _mm_set1_epi8('.')));
    int at = ctz64((uint64_t)dots | 0x10000u);
    __m128i before = _mm_loadu_si128((const __m128i *)(const void *)(run_mask + 16 - at));
    *point = at;
    return _mm_or_si128(_mm_and_si128(before, a), _mm_andnot_si128(before, b));
}

/* num_parse_prefix for the other shapes the tool writes, out of line (the common one then
 * needs few registers), in a straight line with 18 bytes to read: the first 16 digits of
 * the integer part (up to 15 digits) and the fraction at once, with the point taken out, a
 * 17th without a branch and any more (as after 0.000) in one 8-byte run while w holds
 * them; then an exponent of 1 to 3 digits. Everything else takes the general path. */
NUMFMT_NOINLINE static int parse_shapes(const char *s, const char *end, double *x,
                                        const char **stop)
{
    const char *p = s;
    int neg = *p == '-';
    p += neg | (*p == '+');
    if (end - p >= 18) {
        int point;
        uint64_t w;
        int n = digits16_of(without_point(p, &point), &w);
        /* the digits before a point, or all of them when the run ends before one */
        int ni = n < point ? n : point;
        const char *q = p + n + (n >= point);
        long long exp10 = ni - 16;
        if (n == 0 || (n == 16 && point == 16) || (*q | 0x20) == 'x')
            return parse_general(s, end, x, stop);
        if (n == 16 && q < end) {
            /* fraction digits after the 16: w < 10^16 holds a 17th */
            append_17th_digit(&w, &q, &exp10);
            if (q < end && is_digit(*q)) {
                /* up to 7 more while w holds them */
                __extension__ typedef unsigned __int128 u128;
                uint64_t run;
                if (end - q < 8)
                    return parse_general(s, end, x, stop);
                int n2 = digit_run(q, &run);
                u128 W = (u128)w * pow10_small[n2] + run;
                if (n2 == 8 || (W >> 64) != 0)
                    return parse_general(s, end, x, stop);
                w = (uint64_t)W;
                q += n2;
                exp10 -= n2;
            }
        }
        if (q < end && (*q | 0x20) == 'e') {
            if (end - q < 6)
                return parse_general(s, end, x, stop);
            const char *e = q + 1;
            int eneg = *e == '-';
            e += eneg | (*e == '+');
            unsigned d0 = (unsigned)(unsigned char)e[0] - '0';
            unsigned d1 = (unsigned)(unsigned char)e[1] - '0';
            unsigned d2 = (unsigned)(unsigned char)e[2] - '0';
            if (d0 > 9 || (d1 < 10 && d2 < 10 && is_digit(e[3])))
                return parse_general(s, end, x, stop);
            int ne = 1 + (d1 < 10) + (d1 < 10 && d2 < 10);
            long long ev = ne == 1 ? d0 : ne == 2 ? 10 * d0 + d1 : 100 * d0 + 10 * d1 + d2;
            exp10 += eneg ? -ev : ev;
            q = e + ne;
        }
        *stop = q;
        return decimal_to_double(w, exp10, neg, x);
    }
    return parse_general(s, end, x, stop);
}
#endif

int num_parse_prefix(const char *s, const char *end, double *x, const char **stop)
{
#if HAVE_DIGITS16
    if (s >= end)
        return 0;
    /* the sign without a branch (it varies from number to number) */
    const char *p = s;
    int neg = *p == '-';
    p += neg | (*p == '+');
    /* the common shape, d.ddd with 16 bytes to read after the point, in a straight line;
     * an exponent, an 18th digit or a longer integer part take parse_shapes */
    if (end - p >= 18 && is_digit(p[0]) && p[1] == '.') {
        uint64_t f;
        int n = digits16(p + 2, &f);
        const char *q = p + 2 + n;
        uint64_t w = (uint64_t)(p[0] - '0') * 10000000000000000u + f;
        long long exp10 = -16;
        if (n == 16 && q < end)
            append_17th_digit(&w, &q, &exp10);
        if (n > 0 && (q == end || (!is_digit(*q) && (*q | 0x20) != 'e'))) {
            *stop = q;
            return decimal_to_double(w, exp10, neg, x);
        }
    }
    return parse_shapes(s, end, x, stop);
#else
    return parse_general(s, end, x, stop);
#endif
}

#if HAVE_DIGITS16
/* w 10^-k (0 < w < 10^18, 17 <= k <= 34), its sign bit `sign`, rounded to the nearest
 * double with one 64 x 64 bit product: 1 with *x, or 0 when the product's error may
 * straddle the rounding decision. 10^-k = (Th 2^64 + Tl) 2^e rounded down and a = w << lz
 * (top bit set): the true a 10^-k 2^-e lies in [a Th 2^64, a Th 2^64 + 2^129), so in units
 * of the top word H1 of a Th it is H1 plus [0, 2). No value w 10^-k is a tie (a midpoint
 * between two doubles has 54 significant bits, w / 5^k fewer than 21), so the rounding bit
 * alone decides, unless it is 0 with all ones below (the error may carry into it). The
 * value's range (1e-34 to 10) keeps the result normal. */
static NUMFMT_INLINE int scaled_down(uint64_t w, int k, uint64_t sign, double *x)
{
    const struct pow10_entry *t = &pow10_table[-k - POW10_QMIN];
    int lz = clz64(w);
    uint64_t H1;
    (void)mul64(w << lz, t->hi, &H1);
    int top = (int)(H1 >> 63);
    /* the 53-bit significand, the rounding bit and 9 bits under it (with top set, H1's
     * lowest bit is dropped: the check then also sends a few sure cases back) */
    uint64_t h = H1 >> top;
    if ((h & 0x3FF) == 0x1FF)
        return 0;
    uint64_t mant = ((h >> 9) + 1) >> 1;   /* 2^52 <= mant <= 2^53 */
    /* the exponent field less one: adding mant (its bit 52 included) puts it right, also
     * when the rounding reached 2^53 */
    uint64_t field = (uint64_t)(138 + top + t->e - lz + 52 + 1023 - 1);
    uint64_t bits = ((field << 52) + mant) | sign;
    memcpy(x, &bits, sizeof bits);
    return 1;
}

/* num_parse_list's loop over the common shape [-]d.d and up to 16 more digits, with 20
 * bytes to read: the first two digits at once, the next 16 (zeros after a shorter run)
 * in one vector, so that the value is w 10^-17 whatever the digit count; the sign without
 * a branch (it varies from number to number). Parses x[k..n) while the numbers have that
 * shape and end at a comma or at end, and returns the new k; *pp is then the next
 * field's start and *last the end of the last number parsed. Without a call inside, the
 * loop keeps its constants in registers. */
static NUMFMT_INLINE size_t list_common_shape(const char **pp, const char *end, double *x,
                                              size_t k, size_t n, const char **last)
{
    const char *p = *pp;
    while (k < n && end - p >= 20) {
        int neg = *p == '-';
        const char *d = p + neg;
        if (!is_digit(d[0]) || d[1] != '.' || !is_digit(d[2]))
            break;
        uint64_t f;
        int nd = digits16(d + 3, &f);
        const char *q = d + 3 + nd;
        uint64_t lead = (uint64_t)(d[0] - '0') * 10 + (uint64_t)(d[2] - '0');
        uint64_t w = lead * 10000000000000000u + f;
        if ((q != end && *q != ',') || w == 0 ||
            !scaled_down(w, 17, (uint64_t)neg << 63, &x[k]))
            break;
        k++;
        *last = q;
        if (q == end) {
            p = q;
            break;
        }
        p = q + 1;
    }
    *pp = p;
    return k;
}

/* The shape [-]0.000ddd (1 to 15 zeros after the point, then 2 to 18 digits) the same way:
 * the digits from the first nonzero one are w 10^-(18 + zeros). 1 with *x and *stop, or 0
 * for any other text. */
NUMFMT_NOINLINE static int parse_small_fraction(const char *p, const char *end, double *x,
                                                const char **stop)
{
    if (end - p < 40)
        return 0;
    int neg = *p == '-';
    const char *d = p + neg;
    if (d[0] != '0' || d[1] != '.')
        return 0;
    __m128i v = _mm_loadu_si128((const __m128i *)(const void *)(d + 2));
    unsigned zeros = (unsigned)_mm_movemask_epi8(_mm_cmpeq_epi8(v, _mm_set1_epi8('0')));
    int z = ctz64(~(uint64_t)zeros);
    const char *c = d + 2 + z;
    if (z == 0 || z == 16 || !is_digit(c[0]) || !is_digit(c[1]))
        return 0;
    uint64_t f;
    const char *q = c + 2 + digits16(c + 2, &f);
    uint64_t w = ((uint64_t)(c[0] - '0') * 10 + (uint64_t)(c[1] - '0')) * 10000000000000000u + f;
    if ((q != end && *q != ',') || !scaled_down(w, 18 + z, (uint64_t)neg << 63, x))
        return 0;
    *stop = q;
    return 1;
}
#endif

size_t num_parse_list(const char *s, const char *end, double *x, size_t n, const char **stop)
{
    const char *p = s, *last = s;
    size_t k = 0;
    while (k < n) {
#if HAVE_DIGITS16
        k = list_common_shape(&p, end, x, k, n, &last);
        if (k == n || (k > 0 && last == end))
            break;
#endif
        /* any other number: num_parse_prefix decides it or leaves it to num_parse */
        const char *q;
        double v;
#if HAVE_DIGITS16
        if (!parse_small_fraction(p, end, &v, &q))
#endif
            if (num_parse_prefix(p, end, &v, &q) != 1 || (q != end && *q != ','))
                break;
        x[k++] = v;
        last = q;
        if (q == end)
            break;
        p = q + 1;
    }
    *stop = last;
    return k;
}

/* num_parse_prefix for every other text, out of line (the fast path above then needs few
 * registers) */
NUMFMT_NOINLINE static int parse_general(const char *s, const char *end, double *x,
                                         const char **stop)
{
    if (s >= end)
        return 0;
    const char *p = s;
    int neg = *p == '-';
    p += neg | (*p == '+');
    /* every digit goes into w, leading zeros too (they add nothing); more than 19
     * significant ones overflow it and are left to the slow path */
    uint64_t w = 0;
    const char *int_start = p;
    if (end - p >= 2 && is_digit(p[0]) && !is_digit(p[1])) {
        /* one digit before the point, as in 0.123 or 1.5e-06 */
        if (p[0] == '0' && (p[1] == 'x' || p[1] == 'X'))
            return 0;   /* hexadecimal */
        w = (uint64_t)(p[0] - '0');
        p++;
    } else {
        p = digits_into(p, end, &w);
    }
    const char *int_end = p, *frac_start = p;
    int pad = 0;   /* zeros appended to w after the fraction's digits */
    if (p < end && *p == '.') {
        frac_start = ++p;
#if HAVE_DIGITS16
        if (end - p >= 16 && w < 1000) {
            /* w 10^16 + the fraction's first 16 digits (zeros after a shorter one) is below
             * 10^19 */
            uint64_t f;
            int n = digits16(p, &f);
            w = w * 10000000000000000u + f;
            p += n;
            pad = 16 - n;
            if (n == 16 && p < end) {
                /* a 17th digit (or not) without a branch, then any more */
                uint64_t d = (uint64_t)(unsigned char)*p - '0', more = d < 10;
                uint64_t keep = more - 1;   /* all ones when there is none */
                w = (w & keep) | ((10 * w + d) & ~keep);
                p += more;
                for (; p < end && is_digit(*p); p++)
                    w = 10 * w + (uint64_t)(*p - '0');
            }
        } else
#endif
            p = digits_into(p, end, &w);
    }
    long long exp10 = -(long long)(p - frac_start) - pad;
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
    return decimal_to_double_call(w, exp10, neg, x);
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

/* floor(log10(2^q)) and floor(log10(3/4 2^q)), exact for -1074 <= q <= 971 (checked for
 * every such q against exact rationals when written) */
static inline int floor_log10_pow2(int q)
{
    return (q * 78913) >> 18;
}

static inline int floor_log10_three_quarters_pow2(int q)
{
    return (q * 1262611 - 524031) >> 22;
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

/* "e+XX" or "e-XXX" for the decimal exponent x (at least two digits) at p; returns the end */
static inline char *exponent_out(char *p, int x)
{
    *p++ = 'e';
    *p++ = x < 0 ? '-' : '+';
    int ax = x < 0 ? -x : x;
    if (ax >= 100)
        *p++ = (char)('0' + ax / 100);
    memcpy(p, digit_pairs + 2 * (ax % 100), 2);
    return p + 2;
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
        p = exponent_out(p, x);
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
#if HAVE_DIGITS16
/* The 8 digits of a < 10^8 and of b < 10^8 as ASCII words (digit i in byte i), both at
 * once: split into 4-digit halves in 64-bit lanes, then pairs and digits in 16-bit lanes,
 * each division a multiply-shift exact over the lane's range (checked for every value):
 * / 10^4 as x 3518437209 >> 45 for x < 10^8, / 100 as x 5243 >> 19 for x < 10^4, / 10 as
 * x 6554 >> 16 for x < 100. */
static inline void sixteen_digits(uint32_t a, uint32_t b, uint64_t *wa, uint64_t *wb)
{
    __m128i v = _mm_set_epi64x((long long)b, (long long)a);
    __m128i high = _mm_srli_epi64(_mm_mul_epu32(v, _mm_set1_epi32((int)3518437209u)), 45);
    __m128i low = _mm_sub_epi32(v, _mm_mul_epu32(high, _mm_set1_epi32(10000)));
    __m128i fours = _mm_or_si128(high, _mm_slli_epi64(low, 32));   /* 32-bit lanes */
    __m128i hundreds = _mm_srli_epi16(_mm_mulhi_epu16(fours, _mm_set1_epi16(5243)), 3);
    __m128i rest = _mm_sub_epi16(fours, _mm_mullo_epi16(hundreds, _mm_set1_epi16(100)));
    __m128i pairs = _mm_or_si128(hundreds, _mm_slli_epi32(rest, 16));   /* 16-bit lanes */
    __m128i tens = _mm_mulhi_epu16(pairs, _mm_set1_epi16(6554));
    __m128i ones = _mm_sub_epi16(pairs, _mm_mullo_epi16(tens, _mm_set1_epi16(10)));
    __m128i digits = _mm_add_epi8(_mm_or_si128(tens, _mm_slli_epi16(ones, 8)),
                                  _mm_set1_epi8('0'));
    *wa = (uint64_t)_mm_cvtsi128_si64(digits);
    *wb = (uint64_t)_mm_cvtsi128_si64(_mm_unpackhi_epi64(digits, digits));
}
#else
static inline void sixteen_digits(uint32_t a, uint32_t b, uint64_t *wa, uint64_t *wb)
{
    *wa = eight_digits_word(a);
    *wb = eight_digits_word(b);
}
#endif

/* write_decimal for nd <= 17 with the digits kept in registers and only stored: padded
 * with zeros to 17 digits, they are two words of 8 ASCII digits (digit i in byte i) and one
 * more, and each layout is a few overlapping stores (a store that a later one overlaps
 * holds the right bytes where the later one does not reach) */
static size_t write_decimal_17(char *out, int neg, uint64_t N, int nd, int x)
{
    __extension__ typedef unsigned __int128 u128;
    uint64_t M = N * pow10_u64[17 - nd];   /* 10^16 <= M < 10^17 */
    uint64_t A = M / 1000000000u, R = M % 1000000000u;
    uint64_t wa, wb;
    sixteen_digits((uint32_t)A, (uint32_t)(R / 10), &wa, &wb);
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
            if (n > k) {
                /* ddd.ddd: all digits moved up by one, then the 8-byte word holding the
                 * point rewritten with the digits before it moved back down */
                int base = k > 8 ? 8 : 0, kk = k - base;   /* kk: 1..8 */
                uint64_t w = k > 8 ? wb : wa, below = ~0ull >> (64 - 8 * kk);
                memcpy(p + 1, &L, 16);
                p[17] = (char)c;
                memcpy(p, &wa, 8);
                w = (w & below) | ((w << 8) & ~below);
                memcpy(p + base, &w, 8);
                p[k] = '.';
                p += n + 1;
            } else {
                memcpy(p, &L, 16);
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
        p = exponent_out(p, x);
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

/* the digits of N > 0: the bit length times log10(2) is the digit count or one more */
static inline int digit_count(uint64_t N)
{
    int t = ((64 - clz64(N)) * 1233) >> 12;
    return t + (N >= pow10_u64[t]);
}

/* The shortest text near a bound of the rounding interval: the candidates, shortest first,
 * each the multiple of 10^j nearest S(v) = iv + fv 2^-64 among the integers [lo, hi], and
 * each checked by reading it back; value = N 10^k10. */
NUMFMT_NOINLINE static size_t format_checked(double v, char *out, int neg, uint64_t iv,
                                             uint64_t fv, uint64_t lo, uint64_t hi, int k10)
{
    int j = 0;
    for (uint64_t H = hi, Lm = lo - 1; H / 10 > Lm / 10; H /= 10, Lm /= 10)
        j++;
    for (; j >= 0; j--) {
        uint64_t N = nearest_multiple(iv, fv, j, lo, hi);
        if (N == 0)
            continue;
        int nd = digit_count(N);
        size_t n = write_decimal(out, neg, N, nd, k10 + j + nd - 1);
        double back;
        if (num_parse(out, n, &back) == 0 && memcmp(&back, &v, sizeof v) == 0)
            return n;
    }
    return (size_t)snprintf(out, NUM_FORMAT_MAX, "%.17g", v);
}

/* The digit selection of Schubfach (R. Giulietti, "The Schubfach way to render doubles",
 * 2020): v = m 2^q is scaled by 10^-k, k chosen so that the rounding interval, 2^q wide
 * (3/4 of that below a power of two), is 1 to 10 units wide in S(x) = x 10^-k. It then
 * holds at most one multiple of 10, which is the shortest text if there is one (any shorter
 * one is a multiple of 10 too); else the shortest are its integers, and the one nearest
 * S(v) is S(v) rounded, kept inside. */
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
    if ((bits << 1) == 0) {
        memcpy(out, neg ? "-0" : "0", 3u - (unsigned)!neg);
        return neg ? 2 : 1;
    }
    uint64_t m = bexp ? fracbits | (1ull << 52) : fracbits;
    int q = bexp ? bexp - 1075 : -1074;
    /* the interval reaches a quarter unit of m below v, not a half, just above a power of
     * two */
    int irregular = fracbits == 0 && bexp > 1;
    int k = irregular ? floor_log10_three_quarters_pow2(q) : floor_log10_pow2(q);
    const struct pow10_entry *t = &pow10_table[-k - POW10_QMIN];
    /* 10^-k = T 2^e and S(v) = m T 2^(q+e): with g = q + e + 128 (1..4 for every q and
     * its k), (m << g) T is S(v) 2^128, the integer part in the top word; the half unit
     * 2^(q-1) 10^-k is T << (g - 1) in the same scale */
    int g = q + t->e + 128;
    uint64_t h0, h1;
    uint64_t c = m << g;
    uint64_t l0 = mul64(c, t->lo, &h0);
    uint64_t l1 = mul64(c, t->hi, &h1);
    (void)l0;
    uint64_t fv = l1 + h0, iv = h1 + (fv < l1);   /* P[0] (l0) dropped: under a unit of fv */
    int sh = g - 1;
    uint64_t dlo = t->lo << sh, dhi = (t->hi << sh) | ((t->lo >> 1) >> (63 - sh));
    uint64_t dtop = (t->hi >> 1) >> (63 - sh);
    /* (dtop, dhi): the half unit's integer part and fraction (dlo below is dropped) */
    (void)dlo;
    uint64_t fu = fv + dhi, iu = iv + dtop + (fu < fv);
    uint64_t ddhi = dhi, ddtop = dtop;
    if (irregular) {
        ddhi = (dhi >> 1) | (dtop << 63);
        ddtop = dtop >> 1;
    }
    uint64_t fl = fv - ddhi, il = iv - ddtop - (fv < ddhi);
    /* the true S are above the computed ones by under two units of the fraction (T
     * rounded down, the low words dropped): within `margin` of an integer, a bound's
     * openness decides, and a rounding within it of a tie: checked by parsing */
    const uint64_t margin = 4, half = 1ull << 63;
    int doubtful = fl - (margin + 1) >= UINT64_MAX - 2 * margin - 1 ||
                   fu - (margin + 1) >= UINT64_MAX - 2 * margin - 1 ||
                   fv - (half - margin) <= 2 * margin;
    uint64_t lo = fl <= margin ? il : il + 1;            /* integers in the interval */
    uint64_t hi = fu >= UINT64_MAX - margin ? iu + 1 : iu;
    lo += lo == 0;
    if (doubtful || lo > hi)
        return format_checked(v, out, neg, iv, fv, lo, hi, k);
    uint64_t h10 = hi / 10, N;
    int j;
    if (h10 * 10 >= lo) {
        N = h10;   /* the multiple of 10 */
        j = 1;
    } else {
        N = iv + (fv > half);
        N = N > hi ? hi : N < lo ? lo : N;
        j = 0;
    }
    /* a normal v has 2^52 <= S(v) < 10 2^53: N 10^j has 16 or 17 digits */
    int nd = bexp ? 16 - j + (N >= pow10_u64[16 - j]) : digit_count(N);
    return write_decimal_17(out, neg, N, nd, k + j + nd - 1);
}

size_t num_format_digits(double x, int digits, char *out)
{
    return (size_t)snprintf(out, NUM_FORMAT_MAX, "%.*g", digits, x);
}
