"""Shared fixtures: the ETS-MARSE arm, random configurations inside its limits, and the thesis's
MPC problem."""

import numpy as np
import pytest

from marsecli.control.mpc import MpcProblem
from marsecli.control.terminal import terminal_ingredients
from marsecli.robot.arm import Arm, ets_marse


@pytest.fixture(scope="session")
def arm() -> Arm:
    return ets_marse()


@pytest.fixture(scope="session")
def q_inside(arm: Arm) -> np.ndarray:
    """5000 configurations drawn uniformly inside the workspace limits (T4.1)."""
    limits = arm.limits("workspace")
    return np.random.default_rng(7).uniform(limits.lower, limits.upper, (5000, 7))


K1 = -np.array([253, 547, 99, 492, 252, 70, 31.0])
K2 = -np.array([30, 33, 14, 32, 23, 12, 8.0])
Q = np.array([660, 3100, 100, 2500, 650, 50, 10] + [1] * 7, float)
R = np.full(7, 0.01)
NU = np.array([11.0, 9.5, 6.8, 11.7, 12.5, 7.5, 6.8])  # as `marse tune-mpc` sizes it


@pytest.fixture(scope="session")
def problem(arm: Arm) -> MpcProblem:
    """The MPC of T3.5 (weights, K_mpc, N = 10, Δt = 1 ms) with η repaired to 3.6."""
    t = terminal_ingredients(K1, K2, Q, R, NU, eta=3.6)
    box = arm.limits("exercise")
    z_lo = np.column_stack([box.lower, -np.asarray(arm.velocity_max)])
    z_hi = np.column_stack([box.upper, np.asarray(arm.velocity_max)])
    return MpcProblem.from_ingredients(t.k, t.q, t.r, t.p, t.alpha, t.nu_max, z_lo, z_hi, 10, 1e-3)


@pytest.fixture
def bare_checkout(tmp_path_factory, monkeypatch):
    """marse's own checkout, the last place a default model is looked for, stood in for by a
    project holding no model, so that a refusal is seen whatever the real checkout has made."""
    import marsecli.io.project as project

    root = tmp_path_factory.mktemp("checkout")
    (root / "Makefile").write_text("all:\n")
    (root / "pipelines").mkdir()
    monkeypatch.setattr(project, "_CHECKOUT", root)
    return root.resolve()


def pytest_collection_modifyitems(items) -> None:
    """Tests marked ``first`` run first (a stable sort: the rest keep their order)."""
    items.sort(key=lambda item: item.get_closest_marker("first") is None)
