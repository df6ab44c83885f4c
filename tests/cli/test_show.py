"""The one result formatter (marsecli/cli/show.py): labels, units, precision, lists, nested
results, booleans and the thesis's figure for a person; ``--json`` whole, at full precision. A
typed result's fields bring their units; the suffix rule (``label``) is for free-form dicts."""

import json
import re
from dataclasses import dataclass, replace

import numpy as np
import pytest

from marsecli import results
from marsecli.cli.show import label, listing, number, quantity, result_lines
from tests.cli.test_cli import marse
from tests.test_results import _Inner, _outer


@pytest.mark.parametrize(
    ("value", "shown"),
    [
        (0.11920422773550532, "0.1192"),
        (14.654570385343973, "14.65"),
        (2.6767645449999975, "2.677"),
        (1001, "1001"),
        (1001.0, "1001"),
        (np.int64(15001), "15001"),
        (0.0, "0"),
        (-1.0895907495246238, "-1.09"),
        (0.001, "0.001"),
        (4.726713384650694e-05, "47.27e-6"),
        (-4.5678e-7, "-456.8e-9"),
        (123456.789, "123457"),
        (9999.7, "10000"),
        (1.23456e9, "1.235e9"),
        (999.96e6, "1e9"),
        (float("nan"), "nan"),
        (True, "yes"),
    ],
)
def test_numbers_at_four_significant_digits(value, shown):
    assert number(value) == shown


@pytest.mark.parametrize(
    ("key", "shown", "unit"),
    [
        ("training_s", "training", "s"),
        ("mean_rms_rad", "mean RMS", "rad"),
        ("max_velocity_mismatch_rad_s", "max velocity mismatch", "rad/s"),
        ("slew_max_nm_per_ms", "slew max", "N m/ms"),
        ("lateness_ms_p99", "lateness p99", "ms"),
        ("torque_max_nm", "torque max", "N m"),
        ("rate_hz", "rate", "Hz"),
        ("start_us", "start", "µs"),
        ("overshoot_percent", "overshoot", "%"),
        ("emg_samples", "EMG samples", ""),
        ("steps", "steps", ""),
        ("seconds", "duration", "s"),
    ],
)
def test_labels_and_units_of_a_free_form_dict_from_the_key(key, shown, unit):
    assert label(key) == (shown, unit)


def test_a_person_reads_each_field_in_its_own_unit_and_label():
    """The unit comes from the field, not from the key (``validation_rms`` names none); a
    spread dict's keys fall back on their suffix; a JSON-only field is not shown."""
    assert result_lines(_outer()) == [
        "out:            a.h5",
        "validation RMS: 0.1192 rad",
        "T3.3:           GP 0.25 ms",
        "moved:          50 %",
        "rows:           joint 1, offset 0.5 rad",
        "frames read:    10",
        "gap:            1.5 s",
    ]


def test_results_nested_in_a_result_read_in_their_own_units():
    rows = [_Inner(joint=1, offset_rad=0.5), _Inner(joint=2, offset_rad=-0.25)]
    lines = result_lines(replace(_outer(), rows=rows))
    assert lines[4:7] == ["rows:", "  1: joint 1, offset 0.5 rad", "  2: joint 2, offset -0.25 rad"]


def test_the_thesis_figure_beside_ours_in_the_field_unit():
    @dataclass(frozen=True, kw_only=True)
    class Trained(results.Result):
        training_s: float = results.quantity("s")
        test_rms: float = results.quantity("rad", "test RMS")
        thesis: dict = results.quantity("rad")

    theirs = {"test_rms": 0.1172, "training_s": 58.64, "val_rms": 0.1134}
    lines = result_lines(Trained(training_s=2.5, test_rms=0.1309, thesis=theirs))
    assert lines == [
        "training: 2.5 s  (thesis 58.64 s)",
        "test RMS: 0.1309 rad  (thesis 0.1172 rad)",
        "thesis:",
        "  val RMS: 0.1134 rad",  # a figure of no field here: in the thesis field's unit
    ]


def test_a_share_is_shown_in_percent():
    assert quantity(0.01234, label("validation_share")[1]) == "1.234 %"
    assert result_lines({"hf_share": 0.5}) == ["hf share: 50 %"]


def test_lists_short_and_long():
    assert listing([0.5, 1.25, 3], "rad") == "0.5, 1.25, 3 rad"
    assert listing(list(range(1000)), "s") == "1000 values, 0 to 999 s"
    assert listing(["a.csv", "b.csv"]) == "a.csv, b.csv"
    assert listing([f"f{k}" for k in range(20)]) == "f0, f1, f2, … (20 in all)"
    assert listing([]) == "none"
    assert result_lines({"rows_per_stamp": {2: 6400}}) == ["rows per stamp: 2: 6400"]
    assert result_lines({"moved_share": [[0.5, 0.25], [1, None]]}) == [
        "moved share: 50, 25; 100, none %"
    ]


def test_a_result_block_aligned_with_booleans_none_and_paths():
    lines = result_lines(
        {
            "out": "trial.h5",
            "steps": 1001,
            "diverged": False,
            "mean_rms_rad": 0.000503723031918835,
            "protective_stop_s": None,
            "events": {},
        }
    )
    assert lines == [
        "out:             trial.h5",
        "steps:           1001",
        "diverged:        no",
        "mean RMS:        503.7e-6 rad",
        "protective stop: none",
        "events:          none",
    ]


