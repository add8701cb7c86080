"""The batch paths (mbd_*_batch with threads=) against single calls, bit for bit (the single
calls are checked against C in test_reference.py), with shared inputs repeated, loads, and
the errors of a failing state."""
import numpy as np
import pytest

import mbd
from conftest import MODEL_SPECS, model_from_defs, random_states

N = 23   # above the GIL release threshold, not a multiple of the thread counts


def same(a, b):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape
    assert np.array_equal(a.view(np.int64), b.view(np.int64))


@pytest.fixture(scope="module", params=MODEL_SPECS[:5])
def case(request):
    m = model_from_defs(request.param)
    q, qd, qdd = random_states(m, N, seed=31)
    loads = [mbd.Load(m.nbody - 1, force=[0.3, -1.0, 2.0], torque=[0.1, 0.2, -0.3],
                      point=[0.1, 0.0, -0.2])]
    return m, q, qd, qdd, loads


@pytest.mark.parametrize("threads", [1, 2, 3])
def test_batches_equal_single_calls(case, threads):
    m, q, qd, qdd, loads = case
    p = np.array([0.2, -0.1, 0.3])
    tau = m.inverse_dynamics(q, qd, qdd, loads=loads, threads=threads)
    h = m.bias_forces(q, qd, threads=threads)
    M = m.mass_matrix(q, threads=threads)
    bw = m.base_wrench(q, qd, qdd, loads=loads, point=p, threads=threads)
    fd_ok = all(np.all(np.isfinite(m.mass_matrix(q[k]))) for k in range(N))
    for k in range(N):
        same(tau[k], m.inverse_dynamics(q[k], qd[k], qdd[k], loads=loads))
        same(h[k], m.bias_forces(q[k], qd[k]))
        same(M[k], m.mass_matrix(q[k]))
        same(bw[k], m.base_wrench(q[k], qd[k], qdd[k], loads=loads, point=p))
    try:
        qdd_f = m.forward_dynamics(q, qd, qdd, loads=loads, threads=threads)
    except mbd.Error as e:   # a model whose mass matrix is singular somewhere
        assert e.message.startswith("state ")
        return
    assert fd_ok
    for k in range(N):
        same(qdd_f[k], m.forward_dynamics(q[k], qd[k], qdd[k], loads=loads))


def test_shared_inputs_are_repeated(case):
    m, q, qd, qdd, loads = case
    # qd shared, qdd absent, q batched; tau absent is zero
    tau = m.inverse_dynamics(q, qd[0], threads=2)
    for k in range(N):
        same(tau[k], m.inverse_dynamics(q[k], qd[0]))
    try:
        qdd_f = m.forward_dynamics(q, qd[0], threads=2)
    except mbd.Error:
        return
    for k in range(N):
        same(qdd_f[k], m.forward_dynamics(q[k], qd[0]))
    # batched loads (N, nloads) with one shared q
    arr = np.repeat(mbd.loads(loads, m)[None, :], N, axis=0)
    arr["force"][:, 0, 0] = np.linspace(-1, 1, N)
    tau = m.inverse_dynamics(q[0], qd[0], qdd[0], loads=arr, threads=3)
    for k in range(N):
        same(tau[k], m.inverse_dynamics(q[0], qd[0], qdd[0], loads=arr[k]))


def test_out_and_threads_argument(case):
    m, q, qd, qdd, _ = case
    out = np.empty((N, m.nv))
    r = m.bias_forces(q, qd, out=out, threads=2)
    assert r is out
    same(out, m.bias_forces(q, qd))
    for bad in (0, -1, 257):
        with pytest.raises(ValueError, match="threads"):
            m.mass_matrix(q, threads=bad)
    with pytest.raises(TypeError, match="threads must be an integer"):
        m.mass_matrix(q, threads=1.5)
    with pytest.raises(TypeError, match="at most 2 positional"):
        m.mass_matrix(q, None, 2)


@pytest.mark.parametrize("threads", [1, 2, 4])
def test_failing_state_names_itself(hdrive, threads):
    q, qd, qdd = random_states(hdrive, 40, seed=3)
    q[27, 0] = np.nan
    for call in (lambda: hdrive.inverse_dynamics(q, qd, qdd, threads=threads),
                 lambda: hdrive.forward_dynamics(q, qd, qdd, threads=threads),
                 lambda: hdrive.mass_matrix(q, threads=threads),
                 lambda: hdrive.base_wrench(q, qd, qdd, threads=threads)):
        with pytest.raises(mbd.Error) as e:
            call()
        assert e.value.name == "MBD_ERR_NONFINITE"
        assert e.value.message.startswith("state 27: ")
    # the other states are computed
    tau = np.full((40, hdrive.nv), 7.0)
    with pytest.raises(mbd.Error):
        hdrive.inverse_dynamics(q, qd, qdd, out=tau, threads=threads)
    same(tau[26], hdrive.inverse_dynamics(q[26], qd[26], qdd[26]))
    same(tau[28], hdrive.inverse_dynamics(q[28], qd[28], qdd[28]))


def test_threads_kept_between_calls_and_after_fork(hdrive):
    """The model keeps its batch threads: many short batches with varying thread counts give
    the single-call bits, and so does a forked child, which cannot use the parent's threads
    and starts its own."""
    import os
    q, qd, qdd = random_states(hdrive, 40, seed=5)
    ref = hdrive.inverse_dynamics(q, qd, qdd)
    for r in range(60):
        n = 1 + r % 40
        same(hdrive.inverse_dynamics(q[:n], qd[:n], qdd[:n], threads=2 + r % 3), ref[:n])
    pid = os.fork()
    if pid == 0:   # the child: any failure is its exit status
        try:
            ok = np.array_equal(hdrive.inverse_dynamics(q, qd, qdd, threads=2), ref)
        except BaseException:
            ok = False
        os._exit(0 if ok else 1)
    _, status = os.waitpid(pid, 0)
    assert os.WIFEXITED(status) and os.WEXITSTATUS(status) == 0
    same(hdrive.inverse_dynamics(q, qd, qdd, threads=2), ref)
