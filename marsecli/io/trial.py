"""The trial artifact (``contracts.TRIAL``, docs/artifacts.md) as one record: every dataset
``marse simulate`` writes, each field carrying its unit, and the attributes it records, with
:meth:`TrialRecord.read` and :meth:`TrialRecord.write` the only way to and from the file."""

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from numpy.typing import NDArray

from marsecli.errors import InputError, MarseError, SchemaError
from marsecli.io.artifacts import Artifact, require
from marsecli.io.contracts import TRIAL
from marsecli.io.jsontext import field as json_field
from marsecli.io.records import dataset_units, units, write_record
from marsecli.io.series import N_JOINTS, checked_series

__all__ = [
    "SERIES",
    "SIGNAL_UNITS",
    "TrialEvents",
    "TrialMirror",
    "TrialRecord",
]


@dataclass(frozen=True)
class TrialEvents:
    """The safety supervisor's events, one per row (datasets ``events/<field>``)."""

    t: NDArray = field(metadata=units("s"))
    code: NDArray = field(metadata=units("index into the attribute events"))
    joint: NDArray = field(metadata=units(f"joint 1..{N_JOINTS}"))
    value: NDArray = field(
        metadata=units("what tripped the check: rad, rad/s, N m (s for stop-complete)")
    )


@dataclass(frozen=True)
class TrialMirror:
    """A mirror trial's swivel angle, per armband sample (datasets ``mirror/<field>``)."""

    t: NDArray = field(
        metadata=units("s (from the recording's start; the reference lags it by the latency)")
    )
    psi: NDArray = field(metadata=units("rad (swivel angle of the mirrored posture, 3.31)"))
    psi_shift: NDArray = field(
        metadata=units("rad (swivel angle used minus psi; 0 where not projected)")
    )
    psi_jump: NDArray = field(
        metadata=units("rad (discontinuity of the projected swivel angle; 0 where none)")
    )
    projected: NDArray = field(
        metadata=units("1 where the mirrored posture left the limits and psi was projected")
    )


#: The units of the signals every supervised or observed trial may log (``signals/<name>``);
#: a controller's own are its catalogue entry's ``logs``.
SIGNAL_UNITS = {
    "supervisor_mode": "0 run, 1 protective stop, 2 hold",
    "brakes": "1 where the joint's holding brake is engaged",
    "residual": "N m (the observer's estimate of unmodelled joint torque)",
    "tau_request": "N m (the controller's command before the supervisor; NaN in a stop)",
}


