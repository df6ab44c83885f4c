"""The output and input layers (issue 22): an output is never an input, nothing marse did not
write is replaced, special files are never replaced or read, units commit together, what dead
runs left is completed or cleaned, modes follow the umask, and system errors are one line."""

import json
import os
import resource
import subprocess
import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from marsecli.errors import InputError, SchemaError
from marsecli.io.artifacts import Artifact, read_artifact, write_artifact
from marsecli.io.inputs import open_hdf5, read_text
from marsecli.io.outputs import (
    MANIFEST,
    OutputError,
    atomic_dir,
    atomic_files,
    atomic_path,
    command_scope,
    note_input,
)
from tests.cli.test_cli import marse

MARSE = [sys.executable, "-m", "marsecli"]
JOINTS = "t,q1,q2,q3,q4,q5,q6,q7\n0,0.5,0.5,0,1,0,0,0\n1,0.5,0.6,0,1,0,0,0\n"


def marse_process(*args, preexec_fn) -> subprocess.CompletedProcess:
    """`marse ARGS` in a new process set up by ``preexec_fn`` (a umask, a resource limit)."""
    return subprocess.run(
        [*MARSE, *map(str, args)], capture_output=True, text=True, preexec_fn=preexec_fn
    )


def one_error_line(result) -> str:
    assert result.returncode == 1, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), result.stderr
    return lines[0]


def test_an_output_that_is_an_input_is_refused(tmp_path):
    joints = tmp_path / "q.csv"
    joints.write_text(JOINTS)
    before = joints.read_bytes()
    assert "is also an input" in one_error_line(marse("fk", joints, "--out", joints))
    os.link(joints, tmp_path / "same.csv")  # another name of the same file
    assert "is also an input" in one_error_line(marse("fk", joints, "--out", tmp_path / "same.csv"))
    assert joints.read_bytes() == before


def test_folders_marse_did_not_write_are_never_emptied(tmp_path):
    folder = tmp_path / "d"
    folder.mkdir()
    (folder / "p.txt").write_text("keep me")
    with pytest.raises(OutputError, match=r"d: a folder that marse did not write"):
        with atomic_dir(folder) as tmp:
            (tmp / "a.txt").write_text("new")
    assert (folder / "p.txt").read_text() == "keep me"
    empty = tmp_path / "e"
    empty.mkdir()
    for content in ("one", "two"):  # new, then marse's own: replaced whole
        with atomic_dir(empty) as tmp:
            (tmp / "a.txt").write_text(content)
        assert (empty / "a.txt").read_text() == content
        assert list(json.loads((empty / MANIFEST).read_text())["files"]) == ["a.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d", "e"]


def test_a_folder_holding_an_input_is_refused(tmp_path):
    folder = tmp_path / "reports"
    with atomic_dir(folder) as tmp:
        (tmp / "trial.h5").write_text("x")
    with command_scope():
        note_input(folder / "trial.h5")
        with pytest.raises(OutputError, match="holds an input of this command"):
            with atomic_dir(folder):
                pass
    assert (folder / "trial.h5").exists()


def test_special_files_are_never_replaced_and_links_are_written_through(tmp_path):
    with pytest.raises(OutputError, match="not a regular file"):
        with atomic_path(Path("/dev/null")) as tmp:
            tmp.write_text("x")
    assert Path("/dev/null").is_char_device()
    fifo = tmp_path / "pipe"
    os.mkfifo(fifo)
    with pytest.raises(OutputError, match="not a regular file"):
        with atomic_path(fifo) as tmp:
            tmp.write_text("x")
    target, link = tmp_path / "target.csv", tmp_path / "link.csv"
    target.write_text("old")
    link.symlink_to(target)
    with atomic_path(link) as tmp:
        tmp.write_text("new")
    assert link.is_symlink() and target.read_text() == "new"


