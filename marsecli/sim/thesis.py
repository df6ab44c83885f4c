"""The thesis's own figures for the trials of chapters 3–5 (T3.8, T3.9, T4.4, T5.4, T5.5), printed
beside ours.

T3.8 and T3.9 give the mean of the seven joints' RMS tracking errors, in 1e-4 rad, measured on
the ETS-MARSE; the others are per joint, in the units each names.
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

#: T5.4: the mirror sequence on the 160 % plant from a 90° offset, fxt-sta-ppc with §5.5.2's
#: parameters — RMS error (rad), 5 % settling time and its fixed-time bound (s), overshoot (%).
T5_4 = {
    "rms_rad": [0.1306, 0.1304, 0.0799, 0.1372, 0.0792, 0.0714, 0.0563],
    "settling_s": [5.24, 5.38, 0.72, 11.05, 0.32, 0.196, 0.102],
    "bound_s": [15.2, 15.2, 3.1, 15.2, 2.88, 2.88, 0.3958],
    "overshoot_percent": [0.0, 0.0, 2.03, 0.0, 2.09, 5.24, 3.93],
}
#: T5.5: the real-time test with a healthy subject, §5.5.4's parameters — RMS error (rad) and
#: RMS torque (N m) per joint.
T5_5 = {
    "rms_rad": [0.0099, 0.0083, 0.0063, 0.0135, 0.0125, 0.0085, 0.0079],
    "torque_rms_nm": [6.4374, 21.5517, 5.1764, 9.3096, 2.2960, 1.5568, 0.9007],
}
