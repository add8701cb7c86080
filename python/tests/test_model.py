"""Building models from Python (Body mirrors mbd_body_def), URDF loading, queries,
warnings and errors."""
import os
import warnings

import numpy as np
import pytest

import mbd
from conftest import URDF_DIR


def pendulum(**kw):
    m = mbd.Model(**kw)
    m.add_body(name="link", joint="revolute", axis=(0, 1, 0), mass=2.0, com=(0.5, 0, 0),
               inertia=(0.01, 0.2, 0.2))
    m.finalize()
    return m


def test_body_defaults_are_the_c_defaults():
    b = mbd.Body()
    assert b.name is None and b.joint_name is None
    assert b.parent == mbd.WORLD == -1
    assert b.joint == mbd.Joint.FIXED
    assert tuple(b.axis) == (0.0, 0.0, 1.0)
    assert b.mass == 0.0 and b.pitch == 0.0
    assert tuple(b.pos) == (0.0, 0.0, 0.0) and tuple(b.com) == (0.0, 0.0, 0.0)
    assert np.array_equal(b.inertia, np.zeros((3, 3)))
    assert b.has_limits == 0 and b.damping == 0.0 and b.friction == 0.0
    assert repr(b) == "Body()"


def test_body_keywords_and_errors():
    b = mbd.Body(name="x", joint="helical", pitch=0.01, inertia=[1, 2, 3])
    assert b.joint == mbd.Joint.HELICAL
    assert np.array_equal(b.inertia, np.diag([1.0, 2.0, 3.0]))
    assert "joint='helical'" in repr(b)
    with pytest.raises(TypeError, match="unexpected keyword"):
        mbd.Body(mas=1.0)
    with pytest.raises(ValueError, match="unknown joint type"):
        mbd.Body(joint="hinge")
    with pytest.raises(ValueError, match="inertia"):
        mbd.Body(inertia=[1, 2])


def test_build_and_query():
    m = mbd.Model(gravity=(0, 0, -9.0))
    assert not m.finalized and m.dof_names == ()
    a = m.add_body(name="base", joint="floating", mass=3.0, inertia=(1, 1, 1))
    b = m.add_body(mbd.Body(name="arm", joint_name="shoulder", parent="base",
                            joint="revolute", pos=(0, 0, 0.2), mass=1.0, com=(0.1, 0, 0),
                            inertia=(0.01, 0.02, 0.02), has_limits=True, lower=-1,
                            upper=1, effort=10, velocity=2, damping=0.1, friction=0.2))
    c = m.add_body(name="ball", parent=b, joint="free", mass=0.5, inertia=(1e-3,) * 3)
    assert (a, b, c) == (0, 1, 2)
    m.finalize()
    assert m.finalized and len(m) == m.nbody == 3
    assert (m.nq, m.nv) == (6 + 1 + 7, 6 + 1 + 6)
    assert m.dof_names[:7] == ("base.x", "base.y", "base.z", "base.theta", "base.psi",
                               "base.phi", "shoulder")
    assert m.dof_names[7:] == ("ball.vx", "ball.vy", "ball.vz", "ball.wx", "ball.wy",
                               "ball.wz")
    assert m.q_names[7:] == ("ball.x", "ball.y", "ball.z", "ball.qw", "ball.qx", "ball.qy",
                             "ball.qz")
    assert m.total_mass == 4.5
    assert np.array_equal(m.gravity, [0, 0, -9.0])
    assert m.find_body("arm") == 1 and m.find_body("nope") == -1
    assert m.body_names == ("base", "arm", "ball")
    arm = m.body("arm")
    assert arm.id == 1 and arm.parent == 0 and arm.joint == mbd.Joint.REVOLUTE
    assert arm.joint_name == "shoulder" and arm.has_limits is True
    assert (arm.lower, arm.upper, arm.effort, arm.velocity) == (-1, 1, 10, 2)
    assert (arm.damping, arm.friction) == (0.1, 0.2)
    assert (arm.dof_address, arm.dof_count, arm.q_address) == (6, 1, 6)
    assert m.body(2).q_address == 7 and m.body(2).dof_address == 7
    assert [b.name for b in m.bodies] == ["base", "arm", "ball"]
    q0 = m.neutral_configuration()
    assert np.array_equal(q0[10:], [1, 0, 0, 0])
    assert "3 bodies" in repr(m)


def test_finalised_model_is_read_only_and_unfinalised_cannot_run():
    m = mbd.Model()
    m.add_body(name="a", joint="revolute", mass=1.0, inertia=(1, 1, 1))
    with pytest.raises(mbd.Error) as e:
        m.inverse_dynamics([0.0])
    assert e.value.name == "MBD_ERR_MISUSE" and e.value.status == -7
    m.finalize()
    with pytest.raises(mbd.Error, match="read-only"):
        m.add_body(name="b")
    m.finalize()   # a second finalize is harmless


def test_errors_carry_status_name_and_message():
    m = mbd.Model()
    with pytest.raises(mbd.Error) as e:
        m.add_body(name="bad", joint="revolute", mass=-1.0)
    err = e.value
    assert err.status == -3 and err.name == "MBD_ERR_INERTIA"
    assert err.name == mbd.status_name(err.status)
    assert "bad" in err.message and str(err).startswith("MBD_ERR_INERTIA: ")
    with pytest.raises(mbd.Error) as e:
        m.add_body(name="orphan", parent=7)
    assert e.value.name == "MBD_ERR_ARGUMENT"
    with pytest.raises(KeyError):
        m.add_body(name="x", parent="missing")
    m.add_body(name="ok", joint="revolute", mass=1.0, inertia=(1, 1, 1))
    m.finalize()
    with pytest.raises(mbd.Error) as e:
        m.body_pose(5, [0.0])
    assert e.value.name == "MBD_ERR_ARGUMENT"
    with pytest.raises(KeyError, match="no body named"):
        m.body_pose("nope", [0.0])


