"""The view renders in headless Chromium (WebGL on SwiftShader) from a file, with no request
to any network: the screenshot shows the green exoskeleton and the wearer over the viewer's
background before the spasm, and the robot red after the protective stop."""

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from matplotlib.image import imread

from marsecli.io.outputs import atomic_path

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
pytestmark = pytest.mark.skipif(
    CHROMIUM is None, reason="headless Chromium is not installed (.ci/run installs it)"
)
FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--use-gl=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
    "--host-resolver-rules=MAP * ~NOTFOUND",
    "--window-size=800,600",
    "--virtual-time-budget=4000",
)


def _render(page: Path, fragment: str, tmp: Path) -> tuple[np.ndarray, list[str]]:
    """The screenshot (RGB in 0..1) and the URLs the page itself asked for."""
    shot, log = tmp / f"shot{fragment[3:]}.png", tmp / f"net{fragment[3:]}.json"
    subprocess.run(
        [
            CHROMIUM,
            *FLAGS,
            f"--user-data-dir={tmp / 'profile'}",
            f"--log-net-log={log}",
            f"--screenshot={shot}",
            page.resolve().as_uri() + fragment,
        ],
        capture_output=True,
        timeout=180,
        check=False,
    )
    return imread(shot)[..., :3], _page_requests(log)


def _page_requests(log: Path) -> list[str]:
    """URLs of the requests in a Chromium net log that a page started (the browser's own,
    such as its clock or account checks, have no origin)."""
    net = json.loads(log.read_text())
    start = net["constants"]["logEventTypes"]["URL_REQUEST_START_JOB"]
    return [
        e["params"]["url"]
        for e in net["events"]
        if e["type"] == start and e["params"].get("initiator", "not an origin") != "not an origin"
    ]


def _share(mask: np.ndarray) -> float:
    return float(mask.mean())


def _masks(image: np.ndarray) -> dict[str, np.ndarray]:
    r, g, b = (image[..., i] for i in range(3))
    background = np.median(image, axis=1, keepdims=True)  # each row is the gradient's colour
    return {
        "drawn": np.abs(image - background).max(-1) > 0.12,
        "green": (g > r + 0.15) & (g > b + 0.1),
        "red": (r > g + 0.3) & (r > b + 0.25),
        "skin": (r > b + 0.15) & (g > b) & (r > g),
    }


def test_the_view_renders_the_arm_offline(page, tmp_path):
    path = tmp_path / "view.html"
    with atomic_path(path) as tmp:
        tmp.write_text(page, encoding="utf-8")
    image, requests = _render(path, "#t=0.5", tmp_path)
    assert image.shape == (600, 800, 3)
    masks = _masks(image)
    assert _share(masks["drawn"]) > 0.05, "the canvas shows no arm"  # a blank view: 0.016
    assert _share(masks["green"]) > 0.002 and _share(masks["skin"]) > 0.005
    assert _share(masks["red"]) < 0.0005
    assert requests == []
    stopped, requests = _render(path, "#t=1.6", tmp_path)
    after = _masks(stopped)
    assert _share(after["red"]) > 0.002 and _share(after["green"]) < _share(masks["green"]) / 4
    assert requests == []


def test_a_request_would_be_seen(tmp_path):
    """The net-log check sees a page's request (here an image from the network)."""
    leak = tmp_path / "leak.html"
    leak.write_text('<!DOCTYPE html><img src="http://example.invalid/x.png">')
    _, requests = _render(leak, "#t=0", tmp_path)
    assert requests == ["http://example.invalid/x.png"]
