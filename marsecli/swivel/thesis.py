"""The thesis's own figures for chapter 3's swivel comparison, printed beside ours."""

#: T3.6: RMS swivel estimation error (rad) per motion and method.
T3_6 = {
    "pick-and-place": {"jacobian": 0.5082, "discomfort": 0.3506, "gp": 0.2154},
    "diagonal-reaching": {"jacobian": 0.7263, "discomfort": 0.56, "gp": 0.3970},
    "elbow-flexion": {"jacobian": 0.3731, "discomfort": 0.2244, "gp": 0.1151},
}
#: T3.3: average online computation time per query (ms).
T3_3_MS = {"jacobian": 0.810, "discomfort": 1.437, "gp": 0.042}
#: T3.2: offline training (s) and RMS errors (rad; printed as "√rad", docs/deviations.md).
T3_2 = {
    "discomfort": {"training_s": 1623.23, "validation_rms": 0.431, "test_rms": 0.4129},
    "gp": {"training_s": 58.64, "validation_rms": 0.1134, "test_rms": 0.11725},
}
