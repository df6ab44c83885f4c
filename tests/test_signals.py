"""Signals and system errors (issue 31): Ctrl-C or SIGTERM at any moment (while the command line
loads, inside a compiled call, in a commit, after it, after the command) gives one line and exit
130 or 143 with every output old or complete; a full disk, a file-size limit, a read-only file
system and an over-long name give one line naming the user's path, never a crash. The command
is stopped where the signal should land by the test points of :mod:`marsecli.testpoint`."""

import contextlib
import fcntl
import hashlib
import io
import os
import resource
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import typer

from marsecli.cli.app import handles_errors
from marsecli.io.artifacts import read_artifact
from marsecli.testpoint import VARIABLE

MARSE = [sys.executable, "-m", "marsecli"]
TRIAL = ["simulate", "--trajectory", "elbow-flexion", "--controller", "smc", "--duration", "0.05"]


def stopped_at(point: str, args: list, signum: int | None, stops: int = 1) -> subprocess.Popen:
    """Start ``marse ARGS`` paused at test point ``point``; at its ``stops``-th stop send it
    ``signum`` (None: none) and let it go on. The process, its output still to be read."""
    env = {**os.environ, VARIABLE: point}
    pipe = subprocess.PIPE
    process = subprocess.Popen(
        [*MARSE, *map(str, args)], env=env, stdout=pipe, stderr=pipe, text=True
    )
    for k in range(stops):
        _, status = os.waitpid(process.pid, os.WUNTRACED)
        assert os.WIFSTOPPED(status), f"marse ended ({status}) before reaching {point}"
        if k == stops - 1 and signum is not None:
            process.send_signal(signum)
        process.send_signal(signal.SIGCONT)
    return process


def _one_stop_line(process: subprocess.Popen, status: int) -> str:
    out, err = process.communicate(timeout=120)
    assert process.returncode == status, err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: stopped by "), err
    return out


def _digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_a_signal_while_the_command_line_loads_or_parses_is_one_line():
    """Loading: an import's traceback; parsing: typer turned Ctrl-C into a silent exit 130."""
    for point in ("loading", "parsing"):
        for signum, status in ((signal.SIGINT, 130), (signal.SIGTERM, 143)):
            _one_stop_line(stopped_at(point, [*TRIAL, "--help"], signum), status)


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_in_the_commit_waits_for_its_renames(tmp_path, signum, status):
    """Held while the unit's files are renamed (other threads may take the signal): both files
    are the new run's, never one old and one new."""
    out = tmp_path / "k.csv"
    synth = ["synth", "kinect", "--duration", "2", "--out", out]
    subprocess.run([*MARSE, *map(str, synth)], check=True, capture_output=True)
    old = (_digest(out), _digest(tmp_path / "k.truth.h5"))
    _one_stop_line(stopped_at("commit", [*synth, "--seed", "5"], signum), status)
    new = (_digest(out), _digest(tmp_path / "k.truth.h5"))
    assert new[0] != old[0] and new[1] != old[1]
    read_artifact(tmp_path / "k.truth.h5", "marse.kinect-truth/1")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["k.csv", "k.truth.h5"]


@pytest.mark.parametrize("point", ["committed", "finished"])
def test_ctrl_c_after_the_commit_is_one_line_and_the_output_complete(tmp_path, point):
    """The outputs are committed as the command ends, after its result is printed."""
    out = tmp_path / "t.h5"
    printed = _one_stop_line(stopped_at(point, [*TRIAL, "--out", out], signal.SIGINT), 130)
    read_artifact(out, "marse.trial/1")
    assert printed.startswith("out: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.h5"]


