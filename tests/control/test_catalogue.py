"""The controller catalogue: every name looks up its entry, an unknown name is refused with the
nearest, a registered entry is found and taken out again, and every controller the catalogue
builds keeps the Controller protocol (what a wrapper may ask: the MPC's status, its counts, the
solver cap)."""

import dataclasses

import numpy as np
import pytest

from marsecli.control import catalogue
from marsecli.control.catalogue import Family, make_controller
from marsecli.control.protocol import Controller, MpcStatus
from marsecli.disturbance.data import DisturbanceData
from marsecli.disturbance.model import train_disturbance
from marsecli.errors import InputError
from marsecli.robot.model import build_model
from marsecli.sim.references import make_reference
from marsecli.stages.trial_request import TrialRequest

THESIS = ("smc", "smc-erl", "mpc", "mpc-ism", "lbmpc", "lbmpc-ism", "fxt-sta-ppc")


@pytest.mark.parametrize("name", THESIS)
def test_every_name_finds_its_entry(name):
    entry = catalogue.entry(name)
    assert entry.name == name and catalogue.entry(entry) is entry
    # what each name says, read off the name independently of the catalogue's entries
    assert entry.learned == name.startswith("lb")
    assert (entry.ism is not None) == name.endswith("-ism")
    assert entry.uses_mpc == ("mpc" in name)
    assert (entry.family == Family.FIXED_TIME) == (name == "fxt-sta-ppc")
    assert entry.live == (not entry.uses_mpc)
    assert entry.description and entry.roles.label


def test_the_thesis_roles():
    """Who each chapter proposes, the rankings its tables claim, its learning chains."""
    assert [catalogue.proposed(c) for c in (3, 4, 5)] == ["mpc-ism", "lbmpc-ism", "fxt-sta-ppc"]
    assert catalogue.ranked("T3.8") == ("mpc-ism", "mpc", "smc")
    assert catalogue.ranked("T4.4") == ("lbmpc-ism", "smc-erl", "smc")
    assert catalogue.learning_chains() == [("mpc-ism", "lbmpc-ism"), ("mpc", "lbmpc")]
    assert catalogue.live_names() == ("fxt-sta-ppc", "smc", "smc-erl")
    assert catalogue.compared(4) == ("smc", "smc-erl")
    assert catalogue.published("T3.8")["smc"]["elbow-flexion"] == 2202


def test_a_registered_entry_is_found_then_taken_out():
    smc = catalogue.entry("smc")
    twin = catalogue.register(dataclasses.replace(smc, name="smc-twin"))
    try:
        assert catalogue.entry("smc-twin") is twin and catalogue.names()[-1] == "smc-twin"
        with pytest.raises(ValueError, match="already registered"):
            catalogue.register(twin)
    finally:
        catalogue.unregister("smc-twin")
    assert "smc-twin" not in catalogue.names()


@pytest.mark.parametrize(
    ("given", "nearest"), [("mpc_ism", "mpc-ism"), ("smc-rl", "smc-erl"), ("lbmpcism", "lbmpc-ism")]
)
def test_an_unknown_name_is_refused_with_the_nearest(given, nearest):
    with pytest.raises(InputError, match=f"unknown controller '{given}'; did you mean '{nearest}'"):
        catalogue.entry(given)


def test_a_name_without_a_near_one_is_refused_with_the_list():
    with pytest.raises(InputError, match=r"unknown controller 'pid' \(available: smc, smc-erl"):
        catalogue.entry("pid")


@pytest.fixture(scope="module")
def disturbance():
    """A small GP disturbance model on smooth synthetic data (only its shape matters here)."""
    rng = np.random.default_rng(0)
    zeta = rng.uniform(-1, 1, (600, 21))
    xi = np.concatenate([np.zeros((600, 7)), 0.1 * np.sin(zeta[:, :7])], 1)
    model, _ = train_disturbance(DisturbanceData(zeta, xi), rng, m=10, iterations=5)
    return model


@pytest.mark.parametrize("name", THESIS)
def test_every_controller_keeps_the_protocol(arm, problem, disturbance, name):
    spec = catalogue.entry(name)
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


@pytest.mark.parametrize("name", ["smc", "mpc-ism", "fxt-sta-ppc"])
def test_a_caution_is_refused_where_nothing_is_learned(arm, problem, name):
    """What an entry needs is checked before it builds, the same for every family."""
    reference = make_reference(arm, "elbow-flexion")
    limits = (arm.torque_min, arm.torque_max)
    with pytest.raises(InputError, match="learning-based MPC only"):
        make_controller(name, build_model(arm), reference, problem, limits, cautious=1.0)


def test_a_trial_request_keeps_its_entry():
    """The request looks its controller up once, when it is made, and keeps the entry."""
    request = TrialRequest("smc", "elbow-flexion")
    assert request.entry is catalogue.entry("smc") and request.entry is request.entry
    with pytest.raises(InputError, match="did you mean 'smc-erl'"):
        TrialRequest("smc-rl", "elbow-flexion")