def test_special_and_hostile_inputs_are_refused(tmp_path):
    fifo = tmp_path / "in.csv"
    os.mkfifo(fifo)
    with pytest.raises(InputError, match="not a regular file"):
        read_text(fifo)  # would block forever if opened
    zero = tmp_path / "zero.csv"
    zero.symlink_to("/dev/zero")
    with pytest.raises(InputError, match="not a regular file"):
        read_text(zero)
    long_line = tmp_path / "long.csv"
    long_line.write_text("a,b\n" + "1," * 600_000 + "\n")
    with pytest.raises(InputError, match=r"long.csv:2: a line of \d+ characters is longer"):
        read_text(long_line)
    outside = tmp_path / "outside.h5"
    with h5py.File(outside, "w") as h5:
        h5.create_dataset("psi", shape=(10,), dtype="f8", external=[("/etc/passwd", 0, 80)])
    with pytest.raises(InputError, match="keeps its data outside the file"):
        open_hdf5(outside)
    linked = tmp_path / "linked.h5"
    with h5py.File(linked, "w") as h5:
        h5["psi"] = h5py.ExternalLink(str(outside), "psi")
    with pytest.raises(InputError, match="a link to data outside the file"):
        open_hdf5(linked)
    huge = tmp_path / "huge.h5"
    with h5py.File(huge, "w") as h5:
        h5.create_dataset("psi", shape=(2_000_000_000,), dtype="f8", chunks=(1000,))
    assert huge.stat().st_size < 20_000
    with pytest.raises(InputError, match="declares 15259 MiB"):
        open_hdf5(huge)


def test_a_unit_commits_together_and_a_dead_runs_half_is_completed(tmp_path):
    a, b = tmp_path / "k.csv", tmp_path / "k.truth.h5"
    with atomic_files({"a": a, "b": b}) as tmp:
        tmp["a"].write_text("a1")
        tmp["b"].write_text("b1")
    with pytest.raises(RuntimeError), atomic_files({"a": a, "b": b}) as tmp:
        tmp["a"].write_text("a2")
        raise RuntimeError("the run fails after one of its files")
    assert (a.read_text(), b.read_text()) == ("a1", "b1")
    # A run (pid 999999, long gone) died after renaming its first file: its journal remains.
    dead = 999_999
    part_b = tmp_path / f".k.truth.h5.marse-{dead}-0000.part"
    part_b.write_text("b3")
    a.write_text("a3")
    journal = tmp_path / f".k.csv.marse-{dead}-0000.unit"
    journal.write_text(json.dumps([[str(tmp_path / "gone"), str(a)], [str(part_b), str(b)]]))
    stale = tmp_path / f".k.csv.marse-{dead}-1111.part"
    stale.write_text("half")
    with atomic_path(a) as tmp:
        tmp.write_text("a4")
    assert (a.read_text(), b.read_text()) == ("a4", "b3")  # the dead unit was completed first
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.csv", "k.truth.h5"]


def test_a_swap_that_died_between_its_renames_is_put_back(tmp_path):
    folder = tmp_path / "out"
    with atomic_dir(folder) as tmp:
        (tmp / "a.txt").write_text("old")
    old = tmp_path / ".out.marse-999999-0000.old"
    old.mkdir()
    os.replace(folder, old / "out")  # killed right here: no folder at the output path
    (tmp_path / ".out.marse-999999-0000.part").mkdir()
    with atomic_dir(folder) as tmp:
        assert (folder / "a.txt").read_text() == "old"  # restored before the new run
        (tmp / "a.txt").write_text("new")
    assert (folder / "a.txt").read_text() == "new"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_modes_follow_the_umask_and_are_kept(tmp_path):
    joints = tmp_path / "q.csv"
    joints.write_text(JOINTS)
    out = tmp_path / "t.csv"
    assert (
        marse_process("fk", joints, "--out", out, preexec_fn=lambda: os.umask(0o027)).returncode
        == 0
    )
    assert out.stat().st_mode & 0o777 == 0o640
    out.chmod(0o604)
    assert marse("fk", joints, "--out", out).returncode == 0
    assert out.stat().st_mode & 0o777 == 0o604
    with atomic_dir(tmp_path / "d"):
        pass
    assert (tmp_path / "d").stat().st_mode & 0o777 == 0o777 & ~_umask()


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def test_a_file_size_limit_is_one_error_line_not_a_crash(tmp_path):
    recording = tmp_path / "k.csv"
    small = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))  # noqa: E731
    result = marse_process(
        "synth", "kinect", "--duration", "5", "--out", recording, preexec_fn=small
    )
    line = one_error_line(result)
    assert "k.csv: cannot write: the file is larger than this system's file-size limit" in line
    assert sorted(p.name for p in tmp_path.iterdir()) == []


