"""The derivatives, regressor and identification wrappers (mbd_derivatives.h) against the
same library called from C (cref.c), bit for bit; batches against single calls; errors."""
import os
import warnings

import numpy as np
import pytest

import mbd
from conftest import MODEL_SPECS, URDF_DIR, cref, hexs, model_from_defs, random_states
from test_reference import load_list, loads_hex, same

K = 3


@pytest.fixture(scope="module", params=MODEL_SPECS)
def case(request):
    spec = request.param
    m = model_from_defs(spec)
    q, qd, qdd = random_states(m, K, seed=hash(spec) & 0xfff)
    return spec, m, q, qd, qdd, load_list(m, np.random.default_rng(9))


def check_or_refused(ref, call):
    """ref None: the C side refused; the Python call must raise an Error then."""
    if ref is None:
        with pytest.raises(mbd.Error) as e:
            call()
        assert e.value.name.startswith("MBD_ERR_") and e.value.message
        return None
    return call()


def test_dynamics_derivatives(case):
    spec, m, q, qd, qdd, loads = case
    nv, L = m.nv, loads_hex(loads)
    lines = []
    for k in range(K):
        s = "%s %s %s %s" % (hexs(q[k]), hexs(qd[k]), hexs(qdd[k]), L)
        lines += ["idd " + s, "bwd " + s, "ldd %s %s" % (hexs(q[k]), L), "fdd " + s]
    ref = cref(spec, lines)
    batch = None
    if ref[0] is not None:
        batch = (m.inverse_dynamics_derivatives(q, qd, qdd, loads=loads),
                 m.base_wrench_derivatives(q, qd, qdd, loads=loads))
    for k in range(K):
        r = ref[4 * k:4 * k + 4]
        got = check_or_refused(r[0], lambda: m.inverse_dynamics_derivatives(
            q[k], qd[k], qdd[k], loads=loads))
        if got is None:
            continue
        assert got[0].shape == (nv, nv) and got[1].shape == (nv, nv)
        same(np.concatenate([got[0].ravel(), got[1].ravel()]), r[0])
        same(np.concatenate([batch[0][0][k].ravel(), batch[0][1][k].ravel()]), r[0])
        w = m.base_wrench_derivatives(q[k], qd[k], qdd[k], loads=loads)
        assert w[0].shape == (6, nv)
        same(np.concatenate([w[0].ravel(), w[1].ravel()]), r[1])
        same(np.concatenate([batch[1][0][k].ravel(), batch[1][1][k].ravel()]), r[1])
        ld = m.load_derivatives(q[k], loads)
        assert ld[0].shape == (nv, 6 * len(loads)) and ld[1].shape == (6, 6 * len(loads))
        same(np.concatenate([ld[0].ravel(), ld[1].ravel()]), r[2])
        fd = check_or_refused(r[3], lambda: m.forward_dynamics_derivatives(
            q[k], qd[k], qdd[k], loads=loads))
        if fd is not None:
            same(np.concatenate([a.ravel() for a in fd]), r[3])


def test_regressor_and_parameters(case):
    spec, m, q, qd, qdd, _ = case
    np10 = 10 * m.nbody
    ref = cref(spec, ["params"] + ["reg %s %s %s" % (hexs(q[k]), hexs(qd[k]), hexs(qdd[k]))
                                   for k in range(K)])
    pi = m.parameters()
    same(pi, ref[0])
    if ref[1] is None:
        with pytest.raises(mbd.Error) as e:
            m.regressor(q[0], qd[0], qdd[0])
        assert "mimic" in e.value.message
        return
    Y, Yb = m.regressor(q, qd, qdd)
    assert Y.shape == (K, m.nv, np10) and Yb.shape == (K, 6, np10)
    for k in range(K):
        y1, yb1 = m.regressor(q[k], qd[k], qdd[k])
        same(np.concatenate([y1.ravel(), yb1.ravel()]), ref[1 + k])
        same(np.concatenate([Y[k].ravel(), Yb[k].ravel()]), ref[1 + k])
        # tau = Y pi (no armature in these models)
        tau = m.inverse_dynamics(q[k], qd[k], qdd[k])
        np.testing.assert_allclose(y1 @ pi, tau, rtol=0, atol=1e-10 * (1 + abs(tau).max()))


def test_with_parameters(case):
    spec, m, q, qd, qdd, _ = case
    pi = m.parameters()
    pi2 = pi.copy()
    pi2[0::10] *= 1.5   # every mass and first moment scaled: the same centres of mass
    pi2[1::10] *= 1.5
    pi2[2::10] *= 1.5
    pi2[3::10] *= 1.5
    for j in range(4, 10):
        pi2[j::10] *= 1.5
    ref = cref(spec, ["withp %s %s %s %s" % (hexs(pi2), hexs(q[0]), hexs(qd[0]), hexs(qdd[0]))])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mbd.MbdWarning)
        m2 = m.with_parameters(pi2)
    assert isinstance(m2, mbd.Model) and m2.finalized and m2.nv == m.nv
    same(np.concatenate([m2.parameters(), m2.inverse_dynamics(q[0], qd[0], qdd[0])]), ref[0])
    bad = pi.copy()
    bad[10 * (m.nbody - 1)] = -1.0
    with pytest.raises(mbd.Error) as e:
        m.with_parameters(bad)
    assert e.value.name == "MBD_ERR_INERTIA"
    with pytest.raises(ValueError, match="pi must have shape"):
        m.with_parameters(pi[:-1])


