"""The controller registry: every name parses once into its spec and back, an unknown name is
refused with the nearest, and every controller the factory builds keeps the Controller
protocol (what a wrapper may ask: the MPC's status, its counts, the solver cap)."""

import numpy as np
import pytest

from marsecli.control.protocol import Controller, MpcStatus
from marsecli.control.registry import ControllerName, ControllerSpec, Family, make_controller
from marsecli.disturbance.data import DisturbanceData
from marsecli.disturbance.model import train_disturbance
from marsecli.errors import InputError
from marsecli.robot.model import build_model
from marsecli.sim.references import make_reference


@pytest.mark.parametrize("name", list(ControllerName))
def test_every_name_round_trips(name):
    spec = ControllerSpec.parse(name.value)
    assert spec.name is name and str(spec.name) == name.value
    assert ControllerSpec.parse(spec.name) == spec
    # what each name says, read off the name independently of the registry's table
    assert spec.learned == name.value.startswith("lb")
    assert spec.ism == name.value.endswith("-ism")
    assert spec.uses_mpc == ("mpc" in name.value)
    assert (spec.family is Family.FIXED_TIME) == (name.value == "fxt-sta-ppc")


@pytest.mark.parametrize(
    ("given", "nearest"), [("mpc_ism", "mpc-ism"), ("smc-rl", "smc-erl"), ("lbmpcism", "lbmpc-ism")]
)
def test_an_unknown_name_is_refused_with_the_nearest(given, nearest):
    with pytest.raises(InputError, match=f"unknown controller '{given}'; did you mean '{nearest}'"):
        ControllerSpec.parse(given)


def test_a_name_without_a_near_one_is_refused_with_the_list():
    with pytest.raises(InputError, match=r"unknown controller 'pid' \(available: smc, smc-erl"):
        ControllerSpec.parse("pid")


@pytest.fixture(scope="module")
def disturbance():
    """A small GP disturbance model on smooth synthetic data (only its shape matters here)."""
    rng = np.random.default_rng(0)
    zeta = rng.uniform(-1, 1, (600, 21))
    xi = np.concatenate([np.zeros((600, 7)), 0.1 * np.sin(zeta[:, :7])], 1)
    model, _ = train_disturbance(DisturbanceData(zeta, xi), rng, m=10, iterations=5)
    return model


@pytest.mark.parametrize("name", list(ControllerName))
def test_every_controller_keeps_the_protocol(arm, problem, disturbance, name):
    spec = ControllerSpec.parse(name)
    reference = make_reference(arm, "elbow-flexion")
    law = make_controller(
        spec,
        build_model(arm),
        reference,
        problem,
        (arm.torque_min, arm.torque_max),
        disturbance=disturbance if spec.learned else None,
    )
    assert isinstance(law, Controller)
    assert law.can_start(reference.q[0], reference.dq[0])
    law.reset(5)
    for k in range(5):
        tau = law.step(k, reference.q[k], reference.dq[k])
        assert tau.shape == (7,) and np.all(np.isfinite(tau))
        assert isinstance(law.mpc_status, MpcStatus)
    assert law.fallbacks == law.relaxed == law.funnel_exits == 0
    assert all(values.shape == (5, 7) for values in law.signals(5).values())
    if spec.uses_mpc:  # no pivots allowed: the solve fails, the terminal controller takes over
        law.set_solver_cap(0)
        law.step(4, reference.q[4], reference.dq[4])
        assert law.mpc_status is MpcStatus.FALLBACK and law.fallbacks == 1
    else:
        with pytest.raises(InputError, match="needs an MPC controller"):
            law.set_solver_cap(0)


def test_the_mpc_refuses_a_start_outside_its_feasible_region(arm, problem):
    reference = make_reference(arm, "elbow-flexion")
    law = make_controller(
        "mpc", build_model(arm), reference, problem, (arm.torque_min, arm.torque_max)
    )
    assert not law.can_start(reference.q[0] + np.radians(25.0), reference.dq[0])
