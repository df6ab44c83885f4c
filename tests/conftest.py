"""Shared fixtures: the ETS-MARSE arm and random configurations inside its limits."""

import numpy as np
import pytest

from marsecli.robot.arm import Arm, ets_marse


@pytest.fixture(scope="session")
def arm() -> Arm:
    return ets_marse()


@pytest.fixture(scope="session")
def q_inside(arm: Arm) -> np.ndarray:
    """5000 configurations drawn uniformly inside the workspace limits (T4.1)."""
    limits = arm.limits("workspace")
    return np.random.default_rng(7).uniform(limits.lower, limits.upper, (5000, 7))
