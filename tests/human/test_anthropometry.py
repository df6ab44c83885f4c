"""Subjects and anthropometric segments (de Leva 1996)."""

import numpy as np
import pytest

from marsecli.errors import InputError
from marsecli.human.anthropometry import THESIS_SUBJECTS, human_arm, random_subject, subject_by_name


def test_thesis_subjects_of_table_3_4():
    names = {s.name: s for s in THESIS_SUBJECTS}
    assert (names["subject-2"].sex, names["subject-2"].height, names["subject-2"].weight) == (
        "female",
        1.63,
        63.0,
    )
    assert names["subject-3"].age == 41
    assert subject_by_name("subject-ch45").weight == 75.0


def test_segments_scale_with_height_and_weight():
    s = subject_by_name("subject-1")
    assert s.length("upper_arm") == pytest.approx(0.2817 / 1.741 * 1.60)
    assert s.mass("forearm") == pytest.approx(0.0162 * 75.0)
    arm = human_arm(s)
    assert (arm.d_s, arm.d_e, arm.d_w) == (0.0, s.length("upper_arm"), s.length("forearm"))


def test_random_subjects_are_reproducible_and_plausible():
    a = random_subject(np.random.default_rng(5), "r")
    b = random_subject(np.random.default_rng(5), "r")
    assert a == b
    people = [random_subject(np.random.default_rng(k), f"r{k}") for k in range(200)]
    bmi = np.array([p.weight / p.height**2 for p in people])
    assert 17.9 <= bmi.min() and bmi.max() <= 35.1
    assert {p.sex for p in people} == {"male", "female"}


def test_bad_subjects():
    with pytest.raises(InputError, match="unknown subject"):
        subject_by_name("subject-9")
