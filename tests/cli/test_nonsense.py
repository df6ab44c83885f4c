"""Issue 31's nonsense values (findings 11, 13 and 14): each refused in one ``error: …`` line with
its valid range, exit 1, before any work; nothing is written and an earlier output stays as it
was."""

import contextlib
import io
import os
from pathlib import Path

import numpy as np
import pytest
import scipy.io

from marsecli.cli.app import run
from marsecli.settings import MAX_SEED
from marsecli.stages.faults import campaign

CHAPTER3 = Path("pipelines/chapter3.toml")
EARLIER = b"an earlier output"


def _tree(root: Path) -> dict[str, bytes | None]:
    return {
        str(p.relative_to(root)): p.read_bytes() if p.is_file() else None for p in root.rglob("*")
    }


def refused(args: list, root: Path) -> str:
    """Run the command line in-process with an earlier output at ``root/out.h5``; it must refuse
    in one line, exit 1 and leave every file under ``root`` as it was. The line."""
    (root / "out.h5").write_bytes(EARLIER)
    before = _tree(root)
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr), contextlib.redirect_stdout(io.StringIO()):
        code = run([str(a) for a in args])
    lines = stderr.getvalue().strip().splitlines()
    assert code == 1 and len(lines) == 1 and lines[0].startswith("error: "), stderr.getvalue()
    assert _tree(root) == before
    return lines[0]


def _config(tmp_path: Path, old: str, new: str) -> Path:
    text = CHAPTER3.read_text()
    assert old in text
    path = tmp_path / "c.toml"
    path.write_text(text.replace(old, new))
    return path


@pytest.mark.parametrize(
    ("line", "message"),
    [
        ("alpha = nan", "alpha must be a finite number, not nan; valid: > 0 and <= 1e+12"),
        ("alpha = inf", "alpha must be a finite number, not inf"),
        ("alpha = -1", "alpha must be greater than 0, not -1; valid: > 0 and <= 1e+12"),
        ("eta = -3", "eta must be greater than 0, not -3"),
        ("input_reserve = [nan, 1, 1, 1, 1, 1, 1]", "input_reserve[0] must be a finite number"),
    ],
)
def test_tune_mpc_refuses_nonsense_in_mpc(tmp_path, line, message):
    key = line.split(" =")[0]
    old = next(ln for ln in CHAPTER3.read_text().splitlines() if ln.startswith(f"{key} ="))
    config = _config(tmp_path, old, line)
    args = ["tune-mpc", "--config", config, "--out", tmp_path / "out.h5", "--repair"]
    assert message in refused(args, tmp_path)


@pytest.mark.parametrize(
    ("section", "message"),
    [
        ("[control]\nreading_delay = 1000000000", "reading_delay must be at most 1000"),
        ("[control]\nobserver_bandwidth = 1e300", "observer_bandwidth must be at most 500"),
        ("[safety]\nfreeze_travel_deg = -1", "freeze_travel_deg must be greater than 0"),
        ("[safety]\nstale_periods = 1000000000000", "stale_periods must be at most 10000"),
        ("[fxt]\nk1 = [1e300, 1, 1, 1, 1, 1, 1]", "k1[0] must be at most 1e+06"),
        ("[ism]\nk = [1, 1, 1, 1, 1, 1, 1]\nalpha = [1e300, 1, 1, 1, 1, 1, 1]", "alpha[0] must"),
        (f"[plant]\nseed = {MAX_SEED + 1}", f"seed must be at most {MAX_SEED}"),
        ("[mpc]\nhorizn = 10", "[mpc]: unknown key 'horizn'; did you mean 'horizon'?"),
    ],
)
def test_simulate_refuses_nonsense_in_every_section(tmp_path, section, message):
    config = tmp_path / "c.toml"
    config.write_text(section + "\n")
    args = ["simulate", "--controller", "smc-erl", "--trajectory", "elbow-flexion"]
    line = refused(
        [*args, "--supervisor", "--config", config, "--out", tmp_path / "out.h5"], tmp_path
    )
    assert message in line


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--cautious", "nan"], "caution (GP std) must be a finite number, not nan"),
        (["--cautious", "-3"], "caution (GP std) must be at least 0, not -3"),
        (["--duration", "1e300"], "duration (s) must be at most 3600"),
        (["--faults", "spasm:4:20:0.3:12"], "starts after the trial's end: the trial lasts 10 s"),
        (["--duration", "1", "--faults", "spike:2:1.5:0:0.5"], "the trial lasts 1 s"),
        (["--faults", "spasm:4:1:0.3:12,spasm:4:1:0.3:12"], "is given twice"),
    ],
)
def test_simulate_refuses_nonsense_options(tmp_path, option, message):
    args = ["simulate", "--controller", "smc", "--trajectory", "elbow-flexion", *option]
    assert message in refused([*args, "--out", tmp_path / "out.h5"], tmp_path)


