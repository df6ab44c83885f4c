"""A command's outputs are one unit (issue 31): held until the command ends and committed
together, or not at all; two outputs at one file, or an output that is or holds an input, are
refused before any work; nothing is written outside the paths given; a synthetic generator
replaces only what it can prove it wrote; a folder is replaced only when its manifest lists
exactly what it holds; odd output paths (``.``, links, loops) are one line."""

import errno
import json
import os
import shutil
import subprocess
from pathlib import Path

import h5py
import pytest

from marsecli.io.outputs import (
    MANIFEST,
    OutputError,
    atomic_dir,
    atomic_path,
    claim_outputs,
    command_scope,
)
from marsecli.io.sweeptable import SweepTable
from tests.cli.test_cli import assert_one_line_error, marse

TARGETS = "t,wx,wy,wz,alpha,beta,gamma,psi\n0,0.3,0.15,0.35,3.1416,0.087,0.087,-0.17\n"
JOINTS = "t,q1,q2,q3,q4,q5,q6,q7\n0,0.5,0.5,0,1,0,0,0\n1,0.5,0.6,0,1,0,0,0\n"
SYNTH_MYO = ("synth", "myo", "--repetitions", "1", "--out")


def _names(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*"))


def test_in_a_command_writes_are_held_and_dropped_when_it_fails(tmp_path):
    a, b = tmp_path / "a.txt", tmp_path / "sub" / "b.txt"
    a.write_text("old")
    with pytest.raises(RuntimeError), command_scope():
        with atomic_path(a) as tmp:
            tmp.write_text("new")
        assert a.read_text() == "old"  # held until the command ends
        raise RuntimeError("the command fails after its first output")
    assert a.read_text() == "old" and _names(tmp_path) == ["a.txt"]
    with command_scope():
        for path, text in ((a, "new"), (b, "b")):
            with atomic_path(path) as tmp:
                tmp.write_text(text)
        assert a.read_text() == "old" and not b.exists()
    assert (a.read_text(), b.read_text()) == ("new", "b")
    with command_scope():
        with atomic_path(a, now=True) as tmp:  # one that must land at once says so
            tmp.write_text("now")
        assert a.read_text() == "now"
    assert _names(tmp_path) == ["a.txt", "sub", "sub/b.txt"]


def test_a_failing_side_output_leaves_the_main_output_as_it_was(tmp_path):
    targets, joints = tmp_path / "t.csv", tmp_path / "j.csv"
    targets.write_text(TARGETS)
    joints.write_text("old")
    result = marse("ik", targets, "--out", joints, "--result", "/dev/null")
    assert_one_line_error(result, "/dev/null: is not a regular file")
    assert joints.read_text() == "old"


def test_a_command_that_fails_after_writing_commits_nothing(tmp_path):
    trial, out = tmp_path / "t.h5", tmp_path / "e.json"
    simulate = ["simulate", "--trajectory", "elbow-flexion", "--controller", "smc"]
    assert marse(*simulate, "--duration", "0.05", "--out", trial).returncode == 0
    with h5py.File(trial, "a") as h5:  # a trial that evaluates, then fails to be printed
        attrs = json.loads(h5.attrs["attrs"])
        h5.attrs["attrs"] = json.dumps({**attrs, "controller": "bogus"})
    out.write_text("old")
    assert_one_line_error(marse("evaluate", trial, "--out", out), "unknown controller 'bogus'")
    assert out.read_text() == "old" and _names(tmp_path) == ["e.json", "t.h5"]


def test_two_outputs_at_one_file_are_refused_before_any_work(tmp_path):
    model, windows = tmp_path / "m.h5", tmp_path / "emg.h5"
    model.write_bytes(b"the model")
    windows.write_bytes(b"not read: refused before")
    result = marse("train-emg", windows, "--out", model, "--result", model)
    assert_one_line_error(result, "m.h5: is given for two outputs of this command")
    link, hard = tmp_path / "link.json", tmp_path / "hard.json"
    link.symlink_to(model)
    os.link(model, hard)
    for other in (link, hard):
        result = marse("train-emg", windows, "--out", model, "--result", other)
        assert_one_line_error(result, f"is also {model}, another output of this command")
    assert model.read_bytes() == b"the model"
    a = tmp_path / "a.txt"
    with pytest.raises(OutputError, match="is given for two outputs"), command_scope():
        for text in ("one", "two"):  # the same file written twice by one command
            with atomic_path(a) as tmp:
                tmp.write_text(text)
    with pytest.raises(OutputError, match="overlaps"):
        claim_outputs([tmp_path / "d" / "x.csv"], folders=[tmp_path / "d"])
    with pytest.raises(OutputError, match="is also an input"):  # a library caller's too
        claim_outputs([hard], inputs=[windows, model])
    assert not a.exists() and not (tmp_path / "d").exists()


def _sweep_table(path: Path) -> None:
    row = {"task": "smc/elbow-flexion/none/0", "controller": "smc", "trajectory": "elbow-flexion"}
    row.update(subject="none", error="", seed=0, violation_steps=0, mean_rms_rad=1e-3)
    row.update(chattering_index=0.1, elapsed_s=0.1, rms_rad=[1e-3] * 7)
    row.update(interventions=0, stop_s=float("nan"))
    SweepTable([row], {"grid": {}, "config_text": "", "config_hash": "", "depends": {}}).write(path)


def test_report_neither_deletes_its_input_nor_writes_beside_it(tmp_path):
    table, report = tmp_path / "T.h5", tmp_path / "rep"
    _sweep_table(table)
    assert marse("report", "--sweep", table, "--out", report).returncode == 0
    assert (report / "sweep.png").is_file() and _names(tmp_path) == ["T.h5", *_names_in(report)]
    inside = report / "sw.h5"
    shutil.copy(table, inside)
    result = marse("report", "--sweep", inside, "--out", report)
    assert_one_line_error(result, f"rep: holds an input of this command ({inside})")
    assert inside.is_file() and (report / "index.html").is_file()


def _names_in(folder: Path) -> list[str]:
    return [folder.name, *(f"{folder.name}/{name}" for name in _names(folder))]


def test_a_sweep_whose_plot_is_an_input_is_refused_before_any_task(tmp_path):
    config, table = tmp_path / "T.png", tmp_path / "T.h5"
    config.write_text("")  # an empty trial config, where the sweep would draw its box plot
    grid = ["--controllers", "smc", "--trajectories", "elbow-flexion", "--subjects", "none"]
    result = marse(
        "sweep", *grid, "--seeds", "0", "--duration", "0.05", "--scheduler", "none",
        "--out", table, "--config", config,
    )  # fmt: skip
    assert_one_line_error(result, "T.png: is also an input of this command")
    assert _names(tmp_path) == ["T.png"] and config.read_text() == ""


def test_synth_never_replaces_a_file_it_did_not_write(tmp_path):
    synth = ("synth", "kinect", "--duration", "1", "--out")
    real = tmp_path / "subject-1_reaching.csv"
    real.write_text("a real recording\n")
    os.utime(real, (1_000_000, 1_000_000))  # older than anything, as cp -p or tar -x leave it
    result = marse(*synth, real)
    assert_one_line_error(result, f"{real}: marse did not write this file")
    assert "move it away or give another --out" in result.stderr
    assert real.read_text() == "a real recording\n" and _names(tmp_path) == [real.name]
    own = tmp_path / "k.csv"
    assert marse(*synth, own).returncode == 0
    assert marse(*synth, own, "--seed", "2").returncode == 0  # its own: replaced
    own.write_text(own.read_text() + "edited by hand\n")
    assert_one_line_error(marse(*synth, own, "--seed", "3"), f"{own}: marse did not write")
    mine = tmp_path / "o.truth.h5"
    mine.write_text("the user's")
    result = marse(*synth, tmp_path / "o.csv")
    assert_one_line_error(result, f"{mine}: marse did not write this file")
    assert mine.read_text() == "the user's" and not (tmp_path / "o.csv").exists()


def test_a_folder_is_replaced_only_when_its_manifest_lists_exactly_what_it_holds(tmp_path):
    folder = tmp_path / "out"
    with atomic_dir(folder) as tmp:
        (tmp / "a.txt").write_text("a")
    for extra, add, remove in (
        ("notes.txt", lambda p: p.write_text("the user's"), Path.unlink),
        ("patient/", Path.mkdir, Path.rmdir),
    ):
        add(folder / extra)
        with pytest.raises(OutputError, match=f"it holds {extra}, which its"):
            with atomic_dir(folder):
                pass
        remove(folder / extra)
    (folder / "a.txt").write_text("edited")
    with pytest.raises(OutputError, match=r"its a\.txt changed since marse wrote it"):
        with atomic_dir(folder):
            pass
    assert (folder / "a.txt").read_text() == "edited"
    other = tmp_path / "other"
    other.mkdir()
    (other / "x.csv").write_text("the user's")
    (other / MANIFEST).write_text("not json")
    with pytest.raises(OutputError, match="a folder that marse did not write"):
        with atomic_dir(other):
            pass
    (other / MANIFEST).write_text("[" * 100_000 + "]" * 100_000)  # JSON nested without end
    with pytest.raises(OutputError, match="a folder that marse did not write"):
        with atomic_dir(other):
            pass
    (other / MANIFEST).write_text(json.dumps({"written_by": "marse", "files": ["x.csv"]}))
    with pytest.raises(OutputError, match="a folder that marse did not write"):
        with atomic_dir(other):
            pass
    assert (other / "x.csv").read_text() == "the user's"
    session = tmp_path / "myo"
    assert marse(*SYNTH_MYO, session).returncode == 0
    (session / "notes.txt").write_text("the user's")
    assert_one_line_error(marse(*SYNTH_MYO, session), "it holds notes.txt")
    assert (session / "notes.txt").read_text() == "the user's"


def test_the_current_folder_as_a_folder_output_is_one_line(tmp_path):
    session = tmp_path / "myo"
    assert marse(*SYNTH_MYO, session).returncode == 0
    before = _names(session)
    for out in ("../myo/.", ".", "../myo/", "./"):
        result = marse(*SYNTH_MYO, out, cwd=session)
        assert_one_line_error(result, "is the current folder or holds it")
    assert _names(session) == before and _names(tmp_path) == _names_in(session)


def test_links_as_outputs_make_no_folder_elsewhere_and_a_loop_is_one_line(tmp_path):
    joints = tmp_path / "q.csv"
    joints.write_text(JOINTS)
    dangling, folder_link = tmp_path / "d.csv", tmp_path / "dd"
    dangling.symlink_to(tmp_path / "far" / "away" / "x.csv")
    folder_link.symlink_to(tmp_path / "far")
    assert_one_line_error(marse("fk", joints, "--out", dangling), "d.csv: a symbolic link to")
    for out in (folder_link / "x.csv", folder_link / "sub" / "x.csv"):
        assert_one_line_error(marse("fk", joints, "--out", out), "marse makes no folder")
    assert_one_line_error(marse(*SYNTH_MYO, folder_link / "s"), "marse makes no folder")
    assert not (tmp_path / "far").exists()
    loop = tmp_path / "loop"
    loop.symlink_to(loop)
    assert_one_line_error(marse("fk", joints, "--out", loop), "loop: a symbolic link loop")
    assert_one_line_error(marse("fk", joints, "--out", loop / "x.csv"), "loop/x.csv")
    assert_one_line_error(marse(*SYNTH_MYO, loop), "loop: a symbolic link loop")
    assert_one_line_error(marse(*SYNTH_MYO, loop / "s"), "a symbolic link loop")
    assert _names(tmp_path) == ["d.csv", "dd", "loop", "q.csv"]


def test_a_dead_units_folder_swap_is_completed_from_the_journal_beside_any_target(tmp_path):
    """A run died during the renames of its unit (a folder and a file, in two folders): the
    journal beside the file names the folder's swap too, and the next write completes both."""
    folder, result = tmp_path / "rep", tmp_path / "json" / "r.json"
    with atomic_dir(folder) as tmp:
        (tmp / "a.txt").write_text("old")
    result.parent.mkdir()
    dead = 999_999
    new_folder = tmp_path / f".rep.marse-{dead}-0000.part"
    new_folder.mkdir()
    (new_folder / "a.txt").write_text("new")
    new_result = result.with_name(f".r.json.marse-{dead}-0000.part")
    new_result.write_text("new")
    old = tmp_path / f".rep.marse-{dead}-0001.old"
    entries = [[str(new_folder), str(folder), str(old)], [str(new_result), str(result)]]
    result.with_name(f".r.json.marse-{dead}-0002.unit").write_text(json.dumps(entries))
    with atomic_path(result) as tmp:
        assert (folder / "a.txt").read_text() == "new"  # the dead unit, completed first
        tmp.write_text("newer")
    assert result.read_text() == "newer"
    assert _names(tmp_path) == ["json", "json/r.json", "rep", "rep/a.txt"]


def test_synth_remove_deletes_only_what_marse_can_prove_it_synthesised(tmp_path):
    made, edited = tmp_path / "a.csv", tmp_path / "b.csv"
    for path in (made, edited):
        assert marse("synth", "kinect", "--duration", "1", "--out", path).returncode == 0
    with edited.open("a") as out:
        out.write("\n")
    session, own = tmp_path / "myo", tmp_path / "own"
    assert marse(*SYNTH_MYO, session).returncode == 0
    with atomic_dir(own) as tmp:  # marse's folder, but no synthetic ground truth in it
        (tmp / "emg.csv").write_text("a recorded session")
    result = marse("synth", "remove", made, edited, session, own)
    assert result.returncode == 0, result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.csv", "b.truth.h5", "own"]
    assert f"kept: {edited} (its content is not the one b.truth.h5 records)" in result.stdout
    assert f"kept: {own} (it holds no synthetic ground truth" in result.stdout


@pytest.mark.timeout(60)
def test_outputs_in_one_folder_reached_by_two_paths_commit(tmp_path):
    (tmp_path / "here").symlink_to(tmp_path)  # the commit locked the folder twice: a hang
    with command_scope():
        for path in (tmp_path / "a.txt", tmp_path / "here" / "b.txt"):
            with atomic_path(path) as tmp:
                tmp.write_text(path.name)
    assert (tmp_path / "a.txt").read_text() + (tmp_path / "b.txt").read_text() == "a.txtb.txt"


def test_the_folders_made_for_outputs_not_committed_are_removed(tmp_path):
    with pytest.raises(RuntimeError), command_scope():
        with atomic_path(tmp_path / "n1" / "n2" / "a.txt") as tmp:
            tmp.write_text("new")
        raise RuntimeError("the command fails after its output")
    with pytest.raises(OutputError, match="name is too long"), command_scope():
        with atomic_path(tmp_path / "deep" / ("a" * 300) / "x.csv") as tmp:
            tmp.write_text("never")
    assert _names(tmp_path) == []


@pytest.mark.parametrize("out", [".", "/", ".."])
def test_an_output_named_after_a_folder_is_one_line_before_its_side_outputs(tmp_path, out):
    sweep = ["sweep", "--scheduler", "none", "--seeds", "0", "--out", out]
    for args in (["synth", "kinect", "--out", out], sweep):  # the truth file, the plot
        assert_one_line_error(marse(*args, cwd=tmp_path), f"{out}: is a folder; give a file name")
    assert _names(tmp_path) == []


def test_a_write_that_fails_inside_a_folder_output_names_the_users_folder(tmp_path):
    folder = tmp_path / "d"
    with pytest.raises(OutputError) as refused, command_scope(), atomic_dir(folder) as building:
        with atomic_path(building / "x.h5") as tmp:
            raise OSError(errno.ENOSPC, "No space left on device", str(tmp))  # a full disk
    assert str(refused.value) == f"{folder / 'x.h5'}: cannot write: no space left on the device"
    assert _names(tmp_path) == []


def test_two_new_outputs_in_one_folder_reached_by_a_bind_mount_are_refused(tmp_path):
    if os.geteuid() != 0:
        pytest.skip("a bind mount needs root")
    one, two = tmp_path / "one", tmp_path / "two"
    one.mkdir()
    two.mkdir()
    subprocess.run(["mount", "--bind", one, two], check=True)
    try:  # two paths, two resolved names, no file yet: only the folder tells they are one
        with pytest.raises(OutputError, match=r"is also .*, another output"):
            claim_outputs([one / "m.h5", two / "m.h5"])
    finally:
        subprocess.run(["umount", two], check=True)
