"""The Python API of docs/optimize.md runs and prints what the page shows; warm starts."""

from __future__ import annotations

import contextlib
import io

import pytest

pytest.importorskip("casadi")

from test_docs_examples import _examples, _normalise  # noqa: E402


def test_optimize_page_examples_print_what_the_page_shows(repo_root, monkeypatch):
    monkeypatch.chdir(repo_root)
    examples = _examples((repo_root / "docs" / "optimize.md").read_text(encoding="utf-8"))
    assert len(examples) == 2
    namespace: dict = {"__name__": "docs_optimize"}
    for number, (source, expected) in enumerate(examples, start=1):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(source, f"docs/optimize.md block {number}", "exec"), namespace)
        assert expected is not None
        assert _normalise(out.getvalue()) == _normalise(expected), f"block {number}"


def test_warm_start_with_multipliers_confirms_the_optimum_in_few_iterations():
    from nlp_cases import crossing_problem

    import mountopt

    problem = mountopt.parse_problem(crossing_problem(band=(10.0, 20.0)))
    cold = mountopt.solve(problem)
    warm = mountopt.solve(problem, x0=cold)
    assert warm.starts[0].origin == "warm" and warm.status == "optimal"
    # Primal and dual start at the solution: IPOPT needs at most a couple of iterations.
    assert warm.starts[0].iterations <= 2 < cold.starts[0].iterations
    # Both ends are IPOPT solutions at tol 1e-8 (scaled): within 1e-7 of the closed form.
    from nlp_cases import k_for

    assert warm.x[0] == pytest.approx(k_for(10.0), rel=1e-7)
    assert cold.x[0] == pytest.approx(k_for(10.0), rel=1e-7)


def test_missing_convex_stage_is_a_clear_error(monkeypatch):
    import sys

    from nlp_cases import crossing_problem

    import mountopt

    monkeypatch.setitem(sys.modules, "mountopt.convex", None)  # import fails
    problem = mountopt.parse_problem(crossing_problem())
    for stage in ("stiffness", "alternate"):
        with pytest.raises(mountopt.MountoptError, match=f"stage '{stage}' needs the convex"):
            mountopt.solve(problem, stage=stage)


@pytest.mark.parametrize("stage", ["stiffness", "alternate"])
def test_convex_stages_reach_the_closed_form_and_are_verified(stage):
    """Stage dispatch through mountopt.convex.solve_stiffness (the agreed contract): on the
    stiffness-only TRA problem the SDP alone attains the closed form of eq. (35)."""
    pytest.importorskip("cvxpy")
    pytest.importorskip("mountopt.convex")
    from nlp_cases import tra_optimum, tra_problem

    import mountopt

    result = mountopt.solve(mountopt.parse_problem(tra_problem(9.0)), stage=stage)
    assert (result.status, result.stage) == ("optimal", stage)
    assert result.verification.feasible
    assert result.stats["stiffness_stage"]["status"] == "optimal"
    # Clarabel's and IPOPT's tolerances (1e-8) on O(1) scaled problems: 1e-6 relative.
    assert result.x == pytest.approx(tra_optimum(9.0), rel=1e-6)
    if stage == "alternate":
        assert result.stats["stiffness_stage"]["kept"] in ("layout", "stiffness")
        assert len(result.starts) == 2  # IPOPT ran first
