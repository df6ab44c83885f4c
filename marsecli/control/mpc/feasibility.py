"""The feasibility certificate of the MPC solve: the least terminal level any plan in the
input box reaches, compiled by Numba.

Per joint the reachable terminal errors ē_N form a zonotope c + T·box in the plane; in
w = Cᵀē_N coordinates (P = CCᵀ) the level is |w|², so the least level is the squared distance
from the origin to a convex polygon (:func:`zonotope`, set up once), found exactly on its edges
(:func:`min_level`). A state whose least level exceeds α is outside the feasible region.
"""

from typing import NamedTuple

import numpy as np
from numba import njit
from numpy.typing import NDArray

__all__ = ["Zonotope", "min_level", "zonotope"]


class Zonotope(NamedTuple):
    """Each joint's polygon of reachable terminal errors in w = Cᵀē coordinates, as
    :func:`min_level` reads it (7 joints, 2N edges)."""

    ct: np.ndarray  #: (7, 2, 2) Cᵀ, P = CCᵀ
    c_map: np.ndarray  #: (7, 2, width) the centre's terminal error c = c_map u
    mid: np.ndarray  #: (7, 2) the box centre's image CᵀT(v_lo + v_hi)/2
    edge_a: np.ndarray  #: (7, 2N, 2) each edge's first vertex, around the centre
    edge_d: np.ndarray  #: (7, 2N, 2) each edge's direction
    edge_dd: np.ndarray  #: (7, 2N) its squared length (1 for a degenerate edge)


def zonotope(chol: NDArray, t: NDArray, v_lo: NDArray, v_hi: NDArray, c_map: NDArray) -> Zonotope:
    """The reachable terminal errors of each joint, c + T·box, as a polygon around c in
    w = Cᵀē coordinates (the level is |w|²): generators sorted by angle, 2N edges; from P's
    Cholesky factors ``chol`` (7, 2, 2), T (7, 2, N), the input box (7, N) and c's map."""
    half = 0.5 * (v_hi - v_lo)
    ct = np.swapaxes(chol, 1, 2)
    mid = ct @ t @ (0.5 * (v_hi + v_lo))[..., None]
    gens = np.einsum("jab,jbk->jka", ct, t) * half[..., None]  # (7, N, 2)
    flip = (gens[..., 1] < 0) | ((gens[..., 1] == 0) & (gens[..., 0] < 0))
    gens = np.where(flip[..., None], -gens, gens)
    order = np.argsort(np.arctan2(gens[..., 1], gens[..., 0]), 1)
    gens = np.take_along_axis(gens, order[..., None], 1)
    steps = np.concatenate([2 * gens, -2 * gens], 1)
    joints = chol.shape[0]
    verts = -gens.sum(1)[:, None] + np.concatenate(
        [np.zeros((joints, 1, 2)), np.cumsum(steps, 1)], 1
    )
    edge_a, edge_d = verts[:, :-1], np.diff(verts, axis=1)
    dd = np.einsum("jea,jea->je", edge_d, edge_d)
    return Zonotope(ct, c_map, mid[..., 0], edge_a, edge_d, np.where(dd > 0, dd, 1.0))


@njit(cache=True)
def min_level(zone, u):
    """Σⱼ of the squared distance from the origin to joint j's polygon of reachable terminal
    errors (w = Cᵀē coordinates, the :class:`Zonotope` ``zone``), centred at Cᵀc + mid with
    c = c_map u."""
    ct, c_map, mid, edge_a, edge_d, edge_dd = zone
    total = 0.0
    joints, edges = edge_a.shape[0], edge_a.shape[1]
    width = c_map.shape[2]
    for j in range(joints):
        c0 = 0.0
        c1 = 0.0
        for i in range(width):
            c0 += c_map[j, 0, i] * u[j, i]
            c1 += c_map[j, 1, i] * u[j, i]
        w0 = ct[j, 0, 0] * c0 + ct[j, 0, 1] * c1 + mid[j, 0]
        w1 = ct[j, 1, 0] * c0 + ct[j, 1, 1] * c1 + mid[j, 1]
        inside = True
        best = np.inf
        for e in range(edges):
            a0 = edge_a[j, e, 0] + w0
            a1 = edge_a[j, e, 1] + w1
            d0, d1 = edge_d[j, e, 0], edge_d[j, e, 1]
            if d0 * a1 - d1 * a0 > 0:
                inside = False
            t = min(max(-(a0 * d0 + a1 * d1) / edge_dd[j, e], 0.0), 1.0)
            n0, n1 = a0 + t * d0, a1 + t * d1
            best = min(best, n0 * n0 + n1 * n1)
        if not inside:
            total += best
    return total
