"""The adaptive placement of ε limits (mountopt.pareto.adaptive, ``method = "adaptive"``).

On a front known in closed form, solved by an exact oracle, the placement bisects the largest
gap and the hypervolume is the analytic one; the jumps (AUGMECON2) never place a limit a solve
has shown to be inactive; on the shipped problem every adaptive point is verified with its
limits and the front is the same on local processes as serial (the Dask LocalCluster case is
in tests/test_pareto_executors.py).
"""

from __future__ import annotations

import numpy as np
import pytest

from mountopt.design.pareto import ParetoSettings
from mountopt.executor import ExecutorSettings
from mountopt.pareto import hypervolume
from mountopt.pareto.adaptive import Tried, candidates, next_limits, place, predicted_gain

from test_pareto_hypervolume import brute_force

REFERENCE = 1.1
# Sums of a few products of numbers ≤ 1.1 in another order: round-off ~1e-16; 1e-13 leaves margin.
ROUND_OFF = 1e-13


def linear_oracle(step, limits, nearest):
    """The exact ε-problem of the front z1 = 1 − z2: min z1 s.t. z2 ≤ ε ends at (1 − ε, ε)."""
    return np.array([1.0 - limits[0], limits[0]])


def test_the_first_limit_bisects_the_payoff_gap_and_its_gain_is_the_triangle():
    front = np.array([[0.0, 1.0], [1.0, 0.0]])
    assert np.array_equal(candidates(front), [[0.5]])
    # predicted (0.5, 0.5): its box 0.6² less the strips the payoff points dominate
    # (0.6 × 0.1 + 0.1 × 0.5): exactly the triangle 0.25
    assert abs(predicted_gain(front, np.array([0.5]), REFERENCE) - 0.25) <= ROUND_OFF
    assert np.array_equal(next_limits(front, [], REFERENCE), [0.5])


@pytest.mark.parametrize("level", [1, 2, 3, 4])
def test_on_a_linear_front_the_placement_is_bisection_and_the_hypervolume_exact(level):
    budget = 2 ** level - 1  # then the 2^level gaps are all equal
    payoff = [np.array([0.0, 1.0]), np.array([1.0, 0.0])]
    tried = place(payoff, budget, linear_oracle, REFERENCE)
    limits = sorted(float(t.limits[0]) for t in tried)
    m = 2 ** level
    assert limits == [i / m for i in range(1, m)]  # every dyadic point once, exactly
    front = np.array(payoff + [linear_oracle(0, t.limits, 0) for t in tried])
    # m equal steps on z1 + z2 = 1: the box 1.1², less the half below the line, less the m
    # triangles (1/m)²/2 between the line and the staircase
    analytic = REFERENCE ** 2 - 0.5 - 1.0 / (2 * m)
    assert abs(hypervolume(front, np.full(2, REFERENCE)) - analytic) <= ROUND_OFF
    assert abs(brute_force(front, np.full(2, REFERENCE)) - analytic) <= ROUND_OFF


def test_the_bisection_places_each_next_limit_in_the_largest_gap():
    # after the midpoint, the two half-gaps; an uneven front: the larger gap goes first
    payoff = [np.array([0.0, 1.0]), np.array([1.0, 0.0])]
    seen = []

    def oracle(step, limits, nearest):
        seen.append(float(limits[0]))
        e = limits[0]
        return np.array([(1.0 - e) ** 2, e])  # convex front z1 = (1 − z2)²

    place(payoff, 2, oracle, REFERENCE)
    assert seen[0] == 0.5
    # the gaps after (0.25, 0.5): [0, 0.5] spans 0.75 in z1 and [0.5, 1] 0.25; the area of
    # each gap's box is 0.375 against 0.125, so the next limit is the lower midpoint
    assert seen[1] == 0.25


