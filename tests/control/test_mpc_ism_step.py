"""The nominal MPC + ISM step in one compiled call (TubeMpc.solve_ism) against the solve and the
ISM's command taken one after the other: the same status, torque, signals and ISM state, bit for
bit, over optimal, relaxed and failed (capped) solves, alone and in a closed-loop trial."""

from functools import partial

import numpy as np

from marsecli.control.catalogue import make_controller
from marsecli.control.controllers import ISM_GAINS
from marsecli.control.mpc import TubeMpc
from marsecli.control.mpc.ism_step import ism_command
from marsecli.robot.model import build_model
from marsecli.sim.faults import Fault, SolverCap
from marsecli.sim.plant import Plant, PlantSettings
from marsecli.sim.references import make_reference
from marsecli.sim.trial import run_trial
from tests.control.test_mpc import mpc_case


def test_solve_ism_is_the_solve_then_the_ism_command(arm, problem):
    rng = np.random.default_rng(3)
    apart, together = TubeMpc(problem), TubeMpc(problem)
    rates = rng.normal(size=(50, 2, 7))
    limits = np.stack([np.asarray(arm.torque_min, float), np.asarray(arm.torque_max, float)])
    states = [rng.normal(size=(4, 7)) for _ in range(2)]
    states[1][:] = states[0]
    words = set()
    for trial in range(300):
        z0, zd = mpc_case(problem, rng, spread=3.0)
        apart.cap = together.cap = 0 if trial % 7 == 0 else None  # some solves fail
        a = rng.normal(size=(7, 7))
        mass, bias = a @ a.T + 7 * np.eye(7), rng.normal(size=7) * 5
        dq, k = rng.normal(size=7), int(rng.integers(0, 60))
        rows = np.zeros((2, 5, 7))
        ism = (ISM_GAINS.table, 1e-3, True, 0.003, 0.005, limits)
        laws = [(state, *ism) for state in states]
        steps = [(mass, bias, dq, rates, k, row) for row in rows]
        solution = apart.solve(z0, zd, relax=True)
        code = {"optimal": 0, "relaxed": 1, "fallback": 2}[solution.status]
        tau = ism_command(solution.v0, steps[0], laws[0], code)
        word, out = together.solve_ism(z0, zd, steps[1], laws[1])
        words.add(word)
        assert word == solution.status
        if word == "fallback":  # the terminal controller's v₀; the ISM is the caller's to apply
            assert np.array_equal(out, solution.v0)
            ism_command(out, steps[1], laws[1], code)
        else:
            assert np.array_equal(out, tau)
        assert np.array_equal(rows[0], rows[1]) and np.array_equal(states[0], states[1])
    assert words == {"optimal", "relaxed", "fallback"}


def _apart(mpc, z0, zd, step, law):
    """TubeMpc.solve_ism as the solve, then the ISM's command (the step before the one call)."""
    solution = mpc.solve(z0, zd, relax=True)
    if solution.status == "fallback":
        return "fallback", solution.v0
    code = 0 if solution.status == "optimal" else 1
    return solution.status, ism_command(solution.v0, step, law, code)


def test_an_mpc_ism_trial_is_the_same_as_with_the_solve_and_the_ism_apart(arm, problem):
    nominal = build_model(arm)
    reference = make_reference(arm, "pick-and-place")
    logs = []
    for split in (False, True):
        law = make_controller(
            "mpc-ism", nominal, reference, problem, (arm.torque_min, arm.torque_max)
        )
        if split:
            law.mpc.solve_ism = partial(_apart, law.mpc)
        capped = SolverCap(law, (Fault("solver-cap", 0, 0.2, 0.1, 0.0),), reference.dt)
        plant = Plant(nominal, PlantSettings(wearer_force=10.0), arm.torque_min, arm.torque_max)
        logs.append(run_trial(capped, plant, reference, reference.q[0], 400))
    status = logs[0].signals["mpc_status"][:, 0]
    assert np.all(status[200:300] == 2) and np.any(status[:200] < 2)
    assert np.array_equal(logs[0].tau_cmd, logs[1].tau_cmd) and np.array_equal(logs[0].q, logs[1].q)
    for name, signal in logs[0].signals.items():
        assert np.array_equal(signal, logs[1].signals[name]), name
