"""A sweep's and a fault campaign's trials read the models `marse simulate` reads: the learned
disturbance model of lbmpc-ism (``--disturbance``, loaded once per worker) and an identified
wearer (``--wearer-model``) in every controller's nominal model; the journal records both
files and their hashes, and the replay commands name them."""

import json
import shlex
from pathlib import Path

import pytest
import tomli_w

from marsecli.human.anthropometry import subject_by_name
from marsecli.human.wearer_model import segment_table
from marsecli.io.artifacts import read_artifact
from marsecli.io.sweeptable import SweepTable
from marsecli.robot.identify import SEGMENT_NAMES, WEARER_JOINTS
from marsecli.sim.wearer import wearer_inertias
from marsecli.stages.disturbance import train
from marsecli.stages.mpc import tune_mpc
from marsecli.stages.trial_request import TrialRequest
from marsecli.stages.trials import simulate
from tests.cli.test_cli import assert_one_line_error, marse

CONFIG = Path(__file__).parents[2] / "pipelines" / "chapter3.toml"
#: The random wearer of the wearer-model tests.
SEED = 7


@pytest.fixture(scope="module")
def models(arm, tmp_path_factory) -> tuple[Path, Path]:
    """The tuned MPC, and a disturbance model learned on a short no-config mpc-ism trial."""
    folder = tmp_path_factory.mktemp("models")
    mpc, trial, disturbance = folder / "mpc.h5", folder / "T1.h5", folder / "disturbance.h5"
    tune_mpc(arm, CONFIG, mpc, repair=True)
    request = TrialRequest("mpc-ism", "elbow-flexion", "subject-1", mpc=mpc, duration=2.0)
    simulate(arm, trial, request)
    train(arm, [trial], disturbance, seed=0)
    return mpc, disturbance


def _wearer_toml(arm, path: Path, factor: float) -> Path:
    """The true segments of the random wearer ``SEED``, each mass and inertia x ``factor``
    (1: the wearer as it is; another: a wrong but physical model)."""
    truth = wearer_inertias(arm, subject_by_name("random", SEED))
    tables = {}
    for name, joint in zip(SEGMENT_NAMES, WEARER_JOINTS, strict=True):
        table = segment_table(truth[joint])
        table["mass"] *= factor
        table["inertia"] = [x * factor for x in table["inertia"]]
        tables[name] = table
    path.write_text(tomli_w.dumps(tables))
    return path


def _sweep(*args) -> dict:
    """The summary of a sweep run here; exit status 1 when a task failed, else 0."""
    result = marse("sweep", *args, "--scheduler", "none", "--json")
    summary = json.loads(result.stdout)
    assert result.returncode == (1 if summary["failures"] else 0), result.stderr
    return summary


def _replayed(summary: dict, controller: str, out: Path) -> tuple[list[str], dict]:
    """The worst wearer's replay command of ``controller`` and what `marse simulate` says
    running it to ``out``."""
    words = shlex.split(summary["controllers"][controller]["worst"]["command"])
    ran = marse(*words[1:-2], "--out", out, "--json")
    assert ran.returncode == 0, ran.stderr
    return words, json.loads(ran.stdout)