@pytest.mark.parametrize(("signum", "status"), [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_terminal_signal_to_a_local_sweep_and_its_workers_is_one_line(tmp_path, signum, status):
    """Ctrl-C in a terminal signals the command's whole process group: the Dask workers it
    spawned say nothing (each said its own 'stopped by' line), the command says the one."""
    pytest.importorskip("distributed")
    args = ["sweep", "--controllers", "smc-erl", "--trajectories", "elbow-flexion,rest"]
    args += ["--duration", "0.5", "--workers", "2", "--scheduler", "local"]
    process = subprocess.Popen(
        [*MARSE, *args, "--out", str(tmp_path / "s.h5")],
        env={**os.environ, VARIABLE: "sweep-row"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,  # a group of its own, as a terminal gives a command
    )
    _, stopped = os.waitpid(process.pid, os.WUNTRACED)
    assert os.WIFSTOPPED(stopped)  # at the first row: the workers are up
    os.killpg(process.pid, signum)
    process.send_signal(signal.SIGCONT)
    _one_stop_line(process, status)


def test_a_signal_reported_by_a_compiled_call_is_the_signal():
    """Numba's dispatcher reports a KeyboardInterrupt raised while it ran as a SystemError
    ('returned a result with an exception set') caused by it: one line and 130, as for Ctrl-C."""

    @handles_errors
    def compiled_call() -> None:
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise SystemError("<CPUDispatcher(f)> returned a result with an exception set") from exc

    @handles_errors
    def broken() -> None:
        raise SystemError("a real bug")

    err = io.StringIO()
    with contextlib.redirect_stderr(err), pytest.raises(typer.Exit) as stop:
        compiled_call()
    assert stop.value.exit_code == 130
    assert err.getvalue().startswith("error: stopped by SIGINT") and err.getvalue().count("\n") == 1
    with pytest.raises(SystemError, match="a real bug"):
        broken()


CUT_SHORT = """
import os, signal
import typer
from marsecli.cli.app import handles_errors
from marsecli.io.signals import install_signal_handlers
install_signal_handlers()
@handles_errors
def command():
    try:
        os.kill(os.getpid(), signal.SIGINT)
    except KeyboardInterrupt:
        pass  # what an extension's initialisation does with it
    raise ImportError("initialization failed")
try:
    command()
except typer.Exit as exc:
    raise SystemExit(exc.exit_code) from None
"""


def test_an_exception_after_a_signal_is_the_signal():
    """An extension module whose initialisation a Ctrl-C cut short raises ImportError
    ('initialization failed') without a trace of the signal: once one was received, the
    command still ends in its one line and 130."""
    result = subprocess.run([sys.executable, "-c", CUT_SHORT], capture_output=True, text=True)
    assert result.returncode == 130, result.stderr
    assert result.stderr.startswith("error: stopped by SIGINT") and result.stderr.count("\n") == 1


PROBE = """
import ctypes, os, signal, sys
from marsecli.cli import main
from marsecli.io.signals import install_signal_handlers
install_signal_handlers()
run = ctypes.pythonapi.PyRun_String  # how an extension runs Python code
run.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.py_object, ctypes.py_object]
run.restype = ctypes.py_object
scope = {"os": os, "signal": signal}
try:
    run(b"os.kill(os.getpid(), signal.SIGINT)", 257, scope, scope)
except KeyboardInterrupt:
    pass
sys.argv = ["marse", "--version"]
main()
"""


def test_an_interrupt_that_passed_through_an_extension_does_not_kill_the_exit(tmp_path):
    """Once a KeyboardInterrupt has passed through code an extension ran with PyRun_String, even
    one caught, Python's exit (``python -m``, the console script) kills the process by SIGINT:
    status -2 after the command's line. The command's own status stands."""
    (tmp_path / "probe.py").write_text(PROBE)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(tmp_path), *sys.path])}
    result = subprocess.run(
        [sys.executable, "-m", "probe"], capture_output=True, text=True, env=env, cwd=tmp_path
    )
    assert result.returncode == 0, (result.returncode, result.stderr)
    assert result.stdout.startswith("marse ") and result.stderr == ""


def _fails_in_one_line(args: list, shown: Path, reason: str, preexec_fn=None) -> None:
    result = subprocess.run(
        [*MARSE, *map(str, args)], capture_output=True, text=True, preexec_fn=preexec_fn
    )
    assert result.returncode == 1, (result.returncode, result.stderr[-2000:])
    assert result.stderr.strip() == f"error: {shown}: cannot write: {reason}", result.stderr


def test_a_file_size_limit_is_one_line_and_the_old_output_stays(tmp_path):
    """HDF5 meeting the limit used to print dozens of tracebacks from its deallocators, then
    crash the interpreter freeing the file (exit -11)."""
    out = tmp_path / "t.h5"
    out.write_bytes(b"the old output")
    limit = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (20_000, 20_000))  # noqa: E731
    reason = "the file is larger than this system's file-size limit"
    _fails_in_one_line([*TRIAL, "--out", out], out, reason, preexec_fn=limit)
    assert out.read_bytes() == b"the old output"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.h5"]
    tiny = lambda: resource.setrlimit(resource.RLIMIT_FSIZE, (1_000, 1_000))  # noqa: E731
    sweep = ["sweep", "--scheduler", "none", "--controllers", "smc", "--seeds", "0,1"]
    sweep += ["--trajectories", "elbow-flexion", "--duration", "0.05", "--out", tmp_path / "s.h5"]
    journal = tmp_path / "s.h5.journal"  # its rows are appended, not written whole
    _fails_in_one_line(sweep, journal, reason, preexec_fn=tiny)


