"""The thesis's own figures for chapter 3's trials (T3.8, T3.9), printed beside ours.

Mean of the seven joints' RMS tracking errors, in 1e-4 rad, measured on the ETS-MARSE.
"""

#: T3.8: without a subject, per motion and controller.
T3_8 = {
    "smc": {"pick-and-place": 2109, "diagonal-reaching": 2979, "elbow-flexion": 2202},
    "mpc": {"pick-and-place": 158, "diagonal-reaching": 156, "elbow-flexion": 169},
    "mpc-ism": {"pick-and-place": 88, "diagonal-reaching": 94, "elbow-flexion": 109},
}
#: T3.9: with subjects 1–3, per controller, motion and subject.
T3_9 = {
    "mpc": {
        "pick-and-place": {"subject-1": 264, "subject-2": 210, "subject-3": 274},
        "diagonal-reaching": {"subject-1": 262, "subject-2": 205, "subject-3": 276},
        "elbow-flexion": {"subject-1": 332, "subject-2": 271, "subject-3": 339},
    },
    "mpc-ism": {
        "pick-and-place": {"subject-1": 103, "subject-2": 95, "subject-3": 107},
        "diagonal-reaching": {"subject-1": 110, "subject-2": 98, "subject-3": 116},
        "elbow-flexion": {"subject-1": 149, "subject-2": 120, "subject-3": 148},
    },
}
#: The ranking both tables show, best first.
RANKING = ("mpc-ism", "mpc", "smc")

#: T4.4: the infinity exercise with the chapter-4 subject pushing along +z₀ — RMS tracking error
#: per joint (rad), their mean, the mean normalised by the proposed controller's, and the
#: computation time per step (ms).
T4_4 = {
    "lbmpc-ism": {
        "rms_rad": [0.0143, 0.0082, 0.0155, 0.0061, 0.0033, 0.0085, 0.0445],
        "mean_rad": 0.0143,
        "normalised": 1.0,
        "step_ms": 0.687,
    },
    "smc-erl": {
        "rms_rad": [0.0130, 0.0500, 0.0096, 0.0261, 0.0063, 0.0467, 0.0385],
        "mean_rad": 0.0271,
        "normalised": 1.8940,
        "step_ms": 0.281,
    },
    "smc": {
        "rms_rad": [0.0488, 0.1148, 0.0658, 0.0152, 0.0214, 0.0300, 0.0588],
        "mean_rad": 0.0507,
        "normalised": 3.5361,
        "step_ms": 0.273,
    },
}
#: T4.4's ranking, best first; Fig. 4.10 (RMS per trial) is published as a figure only.
RANKING_CH4 = ("lbmpc-ism", "smc-erl", "smc")
