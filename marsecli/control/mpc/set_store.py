"""The stores of the pivoting's factored active sets (:mod:`~marsecli.control.mpc.pivoting`),
filled as the solve meets sets, per joint."""

from functools import partial

import numpy as np
from numpy.typing import NDArray

from marsecli.control.mpc.pivoting import find_slots, set_keys

__all__ = ["SetStore"]

_CACHE = 256  # active sets per joint whose factors are kept


class SetStore:
    """Per joint and set the stores hold: the plan as affine maps of ũ = [u, 1], stored u-major
    (as :func:`~marsecli.control.mpc.pivoting.pivot_step` reads them) — rows x₀ (N), terminal
    error y₀ (2) and gradient (N) at μ = 0; the μ-corrections of (x, gradient) per unit 2μPy;
    and the eigen-factors of G = CᵀSC (λ, UᵀCᵀ, its inverse) for
    :func:`~marsecli.control.mpc.pivoting.multiplier` (:attr:`store`, the fields of a
    :class:`~marsecli.control.mpc.pivoting.SetFactors`). The slot of a set is found by its key
    (:func:`~marsecli.control.mpc.pivoting.set_keys`) in :attr:`keys`, :attr:`count` sets a
    joint. ``factors`` is :func:`~marsecli.control.mpc.pivoting.set_factors` with the problem's
    matrices given; the store starts from the saturation sets (:meth:`prefactor`)."""

    def __init__(self, factors: partial, joints: int, horizon: int) -> None:
        self._factors, self._joints, self._horizon = factors, joints, horizon
        self.prefactor()

    def prefactor(self) -> None:
        """Factor the active sets a saturating input takes, a run of bounds at the start or the
        end of the horizon on one side, so that a step rarely has to factor a new set."""
        joints, n = self._joints, self._horizon
        empty = np.zeros((joints, n), bool)
        self.keys = np.full((joints, _CACHE), -1, np.int64)  # the set in each slot (set_keys)
        self.count = np.zeros(joints, np.int64)
        self.store: list[NDArray] = []
        self.factor(empty, empty)
        for k in range(1, n + 1):
            for run in (np.arange(n) < k, np.arange(n) >= n - k):
                block = np.broadcast_to(run, (joints, n)).copy()
                self.factor(block, empty)
                self.factor(empty, block)

    def factor(self, lo: NDArray, hi: NDArray) -> None:
        """Store the factors of each joint's active set (inputs at their lower/upper bounds,
        each (7, N)) that the stores do not hold yet; a full cache starts again from the
        saturation sets."""
        new = np.flatnonzero(find_slots(lo, hi, self.keys, self.count) < 0)
        if len(new) == 0:
            return
        if self.count[new].max() >= _CACHE:
            self.prefactor()
            self.factor(lo, hi)
            return
        fresh = self._factors(lo, hi)
        if not self.store:
            self.store = [np.zeros((self._joints, 64, *field.shape[1:])) for field in fresh]
        if self.count[new].max() >= self.store[0].shape[1]:  # grow by doubling
            self.store = [np.concatenate([f, np.zeros_like(f)], 1) for f in self.store]
        keys = set_keys(lo, hi)
        for j in new:
            slot = self.count[j]
            for store, field in zip(self.store, fresh, strict=True):
                store[j, slot] = field[j]
            self.keys[j, slot] = keys[j]
            self.count[j] += 1
