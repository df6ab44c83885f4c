"""One definition of each result table (marsecli/report/tables.py): the command line prints the
table the report draws, cell for cell; a result file that is not the result expected is refused
in one line."""

import html
import json
import re

import pytest

from marsecli.cli.app import echo_table
from marsecli.io.jsontext import dumps
from marsecli.io.results import read_json
from marsecli.report import sections
from marsecli.report.document import Table
from marsecli.report.tables import (
    evaluation_tables,
    projected_table,
    query_time_table,
    swivel_table,
    training_table,
)
from marsecli.results.evaluation import Evaluation
from marsecli.results.swivel import HikResult
from marsecli.stages.evaluate import chapter4_tables
from tests.cli.test_cli import assert_one_line_error, marse

METHODS = ("jacobian", "discomfort", "gp")
HIK = {
    "T3.6_rms_rad": {
        "pick-and-place": {
            "jacobian": 0.61,
            "discomfort": 0.33,
            "gp": 0.21,
            "ranking_as_thesis": True,
            "thesis": {"jacobian": 0.5082, "discomfort": 0.3121, "gp": 0.2154},
        },
        "own-motion": {"jacobian": 0.4, "discomfort": 0.5, "gp": 0.1, "ranking_as_thesis": False},
    },
    "T3.6_projected": {
        "pick-and-place": {
            **{
                m: {"rms_before": 0.1 * k, "rms_after": 0.05 * k, "projected_share": 0.25}
                for k, m in enumerate(METHODS, 1)
            },
            "ranking_as_thesis": False,
        }
    },
    "T3.3_per_query_ms": {
        "ours": {"jacobian": 0.0123, "discomfort": 0.5, "gp": 0.04},
        "thesis": {"jacobian": 0.01, "discomfort": 1.2, "gp": 0.03},
    },
    "T3.2_training": {
        "ours": {
            "gp": {"training_s": 3.5, "validation_rms": 0.11, "test_rms": 0.12},
            "discomfort": {"training_s": 9.0, "validation_rms": 0.2},
        },
        "thesis": {
            "gp": {"training_s": 50.0, "validation_rms": 0.1, "test_rms": 0.1},
            "discomfort": {"training_s": 900.0, "validation_rms": 0.3, "test_rms": 0.3},
        },
    },
    "ranking_holds": False,
    "ranking_holds_projected": False,
    "synthetic_data": True,
    "samples": 60,
}


def _html_tables(page: str) -> list[list[list[str]]]:
    """Every table of an HTML page as rows of cell texts, the header first."""
    return [
        [
            [html.unescape(c) for c in re.findall(r"<t[hd]>(.*?)</t[hd]>", row)]
            for row in re.findall(r"<tr>(.*?)</tr>", table)
        ]
        for table in re.findall(r"<table>(.*?)</table>", page)
    ]


def _text_table(table: Table, capsys) -> list[list[str]]:
    """The table as the command line prints it, split back into cells."""
    echo_table(table)
    caption, *lines = capsys.readouterr().out.splitlines()
    assert caption == f"{table.caption}:"
    return [re.split(r"\s{2,}", line.strip()) for line in lines]


def test_the_cli_prints_the_tables_the_report_draws(tmp_path, capsys):
    saved = tmp_path / "hik.json"
    saved.write_text(json.dumps(HIK))
    result = marse("report", "--hik", saved, "--out", tmp_path / "report")
    assert result.returncode == 0, result.stderr
    drawn = _html_tables((tmp_path / "report" / "index.html").read_text())
    hik = HikResult.from_json(read_json(saved))
    builders = (training_table, query_time_table, swivel_table, projected_table)
    for build in builders:
        table = build(hik)
        cells = [table.header, *table.rows]
        assert cells in drawn
        assert _text_table(table, capsys) == cells
    t36 = swivel_table(hik)
    assert t36.rows[0][1:] == ["0.6100 / 0.5082", "0.3300 / 0.3121", "0.2100 / 0.2154", "holds"]
    assert t36.rows[1][1:] == ["0.4000 / -", "0.5000 / -", "0.1000 / -", "does NOT hold"]


def _row(controller: str, mean: float, **extra) -> dict:
    return {
        "controller": controller,
        "trajectory": "infinity",
        "subject": "subject-ch45",
        "mean_rms_rad": mean,
        "rms_rad": [mean] * 7,
        "violations": {"position_steps": 0, "velocity_steps": 1, "torque_steps": 0},
        "step_time_median_s": 2e-4,
        "margins": {"position_rad": 0.1, "velocity_rad_s": 0.5},
        "learned_from": None,
        "cautious": 0.0,
        "compensation": None,
        **extra,
    }


def test_the_report_and_evaluate_share_the_chapter_4_tables(tmp_path, capsys):
    rows = [
        _row("mpc-ism", 1e-3),
        _row("lbmpc-ism", 8e-4, learned_from=1, compensation=[0.9] * 7),
        _row("lbmpc-ism", 6e-4, learned_from=2, compensation=[0.95] * 7),
        _row("lbmpc-ism", 9e-4, learned_from=1, cautious=2.0),
        _row("smc-erl", 2e-3),
        _row("smc", 3e-3),
    ]
    value = json.loads(dumps({"trials": {f"{k}.h5": r for k, r in enumerate(rows)}, "tables": {}}))
    value["tables"] = json.loads(dumps(chapter4_tables(rows)))
    evaluation = Evaluation.from_json(value)
    printed = evaluation_tables(evaluation)
    drawn = [b for b in sections.chapter4(evaluation, tmp_path).blocks if isinstance(b, Table)]
    assert drawn and all(table in printed for table in drawn)
    assert [t.caption.split(" ")[0] for t in printed] == ["Fig.", "Cautious", "T4.4"]
    learning = printed[0]
    shares = " ".join(["95"] * 7)
    chain = ["subject-ch45/lbmpc-ism", "10.0 / 8.0 / 6.0", "yes", shares, "1 / 1 / 1"]
    assert learning.rows == [chain]
    for table in printed:
        assert _text_table(table, capsys) == [table.header, *table.rows]


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("[1, 2]", "a JSON object is expected"),
        ('{"samples": NaN}', "not JSON (NaN is not JSON)"),
        (json.dumps({**HIK, "samples": "many"}), "'samples' is not int"),
        (json.dumps({k: v for k, v in HIK.items() if k != "T3.6_rms_rad"}), "no 'T3.6_rms_rad'"),
    ],
)
def test_a_result_that_is_not_the_one_expected_is_refused(tmp_path, text, message):
    saved = tmp_path / "hik.json"
    saved.write_text(text)
    assert_one_line_error(marse("report", "--hik", saved, "--out", tmp_path / "r"), message)
    assert not (tmp_path / "r").exists()