@pytest.mark.parametrize(
    ("scenarios", "message"),
    [
        (["spasm:4:1:0.3:12", "spasm:4:1:0.3:12"], "is given twice (as scenario 1 and 2)"),
        (["spasm:4:1:0.3:12,spike:2:1:0:0.5", "spike:2:1:0:0.5,spasm:4:1:0.3:12"], "twice"),
        (
            ["spasm:4:5:0.3:12", "--duration", "3"],
            "starts after the trial's end: the trial lasts 3",
        ),
        (["spike:2:9:0:0.5"], "starts after the trial's end: the trial lasts 7 s"),
        (["spasm:4:1:0.3:1e308"], "a spasm fault's size must be within ±10000, not 1e+308"),
        (["jitter:4:1:0.3:-7"], "a jitter fault's size must be within ±6.28319, not -7"),
        (["solver-cap:1:1:0.5:1e20"], "size must be within ±1e+06"),
        (["--controllers", "smc,smc"], "the controller smc is given twice; give each once"),
        (["--trajectories", "rest,rest"], "the exercise rest is given twice; give each once"),
    ],
)
def test_a_campaign_refuses_repeated_and_late_faults(tmp_path, scenarios, message):
    """Before any cell runs: pick-and-place lasts 7 s, elbow-flexion 10 s."""
    exercises = ["--trajectories", "elbow-flexion,pick-and-place"]
    args = ["faults", "--controllers", "smc,smc-erl", *exercises, *scenarios]
    assert message in refused([*args, "--out", tmp_path / "out"], tmp_path)


def test_a_campaign_of_an_empty_scenario_is_refused(arm, tmp_path):
    with pytest.raises(Exception, match="scenario 1 is empty"):
        campaign(arm, tmp_path / "c", scenarios=[""], controllers=["smc"], trajectories=["rest"])


@pytest.mark.parametrize(
    ("seeds", "message"),
    [
        (str(MAX_SEED + 1), f"the seed {MAX_SEED + 1} is out of range; seeds run from 0 to"),
        (f"0-{2**64}", "is out of range"),
        ("0--3", "the seed -3 is out of range"),
        ("-5", f"whole numbers from 0 to {MAX_SEED}"),
    ],
)
def test_sweep_seeds_beyond_32_bits_or_negative_are_refused(tmp_path, seeds, message):
    args = ["sweep", "--seeds", seeds, "--scheduler", "none", "--out", tmp_path / "out.h5"]
    assert message in refused(args, tmp_path)