def test_nested_results_are_indented_and_inherit_their_unit():
    ticks = {"ticks": 15001, "deadline_misses": 0, "lateness_ms_p99": 0.0125}
    ticks |= {"publish_ms_p50": 0.25, "publish_ms_max": 1.0}
    lines = result_lines(
        {
            "ticks": ticks,
            "emg_saturated_s": [{"upperarm": 0.0, "forearm": 1.5}],
            "dropped": {"crosses_gap": 0, "primes_pair": 1},
            "spans_s": [[0.5, 1.0], [2.0, 2.25]],
            "jumps": [{"t_s": 1.0, "size_rad": 0.2}, {"t_s": 2.0, "size_rad": -0.1}],
        }
    )
    assert lines == [
        "ticks:",
        "  ticks:           15001",
        "  deadline misses: 0",
        "  lateness p99:    0.0125 ms",
        "  publish p50:     0.25 ms",
        "  publish max:     1 ms",
        "EMG saturated: upperarm 0 s, forearm 1.5 s",
        "dropped:       crosses gap 0, primes pair 1",
        "spans:         0.5, 1; 2, 2.25 s",
        "jumps:",
        "  1: t 1 s, size 0.2 rad",
        "  2: t 2 s, size -0.1 rad",
    ]
    long = result_lines({"jumps": [{"t_s": float(k)} for k in range(20)]})
    assert len(long) == 1 + 8 + 1 and long[-1] == "  …: 20 in all"


def test_the_thesis_figure_beside_ours():
    lines = result_lines(
        {
            "training_s": 2.6767645449999975,
            "validation_rms": 0.11920422773550532,
            "thesis": {"training_s": 58.64, "validation_rms": 0.1134, "test_rms": 0.11725},
        },
        {"validation_rms": "rad", "test_rms": "rad"},
    )
    assert lines == [
        "training:       2.677 s  (thesis 58.64 s)",
        "validation RMS: 0.1192 rad  (thesis 0.1134 rad)",
        "thesis:",
        "  test RMS: 0.1172 rad",
    ]
    assert result_lines({"eta": {"ours": 3.6, "thesis": 18.61}}) == ["eta: 3.6  (thesis 18.61)"]


#: A float written with more than six significant digits.
LONG_FLOAT = re.compile(r"(?<![\w.])-?(\d+\.\d+|\d+(\.\d+)?e[-+]?\d+)")
#: What a Python repr of a list, dict, string or constant leaves in text.
REPR = re.compile(r"[\[\]{}]|'[^']*':|\b(True|False|None)\b")


def _digits(token: str) -> int:
    mantissa = token.lstrip("-").split("e")[0].replace(".", "")
    return len(mantissa.lstrip("0"))


def _assert_for_a_person(text: str) -> None:
    for line in text.splitlines():
        assert not REPR.search(line), line
        long = [m.group(0) for m in LONG_FLOAT.finditer(line) if _digits(m.group(0)) > 6]
        assert long == [], line


def _both(*args) -> tuple[str, dict]:
    """A command's output for a person and its ``--json``, each run checked."""
    shown = marse(*args)
    assert shown.returncode == 0, shown.stderr
    printed = marse(*args, "--json")
    assert printed.returncode == 0, printed.stderr
    return shown.stdout, json.loads(printed.stdout)


def test_commands_print_for_a_person_and_json_whole(tmp_path):
    """synth, inspect, ingest, train-gp, simulate: no Python repr and no float of more than six
    significant digits for a person; the same numbers whole in --json."""
    raw, data, gp = tmp_path / "k.csv", tmp_path / "swivel.h5", tmp_path / "gp.h5"
    text, result = _both("synth", "kinect", "--out", raw, "--duration", "30", "--seed", "1")
    assert f"frames: {result['frames']}" in text
    outputs = [text]
    inspected = marse("inspect", raw)  # nested facts: the same block, indented
    assert inspected.returncode == 0 and "\n  rate:  " in inspected.stdout, inspected.stderr
    outputs.append(inspected.stdout)
    text, result = _both("ingest", "kinect", raw, "--out", data, "--split", "0.4,0.2")
    assert "rows read:" in text and f" {result['rows_read']}\n" in text
    outputs.append(text)
    train = ("train-gp", data, "--out", gp, "--initial", "4", "--elite", "2", "--iterations", "5")
    text, result = _both(*train)
    outputs.append(text)
    assert f"(thesis {number(result['thesis']['validation_rms'])} rad)" in text
    trial = tmp_path / "trial.h5"
    simulate = ("simulate", "--out", trial, "--controller", "smc-erl", "--duration", "0.3")
    text, simulated = _both(*simulate, "--trajectory", "elbow-flexion")
    outputs.append(text)
    assert f"mean RMS:  {number(simulated['mean_rms_rad'])} rad" in text
    assert "diverged:  no" in text
    text, result = _both("synth", "myo", "--script", "mirror", "--out", tmp_path / "m")
    assert f"duration:    {number(result['seconds'])} s" in text
    outputs.append(text)
    for text in outputs:
        _assert_for_a_person(text)
    assert _digits(repr(simulated["mean_rms_rad"])) > 6  # --json: whole, at full precision
