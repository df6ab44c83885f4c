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