@pytest.fixture(scope="module")
def recordings(tmp_path_factory):
    root = tmp_path_factory.mktemp("recordings")
    assert run(["synth", "kinect", "--duration", "20", "--out", str(root / "k.csv")]) == 0
    assert run(["synth", "myo", "--repetitions", "1", "--out", str(root / "myo")]) == 0
    os.link(root / "k.csv", root / "k-link.csv")
    return root


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["myo", "{r}/myo", "--window", "0"], "window (EMG samples) must be at least 2, not 0"),
        (["myo", "{r}/myo", "--window", "-3"], "window (EMG samples) must be at least 2"),
        (["myo", "{r}/myo", "--step", "0"], "window step (EMG samples) must be at least 1"),
        (
            ["myo", "{r}/myo", "--max-gap", "nan"],
            "longest gap (s) must be a finite number, not nan",
        ),
        (["myo", "{r}/myo", "--max-gap", "-1"], "longest gap (s) must be greater than 0"),
        (["myo", "{r}/myo", "{r}/myo"], "myo: the recording is given twice; give each once"),
        (["kinect", "{r}/k.csv", "{r}/./k.csv"], "the recording is given twice"),
        (["kinect", "{r}/k.csv", "{r}/k-link.csv"], "k-link.csv: the recording is given twice (as"),
        (["kinect", "{r}/k.csv", "--rate", "1e308"], "rate (frames/s) must be at most 10000"),
        (["kinect", "{r}/k.csv", "--rate", "nan"], "rate (frames/s) must be a finite number"),
        (["kinect", "{r}/k.csv", "--state-threshold", "nan"], "state threshold must be a finite"),
        (["kinect", "{r}/k.csv", "--state-threshold", "2"], "state threshold must be at most 1"),
    ],
)
def test_ingest_refuses_nonsense(recordings, tmp_path, args, message):
    given = [a.replace("{r}", str(recordings)) for a in args]
    assert message in refused(["ingest", *given, "--out", tmp_path / "out.h5"], tmp_path)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("rate = 1e308", "rate must be at most 10000, not 1e+308; valid: >= 1 and"),
        ("rate = inf", "rate must be a finite number"),
        ("rate = 0.001", "rate must be at least 1"),
        ("rate = true", "rate must be a number, not True"),
    ],
)
def test_a_layout_file_rate_must_be_a_sampling_rate(recordings, tmp_path, text, message):
    layout = tmp_path / "layout.toml"
    layout.write_text(text + "\n")
    args = ["ingest", "kinect", recordings / "k.csv", "--layout", layout]
    assert message in refused([*args, "--out", tmp_path / "out.h5"], tmp_path)


