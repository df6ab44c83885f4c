"""The README's main command, end to end: `make reproduce-quick` (the whole chain on small sets
and short trials, as CI runs it) writes the report with every section filled from its own run,
self-contained, and headless Chromium renders it to a screenshot that is not blank. The full
`make reproduce-thesis` in a scratch tree is the slow variant."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from matplotlib.image import imread

ROOT = Path(__file__).parents[1]
SECTIONS = (
    "About this report",
    "Chapter 3: human-like inverse kinematics",
    "Chapter 3: robust MPC with integral sliding mode",
    "terminal and feasible regions",
    "Chapter 4: learning-based MPC",
    "Chapter 5: mirror therapy",
    "Safety: fault campaign",
    "Sweep",
    "Deviations from the thesis",
)
TABLES = ("T3.2", "T3.3", "T3.6", "T3.8", "T3.9", "T4.4", "Fig. 4.10", "T5.2", "T5.4", "T5.5")
CHROMIUM_FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--hide-scrollbars",
)


def _make(target: str, folder: Path, tmp_path: Path, *extra: str) -> None:
    if shutil.which("make") is None:
        pytest.skip("make is not installed")
    stamp = tmp_path / "stamp"
    stamp.touch()
    result = subprocess.run(
        ["make", target, f"VENV={sys.prefix}", f"STAMP={stamp}", *extra],
        cwd=folder,
        capture_output=True,
        text=True,
        check=False,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]


def _check_report(folder: Path, tmp_path: Path) -> None:
    markdown = (folder / "report.md").read_text()
    headings = [line for line in markdown.splitlines() if line.startswith("## ")]
    for title in SECTIONS:
        assert any(title in heading for heading in headings), title
    for table in TABLES:
        assert table in markdown, table
    assert "simulated" in markdown and "synthetic" in markdown
    assert "Checks: violation steps with the supervisor 0 " in markdown and "Passed." in markdown
    assert "ranking" in markdown and ("holds" in markdown)
    page = (folder / "index.html").read_text()
    assert page.count("data:image/png;base64,") >= 12  # every figure inside the page
    assert 'src="http' not in page and "<script" not in page  # opens without a server
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        pytest.skip("headless Chromium is not installed (.ci/run installs it)")
    shot = tmp_path / "report.png"
    subprocess.run(
        [
            chromium,
            *CHROMIUM_FLAGS,
            f"--user-data-dir={tmp_path / 'chromium'}",
            "--window-size=1200,3000",
            f"--screenshot={shot}",
            (folder / "index.html").resolve().as_uri(),
        ],
        capture_output=True,
        timeout=120,
        check=False,
    )
    image = imread(shot)
    assert image.shape[:2] == (3000, 1200)
    ink = (image[..., :3].mean(-1) < 0.9).mean()
    assert 0.03 < ink < 0.9  # text, tables and figures: neither blank nor a black page


@pytest.mark.first
@pytest.mark.timeout(1800)  # about 4 minutes beside the other tests (README)
@pytest.mark.xdist_group("cores")  # beside no live loop (tests/live/test_live.py)
def test_reproduce_quick_writes_a_complete_report_that_renders(tmp_path):
    quick = tmp_path / "quick"
    _make("reproduce-quick", ROOT, tmp_path, f"QUICK_DIR={quick}")
    _check_report(quick / "reports" / "thesis", tmp_path)


@pytest.mark.slow
@pytest.mark.timeout(7200)  # 26 minutes on a shared 2-core machine (README)
def test_reproduce_thesis_in_a_scratch_tree(tmp_path):
    tree = tmp_path / "tree"
    tree.mkdir()
    for name in ("marsecli", "pipelines", "pyproject.toml", "Makefile"):
        (tree / name).symlink_to(ROOT / name)
    _make("reproduce-thesis", tree, tmp_path)
    _check_report(tree / "reports" / "thesis", tmp_path)
