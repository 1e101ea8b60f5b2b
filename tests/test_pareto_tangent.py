"""Tangent predictors along a Pareto front (mountopt.pareto.tangent, ``[optimize.pareto]
predict``): the KKT sensitivity against central differences of re-solved ε-problems, the
predicted designs verified and counted, the pure pieces, the bad key, determinism."""

from __future__ import annotations

import numpy as np
import pytest

import mountopt
from mountopt import load_problem, parse_problem
from mountopt.design import design_problem
from mountopt.design.pareto import PREDICT_MAX, ParetoSettings, pareto_settings
from mountopt.errors import ProblemFileError
from mountopt.executor import ExecutorSettings
from mountopt.pareto.tangent import active_rows, offsets, sensitivity

SERIAL = ExecutorSettings("serial")


@pytest.fixture(scope="module")
def shipped(pareto_design):
    return pareto_design


@pytest.fixture(scope="module")
def solved(shipped):
    """The 2-term ε-problem chassis response s.t. full-load travel ≤ 40 mm, solved."""
    from mountopt.nlp import build_layout_nlp, solve_layout
    from mountopt.pareto.front import _bounded
    from mountopt.verify import objective_scales

    scales = objective_scales(shipped)
    limits = (0.040,)
    bounded = _bounded(shipped, 0, (2,), limits, scales)
    result = solve_layout(bounded, progress=False, executor=SERIAL)
    assert result.status == "optimal"
    return scales, limits, bounded, result, build_layout_nlp(bounded, scales)


def test_the_kkt_sensitivity_is_the_central_difference_of_re_solved_problems(shipped, solved):
    from mountopt.nlp import solve_layout
    from mountopt.pareto.front import _bounded
    from mountopt.pareto.tangent import tangent

    scales, limits, _, result, nlp = solved
    t = tangent(nlp, result.x, result.multipliers, limits)
    assert t.active.tolist() == [True]  # the travel limit binds the chassis response
    # IPOPT's dual infeasibility is ≤ tol = 1e-8 (scaled); the rebuilt optimum agrees to that
    assert t.residual <= 1e-6
    # the direction's KKT system is consistent: its least-squares solution solves it
    assert t.kkt_residual <= 1e-6
    h = 1e-5  # m: 0.014 % of the travel's payoff range, small beside any active-set change
    ends = []
    for sign in (1.0, -1.0):
        again = solve_layout(_bounded(shipped, 0, (2,), (limits[0] + sign * h,), scales),
                             x0=result, starts=1, progress=False, executor=SERIAL)
        assert again.status == "optimal"
        ends.append(nlp.z_of(again.x))
    central = (ends[0] - ends[1]) / (2.0 * h)
    predicted = t.directions[: shipped.space.size, 0]
    # IPOPT's optima are accurate to ~1e-8 in z, divided by 2h = 2e-5 m against a sensitivity
    # of O(10) per m: 1e-4 relative noise; the difference's truncation error is O(h²). 1e-2
    # leaves room for both and still fails a wrong active set or Hessian (errors O(1)).
    assert np.linalg.norm(predicted - central) <= 1e-2 * np.linalg.norm(central)


def test_the_tangent_moves_the_term_by_the_change_of_its_limit(shipped, solved):
    from mountopt.pareto.tangent import INSIDE, tangent
    from mountopt.verify import objective_terms, verify

    _, limits, _, result, nlp = solved
    t = tangent(nlp, result.x, result.multipliers, limits)
    key = "load_travel[full_load_first]"
    at = objective_terms(shipped, result.x)[key]
    for delta in (2e-4, -2e-4):  # m
        x = nlp.x_of(t.w + t.directions @ np.array([delta]))
        moved = objective_terms(shipped, x)[key] - at
        # first order in the step: the error is second order, ~ (2e-4 m)² × a curvature of
        # O(100) per m ~ 4e-6 m, inside 5 % (1e-5 m) of the step
        assert abs(moved - delta) <= 0.05 * abs(delta)
    # the full step (held rows aimed INSIDE their bounds, the second-order part) is a
    # verified design for a step of 1.4 % of the travel's range, either way
    for delta in (1e-3, -1e-3):
        x = nlp.x_of(t.w + t.step(np.array([delta])))
        assert INSIDE > 0 and verify(shipped, x).feasible


