"""Every socket marse opens is on the loopback interface: the sockets of ``marse replay --as-lsl``
into ``marse live mirror``, ``marse view --serve``, and a sweep and a fault campaign on the
embedded Dask cluster, listed from /proc while each runs (every process of each command's tree),
none bound or connected on another address; the embedded cluster runs no code for a client
without the run's credentials and serves no page (nor reports distributed's Ctrl-C race); a
malformed scheduler address is refused before any work. All traffic here is to 127.0.0.1."""

import http.client
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.cli.test_cli import assert_one_line_error, marse
from tests.cli.test_sweep_cli import GRID
from tests.live.conftest import TIMEOUT, WAIT_FOR_REPLAY, name

# The live loop holds a core at real-time priority while it runs: beside no other live test.
pytestmark = pytest.mark.xdist_group("cores")

#: Seconds between two looks at a command's sockets.
_LOOK = 0.05
#: The kernel's socket tables (/proc/PID/net), for its network namespace.
_TABLES = ("tcp", "tcp6", "udp", "udp6")


def _address(field: str) -> tuple[str, int]:
    """The IP address and port of a /proc/net socket table's ``ADDR:PORT`` field."""
    ip, port = field.split(":")
    raw = bytes.fromhex(ip)
    order = -1 if sys.byteorder == "little" else 1  # the kernel prints host-order words
    words = b"".join(raw[k : k + 4][::order] for k in range(0, len(raw), 4))
    family = socket.AF_INET if len(raw) == 4 else socket.AF_INET6
    return socket.inet_ntop(family, words), int(port, 16)


def _tree(root: int) -> set[int]:
    """``root`` and every process descended from it (that is still running)."""
    tree, todo = set(), [root]
    while todo:
        pid = todo.pop()
        tree.add(pid)
        try:
            for thread in os.listdir(f"/proc/{pid}/task"):
                todo += map(int, Path(f"/proc/{pid}/task/{thread}/children").read_text().split())
        except OSError:  # it ended while it was read
            continue
    return tree


def _sockets(root: int) -> set[tuple[str, str, int, bool]]:
    """The IP sockets of ``root``'s process tree that have a local port: (protocol, address,
    port, listening)."""
    found = set()
    for pid in _tree(root):
        try:
            links = [os.readlink(f"/proc/{pid}/fd/{fd}") for fd in os.listdir(f"/proc/{pid}/fd")]
            tables = {p: Path(f"/proc/{pid}/net/{p}").read_text() for p in _TABLES}
        except OSError:  # the process ended (or an fd closed) while it was read
            continue
        inodes = {link[8:-1] for link in links if link.startswith("socket:[")}
        for protocol, table in tables.items():
            for row in table.splitlines()[1:]:
                fields = row.split()
                address, port = _address(fields[1])
                if fields[9] in inodes and port:
                    found.add(
                        (protocol, address, port, protocol[:3] == "tcp" and fields[3] == "0A")
                    )
    return found


def _loopback(address: str) -> bool:
    return address.startswith("127.") or address in ("::1", "::ffff:127.0.0.1")


def _watch(processes: list[subprocess.Popen]) -> set[tuple[str, str, int, bool]]:
    """Every socket the processes' trees had while the first of them ran (looked at every
    :data:`_LOOK` s until it ended)."""
    seen = set()
    first = processes[0]
    while first.poll() is None:
        for process in processes:
            seen |= _sockets(process.pid)
        time.sleep(_LOOK)
    return seen


def _assert_loopback(seen: set[tuple[str, str, int, bool]]) -> None:
    assert any(listening for *_, listening in seen), seen  # the command's servers were seen
    wide = sorted(s for s in seen if not _loopback(s[1]))
    assert not wide, f"sockets beyond the loopback interface: {wide}"


def _popen(*args) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "marsecli", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )


