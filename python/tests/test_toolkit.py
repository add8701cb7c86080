"""The toolkit wrappers (mbd_toolkit.h: frames, Jacobians, friction, actuators) against the
same library called from C (cref.c), bit for bit; batches against single calls; errors."""
import os
import warnings

import numpy as np
import pytest

import mbd
from conftest import MODEL_SPECS, URDF_DIR, cref, hexs, model_from_defs, random_states
from test_reference import same

K = 3
AXES = ("world", "local", "local_world_aligned")
FRAME_SPECS = [MODEL_SPECS[5], "urdf:0:1:" + os.path.join(URDF_DIR, "kinova.urdf"),
               "urdf:1:1:" + os.path.join(URDF_DIR, "ur5_robot.urdf"),
               "urdf:0:1:" + os.path.join(URDF_DIR, "panda.urdf")]


def refused(ref, call, what="mimic"):
    if ref is None:
        with pytest.raises(mbd.Error) as e:
            call()
        assert e.value.name == "MBD_ERR_ARGUMENT" and what in e.value.message
        return True
    return False


@pytest.mark.parametrize("spec", FRAME_SPECS)
def test_frames_and_their_jacobians(spec):
    m = model_from_defs(spec)
    q, qd, qdd = random_states(m, K, seed=12)
    nf = len(m.frame_names)
    assert nf > 0
    for f, name in enumerate(m.frame_names):
        assert m.find_frame(name) == f
    assert m.find_frame("no such frame") == -1
    lines = ["fjac %d %s %s %s" % (f, hexs(q[k]), hexs(qd[k]), hexs(qdd[k]))
             for f in range(nf) for k in range(K)]
    ref = cref(spec, lines)
    nv = m.nv
    for f in range(nf):
        name = m.frame_names[f]
        body, Rb, pb = m.frame_placement(name)
        assert -1 <= body < m.nbody and Rb.shape == (3, 3)
        for k in range(K):
            r = ref[f * K + k]
            if refused(r, lambda: m.frame_jacobian(f, q[k])):
                continue
            parts = []
            for ax in AXES:
                J = m.frame_jacobian(name if k == 0 else f, q[k], axes=ax)
                assert J.shape == (6, nv)
                jd, v = m.frame_jacobian_dot_qd(f, q[k], qd[k], axes=ax)
                parts += [J.ravel(), jd, v]
            R, p = m.frame_pose(f, q[k])
            parts += [R.ravel(), p, m.frame_classical_bias(f, q[k], qd[k]),
                      m.frame_classical_bias(f, q[k], qd[k], axes="body")]
            for ax in AXES:
                parts += [m.frame_velocity(f, q[k], qd[k], axes=ax),
                          m.frame_acceleration(f, q[k], qd[k], qdd[k], axes=ax)]
            parts += [m.frame_classical_acceleration(f, q[k], qd[k], qdd[k]),
                      m.frame_classical_acceleration(f, q[k], qd[k], qdd[k], axes="body")]
            same(np.concatenate(parts), r)
        if ref[f * K] is None:
            continue
        # batches, one state per row
        Jb = m.frame_jacobian(f, q, axes="local")
        Rb, pb = m.frame_pose(f, q)
        assert Jb.shape == (K, 6, nv) and Rb.shape == (K, 3, 3)
        for k in range(K):
            same(Jb[k], m.frame_jacobian(f, q[k], axes="local"))
            same(pb[k], m.frame_pose(f, q[k])[1])


@pytest.mark.parametrize("spec", MODEL_SPECS)
def test_point_and_com_jacobians(spec):
    m = model_from_defs(spec)
    q, qd, _ = random_states(m, K, seed=13)
    pt = np.array([0.1, -0.2, 0.05])
    b = m.nbody - 1
    ref = cref(spec, ["pjac %d %s %s %s" % (b, hexs(pt), hexs(q[k]), hexs(qd[k]))
                      for k in range(K)] + ["comj %s" % hexs(q[k]) for k in range(K)])
    for k in range(K):
        if not refused(ref[k], lambda: m.point_jacobian(b, pt, q[k])):
            parts = []
            for ax in AXES:
                parts += [m.point_jacobian(b, pt, q[k], axes=ax).ravel(),
                          *m.point_jacobian_dot_qd(b, pt, q[k], qd[k], axes=ax)]
            same(np.concatenate(parts), ref[k])
            # v = J qd against the point velocity of the core API
            J = m.point_jacobian(b, pt, q[k], axes="local_world_aligned")
            np.testing.assert_allclose(J[3:] @ qd[k], m.point_velocity(b, pt, q[k], qd[k]),
                                       rtol=0, atol=1e-12 * (1 + abs(J).max()))
        if not refused(ref[K + k], lambda: m.center_of_mass_jacobian(q[k])):
            c, Jc = m.center_of_mass_jacobian(q[k])
            assert Jc.shape == (3, m.nv)
            same(np.concatenate([c, Jc.ravel()]), ref[K + k])
    if ref[K] is not None:
        cb, Jcb = m.center_of_mass_jacobian(q)
        for k in range(K):
            same(Jcb[k], m.center_of_mass_jacobian(q[k])[1])