def test_warnings_become_python_warnings_and_strict_errors():
    m = mbd.Model()
    with pytest.warns(mbd.MbdWarning, match="triangle inequality"):
        m.add_body(name="thin", joint="revolute", mass=1.0, inertia=(1, 1, 5))
    assert len(m.warnings) == 1 and "thin" in m.warnings[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error", mbd.MbdWarning)
        with pytest.raises(mbd.MbdWarning):
            m.add_body(name="thin2", joint="revolute", mass=1.0, inertia=(1, 1, 5))
    s = mbd.Model(strict=True)
    with pytest.raises(mbd.Error) as e:
        s.add_body(name="thin", joint="revolute", mass=1.0, inertia=(1, 1, 5))
    assert e.value.name == "MBD_ERR_INERTIA"


def test_constructor_with_bodies_and_gravity():
    m = mbd.Model([mbd.Body(name="p", joint="prismatic", axis=(0, 0, 1), mass=2.0,
                            inertia=(1, 1, 1))],
                  gravity=(0, 0, -10.0))
    assert m.finalized
    # a 2 kg slider against gravity: tau = m g
    assert m.inverse_dynamics([0.0])[0] == 20.0


def test_urdf_file_options_and_errors(tmp_path):
    path = os.path.join(URDF_DIR, "solo12.urdf")
    fixed = mbd.Model.from_urdf(path)
    floating = mbd.load_urdf(path, floating_base=True)
    assert floating.nv == fixed.nv + 6
    assert floating.dof_names[:6] == ("base.x", "base.y", "base.z", "base.theta",
                                      "base.psi", "base.phi")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", mbd.MbdWarning)
        unmerged = mbd.Model.from_urdf(os.path.join(URDF_DIR, "panda.urdf"),
                                       merge_fixed=False)
    merged = mbd.Model.from_urdf(os.path.join(URDF_DIR, "panda.urdf"))
    assert unmerged.nbody > merged.nbody and unmerged.nv == merged.nv
    bad = tmp_path / "bad.urdf"
    bad.write_text('<robot name="r">\n  <link name="a">\n  <joint name="j"/>\n</robot>\n')
    with pytest.raises(mbd.Error) as e:
        mbd.Model.from_urdf(str(bad))
    assert e.value.name == "MBD_ERR_PARSE" and "bad.urdf:" in e.value.message
    with pytest.raises(mbd.Error) as e:
        mbd.Model.from_urdf(str(tmp_path / "missing.urdf"))
    assert e.value.name == "MBD_ERR_IO"


def test_urdf_string_and_strict():
    xml = """<robot name="r">
      <link name="base"/>
      <link name="arm"><inertial><mass value="1"/><origin xyz="0.1 0 0"/>
        <inertia ixx="1" iyy="1" izz="5" ixy="0" ixz="0" iyz="0"/></inertial></link>
      <joint name="j" type="revolute"><parent link="base"/><child link="arm"/>
        <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="5" velocity="2"/></joint>
    </robot>"""
    with pytest.warns(mbd.MbdWarning, match="arm"):
        m = mbd.load_urdf_string(xml)
    assert m.dof_names == ("j",) and m.body("arm").has_limits
    assert m.body("arm").effort == 5.0
    with pytest.warns(mbd.MbdWarning):
        assert mbd.Model.from_urdf_string(xml.encode()).nv == 1
    with pytest.raises(mbd.Error) as e:
        mbd.load_urdf_string(xml, strict=True)
    assert e.value.name == "MBD_ERR_INERTIA"
    with pytest.raises(mbd.Error) as e:
        mbd.load_urdf_string("<robot")
    assert e.value.name == "MBD_ERR_PARSE" and "<string>:" in e.value.message


def test_rotations():
    tb = np.array([0.1, -0.2, 0.3])
    R = mbd.rotation_from_tait_bryan(tb)
    assert np.allclose(R @ R.T, np.eye(3), atol=1e-15)
    assert np.allclose(mbd.tait_bryan_from_rotation(R), tb, atol=1e-15)
    quat = mbd.quaternion_from_rotation(R)
    assert np.allclose(mbd.rotation_from_quaternion(quat), R, atol=1e-15)
    E = mbd.tait_bryan_rate_matrix(tb)
    w = E @ [0.3, 0.2, 0.1]
    assert np.allclose(mbd.tait_bryan_rates(tb, w), [0.3, 0.2, 0.1], atol=1e-14)
    assert mbd.rotation_from_rpy([0, 0, 0]).tolist() == np.eye(3).tolist()
    with pytest.raises(mbd.Error) as e:
        mbd.tait_bryan_from_rotation(np.ones((3, 3)))
    assert e.value.name == "MBD_ERR_ARGUMENT"
    with pytest.raises(ValueError):
        mbd.rotation_from_tait_bryan([1, 2])
    q7, v6 = mbd.floating_to_free([0.1, 0.2, 0.3, *tb], [1, 2, 3, 0.1, 0.2, 0.3])
    q6, qd6 = mbd.free_to_floating(q7, v6)
    assert np.allclose(q6, [0.1, 0.2, 0.3, *tb], atol=1e-15)
    assert np.allclose(qd6, [1, 2, 3, 0.1, 0.2, 0.3], atol=1e-14)
    assert mbd.floating_to_free(q6).shape == (7,)
