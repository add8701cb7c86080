#!/bin/sh
# Makes sure what a make target needs is installed: checks for a file each package
# provides, installs the missing Debian packages with apt-get when run as root, and
# otherwise prints the exact command and fails.
# usage: ensure-deps.sh build|test|demo|bench|closed-form|fuzz|valgrind|python|python-test
set -u
need=""
check() { # check FILE PACKAGE
  [ -e "$1" ] || need="$need $2"
}
case "${1:-build}" in
  build) check /usr/include/expat.h libexpat1-dev
         check /usr/include/suitesparse/cholmod.h libsuitesparse-dev ;;
  test)  check /usr/include/expat.h libexpat1-dev
         check /usr/include/suitesparse/cholmod.h libsuitesparse-dev
         check /usr/include/cmocka.h libcmocka-dev ;;
  demo)  command -v gnuplot >/dev/null 2>&1 || need="$need gnuplot-nox" ;;
  bench) check /usr/include/mujoco/mujoco.h libmujoco-dev ;;
  closed-form) python3 -c 'import sympy' 2>/dev/null || need="$need python3-sympy" ;;
  # make fuzz and make tsan: clang and its sanitizer runtimes (libFuzzer, TSan)
  fuzz)  command -v clang >/dev/null 2>&1 || need="$need clang"
         rt=$(clang --print-runtime-dir 2>/dev/null)
         [ -n "$rt" ] && [ -e "$rt/libclang_rt.fuzzer-$(uname -m).a" ] &&
           [ -e "$rt/libclang_rt.tsan-$(uname -m).a" ] || need="$need libclang-rt-14-dev" ;;
  valgrind) command -v valgrind >/dev/null 2>&1 || need="$need valgrind" ;;
  # make python (python-test: and pytest): Debian's interpreter with its headers and numpy
  # (the Makefile's PYTHON defaults to /usr/bin/python3; another one brings its own)
  python|python-test)
          py=/usr/bin/python3
          check $py python3
          [ -x $py ] && $py -c 'import sysconfig, os, sys
sys.exit(not os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h")))' \
            2>/dev/null || need="$need python3-dev"
          [ -x $py ] && $py -c 'import numpy' 2>/dev/null || need="$need python3-numpy"
          if [ "$1" = python-test ]; then
            [ -x $py ] && $py -c 'import pytest' 2>/dev/null || need="$need python3-pytest"
          fi ;;
esac
[ -z "$need" ] && exit 0
cmd="apt-get install -y --no-install-recommends$need"
if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
  echo "libmbd: installing$need"
  export DEBIAN_FRONTEND=noninteractive
  { apt-get update -qq && apt-get install -y -qq --no-install-recommends $need; } >/dev/null ||
    { echo "libmbd: '$cmd' failed" >&2; exit 1; }
else
  echo "libmbd: missing packages:$need" >&2
  echo "libmbd: install them with: sudo $cmd" >&2
  case "${1:-build}" in demo|bench) exit 0 ;; esac   # plots and MuJoCo are optional
  exit 1
fi
