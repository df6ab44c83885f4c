"""The multi-start, elite search the swivel GP and the discomfort index train with."""

import numpy as np

from marsecli.learning.multistart import elite_search


def test_the_elite_starts_are_refined_and_the_best_validated_is_chosen():
    scores = np.array([5.0, 1.0, 4.0, 0.5, 3.0])
    seen = []

    def refine(best):
        seen.append(best.tolist())
        return scores[best] * 10

    refined, errors, chosen = elite_search(scores, 3, refine, lambda r: np.abs(r - 30))
    assert seen == [[3, 1, 4]]  # the three lowest scores, best first, refined once together
    assert refined.tolist() == [5.0, 10.0, 30.0] and chosen == 2 and errors[chosen] == 0


def test_the_starts_are_ranked_by_the_given_sort():
    """A trainer in torch ranks with torch's sort, whose order of tied scores is its own."""
    scores = np.array([1.0, 0.0, 1.0, 0.0])
    order = np.array([3, 1, 2, 0])
    best, _, _ = elite_search(scores, 2, lambda b: b, lambda r: [0.0, 0.0], rank=lambda s: order)
    assert best.tolist() == [3, 1]
