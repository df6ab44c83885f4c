"""T3.8/T3.9, T4.4 and Fig. 4.10 assembly: the thesis's figures beside ours and the checks the
thesis claims."""

import numpy as np

from marsecli.sim.metrics import funnel_metrics
from marsecli.stages.evaluate import chapter3_tables, chapter4_tables, chapter5_tables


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


def _ch4(controller, rms, learned_from=0, compensation=None):
    row = _row(controller, "subject-ch45", rms, 1.0, motion="infinity")
    row.update(
        learned_from=learned_from,
        cautious=0.0,
        compensation=compensation,
        rms_rad=[rms] * 7,
        step_time_median_s=1e-5,
    )
    return row


def test_chapter4_tables_order_the_chain_and_rank_t4_4():
    share = [0.3] * 7
    rows = [
        _ch4("lbmpc-ism", 0.0012, 2, share),
        _ch4("mpc-ism", 0.0014),
        _ch4("lbmpc-ism", 0.0013, 1, share),
        _ch4("smc-erl", 0.01),
        _ch4("smc", 0.3),
    ]
    tables = chapter4_tables(rows)
    chain = tables["Fig4.10"]["subject-ch45/lbmpc-ism"]
    assert chain["mean_rms_rad"] == [0.0014, 0.0013, 0.0012] and chain["falls_trial_to_trial"]
    assert chain["compensation"] == share
    t44 = tables["T4.4"]["subject-ch45"]
    assert t44["ranking"] == ["lbmpc-ism", "smc-erl", "smc"] and t44["ranking_holds"]
    assert t44["controllers"]["smc"]["ours"]["normalised"] == 0.3 / 0.0012
    rows[0]["mean_rms_rad"] = 0.0015  # T3 worse than T2: the chain no longer falls
    assert not chapter4_tables(rows)["Fig4.10"]["subject-ch45/lbmpc-ism"]["falls_trial_to_trial"]


def test_funnel_metrics_settle_from_the_offset_only():
    t = np.arange(1000) * 1e-3
    error = np.zeros((1000, 7))
    error[:, 1] = 0.5 * np.exp(-5 * t)  # settles within 5 % of 0.5 rad at ln(20)/5 s
    error[:, 2] = -0.2 * np.exp(-8 * t) + 0.05 * (t > 0.5) * np.exp(-20 * (t - 0.5))
    eta = np.full_like(error, 0.6)
    eta[:10, 1] = 0.4  # the start of joint 2 outside its funnel
    m = funnel_metrics(t, error, eta)
    assert m["outside_steps"] == 10 and m["inside_from_s"][1] == t[10]
    assert abs(m["offset_settling_s"][1] - np.log(20) / 5) < 2e-3
    assert m["offset_settling_s"][0] is None and m["offset_overshoot_percent"][0] is None
    assert m["offset_overshoot_percent"][2] > 20  # the later push to +0.05 of a -0.2 start


def test_chapter5_tables_check_the_funnel_and_the_bound():
    funnel = {
        "outside_steps": 0,
        "inside_after_settling": [True] * 7,
        "offset_settling_s": [None, 0.4, None, 0.7, None, None, None],
        "offset_overshoot_percent": [None, 0.0, None, 13.0, None, None, None],
        "settling_bound_s": [15.2] * 7,
    }
    row = {
        "controller": "fxt-sta-ppc",
        "trajectory": "mirror",
        "parameter_scale": 1.6,
        "rms_rad": [0.01] * 7,
        "torque_rms_nm": [1.0] * 7,
        "funnel": funnel,
    }
    t54 = chapter5_tables([row])["T5.4"]
    assert t54["offset_joints"] == [2, 4] and t54["settles_within_bound"]
    assert t54["thesis"]["bound_s"][0] == 15.2
    funnel["offset_settling_s"][3] = 16.0
    assert not chapter5_tables([row])["T5.4"]["settles_within_bound"]
    t55 = chapter5_tables([{**row, "parameter_scale": 1.0}])["T5.5"]
    assert t55["thesis"]["torque_rms_nm"][1] == 21.5517 and t55["inside_after_settling"]
