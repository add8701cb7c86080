"""Simulation with Python control and log callbacks, constraint sets with Python time and
row functions: results, stopping, exceptions, reentrancy and misuse."""
import numpy as np
import pytest

import mbd


@pytest.fixture
def pendulum():
    m = mbd.Model()
    m.add_body(name="link", joint="revolute", axis=(0, 1, 0), mass=2.0, com=(0.5, 0, 0),
               inertia=(0.01, 0.2, 0.2))
    m.add_body(name="tip", parent="link", joint="revolute", axis=(0, 1, 0), pos=(1, 0, 0),
               mass=1.0, com=(0.3, 0, 0), inertia=(0.01, 0.1, 0.1))
    m.finalize()
    return m


def test_control_sets_tau_and_loads(pendulum):
    m = pendulum
    calls = []

    def hold(t, q, qd, tau):
        calls.append(t)
        tau[:] = m.bias_forces(q, qd)     # gravity compensation: the pendulum stays
        return None

    sim = mbd.Simulation(m, integrator="rk4", dt=1e-3, control=hold)
    sim.reset([0.3, -0.2])
    t, Q, V = sim.run(0.1, record=True)
    assert t.shape == (101,) and Q.shape == (101, 2) and V.shape == (101, 2)
    assert t[0] == 0.0 and abs(t[-1] - 0.1) < 1e-15 and sim.t == t[-1]
    assert np.abs(Q - [0.3, -0.2]).max() < 1e-12
    assert len(calls) == 4 * 100 and sim.stats["evaluations"] == 400
    assert sim.stats["steps"] == 100 and not sim.stopped

    # an upward force at the tip's origin equal to the whole weight holds it as well
    def lift(t, q, qd, tau):
        R, p = m.body_pose("tip", q)
        tau[0] = 0.0
        return [mbd.Load("tip", force=(0, 0, 9.81 * 1.0), point=(0.3, 0, 0))]

    free = mbd.Simulation(m, control=lambda t, q, qd, tau: None)
    free.reset([0.3, -0.2])
    free.run(0.05)
    lifted = mbd.Simulation(m, control=lift)
    lifted.reset([0.3, -0.2])
    lifted.run(0.05)
    assert not np.array_equal(free.q, lifted.q)


def test_state_is_a_copy_and_callback_arrays_are_safe(pendulum):
    kept = []

    def control(t, q, qd, tau):
        kept.append((q, qd, tau))
        q[0] = 1e9        # a copy: the simulation does not see it
        tau[:] = 0.0

    sim = mbd.Simulation(pendulum, control=control)
    sim.reset([0.1, 0.0])
    q = sim.q
    q[0] = 5.0
    assert sim.q[0] == 0.1
    sim.step()
    assert abs(sim.q[0]) < 1.0
    kept[0][2][:] = 7.0   # writing to a kept tau array changes nothing
    sim.step()


def test_stop_simulation(pendulum):
    def log(t, q, qd):
        if t >= 0.0095:
            raise mbd.StopSimulation

    sim = mbd.Simulation(pendulum, dt=1e-3, log=log)
    sim.reset([0.5, 0.0])
    sim.run(1.0)
    assert sim.stopped and abs(sim.t - 0.01) < 1e-12
    assert sim.stats["steps"] == 10

    def control(t, q, qd, tau):
        raise mbd.StopSimulation

    sim = mbd.Simulation(pendulum, control=control)
    sim.reset([0.5, 0.0])
    assert sim.step() == 0.0 and sim.stopped and sim.t == 0.0