def test_a_long_name_is_written_and_an_over_long_one_is_named_as_the_user_gave_it(tmp_path):
    """A name the file system takes is written, even where the temporary's suffix would not fit
    beside it (its temporaries are named by the name's digest); one it does not take is refused
    naming the user's file, never the hidden temporary one."""
    out = tmp_path / ("a" * 250 + ".h5")
    result = subprocess.run([*MARSE, *TRIAL, "--out", out], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    assert [p.name for p in tmp_path.iterdir()] == [out.name]
    result = subprocess.run(
        [*MARSE, *TRIAL, "--out", tmp_path / ("b" * 300 + ".h5")], capture_output=True, text=True
    )
    assert result.returncode == 1 and len(result.stderr.strip().splitlines()) == 1
    assert result.stderr.strip().endswith("cannot write: the name is too long for the file system")
    assert "b" * 300 in result.stderr and ".part" not in result.stderr
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


@contextlib.contextmanager
def _tmpfs(folder: Path, options: str):
    """A small tmpfs mounted at ``folder`` (root only), unmounted afterwards."""
    if os.geteuid() != 0:
        pytest.skip("mounting a file system needs root")
    folder.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", folder], check=True)
    try:
        yield folder
    finally:
        subprocess.run(["umount", folder], check=True)


def test_a_full_disk_is_one_line_and_the_old_output_stays(tmp_path):
    with _tmpfs(tmp_path / "disk", "size=32k") as disk:
        out = disk / "t.h5"
        out.write_bytes(b"the old output")
        _fails_in_one_line([*TRIAL, "--out", out], out, "no space left on the device")
        assert out.read_bytes() == b"the old output"
        assert [p.name for p in disk.iterdir()] == ["t.h5"]


def test_a_read_only_file_system_is_named_by_the_users_path(tmp_path):
    with _tmpfs(tmp_path / "disk", "size=64k") as disk:
        out = disk / "t.h5"
        out.write_bytes(b"the old output")
        subprocess.run(["mount", "-o", "remount,ro", disk], check=True)
        _fails_in_one_line([*TRIAL, "--out", out], out, "the file system is read-only")
        assert out.read_bytes() == b"the old output"


def test_a_mount_point_as_a_folder_output_is_one_line_and_leaves_nothing_beside(tmp_path):
    with _tmpfs(tmp_path / "disk", "size=64k") as disk:  # a folder that cannot be moved
        args = ["synth", "myo", "--repetitions", "1", "--out", disk]
        _fails_in_one_line(args, disk, "device or resource busy")
        assert [p.name for p in tmp_path.iterdir()] == ["disk"]  # no .old folder beside it


def _waits_for_a_lock(pid: int) -> bool:
    """Whether process ``pid`` is waiting for a file lock (a ``->`` line of /proc/locks)."""
    lines = Path("/proc/locks").read_text().splitlines()
    return any("->" in line and line.split("->")[1].split()[3] == str(pid) for line in lines)


def test_ctrl_c_while_another_run_holds_the_commit_lock_stops_in_one_line(tmp_path):
    out = tmp_path / "t.h5"
    out.write_bytes(b"the old output")
    held = os.open(tmp_path, os.O_RDONLY)
    fcntl.flock(held, fcntl.LOCK_EX)  # another run committing into this folder
    try:
        run = subprocess.Popen([*MARSE, *TRIAL, "--out", out], stderr=subprocess.PIPE, text=True)
        while not _waits_for_a_lock(run.pid):
            assert run.poll() is None, run.stderr.read()
            time.sleep(0.01)
        run.send_signal(signal.SIGINT)
        try:
            _, err = run.communicate(timeout=30)
        finally:
            run.kill()  # the signal used to wait for the lock, held like the renames
    finally:
        os.close(held)
    assert run.returncode == 130 and len(err.strip().splitlines()) == 1, err
    assert out.read_bytes() == b"the old output"
    assert [p.name for p in tmp_path.iterdir()] == [out.name]


def test_a_signal_ignored_when_marse_started_stays_ignored(tmp_path):
    """A background job of a script starts with SIGINT ignored: a Ctrl-C meant for the terminal
    must not stop it, even in its commit."""
    out = tmp_path / "t.h5"
    process = subprocess.Popen(
        [*MARSE, *TRIAL, "--out", out],
        env={**os.environ, VARIABLE: "commit"},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_IGN),
    )
    _, status = os.waitpid(process.pid, os.WUNTRACED)
    assert os.WIFSTOPPED(status)
    process.send_signal(signal.SIGINT)
    process.send_signal(signal.SIGCONT)
    _, err = process.communicate(timeout=120)
    assert process.returncode == 0, err
    read_artifact(out, "marse.trial/1")
