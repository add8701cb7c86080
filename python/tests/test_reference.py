"""Every algorithm from Python against the same library called from C (cref.c), bit for
bit, on models the C side builds and Python rebuilds field by field; batches against
single calls, exactly."""
import numpy as np
import pytest

import mbd
from conftest import MODEL_SPECS, cref, hexs, model_from_defs, random_states

K = 5   # states per model


def load_list(model, rng):
    """Two loads on random bodies, one in world and one in body axes."""
    b1, b2 = int(rng.integers(model.nbody)), int(rng.integers(model.nbody))
    v = rng.uniform(-1.0, 1.0, 12)
    return [mbd.Load(b1, force=v[0:3], torque=v[3:6], point=v[6:9], point_axes="world",
                     vector_axes="world"),
            mbd.Load(b2, force=v[9:12], torque=v[0:3], point=v[3:6], point_axes="body",
                     vector_axes="body")]


def loads_hex(loads):
    parts = [str(len(loads))]
    for L in loads:
        pa = 0 if L.point_axes == "world" else 1
        va = 0 if L.vector_axes == "world" else 1
        parts.append("%d %d %s %d %s %s" % (L.body, pa, hexs(L.point), va, hexs(L.force),
                                            hexs(L.torque)))
    return " ".join(parts)


@pytest.fixture(scope="module", params=MODEL_SPECS)
def case(request):
    spec = request.param
    m = model_from_defs(spec)
    q, qd, qdd = random_states(m, K, seed=hash(spec) & 0xffff)
    rng = np.random.default_rng(5)
    return spec, m, q, qd, qdd, load_list(m, rng)


def same(a, b):
    """bit for bit (NaN never expected)"""
    a, b = np.asarray(a, dtype=float).ravel(), np.asarray(b, dtype=float).ravel()
    assert a.shape == b.shape
    assert np.array_equal(a.view(np.int64), b.view(np.int64)), np.max(np.abs(a - b))


def test_inverse_dynamics(case):
    spec, m, q, qd, qdd, loads = case
    ref = cref(spec, ["id %s %s %s 0" % (hexs(q[k]), hexs(qd[k]), hexs(qdd[k]))
                      for k in range(K)] +
               ["id %s %s %s %s" % (hexs(q[k]), hexs(qd[k]), hexs(qdd[k]), loads_hex(loads))
                for k in range(K)])
    batch = m.inverse_dynamics(q, qd, qdd)
    batch_l = m.inverse_dynamics(q, qd, qdd, loads=loads)
    for k in range(K):
        same(m.inverse_dynamics(q[k], qd[k], qdd[k]), ref[k])
        same(batch[k], ref[k])
        same(m.inverse_dynamics(q[k], qd[k], qdd[k], loads=loads), ref[K + k])
        same(batch_l[k], ref[K + k])


def test_bias_and_mass(case):
    spec, m, q, qd, qdd, loads = case
    ref = cref(spec, ["bias %s %s" % (hexs(q[k]), hexs(qd[k])) for k in range(K)] +
               ["mass %s" % hexs(q[k]) for k in range(K)])
    hb, Mb = m.bias_forces(q, qd), m.mass_matrix(q)
    assert Mb.shape == (K, m.nv, m.nv)
    for k in range(K):
        same(m.bias_forces(q[k], qd[k]), ref[k])
        same(hb[k], ref[k])
        same(m.mass_matrix(q[k]), ref[K + k])
        same(Mb[k], ref[K + k])
        # the identity M qdd + h = tau
        tau = m.inverse_dynamics(q[k], qd[k], qdd[k])
        np.testing.assert_allclose(Mb[k] @ qdd[k] + hb[k], tau, rtol=0,
                                   atol=1e-12 * (1 + np.abs(tau).max()))