def test_add_frame_and_errors():
    m = mbd.Model()
    a = m.add_body(name="a", joint=mbd.Joint.REVOLUTE, axis=[0, 0, 1], mass=1.0,
                   inertia=np.eye(3))
    m.add_body(name="b", parent=a, joint=mbd.Joint.PRISMATIC, axis=[1, 0, 0], pos=[1, 0, 0],
               mass=2.0, com=[0.1, 0, 0], inertia=np.eye(3))
    assert m.add_frame("b", pos=[0.1, 0.2, 0.3], name="tool") == 0
    assert m.add_frame(mbd.WORLD) == 1
    with pytest.raises(mbd.Error) as e:
        m.add_frame("a", name="tool")
    assert e.value.name == "MBD_ERR_ARGUMENT" and "tool" in e.value.message
    m.finalize()
    assert m.frame_names == ("tool", "frame1")
    with pytest.raises(mbd.Error) as e:
        m.add_frame("a")
    assert e.value.name == "MBD_ERR_MISUSE"
    q, qd = np.array([0.4, 0.3]), np.array([1.0, -0.5])
    # a frame without rotation: its LOCAL_WORLD_ALIGNED Jacobian is the point Jacobian
    same(m.frame_jacobian("tool", q, axes="local_world_aligned"),
         m.point_jacobian("b", [0.1, 0.2, 0.3], q, axes="local_world_aligned"))
    same(m.frame_jacobian("tool", q, axes=2), m.frame_jacobian("tool", q, axes="local_world_aligned"))
    with pytest.raises(ValueError, match="local_world_aligned"):
        m.frame_jacobian("tool", q, axes="body")
    with pytest.raises(KeyError, match="no frame named"):
        m.frame_jacobian("nope", q)
    with pytest.raises(mbd.Error) as e:
        m.frame_jacobian(7, q)
    assert e.value.name.startswith("MBD_ERR_") and e.value.message
    with pytest.raises(ValueError, match="q must have shape"):
        m.frame_jacobian(0, q[:1])
    with pytest.raises(mbd.Error) as e:
        m.frame_jacobian(0, [np.nan, 0.0])
    assert e.value.name == "MBD_ERR_NONFINITE"
    with pytest.raises(TypeError, match="missing required argument 'qd'"):
        m.frame_jacobian_dot_qd(0, q)


@pytest.mark.parametrize("spec", MODEL_SPECS)
def test_friction(spec):
    m = model_from_defs(spec)
    q, qd, qdd = random_states(m, K, seed=14)
    rng = np.random.default_rng(3)
    try:
        P = m.friction_params(0.05)
    except mbd.Error as e:   # panda's mimic joints
        assert "mimic" in e.message and spec.endswith("panda.urdf")
        return
    assert P.dtype == mbd.friction_dtype and P.shape == (m.nbody,)
    P["viscous"] = rng.uniform(0, 1, m.nbody)
    P["coulomb"] = rng.uniform(0, 1, m.nbody)
    P["smoothing_velocity"] = 0.05
    Pl = P.copy()
    loadable = [i for i in range(m.nbody) if m._body_def(i)[3] in
                (int(mbd.Joint.REVOLUTE), int(mbd.Joint.PRISMATIC), int(mbd.Joint.HELICAL))]
    for i in loadable:
        Pl[i]["load_coefficient"], Pl[i]["bearing_radius"], Pl[i]["moment_arm"] = 0.1, 0.02, 0.3
    hx = lambda p: hexs(np.column_stack([p[f] for f in p.dtype.names]))
    lines = []
    for k in range(K):
        s = "%s %s %s" % (hexs(q[k]), hexs(qd[k]), hexs(qdd[k]))
        lines += ["fric %s %s" % (hx(P), s), "fric %s %s" % (hx(Pl), s),
                  "fdfric %s %s" % (hx(P), s)]
        lines += ["nload %d %s %s" % (i, hexs([0.3]), s) for i in loadable]
    ref = cref(spec, lines)
    per = 3 + len(loadable)
    batch = m.joint_friction(qd, Pl, q=q, qdd=qdd)
    for k in range(K):
        r = ref[per * k:per * (k + 1)]
        same(m.joint_friction(qd[k], P), r[0])
        same(m.joint_friction(qd[k], Pl, q=q[k], qdd=qdd[k]), r[1])
        same(batch[k], r[1])
        if r[2] is None:
            with pytest.raises(mbd.Error):
                m.forward_dynamics_friction(q[k], qd[k], P, tau=qdd[k])
        else:
            same(m.forward_dynamics_friction(q[k], qd[k], P, tau=qdd[k]), r[2])
        for j, i in enumerate(loadable):
            same([m.joint_normal_load(i, Pl, q[k], qd[k], qdd[k])], r[3 + j])
    if loadable:
        with pytest.raises(ValueError, match="load_coefficient"):
            m.joint_friction(qd[0], Pl)
        with pytest.raises(mbd.Error) as e:
            m.forward_dynamics_friction(q[0], qd[0], Pl)
        assert e.value.name == "MBD_ERR_ARGUMENT"
    bad = P.copy()
    bad["viscous"][0] = np.nan
    with pytest.raises(mbd.Error) as e:
        m.joint_friction(qd[0], bad)
    assert e.value.name == "MBD_ERR_ARGUMENT"
    with pytest.raises(ValueError, match=r"params must have shape"):
        m.joint_friction(qd[0], P[:-1])
    with pytest.raises(TypeError, match="friction_dtype"):
        m.joint_friction(qd[0], np.zeros(m.nbody))


