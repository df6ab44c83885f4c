"""A command's typed result (marsecli/results.py): fields with their units and labels, JSON
keys as declared, nested results, and every stage a command prints returning one (how a
person reads one: tests/cli/test_show.py)."""

import ast
import dataclasses
import importlib
import inspect
import json
import typing
from dataclasses import FrozenInstanceError, dataclass
from pathlib import Path

import numpy as np
import pytest

import marsecli.cli
from marsecli.io.jsontext import dumps
from marsecli.results import FRACTION, Result, fact, quantity, spread


@dataclass(frozen=True, kw_only=True)
class _Inner(Result):
    joint: int = fact()
    offset_rad: float = quantity("rad", "offset")


@dataclass(frozen=True, kw_only=True)
class _Outer(Result):
    out: str = fact()
    validation_rms: float = quantity("rad", "validation RMS")
    t3_3_ms: dict = quantity("ms", "T3.3", key="T3.3_ms")
    moved: float = quantity(FRACTION)
    rows: list[_Inner] = fact()
    counts: dict = spread()
    note: str | None = fact(optional=True)
    recordings: list = fact(json_only=True)


def _outer(**given) -> _Outer:
    return _Outer(
        out="a.h5",
        validation_rms=0.11920422773550532,
        t3_3_ms={"gp": 0.25},
        moved=0.5,
        rows=[_Inner(joint=1, offset_rad=0.5)],
        counts={"frames_read": 10, "gap_s": 1.5},
        recordings=[{"path": "x"}],
        **given,
    )


def test_json_keys_as_declared_nested_results_as_dicts_at_full_precision():
    data = _outer().as_json()
    assert data == {
        "out": "a.h5",
        "validation_rms": 0.11920422773550532,
        "T3.3_ms": {"gp": 0.25},
        "moved": 0.5,
        "rows": [{"joint": 1, "offset_rad": 0.5}],
        "frames_read": 10,
        "gap_s": 1.5,
        "recordings": [{"path": "x"}],
    }
    assert json.loads(dumps(_outer())) == data  # the JSON writer takes a result as it is
    assert _outer(note="kept").as_json()["note"] == "kept"


def test_as_json_is_the_plain_value_the_json_prints():
    """NumPy as Python, a tuple as a list, a number that is not finite as null."""
    result = dataclasses.replace(
        _outer(), t3_3_ms={"gp": np.float64("nan"), "dm": (np.int64(2), 0.5)}
    )
    data = result.as_json()
    assert data["T3.3_ms"] == {"gp": None, "dm": [2, 0.5]}
    assert type(data["T3.3_ms"]["dm"][0]) is int
    assert data == json.loads(dumps(result))


def test_a_result_reads_as_the_mapping_its_json_is():
    result = _outer()
    assert result["T3.3_ms"] == {"gp": 0.25} and result["frames_read"] == 10
    assert list(result) == list(result.as_json()) and len(result) == len(result.as_json())
    assert "note" not in result
    with pytest.raises(KeyError):
        result["note"]
    with pytest.raises(FrozenInstanceError):
        result.out = "b.h5"  # type: ignore[misc]


#: (stage module, function) of every stage a command prints through cli/show.py.
PRINTED = [
    ("marsecli.stages.trials", "simulate"),
    ("marsecli.stages.evaluate", "evaluate"),
    ("marsecli.stages.sweep", "run_sweep"),
    ("marsecli.stages.mpc", "tune_mpc"),
    ("marsecli.stages.mpc", "build_tube"),
    ("marsecli.stages.disturbance", "train"),
    ("marsecli.stages.identify", "identify"),
    ("marsecli.stages.emg", "train"),
    ("marsecli.stages.eval_emg", "eval_emg_sets"),
    ("marsecli.stages.kinect", "synth_kinect"),
    ("marsecli.stages.kinect", "ingest_kinect"),
    ("marsecli.stages.myo", "synth_myo"),
    ("marsecli.stages.myo", "ingest_myo"),
    ("marsecli.stages.myo", "ingest_ninapro"),
    ("marsecli.stages.swivel", "train_gp"),
    ("marsecli.stages.swivel", "tune_discomfort_weights"),
    ("marsecli.stages.swivel", "evaluate_hik"),
    ("marsecli.stages.swivel_loso", "evaluate_loso"),
    ("marsecli.stages.model", "describe"),
    ("marsecli.stages.plot", "plot"),
    ("marsecli.stages.report", "build_report"),
    ("marsecli.view.render", "write_page"),
    ("marsecli.live.session", "live_mirror"),
    ("marsecli.live.session", "live_kinect"),
    ("marsecli.live.session", "replay_session"),
    ("marsecli.live.session", "replay_kinect"),
    ("marsecli.stages.kinematics", "inverse"),
    ("marsecli.stages.kinematics", "forward"),
    ("marsecli.stages.excitation", "write_excitation"),
    ("marsecli.bench", "run_bench"),
]


