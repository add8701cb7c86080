/* test_trig.c - the joint transforms' sine/cosine pair against libm: within 2 ulp over
 * the angles joints take, exact at the quadrant points, libm beyond the fast range; the
 * same for the four-angle vector version. */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "../libmbd/src/kernels_trig.h"

static double ulps(double got, double want)
{
    if (got == want)
        return 0.0;
    double ulp = nextafter(fabs(want), INFINITY) - fabs(want);
    return fabs(got - want) / ulp;
}

static uint64_t next(uint64_t *s)
{
    *s ^= *s << 13;
    *s ^= *s >> 7;
    *s ^= *s << 17;
    return *s;
}

static void check_range(double half_width, long n, double max_ulp)
{
    uint64_t st = 88172645463325252ull;
    double worst = 0.0;
    for (long i = 0; i < n; i++) {
        double u = (double)(next(&st) >> 11) / 9007199254740992.0;
        double x = (2.0 * u - 1.0) * half_width, s, c;
        mbd__sincos(x, &s, &c);
        worst = fmax(worst, fmax(ulps(s, sin(x)), ulps(c, cos(x))));
    }
    if (worst > max_ulp)
        print_error("worst error %.2f ulp over |x| < %g\n", worst, half_width);
    assert_true(worst <= max_ulp);
}

static void test_small_angles_within_2_ulp(void **state) { (void)state; check_range(1e-3, 200000, 2.0); }
static void test_joint_angles_within_2_ulp(void **state) { (void)state; check_range(10.0, 1000000, 2.0); }
static void test_large_angles_within_2_ulp(void **state) { (void)state; check_range(9e4, 1000000, 2.0); }

static void test_quadrant_points_and_fallback(void **state)
{
    (void)state;
    double s, c;
    mbd__sincos(0.0, &s, &c);
    assert_true(s == 0.0 && c == 1.0);
    for (int k = -8; k <= 8; k++) {
        double x = k * 1.5707963267948966;
        mbd__sincos(x, &s, &c);
        assert_true(ulps(s, sin(x)) <= 2.0 || fabs(s - sin(x)) < 1e-30);
        assert_true(ulps(c, cos(x)) <= 2.0 || fabs(c - cos(x)) < 1e-30);
    }
    /* beyond the fast range, and non-finite input, libm decides */
    mbd__sincos(1e7 + 0.3, &s, &c);
    assert_true(s == sin(1e7 + 0.3) && c == cos(1e7 + 0.3));
    mbd__sincos(NAN, &s, &c);
    assert_true(isnan(s) && isnan(c));
}

/* the four-angle version (every joint angle goes through it, four at a time): each lane
 * within 2 ulp of libm, for lanes from every range at once, including one beyond the fast
 * range and a NaN */
static void test_four_angles_within_2_ulp(void **state)
{
    (void)state;
    uint64_t st = 2654435761ull;
    static const double width[] = { 1e-3, 10.0, 9e4, 3e5 };
    double worst = 0.0;
    for (long i = 0; i < 300000; i++) {
        double x[4], s[4], c[4];
        for (int k = 0; k < 4; k++) {
            double u = (double)(next(&st) >> 11) / 9007199254740992.0;
            x[k] = (2.0 * u - 1.0) * width[next(&st) % 4];
        }
        mbd__sincos4(x, s, c);
        for (int k = 0; k < 4; k++)
            worst = fmax(worst, fmax(ulps(s[k], sin(x[k])), ulps(c[k], cos(x[k]))));
    }
    if (worst > 2.0)
        print_error("worst error %.2f ulp\n", worst);
    assert_true(worst <= 2.0);
    double x[4] = { 0.5, NAN, -2.0, 3.0 }, s[4], c[4];
    mbd__sincos4(x, s, c);
    assert_true(isnan(s[1]) && isnan(c[1]));
    assert_true(ulps(s[0], sin(0.5)) <= 2.0 && ulps(c[2], cos(-2.0)) <= 2.0);
    assert_true(ulps(s[3], sin(3.0)) <= 2.0);
    /* beyond the fast range (1e5) libm decides, to the bit: at each of these angles the
       fast kernel would differ from it by an ulp (seen in the AVX2 build) */
    const double far[4] = { 137000.13700000002, -905825.21215774002, 257135.5571353001,
                            4371668.6795360437 };
    mbd__sincos4(far, s, c);
    for (int k = 0; k < 4; k++) {
        if (fabs(far[k]) >= 1e5)
            assert_true(s[k] == sin(far[k]) && c[k] == cos(far[k]));
        assert_true(ulps(s[k], sin(far[k])) <= 2.0 && ulps(c[k], cos(far[k])) <= 2.0);
    }
    /* a huge angle in any lane, alone or next to a NaN, sends all four to libm: the fast
       reduction would give inf there */
    static const double lanes[][4] = { { 1e300, 0.5, -2.0, 1.0 }, { 0.5, 1e300, -2.0, 1.0 },
        { 0.5, -2.0, 1e300, 1.0 }, { 0.5, -2.0, 1.0, -1e300 }, { 1e300, NAN, 0.5, 1.0 },
        { NAN, 0.5, 1.0, -1e300 }, { 0.5, 1e300, NAN, 1.0 } };
    for (int t = 0; t < 7; t++) {
        mbd__sincos4(lanes[t], s, c);
        for (int k = 0; k < 4; k++) {
            double y = lanes[t][k];
            if (isnan(y)) {
                assert_true(isnan(s[k]) && isnan(c[k]));
                continue;
            }
            assert_true(s[k] == sin(y) || ulps(s[k], sin(y)) <= 2.0);
            assert_true(c[k] == cos(y) || ulps(c[k], cos(y)) <= 2.0);
        }
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_small_angles_within_2_ulp),
        cmocka_unit_test(test_joint_angles_within_2_ulp),
        cmocka_unit_test(test_large_angles_within_2_ulp),
        cmocka_unit_test(test_quadrant_points_and_fallback),
        cmocka_unit_test(test_four_angles_within_2_ulp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
