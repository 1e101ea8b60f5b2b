"""Pareto fronts by ε-constraint sweeps (mountopt.pareto), the objective_limit constraint kind
and the [optimize.pareto] table.

The front is checked against its definition, not against a pinned output: every point is
re-verified here, no verified point dominates a point of the front, the ε rows are in the
verifier's table and hold, every ε point was warm-started, and the hypervolume is the
brute-force union of boxes (tests/test_pareto_hypervolume.py).
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from mountopt import load_problem, parse_problem
from mountopt.design import design_problem
from mountopt.design.kinds import kind_of
from mountopt.design.kinds.objective_limit import ObjectiveLimit, limit_constraint
from mountopt.design.kinds.tra_misalignment import TRAMisalignmentLimit
from mountopt.design.pareto import ParetoSettings, pareto_settings
from mountopt.errors import ProblemFileError
from mountopt.verify import objective_scales, objective_terms, verify

pytest.importorskip("casadi")
from mountopt.nlp import build_layout_nlp  # noqa: E402
from mountopt.pareto import pareto_front  # noqa: E402
from mountopt.pareto.front import _bounded  # noqa: E402

from nlp_cases import nlp_and_verifier_at_random_point  # noqa: E402
from test_pareto_hypervolume import brute_force  # noqa: E402

# The NLP's rows are the verifier's formulas in CasADi: round-off only (tests/test_nlp_parity.py).
PARITY = 1e-10


@pytest.fixture(scope="module")
def shipped(repo_root):
    problem = load_problem(repo_root / "problems" / "pareto-4cyl.toml")
    return problem, design_problem(problem)


@pytest.fixture(scope="module")
def front2(shipped):
    """Two terms of the shipped problem: chassis response at idle against full-load travel."""
    _, design = shipped
    return pareto_front(design, ParetoSettings((0, 2), 4))


def test_every_point_of_the_front_is_verified_with_its_limits(shipped, front2):
    _, design = shipped
    scales = objective_scales(design)
    assert len(front2.front) >= 3
    for point in front2.front:
        assert point.status == "optimal"
        # re-verified here, against the problem's own constraints and against the ε-problem
        assert verify(design, point.x).feasible
        if point.role == "epsilon":
            bounded = _bounded(design, 0, (2,), point.limits, scales)
            check = verify(bounded, point.x)
            assert check.feasible
            (row,) = [c for c in check.checks if c.kind == "objective_limit"
                      and c.constraint != "idle force"]  # the file's own bound is named
            assert row.upper == point.limits[0] and row.value <= row.upper * (1 + 1e-6)
        terms = objective_terms(design, point.x)
        assert point.terms == tuple(terms[k] for k in front2.keys)  # the same verifier numbers


def test_no_verified_point_dominates_the_front_and_it_is_a_staircase(front2):
    verified = np.array([p.terms for p in front2.points if p.status == "optimal"])
    for point in front2.front:
        f = np.array(point.terms)
        assert not any(np.all(v <= f) and np.any(v < f - 1e-5 * (front2.nadir - front2.ideal))
                       for v in verified)
    values = front2.values[np.argsort(front2.values[:, 0])]
    assert np.all(np.diff(values[:, 1]) < 0)  # more chassis response buys less travel


def test_the_sweep_runs_loose_to_tight_from_warm_starts(front2):
    eps = [p for p in front2.points if p.role == "epsilon"]
    limits = [p.limits[0] for p in eps]
    assert limits[0] == pytest.approx(front2.nadir[1]) and np.all(np.diff(limits) < 0)
    assert limits[-1] > front2.ideal[1]  # the ideal itself is the payoff row's point
    assert all(p.result.starts[0].origin == "warm" for p in eps)
    # from the second point on, the neighbour's multipliers came too (same NLP structure):
    # IPOPT then needs few iterations
    assert all(p.result.starts[0].iterations > 0 for p in eps)


def test_payoff_hypervolume_and_evaluations_are_consistent(front2):
    payoff = [p for p in front2.points if p.role == "payoff"]
    assert np.array_equal(front2.payoff, np.array([p.terms for p in payoff]))
    assert np.array_equal(front2.ideal, np.diag(front2.payoff))
    assert np.array_equal(front2.nadir, front2.payoff.max(axis=0))
    span = front2.nadir - front2.ideal
    assert np.allclose(front2.reference, front2.nadir + 0.1 * span, rtol=1e-15)
    hv = brute_force(front2.values, front2.reference)
    assert abs(front2.hypervolume - hv) <= 1e-12 * hv  # round-off of two summation orders
    normalised = brute_force((front2.values - front2.ideal) / span, np.full(2, 1.1))
    assert abs(front2.hypervolume_normalised - normalised) <= 1e-12 * normalised
    assert front2.evaluations == 1 + sum(p.evaluations for p in front2.points)
    for p in front2.points:  # IPOPT's counted calls plus the verifier's
        ipopt = sum(sum(s.evaluations.values()) for s in p.result.starts)
        assert ipopt > 0 and p.evaluations >= ipopt + len(p.result.starts) + 1


# --- objective_limit: the ε row, one definition per term --------------------------------------

def test_limit_constraint_uses_the_kinds_own_smooth_form(shipped):
    _, design = shipped
    chassis, misalignment, travel = design.objectives
    assert isinstance(limit_constraint(chassis, 0.01, 0.02), ObjectiveLimit)
    assert limit_constraint(misalignment, 2.0) == TRAMisalignmentLimit(2.0)
    row = limit_constraint(travel, 0.03, 0.05)
    assert (row.max_value, row.scale, row.objective) == (0.03, 0.05, travel)


def test_the_nlp_rows_of_the_limits_are_the_verifiers(shipped):
    _, design = shipped
    chassis, _, travel = design.objectives
    bounded = dataclasses.replace(design, constraints=design.constraints + (
        limit_constraint(chassis, 0.01, 0.015), limit_constraint(travel, 0.05, 0.06)))
    nlp = build_layout_nlp(bounded)
    for seed in range(3):
        at = nlp_and_verifier_at_random_point(bounded, nlp, seed)
        rows = [(r, v) for r, v in zip(at["rows"], at["values"]) if r.kind == "objective_limit"]
        assert len(rows) == 3  # the file's idle-force bound and the two ε rows
        for row, value in rows:
            expected = at["table"][row.name].value
            assert abs(value - expected) <= PARITY * abs(expected)


def _with(repo_root, edit) -> dict:
    data = tomllib.loads((repo_root / "problems" / "pareto-4cyl.toml").read_text("utf-8"))
    edit(data["optimize"])
    return data


def test_objective_limit_from_a_file(repo_root):
    def edit(section):
        section["constraints"].append({"kind": "objective_limit", "objective": "load_travel",
                                       "case": "full_load_first", "axes": ["u"], "max": 0.04,
                                       "name": "travel"})

    design = design_problem(parse_problem(_with(repo_root, edit), source="f.toml"))
    c = design.constraints[-1]
    assert kind_of(c).kind == "objective_limit" and c.max_value == 0.04 and c.scale == 0.04
    assert c.objective.axes == (0,) and c.objective.case.name == "full_load_first"
    rows = [r for r in verify(design, design.space.baseline).checks if r.constraint == "travel"]
    assert rows[0].name.startswith("travel: load_travel[full_load_first] ≤ 0.04 m")


@pytest.mark.parametrize("entry, key, words", [
    ({"objective": "chassis_reponse", "max": 1.0}, "constraints[3].objective",
     "did you mean 'chassis_response'"),
    ({"objective": "chassis_response"}, "constraints[3].max", "expected a number"),
    ({"objective": "load_travel", "case": "full_load_first", "order": 2, "max": 1.0},
     "constraints[3].order", "takes only"),
])
def test_objective_limit_errors_are_one_line(repo_root, entry, key, words):
    data = _with(repo_root, lambda s: s["constraints"].append({"kind": "objective_limit",
                                                               **entry}))
    with pytest.raises(ProblemFileError) as info:
        design_problem(parse_problem(data, source="f.toml"))
    message = str(info.value)
    assert "\n" not in message and f"optimize.{key}" in message and words in message


# --- [optimize.pareto] ------------------------------------------------------------------------

def test_pareto_settings_by_key_or_position(repo_root, shipped):
    problem, design = shipped
    assert pareto_settings(problem, design) == ParetoSettings((0, 1, 2), 10, "adaptive",
                                                             predict=60)
    data = _with(repo_root, lambda s: s.__setitem__("pareto", {"objectives": [3, 1]}))
    problem2 = parse_problem(data, source="f.toml")
    settings = pareto_settings(problem2, design_problem(problem2))
    assert settings == ParetoSettings((2, 0), 9)  # 9 points by default for two terms
    assert settings.terms(design)[0].kind == "load_travel"
    data = _with(repo_root, lambda s: s.__setitem__("pareto", {"objectives": [1, 3],
                                                               "method": "adaptive"}))
    problem3 = parse_problem(data, source="f.toml")
    # at most 20 ε-problems by default for the adaptive placement
    assert pareto_settings(problem3, design_problem(problem3)) == \
        ParetoSettings((0, 2), 20, "adaptive")


@pytest.mark.parametrize("table, key, words", [
    ({"objectives": ["chassis_response"]}, "optimize.pareto.objectives", "2 or 3"),
    ({"objectives": ["chassis_response", "travel"]}, "optimize.pareto.objectives[1]",
     "expected one of ['chassis_response'"),
    ({"objectives": [1, "chassis_response"]}, "optimize.pareto.objectives[1]", "once"),
    ({"objectives": [1, 4]}, "optimize.pareto.objectives[1]", "position 1 … 3"),
    ({"objectives": [1, 2], "points": 1}, "optimize.pareto.points", "≥ 2"),
    ({"objectives": [1, 2], "point": 3}, "optimize.pareto.point", "did you mean 'points'"),
    ({"objectives": [1, 2], "interpolate": 21}, "optimize.pareto.interpolate", "≤ 20"),
    ({"objectives": [1, 2], "method": "nsga"}, "optimize.pareto.method",
     "expected one of ['grid', 'adaptive']"),
])
def test_pareto_settings_errors_are_one_line(repo_root, table, key, words):
    data = _with(repo_root, lambda s: s.__setitem__("pareto", table))
    problem = parse_problem(data, source="f.toml")
    with pytest.raises(ProblemFileError) as info:
        pareto_settings(problem, design_problem(problem))
    message = str(info.value)
    assert "\n" not in message and key in message and words in message and "f.toml" in message


def test_no_pareto_table_is_a_one_line_error(repo_root):
    problem = load_problem(repo_root / "problems" / "paper-4cyl-tra.toml")
    with pytest.raises(ProblemFileError, match=r"optimize\.pareto.*docs/pareto\.md"):
        pareto_settings(problem, design_problem(problem))