@pytest.fixture(scope="module")
def predicted2(shipped):
    from mountopt.pareto import pareto_front

    return pareto_front(shipped, ParetoSettings((0, 2), 3, "adaptive", predict=6),
                        executor=SERIAL)


def test_predicted_designs_are_verified_labelled_and_counted(shipped, predicted2):
    from mountopt.verify import objective_terms, verify

    front = predicted2
    predicted = [p for p in front.points if p.role == "predicted"]
    optima = [p for p in front.points if p.role not in ("predicted", "interpolated")]
    assert predicted and all(p.status == "feasible" and p.attempts == 0 for p in predicted)
    for p in predicted:
        assert verify(shipped, p.x).feasible  # re-verified here
        terms = objective_terms(shipped, p.x)
        assert p.terms == tuple(terms[k] for k in front.keys)
        assert "tangent" in p.result.message and "not an ε-optimum" in p.result.message
    # the tangents (analysis, KKT pieces, curvature) and every verifier call are evaluations
    eps = [p for p in optima if p.role == "epsilon" and p.on_front]
    assert front.evaluations == 1 + sum(p.evaluations for p in optima) + front.prediction_calls
    # each front ε-optimum (3 here) has a usable tangent: its analysis and KKT pieces, one
    # curvature call (one active limit) and 6 verifier calls, feasible or not (12 of 18 are;
    # the 3 and the 12 pin this code's own output on the shipped problem, which no independent
    # reference counts: they change only with the sweep or the tangents)
    from mountopt.pareto.tangent import TANGENT_EVALUATIONS

    assert len(eps) == 3 and len(predicted) == 12
    assert front.prediction_calls == len(eps) * (TANGENT_EVALUATIONS + 1 + 6)
    counts = front.counts
    assert counts["predicted"] == len(predicted)
    assert counts["front_predicted"] == sum(p.on_front for p in predicted)
    assert counts["prediction_calls"] == front.prediction_calls
    assert counts["solved"] == len(optima)
    assert "predicted designs" in front.describe()
    assert front.hypervolume_normalised >= front.hypervolume_normalised_optima


def test_predictions_are_the_same_on_a_second_run(shipped, predicted2):
    from mountopt.pareto import pareto_front

    again = pareto_front(shipped, ParetoSettings((0, 2), 3, "adaptive", predict=6),
                         executor=SERIAL)
    assert [p.x.tolist() for p in again.points] == [p.x.tolist() for p in predicted2.points]
    assert again.evaluations == predicted2.evaluations


def test_offsets_are_deterministic_and_inside_the_ball():
    one = offsets(5, 1, 0.3)
    # ±r i/⌈5/2⌉, to round-off of the products
    np.testing.assert_allclose(one[:, 0], [0.1, -0.1, 0.2, -0.2, 0.3], rtol=0, atol=1e-15)
    two = offsets(40, 2, 0.3)
    assert two.shape == (40, 2) and np.all(np.linalg.norm(two, axis=1) <= 0.3 + 1e-15)
    assert len({tuple(o) for o in two}) == 40
    np.testing.assert_array_equal(two, offsets(40, 2, 0.3))
    assert offsets(0, 2, 0.3).shape == (0, 2) and offsets(3, 0, 0.3).shape == (0, 0)


def test_active_rows_equations_slack_and_multipliers():
    g = np.array([0.0, 1.0, 0.99999, 0.5, 0.5])
    lbg = np.array([0.0, -np.inf, -np.inf, 0.0, 0.0])
    ubg = np.array([0.0, 1.0, 1.0, 1.0, 1.0])
    lam = np.array([0.0, 0.0, 0.0, 1e-9, 2.0])
    # equation; at its bound; 1e-5 inside (≤ ACTIVE_SLACK); slack 0.5 with a tiny multiplier;
    # slack 0.5 but a multiplier 2 > 0.5 (IPOPT says it binds)
    assert active_rows(g, lbg, ubg, lam).tolist() == [True, True, True, False, True]
    assert active_rows(g, lbg, ubg).tolist() == [True, True, True, False, False]


