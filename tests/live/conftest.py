"""What the live tests share (the command line in this process is
:func:`tests.cli.test_cli.marse`): stream names of this run only, and ``marse`` in a process of
its own with a timeout (a hang fails the test): ``marse replay`` always (in this process its
thread would wait on the interpreter lock the live loop holds while it spins), the live loop
where a test proves the commands end to end."""

import os
import subprocess
import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path

#: Seconds any one command may take: the machine is shared.
TIMEOUT = 600
#: Seconds a live loop in this process waits for the replay's streams (``--timeout``): the
#: replay's process is still importing marse when the loop starts.
WAIT_FOR_REPLAY = 120


def wearer_toml(arm, path: Path) -> Path:
    """An identified wearer's TOML (``marse identify``'s layout): subject-1's true segments."""
    import tomli_w

    from marsecli.human.anthropometry import subject_by_name
    from marsecli.human.wearer_model import segment_table
    from marsecli.robot.identify import SEGMENT_NAMES, WEARER_JOINTS
    from marsecli.sim.wearer import wearer_inertias

    truth = wearer_inertias(arm, subject_by_name("subject-1", 0))
    tables = {n: segment_table(truth[j]) for n, j in zip(SEGMENT_NAMES, WEARER_JOINTS, strict=True)}
    path.write_text(tomli_w.dumps(tables))
    return path


def assert_refused_at_the_streams(result: subprocess.CompletedProcess, fragment: str) -> None:
    """A live command refused once it waited for its streams: exit status 1, one ``error:``
    line with ``fragment`` after the operator's countdown (``hold the … pose in 3…``), nothing
    else, no traceback."""
    assert result.returncode == 1, result.stderr
    *told, last = result.stderr.strip().splitlines()
    assert len(told) == 1 and told[0].startswith("hold the "), result.stderr
    assert last.startswith("error: ") and fragment in last
    assert "Traceback" not in result.stderr


def name(tag: str) -> str:
    """A stream name (or name prefix) of this test run only."""
    return f"t{os.getpid()}-{tag}"


def marse_process(*args) -> subprocess.CompletedProcess:
    """``marse ARGS`` in a process of its own."""
    return subprocess.run(
        [sys.executable, "-m", "marsecli", *map(str, args)],
        capture_output=True,
        text=True,
        timeout=TIMEOUT,
        check=False,
    )


@contextmanager
def replay_process(*args) -> Iterator[Callable[[], subprocess.CompletedProcess]]:
    """``marse replay ARGS --as-lsl`` in a process of its own while the block runs; the block
    gets the call that waits for it to end."""
    replay = subprocess.Popen(
        [sys.executable, "-m", "marsecli", "replay", *map(str, args), "--as-lsl"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )

    def finish() -> subprocess.CompletedProcess:
        out, err = replay.communicate(timeout=TIMEOUT)
        return subprocess.CompletedProcess(replay.args, replay.returncode, out, err)

    try:
        yield finish
    finally:
        replay.kill()
        replay.communicate()
