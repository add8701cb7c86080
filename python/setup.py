"""pip install ./python (from the repository's root): builds mbd._core against the
library of this checkout (make lib, build/libmbd.a) and installs the package.

Debian's numpy must be importable by the interpreter that runs pip; the build needs no
download (no pyproject.toml, so pip uses the installed setuptools). See python/README.md.
"""
import os
import subprocess
import sysconfig

import numpy
from setuptools import Extension, setup

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
STATIC = os.path.join(ROOT, "build", "libmbd.a")

# the static library of this checkout, compiled with -fPIC by make lib
if not os.environ.get("MBD_SKIP_MAKE"):
    subprocess.run(["make", "-C", ROOT, "--no-print-directory", "lib"], check=True)

core = Extension(
    "mbd._core",
    sources=[os.path.join("mbd", "_core.c")],
    depends=[os.path.join("mbd", "_core_sim.h"), os.path.join("mbd", "_core_constraints.h")],
    include_dirs=[os.path.join(ROOT, "libmbd", "include"), "/usr/include/suitesparse",
                  numpy.get_include(), sysconfig.get_paths()["include"]],
    extra_compile_args=["-std=c11", "-O2", "-Wall", "-Wextra"],
    extra_objects=[STATIC],
    libraries=["expat", "spqr", "cholmod", "m"],
    extra_link_args=["-Wl,--exclude-libs,ALL"],
)

setup(
    name="mbd",
    version="0.1.0",
    description="Python interface to libmbd, a recursive multibody dynamics engine",
    packages=["mbd"],
    ext_modules=[core],
    python_requires=">=3.9",
)
