"""T3.6 on a small seeded synthetic data set: the thesis's ranking GP < discomfort < Jacobian."""

import numpy as np

from marsecli.stages.kinect import ingest_kinect, synth_kinect
from marsecli.stages.swivel import evaluate_hik, train_gp, tune_discomfort_weights


def test_the_thesis_ranking_holds_on_unseen_motions(tmp_path, arm):
    recordings = []
    for k, subject in enumerate(("subject-1", "subject-2", "subject-3")):
        path = tmp_path / f"{subject}.csv"
        synth_kinect(path, subject=subject, motion="reaching", seed=k + 1, duration=40)
        recordings.append(path)
    data = tmp_path / "swivel.h5"
    ingest_kinect(recordings, data, arm, split=(333, 300), seed=0)
    motions = []
    for motion in ("pick-and-place", "diagonal-reaching", "elbow-flexion"):
        raw = tmp_path / f"{motion}.csv"
        synth_kinect(raw, subject="subject-1", motion=motion, seed=11, duration=1)
        motions.append(tmp_path / f"{motion}.h5")
        ingest_kinect([raw], motions[-1], arm, split=None)
    train_gp(data, tmp_path / "gp.h5", seed=0)
    tune_discomfort_weights(data, tmp_path / "dis.h5", arm, seed=0)
    result = evaluate_hik(motions, tmp_path / "gp.h5", tmp_path / "dis.h5", arm)
    rms = result["T3.6_rms_rad"]
    for motion in ("pick-and-place", "diagonal-reaching", "elbow-flexion"):
        assert rms[motion]["gp"] < rms[motion]["discomfort"] < rms[motion]["jacobian"], rms[motion]
        assert rms[motion]["thesis"]["gp"] > 0
    assert result["ranking_holds"] and result["synthetic_data"]
    assert set(result["T3.3_per_query_ms"]["ours"]) == {"gp", "discomfort", "jacobian"}
    assert np.isfinite(result["T3.2_training"]["ours"]["gp"]["test_rms"])
    # Issue 18: the same ranking with every estimate projected onto the feasible swivel set.
    after = result["T3.6_projected"]
    for motion in ("pick-and-place", "diagonal-reaching", "elbow-flexion"):
        row = after[motion]
        assert (
            row["gp"]["rms_after"] < row["discomfort"]["rms_after"] < row["jacobian"]["rms_after"]
        )
        for method in ("gp", "discomfort", "jacobian"):
            assert 0.0 <= row[method]["projected_share"] <= 1.0
            if row[method]["projected_share"] == 0.0:
                assert row[method]["rms_after"] == row[method]["rms_before"]
        lower = result["feasible_band_rad"][motion]["lower"]
        assert len(lower) == len(result["swivel_series_rad"][motion]["psi"])
    assert result["ranking_holds_projected"]
