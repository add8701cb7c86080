"""Array handling: shapes, dtypes, contiguity, out=, NaN, no copies of contiguous float64
input, reference counts and memory over many calls."""
import os
import sys

import numpy as np
import pytest

import mbd
from conftest import random_states


@pytest.fixture(scope="module")
def m(hdrive):
    return hdrive


@pytest.fixture(scope="module")
def states(m):
    return random_states(m, 7, seed=9)


def test_single_and_batch_shapes(m, states):
    q, qd, qdd = states
    assert m.inverse_dynamics(q[0]).shape == (m.nv,)
    assert m.inverse_dynamics(q).shape == (7, m.nv)
    assert m.mass_matrix(q[0]).shape == (m.nv, m.nv)
    assert m.mass_matrix(q).shape == (7, m.nv, m.nv)
    R, p = m.body_pose(1, q)
    assert R.shape == (7, 3, 3) and p.shape == (7, 3)
    assert m.energy(q, qd).shape == (7, 2)
    assert m.joint_wrench(0, q[0]).shape == (6,)
    # an argument of shape (n,) is shared by every state of the batch
    shared = m.inverse_dynamics(q, qd[0], qdd)
    for k in range(7):
        assert np.array_equal(shared[k], m.inverse_dynamics(q[k], qd[0], qdd[k]))
    assert m.inverse_dynamics(q[:0]).shape == (0, m.nv)


def test_bad_shapes_raise(m, states):
    q, qd, qdd = states
    with pytest.raises(ValueError, match=r"q must have shape \(nq,\) or \(N, nq\) with nq = 8"):
        m.inverse_dynamics(q[0][:5])
    with pytest.raises(ValueError, match="qd must have shape"):
        m.inverse_dynamics(q[0], qd[:, :3])
    with pytest.raises(ValueError, match="q has 7 states but qdd has 3"):
        m.inverse_dynamics(q, qd, qdd[:3])
    with pytest.raises(ValueError):
        m.inverse_dynamics(np.zeros((2, 2, m.nq)))
    with pytest.raises(ValueError):
        m.inverse_dynamics(1.0)
    with pytest.raises(TypeError, match="missing required argument 'q'"):
        m.inverse_dynamics()
    with pytest.raises(TypeError, match="unexpected keyword argument 'qq'"):
        m.inverse_dynamics(q[0], qq=1)
    with pytest.raises(TypeError, match="multiple values"):
        m.inverse_dynamics(q[0], q=q[0])
    with pytest.raises(TypeError, match="at most"):
        m.inverse_dynamics(q[0], qd[0], qdd[0], None, None, None)
    with pytest.raises(ValueError, match="axes"):
        m.body_velocity(0, q[0], axes="sideways")
    with pytest.raises(ValueError, match="method"):
        m.forward_dynamics(q[0], method="euler")
    with pytest.raises(ValueError, match="point"):
        m.point_position(0, [1.0, 2.0], q[0])


def test_dtypes_convert_or_raise(m, states):
    q, qd, qdd = states
    ref = m.inverse_dynamics(np.zeros(m.nq))
    assert np.array_equal(m.inverse_dynamics(np.zeros(m.nq, dtype=np.int32)), ref)
    assert np.array_equal(m.inverse_dynamics([0] * m.nq), ref)
    assert np.array_equal(m.inverse_dynamics(np.zeros(m.nq, dtype=np.float32)), ref)
    assert np.array_equal(m.inverse_dynamics(np.zeros(m.nq, dtype=">f8")), ref)
    with pytest.raises(TypeError, match="^q: "):
        m.inverse_dynamics(np.zeros(m.nq, dtype=complex))
    with pytest.raises(ValueError, match="^q: "):
        m.inverse_dynamics(["a"] * m.nq)
    with pytest.raises(TypeError):
        m.inverse_dynamics(object())


def test_non_contiguous_input_gives_the_same_numbers(m, states):
    q, qd, qdd = states
    ref = m.inverse_dynamics(q, qd, qdd)
    wide = np.zeros((7, 2 * m.nq))
    wide[:, ::2] = q
    assert not wide[:, ::2].flags.c_contiguous
    assert np.array_equal(m.inverse_dynamics(wide[:, ::2], qd, qdd), ref)
    assert np.array_equal(m.inverse_dynamics(np.asfortranarray(q), qd, qdd), ref)
    assert np.array_equal(m.inverse_dynamics(q[::-1], qd[::-1], qdd[::-1]), ref[::-1])


def test_contiguous_float64_input_is_not_copied(m, states):
    q, qd, qdd = states
    out = np.empty((7, m.nv))
    before = mbd._core._copies()
    m.inverse_dynamics(q, qd, qdd, out=out)
    m.inverse_dynamics(q[2], qd[2], qdd[2])
    m.mass_matrix(q)
    m.joint_wrench(0, q, qd, qdd, point=np.zeros(3))
    assert mbd._core._copies() == before
    m.inverse_dynamics(q.astype(np.float32))
    assert mbd._core._copies() == before + 1


def test_nan_and_inf_raise_nonfinite(m, states):
    q, qd, qdd = states
    bad = q.copy()
    bad[4, 2] = np.nan
    with pytest.raises(mbd.Error) as e:
        m.inverse_dynamics(bad, qd, qdd)
    assert e.value.name == "MBD_ERR_NONFINITE"
    assert e.value.message.startswith("state 4: ")
    with pytest.raises(mbd.Error, match="NONFINITE"):
        m.forward_dynamics(q[0], qd[0], np.full(m.nv, np.inf))
    with pytest.raises(mbd.Error, match="NONFINITE"):
        m.point_position(0, [np.nan, 0, 0], q[0])