def _finish(process: subprocess.Popen) -> tuple[int, str]:
    try:
        _, err = process.communicate(timeout=TIMEOUT)
    finally:
        if process.poll() is None:
            process.kill()
            process.communicate()
    return process.returncode, err


@pytest.fixture(scope="module")
def mirror_files(tmp_path_factory) -> dict[str, Path]:
    """A Myo mirror session and a wrist classifier for it (trained briefly: only the sockets
    of the loop matter here)."""
    from marsecli.stages.emg import train
    from marsecli.stages.myo import ingest_myo, synth_myo

    root = tmp_path_factory.mktemp("sockets")
    subject = "subject-ch45"
    synth_myo(root / "train", subject=subject, script="emg-training", seed=0, repetitions=1)
    ingest_myo([root / "train"], root / "emg.h5")
    train(root / "emg.h5", root / "model.h5", iterations=10)
    synth_myo(root / "mirror", subject=subject, script="mirror", seed=6)
    return {"mirror": root / "mirror", "model": root / "model.h5"}


def test_replay_and_live_mirror_listen_on_loopback_only(mirror_files, tmp_path):
    """The replay's outlets (TCP data and UDP service servers, the multicast responder), the
    live loop's inlets, its resolver and time probes, and its own outlets."""
    names = ("--myo-upper", name("sock-upper"), "--myo-fore", name("sock-fore"))
    replay = _popen("replay", mirror_files["mirror"], *names, "--as-lsl", "--duration", "3")
    live = _popen(
        "live", "mirror", *names, "--emg", mirror_files["model"], "--duration", "1",
        "--timeout", WAIT_FOR_REPLAY, "--out", tmp_path / "live.h5",
    )  # fmt: skip
    try:
        seen = _watch([live, replay])
    finally:
        code, err = _finish(live)
        if code:  # the replay would wait for a consumer
            replay.kill()
        _finish(replay)
    assert code == 0, err
    _assert_loopback(seen)
    assert {"tcp", "udp"} <= {protocol for protocol, *_ in seen}


def test_view_serve_listens_on_loopback_only(tmp_path):
    from marsecli.robot.arm import ets_marse
    from marsecli.stages.trial_request import TrialRequest
    from marsecli.stages.trials import simulate

    trial = tmp_path / "trial.h5"
    simulate(ets_marse(), trial, TrialRequest("fxt-sta-ppc", "elbow-flexion", duration=0.2))
    server = _popen("view", trial, "--serve", "--port", "0")
    try:
        assert server.stdout.readline().startswith("serving http://127.0.0.1:")
        seen = _sockets(server.pid)
    finally:
        server.kill()
        server.communicate()
    _assert_loopback(seen)