def test_callback_exceptions_propagate(pendulum):
    def control(t, q, qd, tau):
        raise ZeroDivisionError("inside control")

    sim = mbd.Simulation(pendulum, control=control)
    sim.reset([0.5, 0.0])
    with pytest.raises(ZeroDivisionError, match="inside control"):
        sim.run(0.1)
    assert sim.t == 0.0

    bad = mbd.Simulation(pendulum, control=lambda t, q, qd, tau: 3.0)
    with pytest.raises(TypeError, match="loads"):
        bad.step()
    many = mbd.Simulation(pendulum, max_loads=1,
                          control=lambda t, q, qd, tau: [mbd.Load(0), mbd.Load(1)])
    with pytest.raises(ValueError, match="max_loads is 1"):
        many.step()

    def nan_control(t, q, qd, tau):
        tau[0] = np.nan

    with pytest.raises(mbd.Error) as e:
        mbd.Simulation(pendulum, control=nan_control).step()
    assert e.value.name == "MBD_ERR_NONFINITE"


def test_simulation_misuse(pendulum):
    with pytest.raises(ValueError, match="integrator"):
        mbd.Simulation(pendulum, integrator="leapfrog")
    with pytest.raises(TypeError, match="callable"):
        mbd.Simulation(pendulum, control=3)
    with pytest.raises(mbd.Error):
        mbd.Simulation(pendulum, dt=-1.0)
    with pytest.raises(TypeError):
        mbd.Simulation("not a model")
    sim = mbd.Simulation(pendulum)
    with pytest.raises(ValueError, match="one state"):
        sim.reset(np.zeros((3, 2)))

    def reenter(t, q, qd, tau):
        sim2.run(1.0)

    sim2 = mbd.Simulation(pendulum, control=reenter)
    with pytest.raises(RuntimeError, match="running"):
        sim2.step()
    unfinished = mbd.Model()
    unfinished.add_body(name="a", joint="revolute", mass=1, inertia=(1, 1, 1))
    with pytest.raises(mbd.Error, match="MISUSE"):
        mbd.Simulation(unfinished)


def test_dopri5_adapts(pendulum):
    sim = mbd.Simulation(pendulum, integrator="dopri5", dt=1e-3, rtol=1e-10, atol=1e-12)
    sim.reset([1.0, -0.5])
    E0 = pendulum.energy(sim.q, sim.qd).sum()
    sim.run(0.5)
    assert abs(pendulum.energy(sim.q, sim.qd).sum() - E0) < 1e-8
    assert sim.stats["steps"] > 1


def test_prescribed_function_and_rows(pendulum):
    m = pendulum
    cs = mbd.Constraints(m)
    row = cs.add_prescribed(0, lambda t: (0.5 * t * t, t, 1.0))
    assert row == 0
    qdd, lam = cs.solve(0.2, [0.02, 0.1], [0.2, 0.0])
    assert abs(qdd[0] - 1.0) < 1e-15   # u'' = 1
    # lam is what the actuator adds to tau: M qdd + h = tau + W lam with W = e_0
    M = m.mass_matrix([0.02, 0.1])
    h = m.bias_forces([0.02, 0.1], [0.2, 0.0])
    np.testing.assert_allclose(M @ qdd + h, [lam[0], 0.0], atol=1e-12)
    Wt, ve, pe = cs.evaluate(0.2, [0.02, 0.1], [0.2, 0.0])
    assert Wt.tolist() == [[1.0, 0.0]] and abs(ve[0]) < 1e-15 and abs(pe[0]) < 1e-15

    # the same row written as a Python row function
    cs2 = mbd.Constraints(m)
    cs2.add_row_function(lambda t, q, qd: (np.array([1.0, 0.0]), -t, -1.0, q[0] - 0.5 * t * t))
    qdd2, lam2 = cs2.solve(0.2, [0.02, 0.1], [0.2, 0.0])
    np.testing.assert_allclose(qdd2, qdd, atol=1e-14)
    np.testing.assert_allclose(lam2, lam, atol=1e-12)
    # a constant row; then changed
    cs3 = mbd.Constraints(m)
    r = cs3.add_row([0.0, 1.0])
    cs3.set_row(r, [0.0, 1.0], 0.0, -2.0)
    assert abs(cs3.solve(0.0, [0.0, 0.0])[0][1] - 2.0) < 1e-14
    with pytest.raises(mbd.Error):
        cs3.set_row(5, [0.0, 1.0])