def test_a_signal_in_a_finaliser_prints_no_traceback_and_still_stops_the_commit():
    """SIGINT that lands inside ``__del__`` (or a weakref callback) cannot propagate there:
    nothing is printed for it, and it is raised again before any commit."""
    script = (
        "import os, signal\n"
        "from marsecli.io.outputs import _raise_if_stopped, install_signal_handlers\n"
        "install_signal_handlers()\n"
        "class Finalised:\n"
        "    def __del__(self):\n"
        "        os.kill(os.getpid(), signal.SIGINT)\n"
        "Finalised()\n"
        "print('went on')\n"
        "try:\n"
        "    _raise_if_stopped()\n"
        "except KeyboardInterrupt:\n"
        "    print('raised again')\n"
    )
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert result.stderr == ""
    assert result.stdout.split() == ["went", "on", "raised", "again"]


def test_artifacts_round_trip_and_malformed_attributes_are_refused(tmp_path):
    path = tmp_path / "a.h5"
    write_artifact(path, Artifact("marse.test/1", {"x": np.arange(3.0)}, {"x": "m"}))
    assert read_artifact(path, "marse.test/1").data["x"].tolist() == [0.0, 1.0, 2.0]
    with h5py.File(path, "a") as h5:
        h5.attrs["attrs"] = "{not json"
    with pytest.raises(SchemaError, match="'attrs' attribute is not valid JSON"):
        read_artifact(path, "marse.test/1")


def test_an_artifact_made_for_another_arm_is_refused(tmp_path):
    trial = tmp_path / "a.h5"
    assert marse("simulate", "--trajectory", "elbow-flexion", "--controller", "smc",
                 "--duration", "0.05", "--out", trial).returncode == 0  # fmt: skip
    other = tmp_path / "other.toml"
    text = marse("model", "show", "--toml").stdout
    start = text.index("mass = [")
    other.write_text(text[:start] + text[start:].replace("3.4", "3.5", 1))
    line = one_error_line(marse("evaluate", trial, "--robot", other))
    assert "a.h5: made for the arm 'ETS-MARSE'" in line and "same --robot" in line
    assert marse("evaluate", trial).returncode == 0


def test_a_journal_naming_other_files_renames_and_removes_none(tmp_path):
    """A journal of a dead run that marse did not write (or copied from elsewhere) names files
    that are not its temporaries: they are neither renamed over the target nor removed."""
    mine, keep, out = tmp_path / "mine.txt", tmp_path / "keep", tmp_path / "out.txt"
    mine.write_text("mine")
    keep.mkdir()
    (keep / "notes.txt").write_text("notes")
    out.write_text("old")
    entries = [[str(mine), str(out), str(keep)]]
    (tmp_path / ".out.txt.marse-999999-0000.unit").write_text(json.dumps(entries))
    with atomic_path(out) as tmp:
        tmp.write_text("new")
    assert (mine.read_text(), (keep / "notes.txt").read_text(), out.read_text()) == (
        "mine",
        "notes",
        "new",
    )