@pytest.mark.parametrize(
    "args",
    [("sweep", *GRID, "--seeds", "0", "--out", "sweep.h5"),
     ("faults", "spasm:2:0.1:0.1:40", "--controllers", "smc-erl", "--out", "campaign")],
)  # fmt: skip
def test_a_local_sweep_or_campaign_listens_on_loopback_only(tmp_path, args):
    pytest.importorskip("distributed")
    options = ("--duration", "0.5", "--workers", "1", "--scheduler", "local")
    sweep = subprocess.Popen(
        [sys.executable, "-m", "marsecli", *args, *options],
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        seen = _watch([sweep])
    finally:
        code, err = _finish(sweep)
    assert code == 0, err
    _assert_loopback(seen)


def _no_page(port: int) -> bool:
    """Whether 127.0.0.1:``port`` serves no page of Dask's (its dashboard, health or info)."""
    for path in ("/status", "/health", "/info/main/workers.html"):
        connection = http.client.HTTPConnection("127.0.0.1", port, timeout=30)
        try:
            connection.request("GET", path)
            if connection.getresponse().status != 404:
                return False
        except (OSError, http.client.HTTPException):  # a TLS port: no HTTP at all
            pass
        finally:
            connection.close()
    return True


def test_the_embedded_cluster_runs_code_for_this_run_only():
    """A client without the run's credentials (plain TCP, or TLS with other ones) cannot reach
    the scheduler; the run's own client can; no port of the cluster serves a page."""
    distributed = pytest.importorskip("distributed")
    from distributed.security import Security

    from marsecli.tasks import local_cluster

    def listening() -> set[int]:
        return {port for _, _, port, listens in _sockets(os.getpid()) if listens}

    before = listening()
    cluster, security = local_cluster(1)
    with cluster, distributed.Client(cluster, security=security) as client:
        assert client.submit(sum, [1, 2]).result() == 3
        address = cluster.scheduler_address
        assert address.startswith("tls://127.0.0.1:")
        plain = "tcp://" + address.removeprefix("tls://")
        with pytest.raises(OSError):
            distributed.Client(plain, timeout="20s")
        with pytest.raises(OSError):
            distributed.Client(address, timeout="20s", security=Security.temporary())
        ports = listening() - before  # the cluster's: its scheduler's, nanny's and worker's
        assert ports and all(_no_page(port) for port in ports)


@pytest.mark.parametrize(
    "address",
    ["tcp://", "tcp://host", "tcp://host:99999", "tcp://:80", "tcp://host:0", "tcp://ho st:80",
     "tcp://host:80/x", "tcp://host:80 ", "tcp://u@host:80", "tcp://host:http", "tcp://h:80#",
     "tcp://h\n:80", "elsewhere"],
)  # fmt: skip
def test_a_malformed_scheduler_is_refused_before_any_work(address, tmp_path):
    out = tmp_path / "sweep.h5"
    args = ("sweep", *GRID, "--seeds", "0", "--duration", "0.5", "--out", out)
    assert_one_line_error(marse(*args, "--scheduler", address), "tcp://host:port")
    assert list(tmp_path.iterdir()) == []
    campaign = ("faults", "spasm:2:0.1:0.1:40", "--controllers", "smc-erl", "--duration", "0.5")
    faults = marse(*campaign, "--scheduler", address, "--out", tmp_path / "campaign")
    assert_one_line_error(faults, "tcp://host:port")
    assert list(tmp_path.iterdir()) == []


def test_a_library_that_cannot_be_held_to_loopback_is_refused():
    """A library whose sockets marse cannot hold to loopback (here libm, which binds none) is
    refused in one line before it is used (in a process of its own: the hold is for life)."""
    code = (
        "import ctypes, ctypes.util\n"
        "from marsecli.live.loopback import hold_to_loopback\n"
        "hold_to_loopback(ctypes.CDLL(ctypes.util.find_library('m')))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=TIMEOUT, check=False
    )
    assert result.returncode == 1
    assert "InputError: liblsl would serve the streams on every network interface" in result.stderr
    assert "does not call bind" in result.stderr


def _unbound_future() -> None:
    """distributed's ``sync`` cancel callback when Ctrl-C comes before its call has a future."""
    future: object

    def cancel() -> None:
        if future is not None:  # noqa: F821 (unbound, as there)
            pass

    cancel()


def test_ctrl_c_before_a_dask_call_starts_is_not_reported_by_tornado(caplog):
    """That race's report (tornado's ERROR with a traceback) is dropped while tasks run on a
    cluster; any other error of tornado's is kept."""
    pytest.importorskip("distributed")
    import logging

    from marsecli.tasks import run_tasks

    tornado = logging.getLogger("tornado.application")

    def keep(_result) -> None:
        for error in (_unbound_future, lambda: 1 / 0):
            try:
                error()
            except Exception:
                tornado.error("Exception in callback", exc_info=True)

    with caplog.at_level(logging.ERROR, logger="tornado.application"):
        run_tasks(abs, [(-1,)], keep, scheduler="local", workers=1)
    errors = [r.exc_info[0] for r in caplog.records if r.name == "tornado.application"]
    assert errors == [ZeroDivisionError]
