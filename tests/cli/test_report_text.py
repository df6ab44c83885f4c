"""report.md shows the text it takes from artifacts as it is (issue 31): no HTML of theirs, no
markup, no line that becomes a heading or ends a table; index.html escapes it too."""

import json

from tests.cli.test_cli import marse

HOSTILE = "<script>alert(1)</script> | `code` [link](javascript:x) *em*\n# heading"


def test_html_and_markup_from_a_trial_are_escaped_in_report_md(tmp_path):
    trial, evaluation = tmp_path / "t.h5", tmp_path / "ev.json"
    short = ("--trajectory", "elbow-flexion", "--controller", "smc-erl", "--duration", "0.05")
    assert marse("simulate", *short, "--out", trial).returncode == 0
    assert marse("evaluate", trial, "--out", evaluation).returncode == 0
    result = json.loads(evaluation.read_text())
    for row in result["trials"].values():
        row["trajectory"] = HOSTILE  # a trajectory may be any CSV file's name
    evaluation.write_text(json.dumps(result))
    report = tmp_path / "report"
    assert marse("report", "--ch3", evaluation, "--out", report).returncode == 0
    markdown = (report / "report.md").read_text()
    line = next(x for x in markdown.splitlines() if x.startswith("Simulated trials of"))
    assert "&lt;script>alert(1)&lt;/script> \\| \\`code\\` \\[link\\](javascript:x)" in line
    assert "\\*em\\* # heading" in line  # one line: the '#' starts no heading
    assert "ranking is not checked" in line and "0 of 0" not in line  # one smc-erl trial
    assert "<script" not in markdown and "\n# heading" not in markdown
    assert "<script" not in (report / "index.html").read_text()


def test_a_dollar_in_an_artifacts_text_is_drawn_not_parsed_as_mathtext(tmp_path):
    """A campaign's controller named ``$\\foo{$`` failed the report in matplotlib's mathtext."""
    from marsecli.report.figures import figure

    with figure(tmp_path / "f.png") as axes:
        axes[0, 0].set_title("$\\foo{$ on elbow-flexion")
    assert (tmp_path / "f.png").stat().st_size > 0


def test_a_log_axis_writes_its_decades_as_mathtext(tmp_path):
    """The figures' own text is not parsed as mathtext, but a log axis's tick labels are: with
    parsing off everywhere, the spectrum's decades were drawn as ``$\\mathdefault{10^{0}}$``."""
    from marsecli.report.figures import figure

    with figure(tmp_path / "f.png") as axes:
        axes[0, 0].semilogy([1, 2, 3], [1e-4, 1e-2, 1.0])
        axes[0, 0].set_title("$\\foo{$")
        axes[0, 0].set_xticks([1, 2], ["$\\foo{$", "smc"])  # a tick named from a file
    ticks = axes[0, 0].yaxis.get_ticklabels()
    assert ticks and all(t.get_parse_math() for t in ticks)
    assert any("mathdefault" in t.get_text() for t in ticks)
    assert not axes[0, 0].title.get_parse_math()
    assert not any(t.get_parse_math() for t in axes[0, 0].xaxis.get_ticklabels())
