"""docs/python.md: its tutorial runs as written, and its API reference is the docstrings'."""
import os
import re
import subprocess
import sys
import warnings

import pytest

from conftest import ROOT

DOC = os.path.join(ROOT, "docs", "python.md")


def test_tutorial_runs(capsys, monkeypatch):
    with open(DOC) as f:
        text = f.read()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) >= 8
    monkeypatch.chdir(ROOT)
    scope = {}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for code in blocks:
            exec(compile(code, DOC, "exec"), scope)   # one namespace, as a reader goes on
    out = capsys.readouterr().out
    assert "MBD_ERR_NONFINITE" in out and "MbdWarning" in out


def test_api_reference_is_current():
    r = subprocess.run([sys.executable, os.path.join(ROOT, "python", "tools", "apidoc.py"),
                        "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
