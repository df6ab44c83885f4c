"""``make reproduce-real DATA=DIR``: the real-data chain (ingest, eval-swivel, eval-emg, report)
run by the Makefile on a folder laid out as docs/real-data.md says, here with small synthetic
stand-ins in the real layouts (synthetic Kinect subjects, a UCI-shaped Myo set), a short search
and few CNN iterations; and its refusals."""

import subprocess
import sys
from pathlib import Path

import pytest

from marsecli.stages.kinect import synth_kinect
from tests.test_makefile import ROOT, tree  # noqa: F401 (the fixture)
from tests.wrist.real_layouts import write_uci

QUICK = (
    "SWIVEL_REAL_ARGS=--initial 3 --elite 1 --iterations 5 --discomfort-points 40",
    "EMG_REAL_ARGS=--iterations 20 --max-train 300",
)


def _make(folder: Path, variables: list[str], *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        ["make", "-f", str(ROOT / "Makefile"), "reproduce-real", *args, *variables],
        cwd=folder,
        capture_output=True,
        text=True,
        check=False,
        env={"PATH": f"{Path(sys.prefix) / 'bin'}:/usr/bin:/bin"},
    )


def test_the_real_chain_ends_in_its_report(tree, tmp_path_factory):  # noqa: F811
    folder, variables = tree
    data = tmp_path_factory.mktemp("data")
    scratch = tmp_path_factory.mktemp("synth")
    for k, person in enumerate(("subject-1", "subject-2", "subject-3")):
        raw = scratch / f"{person}.csv"  # its ground truth is written beside it, kept out
        synth_kinect(raw, subject=person, motion="reaching", seed=20 + k, duration=6)
        (data / "kinect" / person).mkdir(parents=True)
        raw.rename(data / "kinect" / person / "reaching.csv")
    write_uci(data / "myo" / "uci-like", subjects=3, series=2)
    result = _make(folder, variables, f"DATA={data}", *QUICK)
    assert result.returncode == 0, result.stderr[-3000:]
    page = (folder / "reports" / "real" / "index.html").read_text()
    assert "leave-one-subject-out" in page.lower() or "leave one subject out" in page.lower()
    assert "uci-like" in page and "subject-2" in page
    for name in ("swivel_loso.json", "emg_real.json", "kinect/subject-1.h5"):
        assert (folder / "data" / "processed" / "real" / name).is_file()


@pytest.mark.parametrize("given", ["", "DATA=nowhere", "DATA=."])
def test_a_folder_without_recordings_is_refused(tree, given):  # noqa: F811
    folder, variables = tree
    result = _make(folder, variables, *([given] if given else []))
    assert result.returncode != 0
    assert "error: " in result.stderr
    assert not (folder / "reports" / "real").exists()