def test_out(m, states):
    q, qd, qdd = states
    out = np.full((7, m.nv), 99.0)
    r = m.inverse_dynamics(q, qd, qdd, out=out)
    assert r is out
    assert np.array_equal(out, m.inverse_dynamics(q, qd, qdd))
    R, p = np.empty((7, 3, 3)), np.empty((7, 3))
    r = m.body_pose(2, q, out=(R, p))
    assert r[0] is R and r[1] is p
    M = np.empty((m.nv, m.nv))
    assert m.mass_matrix(q[0], out=M) is M
    with pytest.raises(ValueError, match=r"out must have shape \(7, 8\); got \(7, 7\)"):
        m.inverse_dynamics(q, out=np.empty((7, 7)))
    with pytest.raises(TypeError, match="float64"):
        m.inverse_dynamics(q, out=np.empty((7, m.nv), dtype=np.float32))
    with pytest.raises(ValueError, match="C-contiguous"):
        m.inverse_dynamics(q, out=np.empty((m.nv, 7)).T)
    ro = np.empty((7, m.nv))
    ro.flags.writeable = False
    with pytest.raises(ValueError, match="writeable"):
        m.inverse_dynamics(q, out=ro)
    with pytest.raises(TypeError, match="numpy array"):
        m.inverse_dynamics(q, out=[0.0] * m.nv)
    alias = qd.copy()
    with pytest.raises(ValueError, match="share memory with qd"):
        m.inverse_dynamics(q, alias, qdd, out=alias)


def test_loads_forms(m, states):
    q, qd, qdd = states
    L = [mbd.Load("arm", force=(1, 2, 3), point=(0.1, 0, 0)),
         mbd.Load(0, torque=(0, 0, 1), vector_axes="body")]
    ref = m.inverse_dynamics(q, qd, qdd, loads=L)
    arr = mbd.loads(L, m)
    assert arr.dtype == mbd.load_dtype and arr.shape == (2,)
    assert np.array_equal(m.inverse_dynamics(q, qd, qdd, loads=arr), ref)
    # one row of loads per state
    per_state = np.tile(arr, (7, 1))
    per_state[3]["force"][0] = (0, 0, 0)
    r = m.inverse_dynamics(q, qd, qdd, loads=per_state)
    assert np.array_equal(r[2], ref[2]) and not np.array_equal(r[3], ref[3])
    with pytest.raises(mbd.Error, match="body 9 out of range"):
        m.inverse_dynamics(q[0], loads=[mbd.Load(9)])
    with pytest.raises(TypeError, match="not an mbd.Load"):
        m.inverse_dynamics(q[0], loads=[1, 2])
    with pytest.raises(TypeError, match="load_dtype"):
        m.inverse_dynamics(q[0], loads=np.zeros(3))
    with pytest.raises(ValueError, match="point_axes"):
        m.inverse_dynamics(q[0], loads=[mbd.Load(0, point_axes="sideways")])
    with pytest.raises(ValueError, match="loads has 2"):
        m.inverse_dynamics(q, loads=per_state[:2])


def test_reference_counts(m, states):
    q, qd, qdd = states
    q0, qd0, qdd0 = q[0].copy(), qd[0].copy(), qdd[0].copy()
    out = np.empty(m.nv)
    before = [sys.getrefcount(x) for x in (q0, qd0, qdd0, out, q)]
    for _ in range(100):
        m.inverse_dynamics(q0, qd0, qdd0)
        m.inverse_dynamics(q0, qd0, qdd0, out=out)
        m.body_pose(1, q0)
        m.mass_matrix(q)
        try:
            m.inverse_dynamics(q0, qd0[:3])
        except ValueError:
            pass
    after = [sys.getrefcount(x) for x in (q0, qd0, qdd0, out, q)]
    assert before == after
    r = m.inverse_dynamics(q0, qd0, qdd0)
    assert sys.getrefcount(r) == 2   # r and getrefcount's argument
    r = m.inverse_dynamics(q0, out=out)
    assert r is out and sys.getrefcount(out) == 3   # out, r and the argument


def rss_pages():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1])


# Under AddressSanitizer (make sanitize preloads it) freed blocks stay in its quarantine, so
# that RSS grows with every malloc'd block freed (the library's batch functions allocate
# their thread parts per call); ASan checks the memory itself there.
UNDER_ASAN = "libasan" in os.environ.get("LD_PRELOAD", "")


@pytest.mark.skipif(UNDER_ASAN, reason="ASan's quarantine holds freed memory")
def test_memory_stays_flat_over_100000_calls(m, states):
    q, qd, qdd = states
    q0, qd0, qdd0 = q[0].copy(), qd[0].copy(), qdd[0].copy()
    loads = [mbd.Load(1, force=(0, 0, 1))]
    out = np.empty((7, m.nv))
    bad = q0.copy()
    bad[0] = np.nan

    def burst(n):
        for _ in range(n):
            m.inverse_dynamics(q0, qd0, qdd0)
        for _ in range(n // 4):
            m.inverse_dynamics(q, qd, qdd, loads=loads, out=out)
            m.body_pose(2, q0)
            m.joint_wrench("arm", q0, qd0, qdd0, point=q0[:3])
            m.inverse_dynamics_derivatives(q0, qd0, qdd0)
            m.point_jacobian(2, q0[:3], q0)
            try:
                m.inverse_dynamics(bad)
            except mbd.Error:
                pass
        for _ in range(n // 100):
            m.mass_matrix(q, threads=2)

    burst(10000)            # warm up: allocator pools, caches
    start = rss_pages()
    burst(100000)
    grown = (rss_pages() - start) * 4096
    # a leak of 16 bytes per call of any kind above would be 400 kB or more
    assert grown < 256 << 10, "RSS grew by %d bytes" % grown
