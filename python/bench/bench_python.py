#!/usr/bin/env python3
"""Cost of the Python layer over libmbd on the H-drive (8 DOF):

  1. one inverse dynamics from Python (out= given, and a new result array) against the
     bare C call in a C loop on the same model and workspace; the difference is the
     per-call overhead of the binding;
  2. a batch of 100,000 states in one call against a C loop over the same states.

Rounds alternate the Python and C measurements; medians are reported. The C loop is
Model._bench_inverse_dynamics (python/mbd/_core.c), which calls mbd_inverse_dynamics
state by state with no Python in between.

    PYTHONPATH=build/python python3 python/bench/bench_python.py   (or make python-bench)
"""
import importlib.util
import os
import statistics
import sys
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
spec = importlib.util.spec_from_file_location(
    "hdrive_example", os.path.join(ROOT, "python", "examples", "hdrive.py"))
hd = importlib.util.module_from_spec(spec)
spec.loader.exec_module(hd)

ROUNDS = 7
SINGLE_CALLS = 20000
BATCH = 100000


def per_call_ns(fn, calls):
    t0 = time.perf_counter_ns()
    for _ in range(calls):
        fn()
    return (time.perf_counter_ns() - t0) / calls


def main():
    m = hd.hdrive_model(hd.hdrive_params())
    rng = np.random.default_rng(1)
    Q = rng.uniform(-0.5, 0.5, (BATCH, m.nq))
    QD = rng.uniform(-0.5, 0.5, (BATCH, m.nv))
    QDD = rng.uniform(-0.5, 0.5, (BATCH, m.nv))
    q, qd, qdd = Q[0].copy(), QD[0].copy(), QDD[0].copy()
    tau = np.empty(m.nv)
    out = np.empty((BATCH, m.nv))
    id_ = m.inverse_dynamics

    py_out, py_new, c_single, py_batch, c_batch = [], [], [], [], []
    for _ in range(ROUNDS):
        py_out.append(per_call_ns(lambda: id_(q, qd, qdd, out=tau), SINGLE_CALLS))
        c_single.append(m._bench_inverse_dynamics(q[None], qd[None], qdd[None], SINGLE_CALLS))
        py_new.append(per_call_ns(lambda: id_(q, qd, qdd), SINGLE_CALLS))
        t0 = time.perf_counter_ns()
        id_(Q, QD, QDD, out=out)
        py_batch.append((time.perf_counter_ns() - t0) / BATCH)
        c_batch.append(m._bench_inverse_dynamics(Q, QD, QDD, 1))
    # the lambda wrapper's own cost, to take out of the per-call figures
    noop = statistics.median(per_call_ns(lambda: None, SINGLE_CALLS) for _ in range(ROUNDS))

    med = statistics.median
    c1 = med(c_single)
    print("H-drive inverse dynamics (nv = %d), medians of %d rounds" % (m.nv, ROUNDS))
    print("  C call (C loop)                      %8.1f ns" % c1)
    print("  Python call, out= given              %8.1f ns   overhead %6.1f ns"
          % (med(py_out) - noop, med(py_out) - noop - c1))
    print("  Python call, new result array        %8.1f ns   overhead %6.1f ns"
          % (med(py_new) - noop, med(py_new) - noop - c1))
    print("  (a Python lambda call, taken out:    %8.1f ns)" % noop)
    pb, cb = med(py_batch), med(c_batch)
    print("batch of %d states, per state:" % BATCH)
    print("  C loop                               %8.1f ns" % cb)
    print("  Python, one call with out=           %8.1f ns   ratio %.3f" % (pb, pb / cb))
    # the two are computed the same way: identical results
    ref = np.empty(m.nv)
    id_(Q[BATCH - 1], QD[BATCH - 1], QDD[BATCH - 1], out=ref)
    assert np.array_equal(ref, out[BATCH - 1])
    return 0


if __name__ == "__main__":
    sys.exit(main())
