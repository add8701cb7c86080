#!/usr/bin/env python3
"""Cost of the Python layer over libmbd on the H-drive (8 DOF):

  1. one inverse dynamics from Python (out= given, and a new result array) against the
     bare C call in a C loop on the same model and workspace; the difference is the
     per-call overhead of the binding;
  2. a batch of 100,000 states in one call against a C loop over the same states.

Rounds alternate the Python and C measurements, so that both see the same machine;
medians are reported, and the minimum over the rounds next to them (on a loaded machine
the minimum is the better estimate of the unloaded cost). The C loop is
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

ROUNDS = 15
SINGLE_CALLS = 5000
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

    def fig(xs, minus=0.0):
        return "%8.1f ns (min %8.1f)" % (med(xs) - minus, min(xs) - minus)

    c1, c1min = med(c_single), min(c_single)
    print("H-drive inverse dynamics (nv = %d), medians of %d rounds" % (m.nv, ROUNDS))
    print("  C call (C loop)                   %s" % fig(c_single))
    print("  Python call, out= given           %s   overhead %6.1f ns (min %6.1f)"
          % (fig(py_out, noop), med(py_out) - noop - c1, min(py_out) - noop - c1min))
    print("  Python call, new result array     %s   overhead %6.1f ns (min %6.1f)"
          % (fig(py_new, noop), med(py_new) - noop - c1, min(py_new) - noop - c1min))
    print("  (a Python lambda call, taken out: %8.1f ns)" % noop)
    print("batch of %d states, per state:" % BATCH)
    print("  C loop                            %s" % fig(c_batch))
    ratios = [p / c for p, c in zip(py_batch, c_batch)]
    print("  Python, one call with out=        %s   ratio %.3f (median of the rounds' "
          "ratios; min-to-min %.3f)" % (fig(py_batch), med(ratios),
                                        min(py_batch) / min(c_batch)))
    # the two are computed the same way: identical results
    ref = np.empty(m.nv)
    id_(Q[BATCH - 1], QD[BATCH - 1], QDD[BATCH - 1], out=ref)
    assert np.array_equal(ref, out[BATCH - 1])
    return 0


if __name__ == "__main__":
    sys.exit(main())