def stacked(m, n, seed):
    q, qd, qdd = random_states(m, n, seed=seed)
    Y, _ = m.regressor(q, qd, qdd)
    return Y.reshape(-1, 10 * m.nbody)


@pytest.mark.parametrize("spec", ["arm7", "chain:5:4"])
def test_base_parameters_and_identify(spec):
    m = model_from_defs(spec)
    W = stacked(m, 12, seed=4)
    y = W @ m.parameters() + 1e-3 * np.sin(np.arange(W.shape[0]))
    rows, cols = W.shape
    rank, ind, Kb = mbd.base_parameters(W)
    ref = cref(spec, ["basep %d %d 0 %s" % (rows, cols, hexs(W)),
                      "ident %d %d %s %s" % (rows, cols, hexs(W), hexs(y))])
    assert ind.dtype.kind == "i" and Kb.shape == (rank, cols)
    same(np.concatenate([[rank], ind, Kb.ravel()]), ref[0])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mbd.MbdWarning)
        beta, pi, rep = mbd.identify(W, y, Kb, ind)
    f = [rep[k] for k in ("rank", "condition", "residual_rms", "physical", "min_eigenvalue",
                          "worst_body", "iterations", "base_mismatch")]
    same(np.concatenate([[rank], ind, beta, pi, f, rep["std_dev"]]), ref[1])
    # weights and a Gaussian prior
    wts = 0.5 + np.cos(np.arange(rows)) ** 2
    prior = m.parameters() * 1.2
    ref_w = cref(spec, ["identw %d %d %s %s %s %s %s" % (rows, cols, hexs([0.1]), hexs(W),
                                                          hexs(y), hexs(wts), hexs(prior))])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mbd.MbdWarning)
        beta, pi, rep = mbd.identify(W, y, Kb, ind, weights=wts, pi_prior=prior,
                                     prior_std=0.1)
    f = [rep[k] for k in ("rank", "condition", "residual_rms", "physical", "min_eigenvalue",
                          "worst_body", "iterations", "base_mismatch")]
    same(np.concatenate([[rank], ind, beta, pi, f, rep["std_dev"]]), ref_w[0])
    # the base regressor reproduces W pi for any pi
    p = np.random.default_rng(1).normal(size=cols)
    np.testing.assert_allclose(W[:, ind] @ (Kb @ p), W @ p, rtol=1e-9, atol=1e-9 * abs(W @ p).max())
    e, body = mbd.pseudo_inertia_min_eigenvalue(m.parameters())
    assert e >= -1e-12 and 0 <= body < m.nbody


def test_identify_errors():
    m = model_from_defs("arm7")
    W = stacked(m, 6, seed=2)
    rank, ind, Kb = mbd.base_parameters(W)
    y = np.zeros(W.shape[0])
    with pytest.raises(ValueError, match="y must have shape"):
        mbd.identify(W, y[:-1], Kb, ind)
    with pytest.raises(ValueError, match="independent"):
        mbd.identify(W, y, Kb, ind[:-1])
    with pytest.raises(ValueError, match="not a column"):
        mbd.identify(W, y, Kb, np.full(rank, W.shape[1]))
    with pytest.raises(ValueError, match="W must be a matrix"):
        mbd.base_parameters(W.ravel())
    bad = W.copy()
    bad[0, 0] = np.nan
    with pytest.raises(mbd.Error) as e:
        mbd.base_parameters(bad)
    assert e.value.name == "MBD_ERR_NONFINITE"
    with pytest.raises(ValueError, match="pi must have shape"):
        mbd.pseudo_inertia_min_eigenvalue(np.zeros(7))


def test_derivative_errors(hdrive):
    q, qd, qdd = random_states(hdrive, 4, seed=8)
    with pytest.raises(ValueError, match="q must have shape"):
        hdrive.inverse_dynamics_derivatives(q[0][:-1])
    with pytest.raises(ValueError, match="q has 4 states but qd has 2"):
        hdrive.regressor(q, qd[:2])
    bad = q.copy()
    bad[2, 0] = np.nan
    with pytest.raises(mbd.Error) as e:
        hdrive.forward_dynamics_derivatives(bad, qd, qdd)
    assert e.value.name == "MBD_ERR_NONFINITE" and e.value.message.startswith("state 2: ")
    with pytest.raises(TypeError, match="missing required argument 'loads'"):
        hdrive.load_derivatives(q[0])


def test_mimic_model_is_refused_with_the_library_message():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mbd.MbdWarning)
        m = mbd.Model.from_urdf(os.path.join(URDF_DIR, "panda.urdf"))
    q = np.zeros(m.nq)
    for call in (lambda: m.inverse_dynamics_derivatives(q), lambda: m.regressor(q),
                 lambda: m.forward_dynamics_derivatives(q)):
        with pytest.raises(mbd.Error) as e:
            call()
        assert e.value.name == "MBD_ERR_ARGUMENT"
        assert "mimic" in e.value.message
