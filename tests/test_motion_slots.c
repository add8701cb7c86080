/*
 * test_motion_slots.c - the slots RNEA keeps v and a in (model.c: assign_motion_slots).
 *
 * A body's motion is written at its own step and read at each child's, so it is live from
 * its index to its last child's. Two bodies may share a slot only if the first one's life
 * has ended before the second one's step; the slot a body reads must be its parent's; and
 * the slots must actually be reused (a chain needs two, however long). Checked here from
 * the model's own tables on random forests, chains, stars and combs. A white-box test: it
 * reads the model's internals, as the numbers of the recursions alone would not show a slot
 * that is never reused.
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdlib.h>

#include "mbd.h"
#include "internal_access.h"
#include "testutil.h"

static mbd_model *build(int n, const int *parent)
{
    mbd_model *m = mbd_model_create();
    assert_non_null(m);
    for (int i = 0; i < n; i++) {
        mbd_body_def b = mbd_body_default();
        b.parent = parent[i];
        b.joint = MBD_JOINT_REVOLUTE;
        b.mass = 1.0;
        b.inertia[0] = b.inertia[4] = b.inertia[8] = 0.1;
        assert_int_equal(mbd_model_add_body(m, &b, NULL), MBD_OK);
    }
    assert_int_equal(mbd_model_finalize(m), MBD_OK);
    return m;
}

/* the invariants above; returns the number of slots */
static int check_slots(const mbd_model *m)
{
    const int n = mbd_model_body_count(m), nslot = tu_internal_slot_count(m);
    int *last = malloc((size_t)n * sizeof *last), *holder = malloc((size_t)nslot * sizeof *holder);
    assert_non_null(last);
    assert_non_null(holder);
    for (int i = 0; i < n; i++)
        last[i] = i;
    for (int i = 0; i < n; i++)
        if (mbd_body_parent(m, i) >= 0 && i > last[mbd_body_parent(m, i)])
            last[mbd_body_parent(m, i)] = i;
    for (int s = 0; s < nslot; s++)
        holder[s] = -1;
    for (int i = 0; i < n; i++) {
        int s = tu_internal_motion_slot(m, i), p = mbd_body_parent(m, i);
        assert_in_range(s, 0, nslot - 1);
        /* whoever held the slot before is done with it: no later child will read it */
        if (holder[s] >= 0)
            assert_true(last[holder[s]] < i);
        if (p >= 0) {
            assert_int_equal(tu_internal_parent_slot(m, i), tu_internal_motion_slot(m, p));
            assert_int_equal(holder[tu_internal_motion_slot(m, p)], p);   /* still the parent's */
            assert_int_not_equal(s, tu_internal_motion_slot(m, p));
        } else {
            assert_int_equal(tu_internal_parent_slot(m, i), -1);
        }
        holder[s] = i;
    }
    free(last);
    free(holder);
    return nslot;
}

static void test_chain_needs_two_slots(void **state)
{
    (void)state;
    enum { N = 1000 };
    int parent[N];
    for (int i = 0; i < N; i++)
        parent[i] = i - 1;   /* body 0's parent is MBD_WORLD (-1) */
    mbd_model *m = build(N, parent);
    assert_int_equal(check_slots(m), 2);
    mbd_model_free(m);
}

static void test_star_and_comb(void **state)
{
    (void)state;
    enum { N = 200 };
    int star[N], comb[N];
    for (int i = 0; i < N; i++) {
        star[i] = i == 0 ? MBD_WORLD : 0;
        /* a spine of even bodies, each with one leaf */
        comb[i] = i == 0 ? MBD_WORLD : i % 2 ? i - 1 : i - 2;
    }
    mbd_model *m = build(N, star);
    assert_int_equal(check_slots(m), 2);   /* the hub's and one leaf's at a time */
    mbd_model_free(m);
    m = build(N, comb);
    /* a spine body's and its leaf's, which the next spine body takes back at once */
    assert_int_equal(check_slots(m), 2);
    mbd_model_free(m);
}

static void test_random_forests(void **state)
{
    (void)state;
    unsigned seed = 2026u;
    for (int t = 0; t < 100; t++) {
        int n = 1 + tu_uniform_int(&seed, 300), parent[300];
        for (int i = 0; i < n; i++)
            parent[i] = i == 0 || tu_uniform_int(&seed, 8) == 0 ? MBD_WORLD : tu_uniform_int(&seed, i);
        mbd_model *m = build(n, parent);
        int nslot = check_slots(m);
        assert_true(nslot >= 1 && nslot <= n);
        mbd_model_free(m);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_chain_needs_two_slots),
        cmocka_unit_test(test_star_and_comb),
        cmocka_unit_test(test_random_forests),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