@pytest.mark.parametrize("method", ["aba", "crba"])
def test_forward_dynamics(case, method):
    spec, m, q, qd, qdd, loads = case
    tau = qdd   # any torques
    ref = cref(spec, ["%s %s %s %s %s" % (method, hexs(q[k]), hexs(qd[k]), hexs(tau[k]),
                                          loads_hex(loads)) for k in range(K)])
    batch = m.forward_dynamics(q, qd, tau, loads=loads, method=method)
    for k in range(K):
        if ref[k] is None:      # e.g. a massless leaf on a moving joint
            with pytest.raises(mbd.Error):
                m.forward_dynamics(q[k], qd[k], tau[k], loads=loads, method=method)
            continue
        same(m.forward_dynamics(q[k], qd[k], tau[k], loads=loads, method=method), ref[k])
        same(batch[k], ref[k])


def test_wrenches(case):
    spec, m, q, qd, qdd, loads = case
    p = np.array([0.3, -0.2, 0.1])
    body = m.nbody - 1
    lines = []
    for k in range(K):
        s = "%s %s %s %s" % (hexs(q[k]), hexs(qd[k]), hexs(qdd[k]), loads_hex(loads))
        lines += ["jw %d 0 0 %s %s" % (body, hexs(p), s), "jw %d 1 1 %s %s" % (body, hexs(p), s),
                  "jw 0 0 1 %s %s" % (hexs(p), s), "bw 0 %s %s" % (hexs(p), s),
                  "bw 1 %s %s" % (hexs(p), s)]
    ref = cref(spec, lines)
    jw_batch = m.joint_wrench(body, q, qd, qdd, loads=loads)
    bw_batch = m.base_wrench(q, qd, qdd, loads=loads, point=p)
    for k in range(K):
        a = (q[k], qd[k], qdd[k])
        same(m.joint_wrench(body, *a, loads=loads), ref[5 * k])
        same(jw_batch[k], ref[5 * k])
        same(m.joint_wrench(body, *a, loads=loads, axes="body", point=p), ref[5 * k + 1])
        same(m.joint_wrench(0, *a, loads=loads, axes="world", point=p), ref[5 * k + 2])
        same(m.base_wrench(*a, loads=loads), ref[5 * k + 3])
        same(m.base_wrench(*a, loads=loads, point=p), ref[5 * k + 4])
        same(bw_batch[k], ref[5 * k + 4])
    # one point per state
    P = np.tile(p, (K, 1))
    same(m.joint_wrench(0, q, qd, qdd, loads=loads, point=P),
         np.array([ref[5 * k + 2] for k in range(K)]))


@pytest.mark.parametrize("axes", ["world", "body"])
def test_kinematics(case, axes):
    spec, m, q, qd, qdd, loads = case
    pt = np.array([0.05, -0.1, 0.2])
    ax = 0 if axes == "world" else 1
    bodies = range(m.nbody)
    ref = cref(spec, ["kin %d %d %s %s %s %s" % (b, ax, hexs(pt), hexs(q[k]), hexs(qd[k]),
                                                hexs(qdd[k])) for b in bodies for k in range(K)])
    i = 0
    for b in bodies:
        R, p = m.body_pose(b, q)
        v = m.body_velocity(b, q, qd, axes=axes)
        a = m.body_acceleration(b, q, qd, qdd, axes=axes)
        pp = m.point_position(b, pt, q)
        pv = m.point_velocity(b, pt, q, qd, axes=axes)
        pa = m.point_acceleration(b, pt, q, qd, qdd, axes=axes)
        for k in range(K):
            r = ref[i]
            i += 1
            same(R[k], r[0:9])
            same(p[k], r[9:12])
            same(v[k], r[12:18])
            same(a[k], r[18:24])
            same(pp[k], r[24:27])
            same(pv[k], r[27:30])
            same(pa[k], r[30:33])
            R1, p1 = m.body_pose(b, q[k])
            same(R1, r[0:9])
            same(p1, r[9:12])
            same(m.point_acceleration(b, pt, q[k], qd[k], qdd[k], axes=axes), r[30:33])