def test_a_limit_shown_inactive_is_never_placed_again():
    # three terms; a solve at ε = (0.8, 0.8) ended at (0.3, 0.4) in the constrained terms: every
    # ε' in [0.3, 0.8] × [0.4, 0.8] has the same optimum
    front = np.array([[0.0, 0.5, 1.0], [1.0, 0.0, 0.6], [0.9, 1.0, 0.0], [0.2, 0.3, 0.4]])
    tried = [Tried(np.array([0.8, 0.8]), np.array([0.3, 0.4]))]
    inside = [c for c in candidates(front) if np.all(c >= [0.3, 0.4]) and np.all(c <= [0.8, 0.8])]
    assert inside  # the exclusion matters: such candidates exist
    chosen = []
    state = list(tried)
    for _ in range(6):
        limits = next_limits(front, state, REFERENCE)
        if limits is None:
            break
        assert not (np.all(limits >= [0.3, 0.4]) and np.all(limits <= [0.8, 0.8]))
        chosen.append(limits)
        state.append(Tried(limits, None))  # a failed solve: its tighter limits are skipped too
        for earlier in chosen[:-1]:
            assert not np.all(limits <= earlier + 1e-9)
    assert chosen


def test_place_stops_when_nothing_is_predicted_to_gain():
    # one point at the ideal dominates the whole reference box: no candidate adds anything
    tried = place([np.zeros(3)], 5, lambda *a: pytest.fail("no solve expected"), REFERENCE)
    assert tried == []


@pytest.fixture(scope="module")
def shipped(pareto_design):
    return pareto_design


@pytest.fixture(scope="module")
def adaptive3(shipped):
    from mountopt.pareto import pareto_front

    return pareto_front(shipped, ParetoSettings((0, 1, 2), 4, "adaptive"),
                        executor=ExecutorSettings("serial"))


def test_every_adaptive_point_is_verified_with_its_limits(shipped, adaptive3):
    from mountopt.pareto.front import _bounded
    from mountopt.verify import objective_scales, objective_terms, verify

    scales = objective_scales(shipped)
    eps = [p for p in adaptive3.points if p.role == "epsilon"]
    assert 1 <= len(eps) <= 4 and len(adaptive3.front) >= 4
    assert len({p.limits for p in eps}) == len(eps)  # no limit placed twice
    for p in eps:
        assert all(lo < e < hi for lo, e, hi in zip(adaptive3.ideal[1:], p.limits,
                                                   adaptive3.nadir[1:]))
        assert p.result.starts[0].origin == "warm" and len(p.result.starts) == 1
        if p.status == "optimal":
            check = verify(_bounded(shipped, 0, (1, 2), p.limits, scales), p.x)
            assert check.feasible
            terms = objective_terms(shipped, p.x)
            assert p.terms == tuple(terms[k] for k in adaptive3.keys)
    assert adaptive3.evaluations == 1 + sum(p.evaluations for p in adaptive3.points)
    span = adaptive3.nadir - adaptive3.ideal
    normalised = brute_force((adaptive3.values - adaptive3.ideal) / span, np.full(3, REFERENCE))
    assert abs(adaptive3.hypervolume_normalised - normalised) <= 1e-12 * normalised


def test_the_adaptive_front_is_the_same_on_local_processes(shipped, adaptive3):
    from mountopt.pareto import pareto_front

    front = pareto_front(shipped, ParetoSettings((0, 1, 2), 4, "adaptive"),
                         executor=ExecutorSettings("processes", workers=2))
    assert [p.limits for p in front.points] == [p.limits for p in adaptive3.points]
    assert [p.terms for p in front.points] == [p.terms for p in adaptive3.points]
    assert [p.x.tolist() for p in front.points] == [p.x.tolist() for p in adaptive3.points]
    assert front.hypervolume == adaptive3.hypervolume


# --- interpolated designs between neighbouring front points -----------------------------------

