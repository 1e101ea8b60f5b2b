"""Non-dominated filtering and the exact hypervolume of 2 or 3 objectives (minimised).

The hypervolume of a point set ``P`` against a reference point ``r`` is the measure of the
region dominated by ``P`` and bounded by ``r``: the union of the boxes ``[p, r]``. Two
objectives: sort by the first and sum the slabs (O(n log n)). Three: sort by the third and
sweep, each slab ``[z_i, z_{i+1}]`` adding the 2-D hypervolume of the points with ``z ≤ z_i``
(O(n² log n), ample for the tens of points of an ε-constraint front). Points not strictly
better than ``r`` in every objective contribute nothing. ``tests/test_pareto_hypervolume.py``
checks both against a brute-force union of boxes over the compressed grid.
"""

from __future__ import annotations

import numpy as np

__all__ = ["non_dominated", "hypervolume"]


def non_dominated(points, tolerance=0.0) -> np.ndarray:
    """Mask of the points no other point dominates (minimisation).

    ``q`` dominates ``p`` when ``q ≤ p + tol`` in every objective and ``q < p − tol`` in one.
    Of points equal to within ``tol`` in every objective, the first is kept. Rows with a NaN
    are dominated (never on a front).

    Parameters
    ----------
    points : (n, m) array
    tolerance : float or (m,) array, optional
        Per objective, in its unit: differences this small are round-off (an ε-constraint point
        that reproduces a payoff optimum to the solver's tolerance).

    Returns
    -------
    (n,) bool array
    """
    points = np.asarray(points, dtype=float)
    n = len(points)
    tol = np.broadcast_to(np.asarray(tolerance, dtype=float), points.shape[1:] or (0,))
    keep = ~np.isnan(points).any(axis=1) if n else np.zeros(0, bool)
    valid = keep.copy()
    for i in range(n):
        if not valid[i]:
            continue
        others = points[valid]
        dominated = np.all(others <= points[i] + tol, axis=1) & \
            np.any(others < points[i] - tol, axis=1)
        before = points[:i][valid[:i]]
        equal_before = np.all(np.abs(before - points[i]) <= tol, axis=1)
        if dominated.any() or equal_before.any():
            keep[i] = False
    return keep


def _hv2(points: np.ndarray, ref: np.ndarray) -> float:
    """2-D hypervolume of points already inside the reference box."""
    if len(points) == 0:
        return 0.0
    order = np.lexsort((points[:, 1], points[:, 0]))  # by x, ties by y
    xs, ys = points[order, 0], points[order, 1]
    # Sum of strips: each staircase corner (x_i, y_i) covers [x_i, ref_x] × [y_i, y_prev).
    total, prev_y = 0.0, ref[1]
    for x, y in zip(xs, ys):
        if y < prev_y:
            total += (ref[0] - x) * (prev_y - y)
            prev_y = y
    return float(total)


def hypervolume(points, reference) -> float:
    """Exact hypervolume of ``points`` (minimised) up to ``reference``.

    Parameters
    ----------
    points : (n, m) array, m = 2 or 3
        Objective values; dominated points and NaN rows may be included (they add nothing).
    reference : (m,) array
        The reference point (worse than every point of interest in every objective).

    Returns
    -------
    float
        In the product of the objectives' units.
    """
    points = np.asarray(points, dtype=float).reshape(-1, len(reference))
    ref = np.asarray(reference, dtype=float)
    if ref.size not in (2, 3):
        raise ValueError(f"the exact hypervolume is written for 2 or 3 objectives, not {ref.size}")
    inside = points[np.all(points < ref, axis=1) & ~np.isnan(points).any(axis=1)]
    if ref.size == 2:
        return _hv2(inside, ref)
    if len(inside) == 0:
        return 0.0
    inside = inside[np.argsort(inside[:, 2], kind="stable")]
    total = 0.0
    for i in range(len(inside)):
        top = inside[i + 1, 2] if i + 1 < len(inside) else ref[2]
        if top > inside[i, 2]:
            total += _hv2(inside[: i + 1, :2], ref[:2]) * (top - inside[i, 2])
    return float(total)
