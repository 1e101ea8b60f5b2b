"""Hypervolume-driven placement of ε limits (``method = "adaptive"``, docs/pareto.md).

A uniform ε grid spends solves where a limit is inactive: the point reproduces its neighbour
and adds nothing to the front. The adaptive sweep places one ε-problem at a time where the
current front most likely gains hypervolume, in the normalised space of the payoff table
(``z = (f − ideal)/(nadir − ideal)``, the first term minimised, the others bounded by ``ε``):

* **Candidates**: for each constrained term, the midpoints between consecutive distinct values
  of ``{0, 1}`` and that term over the current front; for three terms their cross product.
* **Predicted point**: at candidate ``ε``, the ε-problem's optimum has a ``z_1`` no lower than
  that of a verified point ``q_L`` at looser limits (``z_c(q_L) ≥ ε``: tightening cannot lower
  the minimum) and no higher than that of a verified point ``q_U`` feasible for ``ε``
  (``z_c(q_U) ≤ ε``). The prediction interpolates linearly between the nearest such two (by
  distance in the constrained terms): ``z_1 = U + (L − U) d_U / (d_U + d_L)``, which for two
  terms at a gap's midpoint is the chord's midpoint. With one side unknown, the
  inverse-distance-squared mean of the front's ``z_1``, within the known bound (a bound alone,
  ``L = 0`` or ``U = 1 + margin``, is so optimistic that the placement would keep refining one
  corner).
* **Smallest gap**: a gap narrower than :data:`MIN_GAP` (normalised) is not split again. The
  prediction brackets a candidate only by points at all-looser or all-tighter limits, so in a
  gap whose new points land beside, not inside, its bracket the same gain is predicted at
  every halving; this floor ends such a run (it found 8 of 40 solves of the shipped front
  adding 0.01 % of its hypervolume together).
* **Score**: the hypervolume the predicted point would add to the front (exact,
  :func:`~mountopt.pareto.hypervolume.hypervolume`); the largest wins, ties to the first
  candidate (lowest ``ε``, in lexicographic order), so the placement is deterministic.
* **Jumps** (AUGMECON2's bypass, Mavrotas & Florios 2013, for any number of limits): a solve at
  ``ε`` that ends at ``p`` is the optimum of every ``ε'`` with ``z_c(p) ≤ ε' ≤ ε`` (``p`` is
  feasible there and optimal for the looser ``ε``), so those candidates are never placed.
  A solve at ``ε`` without a verified point excludes every tighter ``ε' ≤ ε`` (likely
  infeasible too).

The functions here are pure NumPy on normalised values; :mod:`.front` runs the solves.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .hypervolume import hypervolume, non_dominated

__all__ = ["Tried", "candidates", "next_limits", "predicted_gain", "place", "MIN_GAP"]

MIN_GAP = 1e-3
"""Narrowest gap between consecutive values of a constrained term that is split again [-]
(normalised: a thousandth of the term's payoff range)."""


@dataclass(frozen=True)
class Tried:
    """An ε-problem already solved, in normalised units.

    Attributes
    ----------
    limits : (k − 1,) array [-]
        The normalised ε of the constrained terms.
    reached : (k − 1,) array [-] or None
        The constrained terms of its verified optimum; None when the solve has no verified point.
    """

    limits: np.ndarray
    reached: np.ndarray | None


def candidates(front: np.ndarray) -> np.ndarray:
    """Candidate normalised ε of the constrained terms: per term the midpoints between
    consecutive distinct values of ``{0, 1}`` and that term over ``front`` (clipped to
    ``[0, 1]``) at least :data:`MIN_GAP` apart, crossed for two constrained terms.

    Parameters
    ----------
    front : (n, k) array [-]
        The normalised front (column 0 the minimised term).

    Returns
    -------
    (m, k − 1) array [-], sorted lexicographically
    """
    axes = []
    for j in range(1, front.shape[1]):
        values = np.unique(np.clip(np.concatenate([[0.0, 1.0], front[:, j]]), 0.0, 1.0))
        wide = np.diff(values) >= MIN_GAP
        axes.append(0.5 * (values[:-1] + values[1:])[wide])
    grid = np.meshgrid(*axes, indexing="ij")
    return np.column_stack([g.ravel() for g in grid])


def predicted_gain(front: np.ndarray, limits: np.ndarray, reference: float) -> float:
    """The hypervolume a solve at normalised ``limits`` is predicted to add to ``front``.

    Parameters
    ----------
    front : (n, k) array [-]
        The normalised verified front.
    limits : (k − 1,) array [-]
    reference : float [-]
        The normalised reference point, the same in every term.

    Returns
    -------
    float [-]
    """
    constrained = front[:, 1:]
    distance = np.sqrt(np.sum((constrained - limits) ** 2, axis=1))
    feasible = np.all(constrained <= limits, axis=1)
    looser = np.all(constrained >= limits, axis=1)
    if feasible.any() and looser.any():
        # linear between the nearest known point on each side: for two terms, at a gap's
        # midpoint, the chord's midpoint
        near_u = np.flatnonzero(feasible)[np.argmin(distance[feasible])]
        near_l = np.flatnonzero(looser)[np.argmin(distance[looser])]
        d_u, d_l = distance[near_u], distance[near_l]
        upper, lower = front[near_u, 0], front[near_l, 0]
        guess = upper + (lower - upper) * (d_u / (d_u + d_l) if d_u + d_l > 0.0 else 0.5)
    else:
        # one side unknown: the inverse-distance mean of the front, within the known bound
        upper = front[feasible, 0].min() if feasible.any() else reference
        lower = front[looser, 0].max() if looser.any() else 0.0
        if np.any(distance == 0.0):
            guess = front[distance == 0.0, 0].min()
        else:
            weights = distance ** -2.0
            guess = float(weights @ front[:, 0] / weights.sum())
        guess = min(max(guess, lower), upper)
    point = np.concatenate([[guess], limits])
    ref = np.full(front.shape[1], reference)
    if np.any(point >= ref):
        return 0.0
    # what the point adds: its box less the part the front already dominates
    clipped = np.maximum(front, point)
    return float(np.prod(ref - point) - hypervolume(clipped, ref))


def _excluded(limits: np.ndarray, tried: list, tolerance: float) -> bool:
    for t in tried:
        if t.reached is None:
            if np.all(limits <= t.limits + tolerance):
                return True  # tighter than a solve without a verified point
        elif np.all(limits >= t.reached - tolerance) and np.all(limits <= t.limits + tolerance):
            return True  # the jump: that solve's optimum is this problem's too
    return False


def next_limits(front: np.ndarray, tried: list, reference: float,
                tolerance: float = 1e-9) -> np.ndarray | None:
    """The normalised ε of the next solve, or None when no candidate is predicted to add
    hypervolume.

    Parameters
    ----------
    front : (n, k) array [-]
        The normalised values of every verified point so far (dominated ones are dropped here).
    tried : list of Tried
        Every ε-problem solved so far.
    reference : float [-]
        The normalised reference point (``1 + REFERENCE_MARGIN``).
    tolerance : float [-]
        Normalised limits this close are the same.

    Returns
    -------
    (k − 1,) array [-] or None
    """
    front = np.asarray(front, dtype=float)
    front = front[non_dominated(front)]
    best, best_gain = None, 0.0
    for limits in candidates(front):
        if _excluded(limits, tried, tolerance):
            continue
        gain = predicted_gain(front, limits, reference)
        if gain > best_gain:
            best, best_gain = limits, gain
    return best


def place(values, budget: int, solve, reference: float) -> list:
    """Up to ``budget`` solves, each at :func:`next_limits` of the front so far.

    Parameters
    ----------
    values : sequence of (k,) arrays [-]
        The normalised terms of the verified points to start from (the payoff rows).
    budget : int
        Solves at most; fewer when no candidate is predicted to add hypervolume.
    solve : callable
        ``solve(step, limits, nearest)``: solve the ε-problem at normalised ``limits`` (warm
        from ``nearest``, the index in the list of verified points so far, payoff rows first,
        of the one whose constrained terms are nearest to ``limits``); returns the normalised
        terms of its verified optimum, or None.
    reference : float [-]
        The normalised reference point.

    Returns
    -------
    list of Tried
        In the order solved.
    """
    values = [np.asarray(v, dtype=float) for v in values]
    tried = []
    for step in range(budget):
        limits = next_limits(np.array(values), tried, reference)
        if limits is None:
            break
        nearest = int(np.argmin([np.sum((v[1:] - limits) ** 2) for v in values]))
        z = solve(step, limits, nearest)
        if z is not None:
            values.append(np.asarray(z, dtype=float))
        tried.append(Tried(limits, None if z is None else values[-1][1:]))
    return tried
