"""The thesis's EMG classification results (T5.2), printed beside ours: test accuracy (%) per
feature pair and movement pair, for the deep CNN and the GP classifier."""

#: Movement pairs of T5.2's columns, each two classes of :data:`~marsecli.wrist.emg.MOVEMENTS`.
MOVEMENT_PAIRS = {
    "flexion_extension": ("wrist_flexion", "wrist_extension"),
    "ulnar_radial": ("ulnar_deviation", "radial_deviation"),
    "pronation_supination": ("pronation", "supination"),
}
#: T5.2: classifier → feature pair → movement pair → accuracy (%).
T5_2 = {
    "cnn": {
        "wl_wl": {"flexion_extension": 100.0, "ulnar_radial": 99.71, "pronation_supination": 99.13},
        "mav_mav": {
            "flexion_extension": 99.71,
            "ulnar_radial": 99.71,
            "pronation_supination": 99.42,
        },
        "wl_mav": {
            "flexion_extension": 98.85,
            "ulnar_radial": 99.42,
            "pronation_supination": 99.14,
        },
    },
    "gp": {
        "wl_wl": {"flexion_extension": 97.14, "ulnar_radial": 98.32, "pronation_supination": 93.10},
        "mav_mav": {
            "flexion_extension": 99.10,
            "ulnar_radial": 98.81,
            "pronation_supination": 85.62,
        },
        "wl_mav": {
            "flexion_extension": 97.45,
            "ulnar_radial": 98.97,
            "pronation_supination": 89.22,
        },
    },
}
