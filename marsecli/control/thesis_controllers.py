"""The thesis's seven controllers as :mod:`~marsecli.control.catalogue` entries, with their
gains, builders and roles, and the figures the thesis publishes for each: T3.8 and T3.9 give the
mean of the seven joints' RMS tracking errors, in 1e-4 rad, measured on the ETS-MARSE (T3.8
per motion without a subject, T3.9 per motion and subject 1–3); T4.4 the infinity exercise with
the chapter-4 subject pushing along +z₀ (RMS per joint and their mean, rad; the mean normalised
by the proposed controller's; the computation time per step, ms); T5.4 the mirror sequence on
the 160 % plant from a 90° offset with §5.5.2's parameters (RMS, rad; 5 % settling time and its
fixed-time bound, s; overshoot, %); T5.5 the real-time test with a healthy subject, §5.5.4's
parameters (RMS, rad; RMS torque, N m); ``step_s`` the computation time of a step the bench
compares with (s)."""

import dataclasses

from marsecli.control.catalogue import (
    ControllerBuild,
    ControllerEntry,
    ControllerRoles,
    Family,
    register,
)
from marsecli.control.controllers import (
    ISM_GAINS,
    ISM_GAINS_CH4,
    MpcController,
    SlidingModeController,
    SmcSettings,
)
from marsecli.control.fixed_time import SIMULATION, FixedTimeController
from marsecli.control.protocol import Controller
from marsecli.control.sliding import ErlGains

__all__: list[str] = []

_MPC_STATUS = "0 optimal, 1 relaxed (outside the feasible region), 2 fallback"
_SLIDING_LOGS = {"nu": "rad/s^2", "sigma": "rad/s"}
_MPC_LOGS = {"v_mpc": "rad/s^2", "mpc_status": _MPC_STATUS, "nu": "rad/s^2"}
_ISM_LOGS = {"v_mpc": "rad/s^2", "mpc_status": _MPC_STATUS, "v_ism": "rad/s^2", **_SLIDING_LOGS}
_MOTIONS = ("pick-and-place", "diagonal-reaching", "elbow-flexion")
_SUBJECTS = ("subject-1", "subject-2", "subject-3")
#: The SMC-ERL's switching and reaching gains of T4.3 (δ = 0.1, α = 20, p = 1).
_ERL_K = (145.0, 155.0, 160.0, 45.0, 180.0, 55.0, 30.0)


def _per_subject(*rows: tuple[int, int, int]) -> dict:
    """T3.9's column of one controller: per motion, per subject."""
    return {m: dict(zip(_SUBJECTS, r, strict=True)) for m, r in zip(_MOTIONS, rows, strict=True)}


def _t4_4(rms: list[float], mean: float, normalised: float, step_ms: float) -> dict:
    """T4.4's column of one controller."""
    return {"rms_rad": rms, "mean_rad": mean, "normalised": normalised, "step_ms": step_ms}


def _sliding(entry: ControllerEntry, build: ControllerBuild) -> Controller:
    """The sliding-mode controller of the entry's gains, discretised as ``[control]`` says."""
    settings = dataclasses.replace(
        entry.settings, discretisation=build.control.discretisation, control=build.control
    )
    return SlidingModeController(build.model, settings, build.reference, build.limits)


def _sliding_entry(
    name: str, description: str, settings: SmcSettings, roles: ControllerRoles
) -> ControllerEntry:
    """A sliding-mode controller's entry: it logs ν and s and runs live."""
    return ControllerEntry(
        name, Family.SLIDING, description, settings, _sliding, _SLIDING_LOGS, roles, live=True
    )


def _mpc(entry: ControllerEntry, build: ControllerBuild) -> Controller:
    """The robust or learning-based MPC, with the entry's ISM if it has one."""
    return MpcController(
        build.model,
        build.problem,
        build.reference,
        build.limits,
        entry.ism_gains(build.ism),
        build.disturbance if entry.learned else None,
        build.cautious,
        build.control.discretisation,
        build.control,
        built=build.mpc,
    )


def _fixed_time(entry: ControllerEntry, build: ControllerBuild) -> Controller:
    """The fixed-time law with ``[fxt]`` (the entry's, §5.5.2's, if not given)."""
    settings = build.fixed_time or entry.settings
    return FixedTimeController(build.model, settings, build.reference, build.control, build.limits)