def test_constraint_batches_warnings_and_rank(pendulum):
    m = pendulum
    cs = mbd.Constraints(m)
    cs.add_prescribed(1)
    cs.add_row([0.0, 2.0])          # the same row again: redundant, consistent
    cs.set_baumgarte(1.0, 1.0)
    cs.set_rank_tolerance(1e-10)
    cs.prepare()
    with pytest.warns(mbd.MbdWarning):
        qdd, lam = cs.solve(np.array([0.0, 0.1, 0.2]), np.zeros((3, 2)))
    assert qdd.shape == (3, 2) and lam.shape == (3, 2)
    rank, dependent = cs.rank()
    assert rank == 1 and dependent == [1]
    assert cs.dependency(1)[0] == 1
    with pytest.raises(ValueError, match="t has 2 times but q has 3"):
        cs.solve(np.array([0.0, 0.1]), np.zeros((3, 2)))
    cs.solver = "dense"
    assert cs.solver == "dense"
    with pytest.raises(ValueError):
        cs.solver = "magic"


def test_constraint_callback_errors(pendulum):
    m = pendulum
    cs = mbd.Constraints(m)
    cs.add_prescribed(0, lambda t: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        cs.solve(0.0, [0.0, 0.0])
    cs = mbd.Constraints(m)
    cs.add_row_function(lambda t, q, qd: (np.zeros(5), 0.0, 0.0))
    with pytest.raises(ValueError, match="row function's w"):
        cs.solve(0.0, [0.0, 0.0])
    cs = mbd.Constraints(m)
    cs.add_row_function(lambda t, q, qd: 4)
    with pytest.raises(TypeError, match="row function returns"):
        cs.solve(0.0, [0.0, 0.0])
    # a callback cannot use the model whose workspace the solve holds
    cs = mbd.Constraints(m)
    cs.add_row_function(lambda t, q, qd: (m.bias_forces(q), 0.0, 0.0))
    with pytest.raises(RuntimeError, match="in use"):
        cs.solve(0.0, [0.0, 0.0])
    assert m.bias_forces([0.0, 0.0]).shape == (2,)   # and the model works again afterwards
    cs = mbd.Constraints(m)
    cs.add_row_function(lambda t, q, qd: (cs.add_row([1.0, 0.0]), 0.0, 0.0))
    with pytest.raises(RuntimeError, match="being solved"):
        cs.solve(0.0, [0.0, 0.0])


def test_loops_by_name_and_bits(pendulum):
    m = pendulum
    cs = mbd.Constraints(m)
    assert cs.add_loop("tip", pos_a=(0.5, 0, 0), pos_b=(1.5, 0, 0), rows=("tx", "tz")) == 0
    assert cs.add_loop(1, mbd.WORLD, rows=mbd.LOOP_RY) == 2
    assert cs.row_count == 3 and cs.model is m
    with pytest.raises(KeyError):
        cs.add_loop("nope")
    with pytest.raises(ValueError):
        cs.add_loop("tip", rows="sideways")
    with pytest.raises(mbd.Error):
        cs.add_loop("tip", rows=0)


def test_solve_out_and_reference_counts(pendulum):
    import sys
    m = pendulum
    base = sys.getrefcount(m)
    cs = mbd.Constraints(m)
    sim = mbd.Simulation(m, control=lambda t, q, qd, tau: None)
    assert sys.getrefcount(m) == base + 2
    cs.add_prescribed(1)
    qdd, lam = np.empty((4, 2)), np.empty((4, 1))
    r = cs.solve(0.0, np.zeros((4, 2)), out=(qdd, lam))
    assert r[0] is qdd and r[1] is lam and np.all(qdd[:, 1] == 0.0)
    with pytest.raises(ValueError, match="out\\[1\\] must have shape"):
        cs.solve(0.0, np.zeros((4, 2)), out=(qdd, np.empty(4)))
    with pytest.raises(TypeError, match="tuple"):
        cs.solve(0.0, np.zeros(2), out=qdd)
    del cs, sim
    assert sys.getrefcount(m) == base
