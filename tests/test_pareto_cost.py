"""The cost of the Pareto sweep's ε-solves (docs/pareto.md, "Cost of a solve").

* A warm start passes IPOPT multipliers only to an NLP of the same layout (the ε-problems of
  one sweep); a payoff row's optimum starts an ε-problem from its design alone.
* ``solve_layout(warm_options=…)`` reaches IPOPT for the warm start only, and is scoped to it.
* On the shipped problem, the ε-solves' options (:data:`mountopt.pareto.front.EPSILON_IPOPT`)
  give the same front for fewer model evaluations.
"""

from __future__ import annotations

import pytest

pytest.importorskip("casadi")

import mountopt  # noqa: E402
from mountopt.design import design_problem  # noqa: E402
from mountopt.design.pareto import ParetoSettings  # noqa: E402
from mountopt.nlp import build_layout_nlp  # noqa: E402
from mountopt.nlp.solve import _fits, _layout, solve_layout  # noqa: E402
from mountopt.pareto import front as front_module  # noqa: E402
from mountopt.pareto import pareto_front  # noqa: E402
from mountopt.pareto.front import _bounded, _single  # noqa: E402
from mountopt.verify import objective_scales  # noqa: E402

from nlp_cases import crossing_problem  # noqa: E402


@pytest.fixture(scope="module")
def design(repo_root):
    return design_problem(mountopt.load_problem(repo_root / "problems" / "pareto-4cyl.toml"))


def _multipliers(nlp, layout=True):
    n_w, n_g = nlp.size
    out = {"lam_x": [0.0] * n_w, "lam_g": [0.0] * n_g}
    if layout:
        out["layout"] = _layout(nlp)
    return out


def test_epsilon_problems_share_a_layout_and_a_payoff_row_has_another(design):
    scales = objective_scales(design)
    loose = build_layout_nlp(_bounded(design, 0, (1, 2), (5.0, 0.08), scales))
    tight = build_layout_nlp(_bounded(design, 0, (1, 2), (0.5, 0.03), scales))
    payoff = build_layout_nlp(_single(design, 0))
    # the ε limits are in the rows' names, not in their layout
    assert _layout(loose) == _layout(tight)
    assert _fits(_multipliers(loose), tight)
    assert _layout(payoff) != _layout(loose)
    assert not _fits(_multipliers(payoff), loose)
    assert not _fits({}, loose)


def test_multipliers_without_a_layout_need_the_same_sizes(design):
    scales = objective_scales(design)
    eps = build_layout_nlp(_bounded(design, 0, (1, 2), (5.0, 0.08), scales))
    payoff = build_layout_nlp(_single(design, 0))
    assert _fits(_multipliers(eps, layout=False), eps)
    assert not _fits(_multipliers(payoff, layout=False), eps)
    # the same sizes but another layout: refused
    moved = _multipliers(eps)
    moved["layout"] = (moved["layout"][0], tuple(reversed(moved["layout"][1])))
    assert not _fits(moved, eps)


def test_warm_options_reach_the_warm_start_only():
    problem = mountopt.design.design_problem(mountopt.parse_problem(crossing_problem()))
    cold = solve_layout(problem, starts=1, progress=False)
    assert cold.status == "optimal" and cold.starts[0].iterations > 1
    # the baseline as an array: a start from the design alone ("primal"), stopped after one
    # iteration; the second (random) start keeps the defaults and converges
    capped = solve_layout(problem, x0=problem.space.baseline, starts=2, progress=False,
                          warm_options={"primal": {"max_iter": 1}, "dual": {"max_iter": 0}})
    first, second = capped.starts
    assert first.origin == "warm" and first.iterations == 1
    assert first.return_status == "Maximum_Iterations_Exceeded" and first.status == "failed"
    assert second.origin == "random" and second.status == "converged"
    assert second.iterations > 1
    # with its multipliers (the "dual" set): zero iterations allowed
    again = solve_layout(problem, x0=cold, starts=1, progress=False,
                         warm_options={"primal": {"max_iter": 1}, "dual": {"max_iter": 0}})
    assert again.starts[0].iterations == 0


def test_unknown_warm_options_are_refused():
    problem = mountopt.design.design_problem(mountopt.parse_problem(crossing_problem()))
    with pytest.raises(ValueError, match="'warm'.*allowed: 'dual', 'primal'"):
        solve_layout(problem, starts=1, progress=False, warm_options={"warm": {}})


def test_epsilon_options_keep_the_front_and_cost_fewer_evaluations(design, monkeypatch):
    settings = ParetoSettings((0, 1, 2), 6, method="adaptive")
    tuned = pareto_front(design, settings, executor=front_module._INSIDE)
    monkeypatch.setattr(front_module, "EPSILON_IPOPT", {})
    plain = pareto_front(design, settings, executor=front_module._INSIDE)
    assert [p.status for p in tuned.points] == [p.status for p in plain.points]
    # The same ε-problems' optima, each a KKT point to IPOPT's tol 1e-8: the hypervolume may
    # move by round-off only; 1e-5 of the normalised range is the sweep's own resolution
    # (front._SAME: points closer than that are one point).
    assert tuned.hypervolume_normalised >= plain.hypervolume_normalised - 1e-5
    # Measured on this problem (a pin of the code's own counts, docs/pareto.md): the payoff
    # rows are untouched, the ε-solves cheaper.
    payoff = [p.evaluations for p in tuned.points if p.role == "payoff"]
    assert payoff == [p.evaluations for p in plain.points if p.role == "payoff"]
    assert tuned.evaluations < plain.evaluations