@pytest.mark.parametrize("spec", MODEL_SPECS[:5])
def test_actuators(spec):
    m = model_from_defs(spec)
    _, qd, tau = random_states(m, K, seed=15)
    rng = np.random.default_rng(4)
    A = np.zeros(m.nv, mbd.actuator_dtype)
    A["gear_ratio"] = rng.uniform(1, 100, m.nv)
    A["gear_ratio"][0] = 0.0   # no actuator
    A["motor_constant"] = rng.uniform(0.01, 0.2, m.nv)
    A["resistance"] = rng.uniform(0.1, 2, m.nv)
    A["rotor_inertia"] = rng.uniform(1e-6, 1e-4, m.nv)
    A["count"] = rng.integers(0, 3, m.nv)
    hx = hexs(np.column_stack([A[f].astype(float) for f in A.dtype.names]))
    ref = cref(spec, ["act %s %s %s" % (hx, hexs(tau[k]), hexs(qd[k])) for k in range(K)])
    out_b = m.actuator_outputs(A, tau, qd)
    assert out_b.shape == (K, m.nv) and out_b.dtype == mbd.actuator_output_dtype
    refl = mbd.actuator_reflected_inertia(A)
    for k in range(K):
        out = m.actuator_outputs(A, tau[k], qd[k])
        flat = np.column_stack([out[f] for f in out.dtype.names]).ravel()
        same(np.concatenate([flat, refl]), ref[k])
        same(out_b[k].view(np.float64), out.view(np.float64))
    bad = A.copy()
    bad["motor_constant"][1] = 0.0
    with pytest.raises(mbd.Error) as e:
        m.actuator_outputs(bad, tau[0])
    assert e.value.name == "MBD_ERR_ARGUMENT" and e.value.message
    t = tau[0].copy()
    t[1] = np.inf
    with pytest.raises(mbd.Error) as e:
        m.actuator_outputs(A, t)
    assert e.value.name == "MBD_ERR_NONFINITE"
    with pytest.raises(ValueError, match="actuators must have shape"):
        m.actuator_outputs(A[:-1], tau[0])


def test_mimic_model_jacobians_and_refusals():
    """A model with mimic joints: the Jacobians come in its reduced coordinates (J G), and
    the per-DOF friction the C side refuses raises mbd.Error with its status and message."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mbd.MbdWarning)
        m = mbd.Model.from_urdf(os.path.join(URDF_DIR, "panda.urdf"))
    q = np.zeros(m.nq)
    assert m.frame_jacobian(0, q).shape == (6, m.nv)
    assert m.point_jacobian(1, [0, 0, 0], q).shape == (6, m.nv)
    com, Jc = m.center_of_mass_jacobian(q)
    assert com.shape == (3,) and Jc.shape == (3, m.nv)
    jd = m.frame_jacobian_dot_qd(0, q, np.zeros(m.nv))
    assert np.asarray(jd[0] if isinstance(jd, tuple) else jd).shape[-1] == 6
    with pytest.raises(mbd.Error) as e:
        m.friction_params(0.1)
    assert e.value.name == "MBD_ERR_ARGUMENT" and "mimic" in e.value.message