def _ninapro(path: Path, repetition: np.ndarray) -> Path:
    rng = np.random.default_rng(0)
    n = len(repetition)
    stimulus = np.where(np.arange(n) % 200 < 100, 0, 13)
    emg = rng.normal(0, 10, (n, 16))
    scipy.io.savemat(
        path, {"emg": emg, "restimulus": stimulus[:, None], "rerepetition": repetition[:, None]}
    )
    return path


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (np.nan, "'rerepetition' row 5 is nan; it must be a whole number from 0 to 1000"),
        (-1.0, "'rerepetition' row 5 is -1"),
        (2.5, "'rerepetition' row 5 is 2.5"),
        (1e300, "'rerepetition' row 5 is 1e+300"),
    ],
)
def test_ninapro_repetitions_must_be_whole_numbers(tmp_path, value, message):
    repetition = np.ones(800)
    repetition[4] = value
    path = _ninapro(tmp_path / "S1_E2_A1.mat", repetition)
    assert message in refused(["ingest", "ninapro", path, "--out", tmp_path / "out.h5"], tmp_path)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["{f}", "{f}"], "S1_E2_A1.mat: the NinaPro file is given twice"),
        (["{f}", "--window", "0"], "window (EMG samples) must be at least 2"),
        (["{f}", "--step", "-1"], "window step (EMG samples) must be at least 1"),
    ],
)
def test_ninapro_refuses_a_file_twice_and_nonsense_windows(tmp_path, args, message):
    path = _ninapro(tmp_path / "S1_E2_A1.mat", np.ones(800))
    given = [a.replace("{f}", str(path)) for a in args]
    assert message in refused(["ingest", "ninapro", *given, "--out", tmp_path / "out.h5"], tmp_path)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["kinect", "--duration", "3000"], "at most 300 s, not 3000: the session's reference is"),
        (["kinect", "--timeout", "-1"], "stream timeout (s) must be greater than 0, not -1"),
        (["kinect", "--timeout", "nan"], "stream timeout (s) must be a finite number, not nan"),
        (["kinect", "--stall", "0"], "stall (s) must be greater than 0"),
        (["kinect", "--channels", "0"], "channel count must be at least 1"),
        (["mirror", "--duration", "inf"], "duration (s) must be a finite number, not inf"),
        (["mirror", "--timeout", "-1"], "stream timeout (s) must be greater than 0"),
    ],
)
def test_live_bounds_its_duration_and_timeouts(tmp_path, args, message):
    models = ["--gp", tmp_path / "gp.h5"] if args[0] == "kinect" else ["--emg", tmp_path / "e.h5"]
    line = refused(["live", *args, *models, "--out", tmp_path / "out.h5"], tmp_path)
    assert message in line


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--wait", "-1"], "wait for consumers (s) must be greater than 0"),
        (["--linger", "nan"], "linger (s) must be a finite number"),
        (["--duration", "-2"], "duration (s) must be greater than 0"),
    ],
)
def test_replay_refuses_nonsense_times(recordings, tmp_path, option, message):
    assert message in refused(["replay", recordings / "k.csv", "--as-lsl", *option], tmp_path)


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["trajectory", "infinity", "--swivel-rate", "nan"], "swivel rate (rad/s) must be a fin"),
        (["trajectory", "infinity", "--swivel-rate", "-1"], "swivel rate (rad/s) must be greater"),
        (["synth", "myo", "--sessions", "100000"], "the sessions must be at most 100"),
        (["synth", "myo", "--repetitions", "1000"], "the repetitions must be at most 100"),
    ],
)
def test_generators_refuse_nonsense(tmp_path, args, message):
    assert message in refused([*args, "--out", tmp_path / "out.h5"], tmp_path)


@pytest.mark.parametrize(
    ("option", "message"),
    [
        (["--std-max", "-1"], "GP swivel std bound (rad) must be greater than 0"),
        (["--std-max", "nan"], "GP swivel std bound (rad) must be a finite number"),
        (["--swivel-rate", "0"], "swivel rate (rad/s) must be greater than 0"),
    ],
)
def test_ik_refuses_nonsense_bounds(tmp_path, option, message):
    targets = tmp_path / "t.csv"
    targets.write_text("t,wx,wy,wz,alpha,beta,gamma,psi\n0,0.3,0.2,0.1,0,0,0,0.5\n")
    assert message in refused(["ik", targets, *option, "--out", tmp_path / "out.h5"], tmp_path)


def test_tune_discomfort_refuses_negative_points(recordings, tmp_path):
    swivel = tmp_path / "k.h5"
    args = ["ingest", "kinect", recordings / "k.csv", "--split", "0.5,0.2", "--out", swivel]
    assert run([str(a) for a in args]) == 0
    line = refused(
        ["tune-discomfort", swivel, "--points", "-1", "--out", tmp_path / "out.h5"], tmp_path
    )
    assert "training targets must be at least 1, not -1" in line


@pytest.mark.parametrize(("command", "what"), [("evaluate", "trial"), ("eval-hik", "motion")])
def test_an_input_file_given_twice_is_refused(tmp_path, command, what):
    given = tmp_path / "t.h5"
    given.write_bytes(b"refused before it is read")
    (tmp_path / "link.h5").symlink_to(given)
    models = ["--gp", "gp.h5", "--discomfort", "dis.h5"] if command == "eval-hik" else []
    line = refused([command, given, tmp_path / "link.h5", *models], tmp_path)
    assert line.endswith(f"link.h5: the {what} is given twice (as {given}); give each once")