def test_neighbours_are_consecutive_for_two_terms_and_delaunay_edges_for_three():
    from mountopt.pareto.interpolate import fractions, neighbour_edges

    two = np.array([[0.0, 1.0], [1.0, 0.0], [0.4, 0.5]])
    assert neighbour_edges(two) == [(0, 2), (1, 2)]  # sorted by the constrained term
    # three terms: a square of constrained values and its centre; the Delaunay triangulation
    # joins the centre to every corner and the corners along the sides (no diagonal)
    square = np.array([[0.5, 0.0, 0.0], [0.5, 1.0, 0.0], [0.5, 0.0, 1.0], [0.5, 1.0, 1.0],
                       [0.2, 0.5, 0.5]])
    assert neighbour_edges(square) == [(0, 1), (0, 2), (0, 4), (1, 3), (1, 4), (2, 3), (2, 4),
                                       (3, 4)]
    collinear = np.array([[0.0, 0.0, 1.0], [0.5, 0.5, 0.5], [1.0, 1.0, 0.0]])
    assert neighbour_edges(collinear) == [(0, 1), (1, 2)]  # no triangulation: a chain
    assert np.array_equal(fractions(3), [0.25, 0.5, 0.75])


@pytest.fixture(scope="module")
def interpolated2(shipped):
    from mountopt.pareto import pareto_front

    return pareto_front(shipped, ParetoSettings((0, 2), 3, "adaptive", interpolate=2),
                        executor=ExecutorSettings("serial"))


def test_interpolated_designs_are_verified_and_counted(shipped, interpolated2):
    from mountopt.verify import objective_terms, verify

    front = interpolated2
    between = [p for p in front.points if p.role == "interpolated"]
    optima = [p for p in front.points if p.role != "interpolated"]
    assert between and all(p.status == "feasible" and p.attempts == 0 for p in between)
    for p in between:
        assert verify(shipped, p.x).feasible  # re-verified here
        terms = objective_terms(shipped, p.x)
        assert p.terms == tuple(terms[k] for k in front.keys)
        assert p.result.starts == () and "not an ε-optimum" in p.result.message
    # every verifier call on a design between neighbours is an evaluation, feasible or not
    assert front.evaluations == 1 + sum(p.evaluations for p in optima) + \
        front.interpolation_calls
    assert front.interpolation_calls >= len(between)
    # points only add to a hypervolume
    assert front.hypervolume_normalised >= front.hypervolume_normalised_optima
    span = front.nadir - front.ideal
    expected = brute_force((front.values - front.ideal) / span, np.full(2, REFERENCE))
    assert abs(front.hypervolume_normalised - expected) <= 1e-12 * expected


def test_a_gap_narrower_than_the_floor_is_not_split_again():
    from mountopt.pareto.adaptive import MIN_GAP, candidates

    # two terms: the constrained term's values 0, 0.4, 0.4 + MIN_GAP/2, 1 -> gaps 0.4, MIN_GAP/2,
    # 0.6 - MIN_GAP/2: only the two wide gaps give a midpoint
    front = np.array([[0.9, 0.4], [0.5, 0.4 + MIN_GAP / 2]])
    np.testing.assert_allclose(candidates(front)[:, 0],
                               [0.2, 0.5 * (0.4 + MIN_GAP / 2 + 1.0)], rtol=0, atol=1e-15)


def test_the_counts_keep_optima_and_interpolated_designs_apart():
    from mountopt.pareto.front import ParetoFront, ParetoPoint

    def point(role, status, on_front):
        return ParetoPoint(0, role, (), status, (0.0, 0.0), np.zeros(1), None, 0, 0,
                           on_front=on_front)

    points = (point("payoff", "optimal", True), point("epsilon", "optimal", True),
              point("epsilon", "infeasible", False), point("interpolated", "feasible", True),
              point("interpolated", "feasible", True))
    front = ParetoFront.__new__(ParetoFront)  # only the fields the counts read
    object.__setattr__(front, "points", points)
    object.__setattr__(front, "interpolation_calls", 3)
    counts = front.counts
    assert (counts["solved"], counts["verified"], counts["infeasible"]) == (3, 2, 1)
    assert (counts["interpolated"], counts["front"], counts["front_interpolated"]) == (2, 4, 2)
