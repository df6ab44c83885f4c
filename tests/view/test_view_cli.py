"""marse view: the page written (atomically, beside the trial by default) or served on
127.0.0.1 until Ctrl-C; bad input is one error line with no output left behind."""

import json
import signal
import subprocess
import sys
import urllib.request

import h5py
import numpy as np

from marsecli.io.artifacts import Artifact, write_artifact
from tests.cli.test_cli import assert_one_line_error, assert_usage_error, marse


def test_view_writes_one_page(trial, page, tmp_path):
    out = tmp_path / "view.html"
    result = marse("view", trial, "--out", out, "--json")
    assert result.returncode == 0, result.stderr
    written = json.loads(result.stdout)
    assert written["out"] == str(out) and written["bytes"] == out.stat().st_size
    assert out.read_text(encoding="utf-8") == page
    assert sorted(p.name for p in tmp_path.iterdir()) == ["view.html"]  # no temporary left
    beside = marse("view", trial)
    assert beside.returncode == 0, beside.stderr
    assert trial.with_suffix(".html").read_text(encoding="utf-8") == page
    assert "--serve" in marse("view", "--help").stdout


def _trial_without(name: str, path, source) -> None:
    with h5py.File(source) as h5:
        data = {k: h5[k][()] for k in ("t", "q", "q_ref") if k != name}
    write_artifact(path, Artifact("marse.trial/1", data, {k: "-" for k in data}))


def test_a_trial_whose_name_is_not_utf8_is_viewed(trial, tmp_path):
    """Its name (a byte a UTF-8 page cannot hold) is written as an escape, not a traceback."""
    import os
    import shutil

    named = tmp_path / os.fsdecode(b"patient-\xe9.h5")
    shutil.copyfile(trial, named)
    result = marse("view", named, "--out", tmp_path / "p.html")
    assert result.returncode == 0, result.stderr
    assert "patient-\\udce9.h5" in (tmp_path / "p.html").read_text(encoding="utf-8")


def test_bad_input_is_one_error_line_and_no_page(trial, tmp_path):
    out = tmp_path / "view.html"
    text = tmp_path / "notes.txt"
    text.write_text("not a trial\n")
    cases = {
        tmp_path / "missing.h5": "no such file",
        text: "not a readable HDF5 file",
        tmp_path / "other.h5": "'marse.trial/1' or 'marse.live/1' is needed here",
        tmp_path / "no_q.h5": "no dataset 'q'",
        tmp_path / "nan.h5": "NaN or infinite",
    }
    other = Artifact("marse.kinect/1", {"t": np.zeros(3)}, {"t": "s"})
    write_artifact(tmp_path / "other.h5", other)
    _trial_without("q", tmp_path / "no_q.h5", trial)
    with h5py.File(trial) as h5:
        data = {k: h5[k][()] for k in h5 if isinstance(h5[k], h5py.Dataset)}
    data["q"][5, 2] = np.nan
    write_artifact(tmp_path / "nan.h5", Artifact("marse.trial/1", data, dict.fromkeys(data, "-")))
    for path, fragment in cases.items():
        assert_one_line_error(marse("view", path, "--out", out), fragment)
        assert not out.exists()
    assert_usage_error(marse("view", trial, "--fps", "0", "--out", out), "marse view", "--fps")
    assert not out.exists()


def _status(url: str, host: str | list[str] | None, target: str = "/") -> int:
    """The HTTP status of a GET of ``target`` from ``url``'s server (on loopback) with the
    ``Host`` header ``host`` (a list: one header each; None: none sent)."""
    import http.client
    from urllib.parse import urlsplit

    parts = urlsplit(url)
    connection = http.client.HTTPConnection(parts.hostname, parts.port, timeout=30)
    try:
        connection.putrequest("GET", target, skip_host=True)
        for name in [host] if isinstance(host, str) else host or []:
            connection.putheader("Host", name)
        connection.endheaders()
        return connection.getresponse().status
    finally:
        connection.close()


def test_serve_answers_only_this_machine_on_loopback_until_ctrl_c(trial, page):
    """Only requests for this machine's page (DNS rebinding: a page of another site whose name
    resolves to 127.0.0.1 sends its own host name) are answered."""
    server = subprocess.Popen(
        [sys.executable, "-m", "marsecli", "view", str(trial), "--serve", "--port", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = server.stdout.readline()
        assert line.startswith("serving http://127.0.0.1:"), line + server.stderr.read()
        url = line.split()[1]
        with urllib.request.urlopen(url, timeout=30) as answer:
            assert answer.read().decode("utf-8") == page
        port = url.rstrip("/").rsplit(":", 1)[1]
        assert _status(url, f"LocalHost:{port}") == 200
        for host in ("attacker.example", f"attacker.example:{port}", "127.0.0.1", "localhost:1",
                     f"127.0.0.1:{port}.attacker.example", None):  # fmt: skip
            assert _status(url, host) == 403, host
        mine = f"127.0.0.1:{port}"
        assert _status(url, [mine, "attacker.example"]) == 403  # two Host headers
        assert _status(url, mine, "http://attacker.example/") == 403  # a proxy's request
        server.send_signal(signal.SIGINT)
        out, err = server.communicate(timeout=60)
    finally:
        if server.poll() is None:
            server.kill()
            server.wait()
    assert server.returncode == 0, err
    assert out.strip() == "stopped serving"