register(
    _sliding_entry(
        "smc",
        "conventional sliding-mode control (T3.5 gains)",
        SmcSettings(),
        ControllerRoles(
            "SMC",
            compared=(3, 4),
            defaults=("faults",),
            ranks={"T3.8": 2, "T4.4": 2, "Fig3.20": 0, "faults": 4, "bench": 0, "live": 1},
            published={
                "T3.8": dict(zip(_MOTIONS, (2109, 2979, 2202), strict=True)),
                "T4.4": _t4_4(
                    [0.0488, 0.1148, 0.0658, 0.0152, 0.0214, 0.0300, 0.0588], 0.0507, 3.5361, 0.273
                ),
            },
        ),
    )
)
register(
    _sliding_entry(
        "smc-erl",
        "sliding-mode control with the exponential reaching law (T4.3 gains)",
        SmcSettings(k=_ERL_K, erl=ErlGains(k=_ERL_K)),
        ControllerRoles(
            "SMC-ERL",
            compared=(3, 4),
            defaults=("simulate", "sweep", "faults"),
            ranks={"T4.4": 1, "faults": 2, "bench": 1, "live": 2},
            published={
                "T4.4": _t4_4(
                    [0.0130, 0.0500, 0.0096, 0.0261, 0.0063, 0.0467, 0.0385], 0.0271, 1.8940, 0.281
                )
            },
        ),
    )
)
register(
    ControllerEntry(
        "mpc",
        Family.MPC,
        "the robust tube MPC (3.76)-(3.82) alone (needs a tuned MPC)",
        None,
        _mpc,
        _MPC_LOGS,
        ControllerRoles(
            "MPC",
            compared=(3,),
            defaults=("faults",),
            ranks={"T3.8": 1, "faults": 3, "bench": 2},
            published={
                "T3.8": dict(zip(_MOTIONS, (158, 156, 169), strict=True)),
                "T3.9": _per_subject((264, 210, 274), (262, 205, 276), (332, 271, 339)),
            },
        ),
        uses_mpc=True,
    )
)
register(
    ControllerEntry(
        "mpc-ism",
        Family.MPC,
        "the robust tube MPC with the integral sliding mode, chapter 3's (needs a tuned MPC)",
        None,
        _mpc,
        _ISM_LOGS,
        ControllerRoles(
            "MPC+ISM",
            proposed=3,
            compared=(3,),
            defaults=("sweep", "faults"),
            ranks={"T3.8": 0, "faults": 0, "bench": 3},
            published={
                "T3.8": dict(zip(_MOTIONS, (88, 94, 109), strict=True)),
                "T3.9": _per_subject((103, 95, 107), (110, 98, 116), (149, 120, 148)),
                "step_s": 0.387e-3,
            },
            targets={"step_s": (1e-4, 5e-4)},
        ),
        uses_mpc=True,
        ism=ISM_GAINS,
    )
)
register(
    ControllerEntry(
        "lbmpc",
        Family.MPC,
        "the learning-based MPC on a GP disturbance model (needs a tuned MPC and --disturbance)",
        None,
        _mpc,
        _MPC_LOGS,
        ControllerRoles("LB-MPC", learns_after="mpc"),
        uses_mpc=True,
        learned=True,
    )
)
register(
    ControllerEntry(
        "lbmpc-ism",
        Family.MPC,
        "the learning-based MPC with the ISM, chapter 4's (needs a tuned MPC and --disturbance)",
        None,
        _mpc,
        _ISM_LOGS,
        ControllerRoles(
            "LB-MPC+ISM",
            proposed=4,
            ranks={"T4.4": 0, "faults": 5, "bench": 4},
            learns_after="mpc-ism",
            published={
                "T4.4": _t4_4(
                    [0.0143, 0.0082, 0.0155, 0.0061, 0.0033, 0.0085, 0.0445], 0.0143, 1.0, 0.687
                ),
                "step_s": 0.687e-3,
            },
            targets={"step_s": (2e-4, 1e-3)},
        ),
        uses_mpc=True,
        learned=True,
        ism=ISM_GAINS_CH4,
    )
)
register(
    ControllerEntry(
        "fxt-sta-ppc",
        Family.FIXED_TIME,
        "the fixed-time super-twisting law with prescribed performance, chapter 5's",
        SIMULATION,
        _fixed_time,
        {
            "nu": "rad/s^2",
            "sigma": "1/s",
            "z": "- (transformed error)",
            "eta": "rad (funnel half-width)",
        },
        ControllerRoles(
            "FxT-STA-PPC",
            proposed=5,
            defaults=("sweep", "faults"),
            ranks={"faults": 1, "live": 0},
            published={
                "T5.4": {
                    "rms_rad": [0.1306, 0.1304, 0.0799, 0.1372, 0.0792, 0.0714, 0.0563],
                    "settling_s": [5.24, 5.38, 0.72, 11.05, 0.32, 0.196, 0.102],
                    "bound_s": [15.2, 15.2, 3.1, 15.2, 2.88, 2.88, 0.3958],
                    "overshoot_percent": [0.0, 0.0, 2.03, 0.0, 2.09, 5.24, 3.93],
                },
                "T5.5": {
                    "rms_rad": [0.0099, 0.0083, 0.0063, 0.0135, 0.0125, 0.0085, 0.0079],
                    "torque_rms_nm": [6.4374, 21.5517, 5.1764, 9.3096, 2.2960, 1.5568, 0.9007],
                },
            },
        ),
        live=True,
    )
)