def test_energy_momentum_com(case):
    spec, m, q, qd, qdd, loads = case
    p = np.array([0.1, 0.2, -0.3])
    lines = []
    for k in range(K):
        lines += ["energy %s %s" % (hexs(q[k]), hexs(qd[k])), "com %s" % hexs(q[k]),
                  "mom 0 %s %s %s" % (hexs(p), hexs(q[k]), hexs(qd[k])),
                  "mom 1 %s %s %s" % (hexs(p), hexs(q[k]), hexs(qd[k]))]
    ref = cref(spec, lines)
    E, C, H = m.energy(q, qd), m.center_of_mass(q), m.momentum(q, qd, point=p)
    for k in range(K):
        same(m.energy(q[k], qd[k]), ref[4 * k])
        same(E[k], ref[4 * k])
        same(m.center_of_mass(q[k]), ref[4 * k + 1][:3])
        same(C[k], ref[4 * k + 1][:3])
        assert m.total_mass == ref[4 * k + 1][3]
        same(m.momentum(q[k], qd[k]), ref[4 * k + 2])
        same(m.momentum(q[k], qd[k], point=p), ref[4 * k + 3])
        same(H[k], ref[4 * k + 3])


def test_configurations(case):
    spec, m, q, qd, qdd, loads = case
    dt = 0.01
    q1 = m.integrate_configuration(q, qd, dt)
    ref = cref(spec, ["neutral"] +
               ["integ %s %s %s" % (hexs(q[k]), hexs(qd[k]), hexs(dt)) for k in range(K)] +
               ["diff %s %s %s" % (hexs(q[k]), hexs(q1[k]), hexs(dt)) for k in range(K)])
    same(m.neutral_configuration(), ref[0])
    v = m.configuration_difference(q, q1, dt)
    for k in range(K):
        same(q1[k], ref[1 + k])
        same(m.integrate_configuration(q[k], qd[k], dt), ref[1 + k])
        same(v[k], ref[1 + K + k])


@pytest.mark.parametrize("integrator", [0, 1, 2])
def test_simulation_matches_c(integrator):
    spec = "hdrive" if integrator != 1 else "arm7"
    m = model_from_defs(spec)
    kp, kd = 3.0, 0.5
    q0 = np.linspace(-0.1, 0.1, m.nq)
    qd0 = np.linspace(0.2, -0.2, m.nv)
    ref = cref(spec, ["sim %d %s %s %s %s %s %s" % (integrator, hexs(2e-3), hexs(0.05),
                                                    hexs(kp), hexs(kd), hexs(q0), hexs(qd0))])[0]

    def control(t, q, qd, tau):
        tau[:] = -kp * q - kd * qd

    names = ["semi_implicit_euler", "rk4", "dopri5"]
    sim = mbd.Simulation(m, integrator=names[integrator], dt=2e-3, control=control)
    sim.reset(q0, qd0)
    sim.run(0.05)
    same(sim.t, ref[0:1])
    same(sim.q, ref[1:1 + m.nq])
    same(sim.qd, ref[1 + m.nq:1 + m.nq + m.nv])
    assert sim.stats["steps"] == int(ref[-1])


@pytest.mark.parametrize("solver", ["dense", "sparse"])
def test_constraints_match_c(solver):
    spec = "hdrive"
    m = model_from_defs(spec)
    q, qd, tau = random_states(m, K, seed=3)
    lines = []
    for k in range(K):
        # prescribe the beam, close a point loop from the arm's tip to a world point
        lines.append("cons %d 1 6 1 2 %s %s -1 %s %s 56 %s %s %s %s" % (
            1 if solver == "dense" else 2, hexs([0.1, 0, 0]), hexs([0, 0, 0]),
            hexs([0.2, 0.1, 0.05]), hexs([0, 0, 0]), hexs(0.5), hexs(q[k]), hexs(qd[k]),
            hexs(tau[k])))
    ref = cref(spec, lines)
    cs = mbd.Constraints(m)
    cs.solver = solver
    assert cs.add_prescribed(6) == 0
    assert cs.add_loop("arm", mbd.WORLD, pos_a=(0.1, 0, 0), pos_b=(0.2, 0.1, 0.05),
                       rows=("tx", "ty", "tz")) == 1
    assert len(cs) == 4
    qdd_b, lam_b = cs.solve(0.5, q, qd, tau)
    for k in range(K):
        qdd, lam = cs.solve(0.5, q[k], qd[k], tau[k])
        same(np.concatenate([qdd, lam]), ref[k])
        same(np.concatenate([qdd_b[k], lam_b[k]]), ref[k])
    assert cs.solver == solver
