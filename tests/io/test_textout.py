"""Text cells of every CSV marse writes are inert (marsecli/io/textout.py; issue 31, finding
4): a cell a spreadsheet would run as a formula starts with ``'``, a line break inside a cell
adds no line, a separator or quote adds no field; the live recorder's skeleton CSV with such
channel labels and stream name still reads back through ``marse ingest kinect``."""

import csv

import pytest

from marsecli.io.csvtable import read_csv
from marsecli.io.textout import csv_cell
from tests.cli.test_cli import marse


@pytest.mark.parametrize(
    ("text", "cell"),
    [
        ("SpineBase_X", "SpineBase_X"),
        ('=HYPERLINK("x")', '"\'=HYPERLINK(""x"")"'),
        ("+1+cmd", "'+1+cmd"),
        ("-2", "'-2"),
        ("@SUM(A1)", "'@SUM(A1)"),
        ("\t=1", "'\t=1"),
        ("\r=1", "' =1"),
        ("  =1", "'  =1"),
        ("Foot\r\nLeft", "Foot Left"),
        ("a\nb\u2028c", "a b c"),
        ("a,b", '"a,b"'),
        ("a;b", '"a;b"'),
    ],
)
def test_a_text_cell_is_made_inert(text, cell):
    assert csv_cell(text) == cell


def test_the_recorders_skeleton_csv_neutralises_labels_and_reads_back(tmp_path):
    from marsecli.ingest.kinect_read import read_kinect
    from marsecli.live.lsl import LSL_KINECT, StreamSpec
    from marsecli.live.lsl_input import Received
    from marsecli.live.record import write_skeleton
    from marsecli.live.replay import kinect_track
    from marsecli.stages.kinect import synth_kinect

    session, recorded = tmp_path / "session.csv", tmp_path / "recorded.csv"
    synth_kinect(session, subject="subject-1", motion="reaching", seed=2, duration=4,
                 layout="lsl-kinect")  # fmt: skip
    track = kinect_track(read_kinect(session), "right")
    spec = StreamSpec("Kinect\r\n=cmd", LSL_KINECT.kind, LSL_KINECT.channels, LSL_KINECT.rate)
    got = Received(spec, t=list(track.t), values=[list(v) for v in track.values], unix=True)
    labels = list(track.labels)
    formula, broken = labels.index("FootLeft_X"), labels.index("FootLeft_Y")
    labels[formula], labels[broken] = '=HYPERLINK("x")', "Foot\r\nLeft"
    write_skeleton(recorded, got, labels)

    text = recorded.read_text(encoding="utf-8")
    assert len(text.splitlines()) == 3 + len(track.t)  # preamble, blank line, header, rows
    rows = list(csv.reader(text.splitlines()))
    assert [len(r) for r in rows[2:]] == [LSL_KINECT.channels] * (1 + len(track.t))
    header = read_csv(recorded).header
    assert header[formula] == '\'=HYPERLINK("x")' and header[broken] == "Foot Left"
    assert not any(name.startswith(("=", "+", "-", "@")) for name in header)

    result = marse("ingest", "kinect", recorded, "--split", "0.4,0.2", "--json",
                   "--out", tmp_path / "k.h5")  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert f'"rows_read": {len(track.t)}' in result.stdout
