"""T3.8/T3.9 assembly: the thesis's figures beside ours and the checks the thesis claims."""

from marsecli.stages.trials import chapter3_tables


def _row(controller, subject, rms, chatter, violations=0, motion="elbow-flexion"):
    return {
        "controller": controller,
        "trajectory": motion,
        "subject": subject,
        "mean_rms_rad": rms,
        "chattering_index": chatter,
        "violations": {"position_steps": violations, "velocity_steps": 0, "torque_steps": 0},
    }


def test_tables_rank_and_check():
    rows = [
        _row("smc", "none", 0.2, 1e5),
        _row("mpc", "none", 0.002, 1.0),
        _row("mpc-ism", "none", 0.001, 10.0, violations=3),
        _row("smc-erl", "none", 0.005, 2e5),
        _row("mpc", "subject-2", 0.001, 1.0),
        _row("mpc-ism", "subject-2", 0.002, 1.0),
    ]
    tables = chapter3_tables(rows)
    t38 = tables["T3.8"]["elbow-flexion/none"]
    assert t38["rms_1e-4_rad"]["smc"] == {"ours": 2000.0, "thesis": 2202}
    assert t38["rms_1e-4_rad"]["smc-erl"]["thesis"] is None
    assert t38["ranking"] == ["mpc-ism", "mpc", "smc"] and t38["ranking_holds"]
    assert t38["mpc_violation_steps"] == 3
    assert t38["smc_chatters_most"]  # smc-erl chatters more but is not a chapter-3 controller
    t39 = tables["T3.9"]["elbow-flexion/subject-2"]
    assert t39["rms_1e-4_rad"]["mpc"]["thesis"] == 271 and not t39["ranking_holds"]
    assert "smc_chatters_most" not in t39
