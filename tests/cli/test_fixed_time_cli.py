"""fxt-sta-ppc from the command line: a short trial with the real-time parameters from a
config's [fxt] section, its evaluation (funnel containment, settling vs the fixed-time bound),
and the refusal of the published surface exponent that breaks 0.5 < alpha2 < 1."""

import json

from marsecli.io.artifacts import read_artifact
from tests.cli.test_cli import assert_one_line_error, marse


def test_trial_evaluation_and_refusal(tmp_path):
    config = tmp_path / "fxt.toml"
    config.write_text('[fxt]\npreset = "real-time"\nw = 0.5\nw0 = 0.2\n')
    out = tmp_path / "fxt.h5"
    args = ("simulate", "--controller", "fxt-sta-ppc", "--trajectory", "rest", "--offset", "3")
    result = marse(*args, "--config", config, "--out", out)
    assert result.returncode == 0, result.stderr
    trial = read_artifact(out, "marse.trial/1")
    assert trial.attrs["fixed_time"]["eta0"] == 0.1 and trial.attrs["funnel_exits"] == 0
    assert trial.attrs["disturbance_bounds"]["w"] == [0.5] * 7
    row = json.loads(marse("evaluate", out, "--json").stdout)["trials"][str(out)]
    assert row["funnel"]["outside_steps"] == 0 and all(row["funnel"]["inside_after_settling"])
    settle, bound = row["funnel"]["offset_settling_s"], row["funnel"]["settling_bound_s"]
    assert all(s is not None and s < b for s, b in zip(settle, bound, strict=True))
    assert "fixed-time bound" in marse("evaluate", out).stdout
    bad = tmp_path / "bad.toml"
    bad.write_text("[fxt]\nalpha2 = 1.3\n")
    refused = tmp_path / "refused.h5"
    assert_one_line_error(marse(*args, "--config", bad, "--out", refused), "alpha2")
    assert not refused.exists()
    bad.write_text("[fxt]\ngain = 1\n")
    assert_one_line_error(
        marse(*args, "--config", bad, "--out", refused), "[fxt]: unknown key 'gain'"
    )
