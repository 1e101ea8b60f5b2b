"""The exact hypervolume (2 and 3 objectives) and the non-dominated filter of mountopt.pareto.

Reference: a brute-force union of the boxes ``[p, r]`` over the grid the points' coordinates
compress to (every cell is either inside some box or not, so the sum of the covered cells is
exact), and the definition of dominance checked pair by pair.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mountopt.pareto import hypervolume, non_dominated

# Sums of at most a few hundred products of numbers ≤ 1 in another order: round-off is
# ~1e-15 of the total; 1e-12 relative leaves a margin, with an absolute floor of 1e-14 for
# volumes that are zero (every point outside the reference box).
RELATIVE, FLOOR = 1e-12, 1e-14


def brute_force(points, ref) -> float:
    """The measure of the union of the boxes [p, ref] over the compressed grid."""
    points = np.asarray(points, dtype=float).reshape(-1, len(ref))
    points = points[np.all(points < ref, axis=1)]
    if len(points) == 0:
        return 0.0
    axes = [np.unique(np.append(points[:, d], ref[d])) for d in range(len(ref))]
    total = 0.0
    for cell in itertools.product(*[range(len(a) - 1) for a in axes]):
        corner = np.array([axes[d][i] for d, i in enumerate(cell)])
        if np.any(np.all(points <= corner, axis=1)):
            total += float(np.prod([axes[d][i + 1] - axes[d][i] for d, i in enumerate(cell)]))
    return total


def point_sets(dimension: int):
    coordinate = st.floats(0.0, 1.25, allow_nan=False, width=32)  # some beyond the reference 1
    return st.lists(st.lists(coordinate, min_size=dimension, max_size=dimension),
                    min_size=0, max_size=9 if dimension == 3 else 14)


@given(points=point_sets(2))
def test_the_2d_hypervolume_is_the_union_of_boxes(points):
    ref = np.array([1.0, 1.0])
    expected = brute_force(points, ref)
    assert abs(hypervolume(np.array(points).reshape(-1, 2), ref) - expected) <= \
        RELATIVE * expected + FLOOR


@given(points=point_sets(3))
def test_the_3d_hypervolume_is_the_union_of_boxes(points):
    ref = np.array([1.0, 1.0, 1.0])
    expected = brute_force(points, ref)
    assert abs(hypervolume(np.array(points).reshape(-1, 3), ref) - expected) <= \
        RELATIVE * expected + FLOOR


def test_known_volumes():
    assert hypervolume([[0.0, 0.0]], [2.0, 3.0]) == 6.0
    # two boxes of 2 × 1 and 1 × 2 overlapping in a unit square: 3
    assert hypervolume([[0.0, 1.0], [1.0, 0.0]], [2.0, 2.0]) == 3.0
    # a point on the reference plane adds nothing; a dominated one neither
    assert hypervolume([[0.0, 0.0, 0.0], [2.0, 0.0, 0.0], [0.5, 0.5, 0.5]], [1.0, 1.0, 1.0]) == 1.0
    assert hypervolume(np.zeros((0, 3)), [1.0, 1.0, 1.0]) == 0.0
    with pytest.raises(ValueError, match="2 or 3 objectives"):
        hypervolume([[0.0] * 4], [1.0] * 4)


@given(points=st.lists(st.lists(st.integers(0, 4), min_size=3, max_size=3), max_size=12))
def test_non_dominated_is_the_definition(points):
    # Integer coordinates make ties and repeated points frequent.
    p = np.array(points, dtype=float).reshape(-1, 3)
    keep = non_dominated(p)
    for i in range(len(p)):
        dominated = any(np.all(p[j] <= p[i]) and np.any(p[j] < p[i]) for j in range(len(p)))
        repeated = any(np.all(p[j] == p[i]) for j in range(i))
        assert keep[i] == (not dominated and not repeated)


def test_the_tolerance_merges_round_off_twins_and_nan_rows_are_dropped():
    p = np.array([[1.0, 2.0], [1.0 + 1e-9, 2.0 - 1e-9], [0.5, 3.0], [np.nan, 0.0]])
    assert non_dominated(p).tolist() == [True, True, True, False]
    assert non_dominated(p, tolerance=1e-6).tolist() == [True, False, True, False]


def test_pymoo_agrees_when_installed():
    hv = pytest.importorskip("pymoo.indicators.hv")
    rng = np.random.default_rng(3)
    points = rng.random((30, 3))
    ref = np.array([1.1, 1.1, 1.1])
    ours = hypervolume(points, ref)
    assert abs(hv.HV(ref_point=ref)(points) - ours) <= RELATIVE * ours
