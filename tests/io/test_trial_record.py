"""The trial artifact as one record (marsecli/io/trial.py): what it writes is what it reads,
each dataset under the unit its field carries; every reader of a trial (plot, view, evaluate)
checks every series of it, in the reader."""

import h5py
import numpy as np
import pytest

from marsecli.errors import InputError, SchemaError
from marsecli.io.artifacts import Artifact, write_artifact
from marsecli.io.records import dataset_units
from marsecli.io.trial import SERIES, TrialEvents, TrialMirror, TrialRecord
from marsecli.robot.arm import N_JOINTS, ets_marse
from marsecli.stages.evaluate import evaluate
from marsecli.stages.identify import identify
from marsecli.stages.plot import plot
from marsecli.view.files import read_motion

STEPS = 50


def _series() -> dict[str, np.ndarray]:
    t = np.arange(STEPS) * 1e-3
    wave = 0.01 * np.sin(t[:, None] * 20 + np.arange(N_JOINTS))
    data = {name: wave.copy() for name in SERIES}
    data["t"], data["step_time"] = t, np.full(STEPS, 1e-5)
    return data


def _record() -> TrialRecord:
    events = TrialEvents(
        t=np.array([0.01]), code=np.array([1]), joint=np.array([3]), value=np.array([0.5])
    )
    mirror = TrialMirror(*(np.zeros(4) for _ in range(4)), projected=np.zeros(4, np.int8))
    return TrialRecord(
        **_series(),
        signals={"supervisor_mode": np.zeros((STEPS, N_JOINTS))},
        signal_units={"supervisor_mode": "0 run, 1 protective stop, 2 hold"},
        events=events,
        mirror=mirror,
        attrs={"controller": "smc", "trajectory": "infinity", "events": ["a", "b"]},
        config="x = 1\n",
    )


def test_a_trial_record_reads_back_what_it_wrote_under_its_fields_units(tmp_path):
    path = tmp_path / "trial.h5"
    record = _record()
    record.write(path)
    back = TrialRecord.read(path)
    for name in SERIES:
        np.testing.assert_array_equal(getattr(back, name), getattr(record, name))
    np.testing.assert_array_equal(back.mirror.projected, record.mirror.projected)
    assert back.event_list() == [(0.01, "b")] and back.config == "x = 1\n"
    assert back.signal_units == record.signal_units
    with h5py.File(path) as h5:
        units = {name: h5[name].attrs["units"] for name in SERIES}
        assert units == dataset_units(TrialRecord)
        assert h5["events/joint"].attrs["units"] == dataset_units(TrialEvents)["joint"]
        assert h5["mirror/projected"].dtype == np.int8


def _trial_with(path, name: str) -> None:
    """A trial of every series whose dataset ``name`` holds a NaN (written as an artifact, as
    any file of that layout may be)."""
    data = _series()
    data[name][5, 2] = np.nan
    write_artifact(path, Artifact("marse.trial/1", data, dict.fromkeys(data, "-")))


@pytest.mark.parametrize("name", ["dq", "q_meas", "tau"])
def test_every_reader_refuses_a_trial_with_a_non_finite_series_it_does_not_draw(tmp_path, name):
    """plot drew, and view showed, a trial whose velocities were NaN, identify fitted one: they
    checked only the series they used, or none. The record's reader checks every series for
    every command."""
    path = tmp_path / "trial.h5"
    _trial_with(path, name)
    arm = ets_marse()
    readers = {
        "plot": lambda: plot(arm, path, "joints", tmp_path / "p.png"),
        "view": lambda: read_motion(path),
        "evaluate": lambda: evaluate(arm, [path]),
        "identify": lambda: identify(arm, [path], tmp_path / "w.toml"),
    }
    for reader, call in readers.items():
        with pytest.raises(InputError, match=f"dataset '{name}' holds NaN"):
            call()
        assert not (tmp_path / "p.png").exists() and not (tmp_path / "w.toml").exists(), reader


def test_a_trial_records_signal_is_checked_against_its_times(tmp_path):
    """train-disturbance and build-tube take a logged signal through TrialRecord.signal: a
    signal of the wrong length or with a NaN is refused in one line naming it."""
    record = _record()
    np.testing.assert_array_equal(
        record.signal("supervisor_mode", "here"), record.signals["supervisor_mode"]
    )
    short = TrialRecord(**_series(), signals={"nu": np.zeros((STEPS - 1, N_JOINTS))})
    with pytest.raises(InputError, match=r"^trial\.h5: dataset 'signals/nu' has shape"):
        short.signal("nu", "trial.h5")
    bad = np.zeros((STEPS, N_JOINTS))
    bad[3, 1] = np.inf
    with pytest.raises(InputError, match="'signals/v_mpc' holds NaN or infinite"):
        TrialRecord(**_series(), signals={"v_mpc": bad}).signal("v_mpc", "trial.h5")


def test_a_trial_with_part_of_its_mirror_group_is_refused_in_one_line(tmp_path):
    """A trial holding 'mirror/t' but not the rest of the group raised a KeyError."""
    path = tmp_path / "trial.h5"
    data = {**_series(), "mirror/t": np.zeros(4), "mirror/psi": np.zeros(4)}
    write_artifact(path, Artifact("marse.trial/1", data, dict.fromkeys(data, "-")))
    with pytest.raises(
        SchemaError, match=r"trial\.h5: its 'mirror' group has no dataset 'mirror/psi_shift'$"
    ):
        TrialRecord.read(path)
