"""Shared fixtures: the C reference program (cref.c) and models rebuilt from its output.

The build directory comes from MBD_BUILD (set by make python-test), default build/.
"""
import os
import subprocess
import warnings

import numpy as np
import pytest

import mbd

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.join(ROOT, os.environ.get("MBD_BUILD", "build"))
CREF = os.path.join(BUILD, "python", "cref")

# every joint type the random trees draw (fixed .. floating)
ALL_JOINTS = (1 << (int(mbd.Joint.FLOATING) + 1)) - 1
# models the reference program builds; the tests rebuild each from Python
URDF_DIR = os.path.join(ROOT, "tests", "models")
MODEL_SPECS = ["hdrive", "arm7", "tree:12:7:%d:1" % ALL_JOINTS, "tree:9:11:%d:0" % ALL_JOINTS,
               "chain:5:4", "urdf:1:1:" + os.path.join(URDF_DIR, "solo12.urdf"),
               "urdf:0:0:" + os.path.join(URDF_DIR, "panda.urdf")]


def hexs(values):
    return " ".join(float(v).hex() for v in np.ravel(values))


def cref(spec, lines):
    """Runs the reference program on the model spec; one result array per command line
    (None for an error line)."""
    if not os.path.exists(CREF):
        pytest.skip("no %s (make python-test builds it)" % CREF)
    out = subprocess.run([CREF, spec], input="\n".join(lines) + "\n", capture_output=True,
                         text=True, check=True).stdout.splitlines()
    assert len(out) == len(lines)
    return [None if o.startswith("ERR") else np.array([float.fromhex(t) for t in o.split()])
            for o in out]


def model_from_defs(spec):
    """A Python-built Model with the bodies of the C-built one, field by field (a URDF
    spec: the same file loaded from Python)."""
    if spec.startswith("urdf:"):
        _, fb, merge, path = spec.split(":", 3)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", mbd.MbdWarning)   # massless links, as in C
            return mbd.Model.from_urdf(path, floating_base=fb == "1", merge_fixed=merge == "1")
    if not os.path.exists(CREF):
        pytest.skip("no %s (make python-test builds it)" % CREF)
    out = subprocess.run([CREF, spec], input="defs\n", capture_output=True, text=True,
                         check=True).stdout.splitlines()
    gravity = [float.fromhex(t) for t in out[0].split()]
    m = mbd.Model(gravity=gravity)
    for line in filter(None, out[1:]):
        f = line.split()
        v = [float.fromhex(t) for t in f[4:]]
        m.add_body(name=f[0], joint_name=None if f[1] == "-" else f[1], parent=int(f[2]),
                   joint=int(f[3]), axis=v[0:3], pitch=v[3], pos=v[4:7], tait_bryan=v[7:10],
                   mass=v[10], com=v[11:14], inertia=v[14:23], has_limits=bool(v[23]),
                   lower=v[24], upper=v[25], effort=v[26], velocity=v[27], damping=v[28],
                   friction=v[29])
    m.finalize()
    return m


def random_states(model, n, seed=1):
    """n random states (q, qd, qdd) away from gimbal lock: angles and translations in
    [-1, 1] (Tait-Bryan psi = |.| < 1 < pi/2)."""
    rng = np.random.default_rng(seed)
    q = rng.uniform(-1.0, 1.0, (n, model.nq))
    qd = rng.uniform(-1.0, 1.0, (n, model.nv))
    qdd = rng.uniform(-1.0, 1.0, (n, model.nv))
    return q, qd, qdd


@pytest.fixture(scope="session")
def hdrive():
    return model_from_defs("hdrive")
