"""Kill test (issue 22): commands that write are killed by SIGKILL, SIGTERM and SIGINT at random
moments, inside the write too. Afterwards each output is the old one, intact (same SHA-256), or
the new one, complete (it reads back); a signal that stops a command ends it with one line and
exit status 143 or 130; and the next run leaves no temporary file behind."""

import hashlib
import random
import signal
import subprocess
import sys
import time
import zlib
from pathlib import Path
from xml.etree import ElementTree

import pytest

from marsecli.io.artifacts import read_artifact
from marsecli.io.outputs import MANIFEST
from marsecli.io.tables import read_joints
from marsecli.targets import read_targets

MARSE = [sys.executable, "-m", "marsecli"]
JOINTS = "t,q1,q2,q3,q4,q5,q6,q7\n" + "".join(
    f"{k / 100},0.5,{0.5 + k / 1000},0,1,0,0,0\n" for k in range(300)
)


TRIAL = ["simulate", "--trajectory", "elbow-flexion", "--controller", "smc", "--duration", "1"]


def _digest(path: Path) -> str:
    if path.is_dir():
        return hashlib.sha256(
            b"".join(
                p.name.encode() + p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()
            )
        ).hexdigest()
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _complete(kind: str, path: Path) -> None:
    """Raise unless ``path`` is a complete output of ``kind``."""
    if kind == "targets":
        read_targets(path)
    elif kind == "joints":
        read_joints(path)
    elif kind == "kinect":
        read_artifact(path.with_name(path.stem + ".truth.h5"), "marse.kinect-truth/1")
        assert path.read_text().count("\n") > 100
    elif kind == "swivel":
        read_artifact(path, "marse.kinect/1")
    elif kind == "session":
        assert (path / MANIFEST).is_file()
        read_artifact(path / "truth.h5", "marse.myo-truth/1")
    elif kind == "trial":
        read_artifact(path, "marse.trial/1")
    elif kind == "gp":
        read_artifact(path, "marse.swivel-gp/1")
    elif kind == "urdf":
        ElementTree.parse(path)


def _commands(root: Path) -> dict[str, tuple[str, list[str], Path]]:
    joints = root / "q.csv"
    joints.write_text(JOINTS)
    recording, swivel = root / "rec.csv", root / "rec.h5"
    subprocess.run([*MARSE, "synth", "kinect", "--duration", "8", "--out", recording], check=True)
    ingest = ["ingest", "kinect", recording, "--out", swivel, "--split", "0.5,0.2"]
    subprocess.run([*MARSE, *ingest], check=True, capture_output=True)
    return {
        "fk": ("targets", ["fk", str(joints), "--out", str(root / "t.csv")], root / "t.csv"),
        "synth-kinect": (
            "kinect",
            ["synth", "kinect", "--duration", "5", "--out", str(root / "k.csv")],
            root / "k.csv",
        ),
        "synth-myo": (
            "session",
            ["synth", "myo", "--repetitions", "1", "--out", str(root / "s")],
            root / "s",
        ),
        "ingest-kinect": (
            "swivel",
            ["ingest", "kinect", str(recording), "--out", str(root / "w.h5"), "--split", "none"],
            root / "w.h5",
        ),
        "simulate": ("trial", [*TRIAL, "--out", str(root / "t.h5")], root / "t.h5"),
        "train-gp": (
            "gp",
            [
                "train-gp",
                str(swivel),
                "--points",
                "30",
                "--initial",
                "5",
                "--out",
                str(root / "g.h5"),
            ],
            root / "g.h5",
        ),
        "export-urdf": (
            "urdf",
            ["model", "export-urdf", "--out", str(root / "m.urdf")],
            root / "m.urdf",
        ),
    }


def _leftovers(root: Path) -> list[str]:
    return sorted(p.name for p in root.iterdir() if ".marse-" in p.name)


def _kill_loop(tmp_path: Path, name: str, rounds: int, seed: int) -> None:
    kind, args, out = _commands(tmp_path)[name]
    started = time.monotonic()
    subprocess.run([*MARSE, *args], check=True, capture_output=True)
    runtime = time.monotonic() - started
    rng = random.Random(seed)
    signals = [signal.SIGKILL, signal.SIGTERM, signal.SIGINT]
    for k in range(rounds):
        old = _digest(out)
        sent = signals[k % 3]
        extra = ["--seed", str(k + 1)] if name.startswith("synth") else []
        process = subprocess.Popen(
            [*MARSE, *args, *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        time.sleep(rng.uniform(0.5, 1.0) * runtime)
        process.send_signal(sent)
        _, stderr = process.communicate(timeout=120)
        code = process.returncode
        if code == 0:
            _complete(kind, out)  # it finished before the signal: the new output, complete
        elif sent == signal.SIGKILL:
            assert code == -signal.SIGKILL
        else:
            assert code in (128 + sent, -sent), (code, stderr)  # -sent: killed before startup
            if code == 128 + sent:
                # One line, unless the signal came while the line itself was being written.
                lines = stderr.strip().splitlines()
                assert len(lines) <= 1 and all(x.startswith("error: stop") for x in lines), stderr
        # Either the old output, byte for byte, or a new one that reads back complete.
        assert _digest(out) == old or _complete(kind, out) is None
    subprocess.run([*MARSE, *args], check=True, capture_output=True)
    assert _leftovers(tmp_path) == []
    _complete(kind, out)


FAST = ["fk", "synth-kinect", "synth-myo", "ingest-kinect"]
EVERY = [*FAST, "simulate", "train-gp", "export-urdf"]


@pytest.mark.parametrize("name", FAST)
def test_killed_writes_leave_old_or_new_outputs(tmp_path, name):
    _kill_loop(tmp_path, name, rounds=3, seed=zlib.crc32(name.encode()))  # the same every run


@pytest.mark.slow
@pytest.mark.parametrize("name", EVERY)
def test_killed_writes_many_times(tmp_path, name):
    _kill_loop(tmp_path, name, rounds=15, seed=7)
