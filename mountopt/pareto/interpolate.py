"""Verified designs between neighbouring points of a front (``[optimize.pareto] interpolate``).

The ε-constraint points are optima, but few; the hypervolume rewards coverage. Between two
neighbouring front points the designs on the segment ``x(t) = (1 − t) x_a + t x_b`` are often
close to the front too (a smooth, connected Pareto set), and each costs one verifier call — the
same unit as one NSGA-II evaluation. ``interpolate = m`` evaluates ``t = 1/(m+1) … m/(m+1)`` on
every edge between neighbours; a design counts only when the NumPy verifier finds it feasible
(it is then a verified feasible layout, *not* an optimum of any ε-problem: its role is
``interpolated``, its status ``feasible``), and only where no other verified point dominates it.

Neighbours: for two terms, consecutive points along the front; for three, the edges of the
Delaunay triangulation of the front's constrained terms (normalised), or consecutive points in
that projection sorted lexicographically when the points are too few or collinear for one.
The bounds of the design space are a box, so every ``x(t)`` is inside them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["Interpolated", "neighbour_edges", "fractions"]


@dataclass(frozen=True)
class Interpolated:
    """A verified design between two front points: the fields of a
    :class:`~mountopt.nlp.solve.LayoutResult` the Pareto reports read, without a solve.

    Attributes
    ----------
    x : (n,) array [SI]
    vehicle : Vehicle
        The numeric vehicle of ``x``.
    verification : Verification
        The verifier's table at ``x`` (feasible).
    message : str
        Where it comes from (its two front points and ``t``).
    status : str
        ``"feasible"``: verified, not an optimum.
    starts : tuple
        Empty: no IPOPT run.
    multipliers : dict
        Empty.
    """

    x: np.ndarray
    vehicle: object
    verification: object
    message: str
    status: str = "feasible"
    starts: tuple = ()
    multipliers: dict = field(default_factory=dict)


def fractions(count: int) -> np.ndarray:
    """``t = 1/(count+1) … count/(count+1)``: ``count`` equally spaced interior points."""
    return np.arange(1, count + 1) / (count + 1)


def neighbour_edges(values: np.ndarray) -> list:
    """Pairs ``(i, j)``, ``i < j``, of neighbouring points of a front, sorted.

    Parameters
    ----------
    values : (n, k) array [-]
        The normalised front, k = 2 or 3 (column 0 the minimised term).

    Returns
    -------
    list of (int, int)
    """
    values = np.asarray(values, dtype=float)
    n = len(values)
    if n < 2:
        return []
    if values.shape[1] == 3 and n >= 3:
        from scipy.spatial import Delaunay, QhullError

        try:
            simplices = Delaunay(values[:, 1:]).simplices
        except QhullError:  # collinear or repeated points: no triangulation
            simplices = None
        if simplices is not None:
            edges = {tuple(sorted((int(s[a]), int(s[b]))))
                     for s in simplices for a in range(3) for b in range(a + 1, 3)}
            return sorted(edges)
    order = np.lexsort(values[:, :0:-1].T)  # along the constrained terms, last key first
    return sorted(tuple(sorted((int(order[i]), int(order[i + 1])))) for i in range(n - 1))
