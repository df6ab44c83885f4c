"""The multi-start, elite training of T3.2 shared by the swivel GP and the discomfort index.

Many random starts are scored at once; the ``elite`` best are refined together (Adam: on the
GP's log marginal likelihood, or on the discomfort index's swivel error); the refined member
with the smallest validation error is chosen.
"""

from collections.abc import Callable, Sequence
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["elite_search"]

Refined = TypeVar("Refined")


def elite_search(
    scores: ArrayLike,
    elite: int,
    refine: Callable[[NDArray[np.int64]], Refined],
    validate: Callable[[Refined], Sequence[float] | NDArray],
    rank: Callable[[ArrayLike], NDArray[np.int64]] = np.argsort,
) -> tuple[Refined, Sequence[float] | NDArray, int]:
    """Refine the ``elite`` starts of lowest ``scores`` and choose one.

    Parameters
    ----------
    scores
        First-stage score of every start, lower is better, ``(initial,)``.
    elite
        How many of the best starts are refined.
    refine
        The refinement of the starts at the given indices (best first), all at once.
    validate
        Validation error of each refined member, ``(elite,)``.
    rank
        The order of the starts by score (ties kept in the order this sort gives them).

    Returns
    -------
    refined, errors, chosen
        What ``refine`` returned, the validation errors, and the index of the smallest.
    """
    best = rank(scores)[:elite]
    refined = refine(best)
    errors = validate(refined)
    return refined, errors, int(np.argmin(errors))