def test_sensitivity_of_an_equality_constrained_quadratic():
    # min ½ wᵀ w s.t. w0 + w1 = b: w = (b/2, b/2), dw/db = (½, ½)
    dw = sensitivity(np.eye(2), np.array([[1.0, 1.0]]), np.array([[1.0]]))
    np.testing.assert_allclose(dw[:, 0], [0.5, 0.5], rtol=0, atol=1e-15)
    _, residual = sensitivity(np.eye(2), np.array([[1.0, 1.0]]), np.array([[1.0]]),
                              with_residual=True)
    assert residual <= 1e-15  # consistent: round-off of a 3 × 3 solve


def test_an_inconsistent_kkt_system_says_so_by_its_residual():
    # w0 held at +1 and at +2 at once: least squares gives w0 = 1.5 and leaves the two row
    # equations off by ∓0.5 (stationarity, dw + Cᵀ dμ = 0, is met), so the relative residual
    # is ‖(0.5, 0.5)‖ / ‖(1, 2)‖ = √(0.5 / 5)
    dw, residual = sensitivity(np.eye(2), np.array([[1.0, 0.0], [1.0, 0.0]]),
                               np.array([[1.0], [2.0]]), with_residual=True)
    np.testing.assert_allclose(dw[:, 0], [1.5, 0.0], rtol=0, atol=1e-12)
    assert residual == pytest.approx(np.sqrt(0.1), rel=1e-12)


def _with_pareto(repo_root, table):
    import tomllib

    data = tomllib.loads((repo_root / "problems" / "pareto-4cyl.toml").read_text("utf-8"))
    data["optimize"]["pareto"] = table
    return parse_problem(data, source="f.toml")


@pytest.mark.parametrize("value, words", [(-1, "≥ 0"), (PREDICT_MAX + 1, f"≤ {PREDICT_MAX}"),
                                          ("many", "integer")])
def test_a_bad_predict_key_is_one_line(repo_root, value, words):
    problem = _with_pareto(repo_root, {"objectives": [1, 2], "predict": value})
    with pytest.raises(ProblemFileError) as info:
        pareto_settings(problem, design_problem(problem))
    message = str(info.value)
    assert "\n" not in message and "optimize.pareto.predict" in message and words in message
    assert "f.toml" in message


def test_the_predict_key_and_its_override(repo_root):
    problem = _with_pareto(repo_root, {"objectives": [1, 2], "predict": 7})
    settings = pareto_settings(problem, design_problem(problem))
    assert settings.predict == 7
    assert settings.overridden(predict=None).predict == 7
    assert settings.overridden(predict=0).predict == 0


def test_a_bad_predict_option_is_refused_in_one_line(repo_root, capsys):
    from mountopt.cli import main

    status = main(["pareto", str(repo_root / "problems" / "pareto-4cyl.toml"), "--predict",
                   str(PREDICT_MAX + 1)])
    err = capsys.readouterr().err
    assert status == 2 and "--predict" in err and err.count("\n") == 1


@pytest.mark.parametrize("keywords, words", [
    ({"predict": PREDICT_MAX + 1}, f"key 'predict': got {PREDICT_MAX + 1}; expected an integer ≤"),
    ({"interpolate": -1}, "key 'interpolate': got -1; expected an integer ≥ 0"),
    ({"points": 1}, "key 'points': got 1; expected an integer ≥ 2"),
    ({"method": "nsga"}, "key 'method': got 'nsga'; expected one of ['grid', 'adaptive']"),
])
def test_the_api_checks_its_overrides_as_the_file_does_before_any_solve(repo_root, keywords,
                                                                        words):
    problem = load_problem(repo_root / "problems" / "pareto-4cyl.toml")
    with pytest.raises(ProblemFileError) as info:
        mountopt.pareto_front(problem, **keywords)
    message = str(info.value)
    assert "\n" not in message and message.startswith("pareto_front") and words in message
