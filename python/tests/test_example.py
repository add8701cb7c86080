"""python/examples/hdrive.py: its model is the C example's H-drive, and its disturbance
wrench is the C demo's (build/examples/hdrive), to the demo's printed precision."""
import csv
import importlib.util
import os
import subprocess

import numpy as np
import pytest

from conftest import BUILD, ROOT, cref, hexs

EXAMPLE = os.path.join(ROOT, "python", "examples", "hdrive.py")
DEMO = os.path.join(BUILD, "examples", "hdrive")


@pytest.fixture(scope="module")
def example():
    spec = importlib.util.spec_from_file_location("hdrive_example", EXAMPLE)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return {name: np.array([float(r[i]) for r in rows[1:]]) for i, name in enumerate(rows[0])}


def test_model_is_the_c_example_model(example):
    m = example.hdrive_model(example.hdrive_params())
    q = np.linspace(-0.3, 0.4, 8)
    qd = np.linspace(0.5, -0.2, 8)
    ref = cref("hdrive", ["id %s %s %s 0" % (hexs(q), hexs(qd), hexs(qd)), "mass %s" % hexs(q)])
    # the parameters are assembled with the C code's operations in its order: the same
    # numbers, unless the compiler fused the C side's multiply-adds (FMA builds)
    np.testing.assert_allclose(m.inverse_dynamics(q, qd, qd), ref[0], rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(m.mass_matrix(q).ravel(), ref[1], rtol=1e-13, atol=1e-15)
    assert m.dof_names[6:] == ("y_LM", "phi_RM")
    assert m.body("beam").friction == 2.0


def test_wrench_matches_the_c_demo(example, tmp_path):
    if not os.path.exists(DEMO):
        pytest.skip("no %s" % DEMO)
    assert example.main(["--out", str(tmp_path / "py"), "--csv"]) == 0
    py = read_csv(tmp_path / "py" / "hdrive_wrench.csv")
    subprocess.run([DEMO, "--out", str(tmp_path / "c"), "--no-plots"], check=True,
                   capture_output=True)
    c = read_csv(tmp_path / "c" / "hdrive.csv")
    assert len(py["t"]) == len(c["t"]) == 4251
    np.testing.assert_allclose(py["t"], c["t"], rtol=1e-11, atol=0)
    for name in example.WRENCH + ("q.y_LM", "q.phi_RM", "lambda.y_LM", "lambda.phi_RM"):
        scale = np.abs(c[name]).max()
        # the demo prints 12 significant digits
        np.testing.assert_allclose(py[name], c[name], rtol=0, atol=1e-11 * max(scale, 1.0),
                                   err_msg=name)
    assert abs(py["bearing.fy"]).max() > 1.0   # the beam's reaction is there


def test_plot_when_matplotlib_is_there(example, tmp_path):
    pytest.importorskip("matplotlib")
    assert example.main(["--out", str(tmp_path), "--samples", "200"]) == 0
    png = tmp_path / "hdrive_wrench.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not any(p.name.endswith(".tmp.png") for p in tmp_path.iterdir())
