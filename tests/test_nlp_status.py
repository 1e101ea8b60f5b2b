"""IPOPT's return statuses are mapped explicitly; anything unknown is a failure."""

from __future__ import annotations

import pytest

pytest.importorskip("casadi")
from mountopt.nlp import IPOPT_STATUS, map_status  # noqa: E402
from mountopt.nlp.status import SUCCESS  # noqa: E402

# IPOPT 3.14's ApplicationReturnStatus values, as CasADi spells them in stats()["return_status"].
IPOPT_RETURN_STATUSES = (
    "Solve_Succeeded", "Solved_To_Acceptable_Level", "Infeasible_Problem_Detected",
    "Search_Direction_Becomes_Too_Small", "Diverging_Iterates", "User_Requested_Stop",
    "Feasible_Point_Found", "Maximum_Iterations_Exceeded", "Restoration_Failed",
    "Error_In_Step_Computation", "Maximum_CpuTime_Exceeded", "Maximum_WallTime_Exceeded",
    "Not_Enough_Degrees_Of_Freedom", "Invalid_Problem_Definition", "Invalid_Option",
    "Invalid_Number_Detected", "Unrecoverable_Exception", "NonIpopt_Exception_Thrown",
    "Insufficient_Memory", "Internal_Error",
)


def test_every_ipopt_status_is_listed():
    assert set(IPOPT_STATUS) == set(IPOPT_RETURN_STATUSES)


def test_only_convergence_counts_as_success():
    winners = {s for s in IPOPT_RETURN_STATUSES if map_status(s) in SUCCESS}
    assert winners == {"Solve_Succeeded", "Solved_To_Acceptable_Level"}
    assert map_status("Infeasible_Problem_Detected") == "infeasible"
    assert map_status("Maximum_Iterations_Exceeded") == "failed"


@pytest.mark.parametrize("status", ["", "unknown", "Solve_Succeeded ", "solve_succeeded",
                                    "exception: Error in Function::call"])
def test_unknown_status_is_failure(status):
    assert map_status(status) == "failed"


def test_iteration_limit_is_a_failure_even_at_a_feasible_point():
    """max_iter = 1: IPOPT stops early; the verifier may find the point feasible, but the
    result is not reported optimal."""
    import dataclasses

    from nlp_cases import crossing_problem

    from mountopt import parse_problem
    from mountopt.design import design_problem
    from mountopt.nlp import solve_layout

    design = design_problem(parse_problem(crossing_problem(band=(10.0, 20.0))))
    design = dataclasses.replace(design, settings=dataclasses.replace(design.settings,
                                                                      max_iter=1))
    result = solve_layout(design, progress=False)
    assert [r.return_status for r in result.starts] == ["Maximum_Iterations_Exceeded"]
    assert result.status != "optimal"
    assert "Maximum_Iterations_Exceeded" in result.message