@dataclass(frozen=True)
class TrialRecord:
    """One closed-loop trial at 1 kHz, logged step by step.

    The series (``t`` (steps,), ``step_time`` (steps,), the others (steps, 7)) are datasets of
    their names, their units in their fields' metadata (:data:`SERIES`); ``signals`` are the
    datasets ``signals/<name>`` (``signal_units`` theirs), ``events`` the supervisor's
    (``events/…``, None without one), ``mirror`` a mirror trial's swivel (``mirror/…``).
    ``attrs`` are the attributes the simulate stage records (their kinds checked by
    ``contracts.TRIAL``; docs/artifacts.md), ``config`` and ``inputs`` how it was made.
    """

    t: NDArray = field(metadata=units("s"))
    q: NDArray = field(metadata=units("rad"))
    dq: NDArray = field(metadata=units("rad/s"))
    q_meas: NDArray = field(metadata=units("rad"))
    dq_meas: NDArray = field(metadata=units("rad/s"))
    q_ref: NDArray = field(metadata=units("rad"))
    dq_ref: NDArray = field(metadata=units("rad/s"))
    ddq_ref: NDArray = field(metadata=units("rad/s^2"))
    tau: NDArray = field(metadata=units("N m (delivered)"))
    tau_cmd: NDArray = field(metadata=units("N m (commanded)"))
    step_time: NDArray = field(metadata=units("s (controller computation per step)"))
    signals: Mapping[str, NDArray] = field(default_factory=dict)
    signal_units: Mapping[str, str] = field(default_factory=dict)
    events: TrialEvents | None = None
    mirror: TrialMirror | None = None
    attrs: Mapping[str, Any] = field(default_factory=dict)
    config: str = ""
    inputs: Sequence[Mapping[str, str]] = ()

    @property
    def series(self) -> dict[str, NDArray]:
        """The time series by name (:data:`SERIES`)."""
        return {name: getattr(self, name) for name in SERIES}

    def event_list(self) -> list[tuple[float, str]]:
        """The supervisor's events as (time s, name); none without a supervisor."""
        if self.events is None:
            return []
        names = self.attrs["events"]
        return [
            (float(t), names[int(c)]) for t, c in zip(self.events.t, self.events.code, strict=True)
        ]

    def signal(self, name: str, where: object) -> NDArray:
        """The logged signal ``name`` (``signals/<name>``), checked against the trial's times
        (:func:`~marsecli.io.series.checked_series`; ``where`` names it in the refusal)."""
        key = f"signals/{name}"
        return checked_series({"t": self.t, key: self.signals[name]}, where)[key]

    def write(self, path: Path) -> None:
        """Write the trial to ``path``, atomically (:func:`~marsecli.io.records.write_record`):
        its series, then the events, the signals and the mirror group."""
        more = {
            **_group_datasets("events", self.events),
            **{
                f"signals/{name}": (values, self.signal_units[name])
                for name, values in self.signals.items()
            },
            **_group_datasets("mirror", self.mirror),
        }
        write_record(path, self, TRIAL.schema, self.attrs, more, self.config)

    @classmethod
    def read(cls, path: Path, min_steps: int = 1) -> "TrialRecord":
        """The trial at ``path``, its series checked (at least ``min_steps`` steps,
        :func:`~marsecli.io.series.checked_series`) and its events against their names; any
        other file, or a trial without a series, is refused in one line."""
        return cls.of_artifact(TRIAL.read(path), Path(path), min_steps)

    @classmethod
    def of_artifact(cls, artifact: Artifact, path: Path, min_steps: int = 1) -> "TrialRecord":
        """The record of a trial artifact read from ``path`` (:meth:`read`)."""
        missing = [name for name in SERIES if name not in artifact.data]
        if missing:
            raise InputError(f"{path}: no dataset {missing[0]!r}; not a complete trial")
        try:
            series = {name: require(artifact, name) for name in SERIES}
        except MarseError as exc:
            raise InputError(f"{path}: {exc}; not a complete trial") from None
        checked_series(series, path, min_steps)
        signals = {
            name.removeprefix("signals/"): values
            for name, values in artifact.data.items()
            if name.startswith("signals/")
        }
        return cls(
            **series,
            signals=signals,
            signal_units={name: artifact.units[f"signals/{name}"] for name in signals},
            events=_events(artifact, path),
            mirror=_group(artifact, path, "mirror", TrialMirror),
            attrs=artifact.attrs,
            config=artifact.config,
            inputs=artifact.inputs,
        )


#: A trial's time series, in the order they are written.
SERIES = tuple(dataset_units(TrialRecord))


def _group_datasets(group: str, values: Any) -> dict[str, tuple[NDArray, str]]:
    """The fields of the record ``values`` (nothing for None) as datasets ``group/<field>``
    with their units."""
    if values is None:
        return {}
    return {
        f"{group}/{name}": (getattr(values, name), unit)
        for name, unit in dataset_units(type(values)).items()
    }


def _group(artifact: Artifact, path: Path, group: str, record: type) -> Any:
    """The datasets ``group/<field>`` of ``artifact`` (read from ``path``) as a ``record``;
    None when it has none of them, refused in one line when it has some but not all."""
    keys = {name: f"{group}/{name}" for name in dataset_units(record)}
    missing = [key for key in keys.values() if key not in artifact.data]
    if len(missing) == len(keys):
        return None
    if missing:
        raise SchemaError(f"{path}: its '{group}' group has no dataset {missing[0]!r}")
    return record(**{name: artifact.data[key] for name, key in keys.items()})


def _events(artifact: Artifact, path: Path) -> TrialEvents | None:
    """A supervised trial's events, their codes, times and names checked against each other
    (every code names an event; one time, joint and value per code); None without a
    supervisor."""
    if "events/code" not in artifact.data:
        return None
    try:
        names = json_field(artifact.attrs, "events", list)
    except InputError as exc:
        raise SchemaError(f"{path}: its supervisor's attributes are malformed ({exc})") from None
    got = {name: artifact.data.get(f"events/{name}") for name in dataset_units(TrialEvents)}
    codes = got["code"]
    if (
        not all(isinstance(name, str) for name in names)
        or any(values is None or values.shape != codes.shape for values in got.values())
        or codes.ndim != 1
        or codes.dtype.kind not in "iu"
        or (codes.size and not 0 <= codes.min() <= codes.max() < len(names))
    ):
        raise SchemaError(f"{path}: its supervisor's event codes, times and names do not match")
    return TrialEvents(**got)
