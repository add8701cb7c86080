"""Threads: a batch runs without the GIL; calls on one model from several threads wait
for its workspace in turn and give the serial results; other models run meanwhile."""
import threading

import numpy as np

import mbd
from conftest import model_from_defs, random_states


def run_threads(targets):
    errors = []

    def wrap(fn):
        try:
            fn()
        except BaseException as e:   # noqa: B902 - reported below
            errors.append(e)

    threads = [threading.Thread(target=wrap, args=(t,)) for t in targets]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors, errors


def test_one_model_many_threads_gives_the_serial_results(hdrive):
    m = hdrive
    q, qd, qdd = random_states(m, 500, seed=21)
    tau = m.inverse_dynamics(q, qd, qdd)
    M = m.mass_matrix(q[:50])
    results = {}

    def worker(i):
        def go():
            for _ in range(20):
                r = m.inverse_dynamics(q, qd, qdd)
                assert np.array_equal(r, tau)
                assert np.array_equal(m.inverse_dynamics(q[i], qd[i], qdd[i]), tau[i])
                assert np.array_equal(m.mass_matrix(q[:50]), M)
            results[i] = True
        return go

    run_threads([worker(i) for i in range(4)])
    assert len(results) == 4


def test_models_in_threads_and_a_solve_in_the_main_thread():
    models = [model_from_defs("arm7") for _ in range(3)]
    q, qd, qdd = random_states(models[0], 2000, seed=5)
    ref = models[0].forward_dynamics(q, qd, qdd)

    def worker(m):
        return lambda: [np.testing.assert_array_equal(m.forward_dynamics(q, qd, qdd), ref)
                        for _ in range(5)]

    cs = mbd.Constraints(models[0])
    cs.add_prescribed(0, lambda t: (t, 1.0, 0.0))
    threads = [threading.Thread(target=worker(m)) for m in models]
    for t in threads:
        t.start()
    for _ in range(50):   # the solve holds models[0]'s workspace; its thread waits in turn
        qdd_c, lam = cs.solve(0.1, q[0], qd[0])
        assert abs(qdd_c[0]) < 1e-12   # u'' = 0
    for t in threads:
        t.join()


def test_errors_in_a_released_batch(hdrive):
    q, qd, qdd = random_states(hdrive, 100, seed=2)
    q[60, 1] = np.inf

    def go():
        try:
            hdrive.inverse_dynamics(q, qd, qdd)
        except mbd.Error as e:
            assert e.message.startswith("state 60: ")
        else:
            raise AssertionError("no error")

    run_threads([go, go])