def test_a_sweep_runs_lbmpc_ism_with_its_disturbance_model(models, tmp_path):
    """Issue 32's six controllers in one sweep: lbmpc-ism reads the --disturbance model (loaded
    once here), the others take none; the table records the file and its hash. Its tasks fail
    without the model, and a retry that gives it runs them in the same sweep; another model is
    refused while finished rows used the first."""
    mpc, disturbance = models
    out = tmp_path / "sweep.h5"
    grid = ("--controllers", "lbmpc-ism,smc", "--trajectories", "elbow-flexion")
    grid += ("--subjects", "random", "--seeds", "0-1", "--duration", "0.3", "--mpc", mpc)
    summary = _sweep(*grid, "--disturbance", disturbance, "--out", out)
    assert not summary["failures"] and summary["ran"] == 4
    assert summary["throughput"]["disturbance_loads_here"] == 1  # two lbmpc-ism tasks
    attrs = SweepTable.read(out).attrs
    assert json.loads(attrs["grid"])["disturbance"] == str(disturbance)
    assert json.loads(attrs["depends"])["disturbance"] is not None
    words, replay = _replayed(summary, "lbmpc-ism", tmp_path / "replay.h5")
    assert words[words.index("--disturbance") + 1] == str(disturbance)
    assert replay["mean_rms_rad"] == summary["controllers"]["lbmpc-ism"]["worst"]["mean_rms_rad"]
    assert "--disturbance" not in summary["controllers"]["smc"]["worst"]["command"]
    other = tmp_path / "other.h5"
    other.write_bytes(disturbance.read_bytes() + b"\0")  # another file: the rows may differ
    changed = marse("sweep", *grid, "--disturbance", other, "--out", out, "--scheduler", "none")
    assert_one_line_error(changed, "another disturbance model file")
    retried = marse("sweep", *grid, "--disturbance", other, "--out", out, "--retry-failed")
    assert_one_line_error(retried, "another disturbance model file")  # finished rows used it
    without = _sweep(*grid, "--out", tmp_path / "without.h5")
    assert all("disturbance model" in f["error"] for f in without["failures"])
    assert {f["task"].split("|")[0] for f in without["failures"]} == {"lbmpc-ism"}
    mended = _sweep(*grid, "--disturbance", disturbance, "--out", tmp_path / "without.h5",
                    "--retry-failed")  # fmt: skip
    assert not mended["failures"] and mended["ran"] == 2 and mended["skipped"] == 2
    worst = [s["controllers"]["lbmpc-ism"]["worst"]["mean_rms_rad"] for s in (summary, mended)]
    assert worst[0] == worst[1]  # the same tasks with the model given from the start


def test_a_sweep_task_uses_the_wearer_model(arm, tmp_path):
    """--wearer-model reaches every task's controller: the true wearer tracks better than the
    nominal model, a wrong one otherwise again; the replay command names the file."""
    true = _wearer_toml(arm, tmp_path / "true.toml", 1.0)
    wrong = _wearer_toml(arm, tmp_path / "wrong.toml", 4.0)
    grid = ("--controllers", "fxt-sta-ppc", "--trajectories", "elbow-flexion")
    grid += ("--subjects", "random", "--seeds", str(SEED), "--duration", "1")
    rms = {}
    for label, extra in (("nominal", ()), ("true", ("--wearer-model", true))):
        summary = _sweep(*grid, *extra, "--out", tmp_path / f"{label}.h5")
        assert not summary["failures"]
        rms[label] = summary["controllers"]["fxt-sta-ppc"]["worst"]["mean_rms_rad"]
    summary = _sweep(*grid, "--wearer-model", wrong, "--out", tmp_path / "wrong.h5")
    rms["wrong"] = summary["controllers"]["fxt-sta-ppc"]["worst"]["mean_rms_rad"]
    assert rms["true"] < 0.9 * rms["nominal"]
    assert rms["wrong"] > 1.1 * rms["true"]
    words, replay = _replayed(summary, "fxt-sta-ppc", tmp_path / "replay.h5")
    assert words[words.index("--wearer-model") + 1] == str(wrong)
    assert replay["mean_rms_rad"] == rms["wrong"]
    trial = read_artifact(tmp_path / "wrong.worst-fxt-sta-ppc.h5", "marse.trial/1")
    assert trial.attrs["wearer_model"] == str(wrong)
    assert json.loads(SweepTable.read(tmp_path / "wrong.h5").attrs["grid"])["wearer_model"] == str(
        wrong
    )
    changed = marse("sweep", *grid, "--wearer-model", true, "--out", tmp_path / "wrong.h5")
    assert_one_line_error(changed, "another wearer model file")


def test_a_fault_campaign_takes_the_disturbance_and_wearer_models(arm, models, tmp_path):
    mpc, disturbance = models
    wearer = _wearer_toml(arm, tmp_path / "wearer.toml", 1.0)
    out = tmp_path / "faults"
    result = marse(
        "faults",
        "spike:2:0.1:0:0.5",
        "--controllers",
        "lbmpc-ism,smc",
        "--trajectories",
        "elbow-flexion",
        "--subject",
        "random",
        "--seed",
        SEED,
        "--duration",
        "0.3",
        "--mpc",
        mpc,
        "--disturbance",
        disturbance,
        "--wearer-model",
        wearer,
        "--out",
        out,
        "--json",
    )
    assert result.returncode == 0, result.stderr
    cells = json.loads(result.stdout)["cells"]
    assert len(cells) == 8
    for cell in cells:
        attrs = read_artifact(Path(cell["trial"]), "marse.trial/1").attrs
        assert attrs["wearer_model"] == str(wearer)
        learned = cell["controller"] == "lbmpc-ism"
        assert attrs["disturbance"] == (str(disturbance) if learned else None)
