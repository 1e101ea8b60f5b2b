"""Statuses, verification, refusals and re-solves of the stiffness SDP."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from convex_layouts import INF, box_problem, plane_problem, shared_box
from mountopt.convex import (
    STATUS_TABLE, ConvexityError, StiffnessStage, map_status, solve_stiffness,
)
from mountopt.convex.status import INACCURATE_GAP

TOTAL = [{"kind": "total_stiffness"}]
BAND = [{"kind": "frequency_band", "min_hz": 5.0}]


def test_status_table_covers_every_clarabel_status_and_agrees_with_cvxpy():
    import clarabel
    from cvxpy.reductions.solvers.conic_solvers.clarabel_conif import CLARABEL

    members = {name for name in dir(clarabel.SolverStatus) if not name.startswith("_")}
    # Every status this Clarabel can return is mapped; the table may also name statuses of newer
    # releases (CallbackTerminated is not in clarabel 0.9.0, the declared minimum).
    assert members <= set(STATUS_TABLE)
    assert set(STATUS_TABLE) - members <= {"CallbackTerminated"}
    for clarabel_status, cvxpy_status in CLARABEL.STATUS_MAP.items():
        assert STATUS_TABLE[clarabel_status][0] == cvxpy_status
    assert {mapped for _, mapped in STATUS_TABLE.values()} == {
        "optimal", "inaccurate", "infeasible", "failed"}


@pytest.mark.parametrize("clarabel_status,cvxpy_status,expected", [
    ("Solved", "optimal", "optimal"),
    ("PrimalInfeasible", "infeasible", "infeasible"),
    ("AlmostPrimalInfeasible", "infeasible_inaccurate", "failed"),
    ("DualInfeasible", "unbounded", "failed"),
    ("SomethingNew", "optimal", "failed"),  # unknown status: a failure, never success
    ("Solved", "infeasible", "failed"),  # the two layers disagree: a failure
])
def test_map_status(clarabel_status, cvxpy_status, expected):
    assert map_status(clarabel_status, cvxpy_status) == expected


def test_iteration_limits_and_inaccurate_results_follow_the_documented_rule():
    # Stop Clarabel early at every iteration count: MaxIterations is a failure that keeps the
    # input x; AlmostSolved is optimal exactly when the verifier accepts the design and the
    # duality gap is ≤ INACCURATE_GAP; Solved is optimal (and verified).
    problem = shared_box(BAND, TOTAL)
    seen = set()
    for iterations in range(1, 13):
        result = StiffnessStage(problem, {"max_iter": iterations}).solve(problem.space.baseline)
        seen.add((result.solver_status, result.status))
        if result.solver_status == "MaxIterations":
            assert result.status == "failed" and "MaxIterations" in result.message
            np.testing.assert_array_equal(result.x, problem.space.baseline)
        elif result.solver_status == "AlmostSolved":
            accepted = result.verification.feasible and result.duality_gap <= INACCURATE_GAP
            assert result.status == ("optimal" if accepted else "failed"), result.message
        else:
            assert (result.solver_status, result.status) == ("Solved", "optimal")
            assert result.verification.feasible
    assert ("MaxIterations", "failed") in seen and ("Solved", "optimal") in seen


def test_a_solved_sdp_that_the_verifier_rejects_is_failed():
    # Exact decoupling at minimum stiffness with no frequency floor: the SDP drives column 5 of
    # K(e) to zero (k_x = k_z = 0 on A and B), where the residual ρ = 0/0 is undefined. Clarabel
    # says Solved; the verifier cannot confirm eq. (27), so the stage says failed.
    variables = [{"mount": name, "stiffness_N_per_mm": {"lower": [0, 50, 0],
                                                        "upper": [500, 50, 500]}}
                 for name in ("A", "B")]
    problem = plane_problem(variables, [{"kind": "tra_residual", "max": 0.0}], TOTAL)
    result = solve_stiffness(problem, problem.space.baseline)
    assert result.solver_status == "Solved"
    assert result.status == "failed"
    assert "verifier rejects" in result.message and "TRA residual" in result.message
    assert not result.verification.feasible


@pytest.mark.parametrize("constraint,words", [
    ({"kind": "mode_separation", "min_hz": 0.5}, "mode_separation"),
    ({"kind": "energy_decoupling", "mode": "bounce", "min_percent": 80}, "energy_decoupling"),
    ({"kind": "frequency_band", "mode": "bounce", "min_hz": 6.0}, "labelled 'bounce'"),
    ({"kind": "frequency_band", "mode_index": 3, "min_hz": 6.0}, "middle mode #3"),
    ({"kind": "frequency_band", "mode_index": 1, "max_hz": 6.0}, "upper bound on the lowest"),
    ({"kind": "frequency_band", "mode_index": 6, "min_hz": 6.0}, "lower bound on the highest"),
    ({"kind": "mount_deflection", "load": "weight", "max_mm": [5, 5, 5]}, "mount_deflection"),
    ({"kind": "static_deflection", "load": "weight", "max_mm": [1.0, INF, 3.0]}, "['x']"),
])
def test_constraints_that_are_not_convex_are_refused_by_name(constraint, words):
    problem = shared_box([{"kind": "frequency_band", "min_hz": 1.0}, constraint], TOTAL)
    with pytest.raises(ConvexityError) as error:
        solve_stiffness(problem, problem.space.baseline)
    message = str(error.value)
    assert "optimize.constraints[1]" in message and words in message
    assert 'stage = "layout"' in message
    assert "optimize.constraints[0]" not in message  # the convex band is not blamed


def test_every_refusal_is_listed_in_one_message():
    problem = shared_box([{"kind": "mode_separation", "min_hz": 0.5},
                          {"kind": "energy_decoupling", "mode_index": 1, "min_percent": 80}],
                         [{"kind": "energy_decoupling"}])
    with pytest.raises(ConvexityError, match=r"constraints\[0\].*constraints\[1\].*objectives"
                                             r"\[0\] \(energy_decoupling\)"):
        StiffnessStage(problem)


def test_tra_residual_objective_with_other_terms_is_refused():
    problem = shared_box([], [{"kind": "tra_residual"}, {"kind": "total_stiffness"}])
    with pytest.raises(ConvexityError, match="quasi-convex"):
        StiffnessStage(problem)


def test_a_design_space_without_stiffness_is_refused():
    problem = box_problem({"variables": [{"mount": "m1", "position_mm": {"delta": [5, 5, 5]}}]})
    with pytest.raises(ConvexityError, match="no stiffness variable"):
        StiffnessStage(problem)


def test_importing_the_package_does_not_import_cvxpy():
    code = "import sys, mountopt.convex; print('cvxpy' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def _movable_box():
    return box_problem({
        "normalize": False,
        "variables": [{"mount": "m1", "position_mm": {"delta": [50, 0, 0]},
                       "stiffness_N_per_mm": {"lower": [1, 1, 1], "upper": [300, 300, 300]}},
                      {"mount": "m4", "stiffness_N_per_mm": {"lower": [1, 1, 1],
                                                             "upper": [300, 300, 300]}}],
        "constraints": BAND + [{"kind": "static_deflection", "load": "torque", "torque_N_m": 100.0,
                                "max_deg": [INF, 0.5, INF]}],
        "objectives": TOTAL,
    })


def test_a_re_solve_at_another_geometry_reuses_the_compiled_model():
    problem = _movable_box()
    stage = StiffnessStage(problem)
    x0 = problem.space.baseline
    first = stage.solve(x0)
    compiled = stage._model.problem
    x1 = x0.copy()
    x1[0] += 0.04  # m1 40 mm further out along X: a longer lever for the pitch stiffness
    second = stage.solve(x1)
    assert (first.status, second.status) == ("optimal", "optimal")
    assert not first.reused_model and second.reused_model
    assert stage._model.problem is compiled and second.timings["build"] == 0.0
    fresh = StiffnessStage(problem).solve(x1)
    # Same parameter values, same canonical data: the reused model gives the fresh answer
    # to Clarabel's own precision (1e-8 of the scaled problem).
    np.testing.assert_allclose(second.x, fresh.x, rtol=1e-7)
    assert second.x[3] < 0.99 * first.x[3]  # geometry mattered: a softer k_w suffices


def test_solve_stiffness_keeps_the_stage_of_a_problem():
    problem = shared_box(BAND, TOTAL)
    first = solve_stiffness(problem, problem.space.baseline)
    second = solve_stiffness(problem, problem.space.baseline)
    assert second.reused_model
    np.testing.assert_array_equal(first.x, second.x)


def test_new_targets_and_bounds_reuse_the_compiled_model():
    # Same structure, other numbers: a higher frequency floor and other bounds.
    stage = StiffnessStage(shared_box(BAND, TOTAL))
    stage.solve(stage.problem.space.baseline)
    compiled = stage._model.problem
    other = shared_box([{"kind": "frequency_band", "min_hz": 6.0}], TOTAL, lower=(2, 2, 2),
                       upper=(250, 250, 250))
    stage.retarget(other)
    result = stage.solve(other.space.baseline)
    assert result.reused_model and stage._model.problem is compiled
    fresh = StiffnessStage(other).solve(other.space.baseline)
    np.testing.assert_allclose(result.x, fresh.x, rtol=1e-7)  # Clarabel's own precision
    assert result.verification.analysis.grounded.frequencies_hz[0] == pytest.approx(6.0,
                                                                                    rel=1e-6)
