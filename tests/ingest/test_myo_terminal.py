"""What ``marse ingest myo`` says on the terminal (every dropped window by cause, the gaps, the
files ignored), its one-line refusals, and the mirror loop's refusal of one armband."""

from typer.testing import CliRunner

from marsecli.cli import app
from marsecli.io.artifacts import read_artifact


def _run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def test_dropped_windows_gaps_and_ignored_files_are_said(tmp_path):
    rec, out = tmp_path / "rec", tmp_path / "emg.h5"
    made = _run(
        "synth",
        "myo",
        "--out",
        rec,
        "--armbands",
        1,
        "--stamps",
        "real",
        "--repetitions",
        1,
        "--seed",
        2,
    )
    assert made.exit_code == 0, made.output
    result = _run("ingest", "myo", rec, "--out", out)
    assert result.exit_code == 0, result.output
    said = result.stderr
    record = read_artifact(out, "marse.emg/1").attrs["recordings"][0]
    w = record["windows"]
    assert w["kept"] == w["labelled"] + w["unlabelled"]
    counts = f"({w['labelled']} labelled, {w['unlabelled']} unlabelled)"
    assert f"{w['kept']} windows kept {counts}" in said
    assert f"dropped {w['crosses_gap']} that would cross a gap" in said and w["crosses_gap"] > 0
    assert "forearm: 1 gap(s), 46 samples lost" in said
    assert "ignored" in said and "orientationEuler" in said
    clock = record["armbands"]["forearm"]["emg_clock"]
    assert clock["gaps"][0]["samples"] == 46 and clock["segments"] == 2
    assert {"anchor_s", "drift_ppm", "lost_samples", "slip_s"} <= set(clock)


def test_refusals_are_one_line(tmp_path):
    rec, out = tmp_path / "rec", tmp_path / "emg.h5"
    assert (
        _run(
            "synth", "myo", "--out", rec, "--armbands", 1, "--sessions", 2, "--repetitions", 1
        ).exit_code
        == 0
    )
    result = _run("ingest", "myo", rec, "--out", out)
    assert result.exit_code == 1 and "choose one with --session STAMP" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1 and not out.exists()
    mirror = _run(
        "simulate",
        "--controller",
        "fxt-sta-ppc",
        "--trajectory",
        "mirror",
        "--recording",
        rec,
        "--out",
        tmp_path / "t.h5",
    )
    assert mirror.exit_code == 1 and "the mirror loop needs two armbands" in mirror.stderr
    bad = _run("synth", "myo", "--out", tmp_path / "x", "--layout", "nope")
    assert bad.exit_code == 1 and "unknown Myo layout 'nope'" in bad.stderr