@pytest.mark.parametrize(("module", "name"), PRINTED)
def test_no_stage_a_command_prints_returns_a_bare_dict(module, name):
    function = getattr(importlib.import_module(module), name)
    returned = typing.get_type_hints(function)["return"]
    assert inspect.isclass(returned) and issubclass(returned, Result), (module, name, returned)


#: (stage module, function, module and class of the reader) of each result read back.
READ_BACK = [
    ("marsecli.stages.evaluate", "evaluate", "marsecli.results.evaluation", "Evaluation"),
    ("marsecli.stages.emg", "train", "marsecli.results.emg", "EmgResult"),
    ("marsecli.stages.eval_emg", "eval_emg_sets", "marsecli.results.emg", "RealEmgResult"),
    ("marsecli.stages.swivel", "evaluate_hik", "marsecli.results.swivel", "HikResult"),
    ("marsecli.stages.swivel_loso", "evaluate_loso", "marsecli.results.swivel", "LosoResult"),
    ("marsecli.stages.sweep", "run_sweep", "marsecli.results.sweep", "SweepSummary"),
]


@pytest.mark.parametrize(("module", "name", "reader_module", "reader"), READ_BACK)
def test_a_result_read_back_is_the_class_its_stage_returns(module, name, reader_module, reader):
    """One class per result: what the report reads from the file is what the stage returned."""
    returned = typing.get_type_hints(getattr(importlib.import_module(module), name))["return"]
    read = getattr(importlib.import_module(reader_module), reader)
    assert issubclass(read, Result) and issubclass(returned, read), (returned, read)


def test_stages_return_their_typed_result(tmp_path):
    """Two stages called as a notebook would: fields by name, the JSON as the command's."""
    from marsecli.robot.arm import load_arm
    from marsecli.stages.kinect import ingest_kinect, synth_kinect
    from marsecli.stages.results.kinect import IngestKinectResult, SynthKinectResult

    raw = tmp_path / "k.csv"
    made = synth_kinect(raw, subject="subject-1", motion="reaching", seed=1, duration=5.0)
    assert isinstance(made, SynthKinectResult) and made.out == str(raw) and made.frames > 0
    kept = ingest_kinect([raw], tmp_path / "k.h5", load_arm(None), split=None)
    assert isinstance(kept, IngestKinectResult) and kept.counts["frames_read"] == made.frames
    assert kept.as_json()["frames_read"] == made.frames  # the readers' counts beside out


def test_the_command_line_reads_a_typed_result_by_its_fields():
    """``result.rows``, not ``result["rows"]``: a field renamed is then an error where it is
    read, not a key looked up in vain."""
    found = []
    for path in sorted(Path(marsecli.cli.__file__).parent.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            keyed = isinstance(node, ast.Subscript) and isinstance(node.slice, ast.Constant)
            if keyed and isinstance(node.value, ast.Name) and node.value.id == "result":
                found.append(f"{path.name}:{node.lineno}")
    assert found == []


def test_bench_rows_print_as_they_did():
    """``marse bench --json``: each figure's row under its name, with the keys it always had."""
    from marsecli.bench.rows import BenchResult, row
    from marsecli.io.jsontext import dumps

    result = BenchResult(rows={"gp_training": row(2.0, 4.0, "<= 5 s", True, "ours 2 s")})
    assert result.rows["gp_training"].passed and result["gp_training"]["pass"]
    assert json.loads(dumps(result, indent=2)) == {
        "gp_training": {
            "ours_s": 2.0,
            "reference_s": 4.0,
            "ratio": 2.0,
            "target": "<= 5 s",
            "pass": True,
            "summary": "ours 2 s",
        }
    }
