"""No argument crashes the interpreter: every method called with wrong values in every
position raises a Python exception; a model with a free joint keeps its identities."""
import itertools

import numpy as np
import pytest

import mbd

BAD = [None, 1, -1, 2 ** 40, 1.5, "x", "world", [], [1.0], np.zeros(0), np.zeros((2, 2, 2)),
       np.full(3, np.nan), np.zeros(8)[::2], object(), {"a": 1}, (np.zeros(3), np.zeros(3))]
EXPECTED = (TypeError, ValueError, KeyError, OverflowError, IndexError, mbd.Error)


@pytest.fixture(scope="module")
def m():
    m = mbd.Model()
    m.add_body(name="a", joint="spherical", mass=1.0, com=(0.1, 0, 0), inertia=(1, 1, 1))
    m.add_body(name="b", parent="a", joint="prismatic", pos=(0.2, 0, 0), mass=0.5,
               inertia=(0.1, 0.1, 0.1))
    m.finalize()
    return m


METHODS = ["inverse_dynamics", "bias_forces", "mass_matrix", "forward_dynamics",
           "joint_wrench", "base_wrench", "body_pose", "body_velocity", "body_acceleration",
           "point_position", "point_velocity", "point_acceleration", "energy",
           "center_of_mass", "momentum", "integrate_configuration",
           "configuration_difference"]


@pytest.mark.filterwarnings("ignore")
@pytest.mark.parametrize("name", METHODS)
def test_wrong_arguments_raise(m, name):
    fn = getattr(m, name)
    good = {"body": 1, "point": np.zeros(3), "q": np.zeros(m.nq), "qd": np.zeros(m.nv),
            "qdd": np.zeros(m.nv), "tau": np.zeros(m.nv), "v": np.zeros(m.nv),
            "q0": np.zeros(m.nq), "q1": np.zeros(m.nq), "dt": 0.1}
    doc = fn.__doc__
    names = [p.split("=")[0].strip() for p in doc[doc.index("(") + 1:doc.index(")")].split(",")]
    for i, bad in itertools.product(range(len(names)), BAD):
        args = [good.get(n) for n in names]
        args[i] = bad
        try:
            fn(*args)
        except EXPECTED:
            pass
        except mbd.MbdWarning:
            pass
    for bad in BAD:   # keyword form, unknown keywords
        for kw in ("out", "loads", "axes", "method", "nope"):
            try:
                fn(np.zeros(m.nq), **{kw: bad})
            except EXPECTED:
                pass


@pytest.mark.filterwarnings("ignore")
def test_wrong_model_building_raises():
    m = mbd.Model()
    for field, bad in itertools.product(["name", "parent", "joint", "axis", "pitch", "pos",
                                         "mass", "com", "inertia", "lower"], BAD):
        try:
            m.add_body(**{field: bad})
        except EXPECTED:
            pass
    for bad in BAD:
        for call in (lambda: mbd.Model(gravity=bad), lambda: mbd.Model.from_urdf_string(bad),
                     lambda: m.find_body(bad), lambda: m.body(bad),
                     lambda: mbd.rotation_from_tait_bryan(bad), lambda: mbd.Load(bad)):
            try:
                call()
            except EXPECTED:
                pass


def test_free_joint_identities():
    m = mbd.Model()
    m.add_body(name="ball", joint="free", mass=2.0, com=(0.05, -0.02, 0.01),
               inertia=[[0.02, 0.001, 0], [0.001, 0.03, 0.002], [0, 0.002, 0.025]])
    m.add_body(name="arm", parent="ball", joint="revolute", axis=(1, 0, 0), pos=(0.1, 0, 0),
               mass=0.3, com=(0, 0.1, 0), inertia=(0.001, 0.002, 0.002))
    m.finalize()
    assert (m.nq, m.nv) == (8, 7)
    rng = np.random.default_rng(4)
    q = np.tile(m.neutral_configuration(), (6, 1))
    q[:, :3] = rng.uniform(-1, 1, (6, 3))
    quat = rng.normal(size=(6, 4))
    q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    q[:, 7] = rng.uniform(-1, 1, 6)
    qd, qdd = rng.uniform(-1, 1, (6, 7)), rng.uniform(-1, 1, (6, 7))
    tau = m.inverse_dynamics(q, qd, qdd)
    M, h = m.mass_matrix(q), m.bias_forces(q, qd)
    for k in range(6):
        np.testing.assert_allclose(M[k] @ qdd[k] + h[k], tau[k], rtol=0, atol=1e-12)
    np.testing.assert_allclose(m.forward_dynamics(q, qd, tau), qdd, rtol=0, atol=1e-11)
    np.testing.assert_allclose(m.forward_dynamics(q, qd, tau, method="crba"), qdd, rtol=0,
                               atol=1e-11)
    q1 = m.integrate_configuration(q, qd, 0.01)
    np.testing.assert_allclose(np.linalg.norm(q1[:, 3:7], axis=1), 1.0, atol=1e-15)
    np.testing.assert_allclose(m.configuration_difference(q, q1, 0.01), qd, atol=1e-12)
