"""trajectory excitation, identify and --wearer-model from the command line.

Run as a script (``python -m tests.cli.test_identify_cli [SEEDS…]``) it prints the issue's
must-show table: per random wearer, the validation torque error, the worst identified base
parameter's error, and fxt-sta-ppc's and mpc-ism's tracking RMS with the nominal model and with
the identified one (elbow flexion, chapter 3's config; the MPC of ``marse tune-mpc``)."""

import json
import sys
import tomllib
from pathlib import Path

import pytest

from marsecli.io.artifacts import read_artifact
from tests.cli.test_cli import assert_one_line_error, marse

CONFIG = "pipelines/identification.toml"
#: The population's seeds: none the other tests use for a random wearer.
POPULATION = tuple(range(101, 111))


def _ok(*args) -> dict:
    result = marse(*args, "--json") if args[0] in ("simulate", "identify") else marse(*args)
    assert result.returncode == 0, result.stderr
    return json.loads(result.stdout) if args[0] in ("simulate", "identify") else {}


def _trajectories(folder: Path, period: float, periods: int) -> tuple[Path, Path]:
    """An excitation to fit on and another (another seed, one period) to validate on."""
    fit, check = folder / "excitation.csv", folder / "validation.csv"
    common = ("--period", period, "--harmonics", 5)
    _ok("trajectory", "excitation", "--out", fit, "--periods", periods, *common)
    _ok("trajectory", "excitation", "--out", check, "--periods", 1, "--seed", 1, *common)
    return fit, check


def _identified(folder: Path, seed: int, fit: Path, check: Path, *extra) -> tuple[dict, Path]:
    """Simulate both trials of wearer ``random`` ``seed`` and identify it (``extra``: more
    options of identify)."""
    trials = []
    for name, trajectory in (("fit", fit), ("check", check)):
        out = folder / f"{name}-{seed}.h5"
        wearer = ("--subject", "random", "--seed", seed)
        _ok(
            "simulate",
            "--controller",
            "smc-erl",
            "--trajectory",
            trajectory,
            *wearer,
            "--config",
            CONFIG,
            "--out",
            out,
        )
        trials.append(out)
    model = folder / f"wearer-{seed}.toml"
    return _ok("identify", *trials, "--out", model, *extra), model


def test_identify_a_random_wearer(tmp_path):
    """Short version of the must-show: one wearer, a 4 s excitation twice; the torque predicted
    on a separate trial within 2 % of its RMS, every identified base parameter within 5 % of
    the truth; the wearer TOML holds the true values and runs as a nominal model."""
    fit, check = _trajectories(tmp_path, 4.0, 2)
    result, model = _identified(tmp_path, 7, fit, check)
    assert result["validation_share"] < 0.02
    assert result["worst_identified_error_share"] < 0.05
    assert result["rank"] == 27 and len(result["unidentified"]) == 3
    saved = tomllib.loads(model.read_text())
    assert saved["true"]["subject"] == "random" and saved["true"]["seed"] == 7
    for segment in ("upper_arm", "forearm", "hand"):
        assert saved[segment]["mass"] > 0 and len(saved[segment]["inertia"]) == 6
    rms = {}
    for label, extra in (("nominal", ()), ("identified", ("--wearer-model", model))):
        trial = tmp_path / f"{label}.h5"
        rms[label] = _ok(
            "simulate",
            "--controller",
            "fxt-sta-ppc",
            "--trajectory",
            "elbow-flexion",
            "--subject",
            "random",
            "--seed",
            7,
            "--duration",
            2,
            "--out",
            trial,
            *extra,
        )["mean_rms_rad"]
    assert read_artifact(trial, "marse.trial/1").attrs["wearer_model"] == str(model)
    assert rms["identified"] < 0.9 * rms["nominal"]


def test_identify_errors(tmp_path):
    """Bad input ends in one error line and writes nothing."""
    out = tmp_path / "w.toml"
    text = tmp_path / "not-a-trial.h5"
    text.write_text("hello")
    assert_one_line_error(marse("identify", text, "--out", out), str(text))
    assert not out.exists()
    still = tmp_path / "rest.h5"
    _ok("simulate", "--controller", "smc", "--trajectory", "rest", "--duration", 1, "--out", still)
    assert_one_line_error(marse("identify", still, "--out", out), "every joint moving")
    assert not out.exists()
    bad = tmp_path / "bad.toml"
    simulate = ("simulate", "--controller", "smc", "--trajectory", "elbow-flexion")
    simulate += ("--duration", "0.1", "--wearer-model", bad, "--out", tmp_path / "t.h5")
    bad.write_text("[upper_arm]\nmass = 2.0\n")
    assert_one_line_error(marse(*simulate), "com")
    bad.write_text(
        "\n".join(
            f"[{s}]\nmass = 1.0\ncom = [0.0, 0.0, 0.0]\ninertia = [1.0, 0.01, 0.01, 0, 0, 0]"
            for s in ("upper_arm", "forearm", "hand")
        )
    )
    assert_one_line_error(marse(*simulate), "not a physical body")
    result = marse("trajectory", "excitation", "--out", tmp_path / "e.csv", "--period", "0")
    assert_one_line_error(result, "period")
    result = marse("trajectory", "excitation", "--out", tmp_path / "e.csv", "--periods", "0")
    assert_one_line_error(result, "give another --periods")
    assert not (tmp_path / "e.csv").exists()


def population(folder: Path, seeds=POPULATION, mpc: Path = Path("models/mpc.h5")) -> list[dict]:
    """The must-show's rows (module docstring), one per wearer seed."""
    fit, check = _trajectories(folder, 10.0, 2)
    rows = []
    for seed in seeds:
        result, model = _identified(folder, seed, fit, check)
        row = {
            "seed": seed,
            "validation_share": result["validation_share"],
            "worst_identified_error_share": result["worst_identified_error_share"],
            "weakly_identified": len(result["weakly_identified"]),
        }
        for controller in ("fxt-sta-ppc", "mpc-ism"):
            for label, extra in (("nominal", ()), ("identified", ("--wearer-model", model))):
                out = folder / f"{controller}-{label}-{seed}.h5"
                row[f"{controller} {label}"] = _ok(
                    "simulate",
                    "--controller",
                    controller,
                    "--trajectory",
                    "elbow-flexion",
                    "--subject",
                    "random",
                    "--seed",
                    seed,
                    "--config",
                    "pipelines/chapter3.toml",
                    "--mpc",
                    mpc,
                    "--out",
                    out,
                    *extra,
                )["mean_rms_rad"]
        rows.append(row)
    return rows


@pytest.mark.slow
def test_identify_population(tmp_path):
    """The must-show on ten random wearers (needs the MPC of ``make models/mpc.h5``)."""
    mpc = Path("models/mpc.h5")
    if not mpc.exists():
        pytest.skip("needs models/mpc.h5 (make models/mpc.h5)")
    for row in population(tmp_path, mpc=mpc):
        assert row["validation_share"] < 0.02
        assert row["worst_identified_error_share"] < 0.05
        for controller in ("fxt-sta-ppc", "mpc-ism"):
            assert row[f"{controller} identified"] <= row[f"{controller} nominal"]


if __name__ == "__main__":
    import tempfile

    args = sys.argv[1:]
    mpc = Path(args.pop(0)) if args and args[0].endswith(".h5") else Path("models/mpc.h5")
    with tempfile.TemporaryDirectory() as folder:
        rows = population(Path(folder), tuple(int(s) for s in args) or POPULATION, mpc)
    print(json.dumps(rows, indent=1))
