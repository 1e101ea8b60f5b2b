"""The SDP and IPOPT agree on the 4-cylinder of Courteille et al. (2005) at the paper's geometry.

Geometry (positions, orientations) and inertia from ``problems/paper-4cyl.toml`` (Tables 1–2);
the seven non-zero stiffnesses are free within engineering bounds. The constraints are chosen so
that each kind is *active* at the optimum (the verifier's margins are 0): the TRA residual bound
of eq. (27) (second-order cone), the lowest grounded mode at 3.5 Hz (LMI K − ω²M ⪰ 0) and the
static deflection under the weight (compliance LMI). The problem is convex in the stiffnesses,
so the two solvers must reach the same optimum: IPOPT (:func:`mountopt.nlp.solve_layout`, which
poses the frequencies through eigenvalues) and Clarabel (the SDP).
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest

from mountopt.convex import solve_stiffness
from mountopt.design import TRAResidualLimit, design_problem
from mountopt.io.problem_file import parse_problem

INF = float("inf")
REL = 1e-6  # the requirement; both solvers resolve to ~1e-9 here
CONSTRAINTS = [
    {"kind": "tra_residual", "max": 0.3},
    {"kind": "frequency_band", "min_hz": 3.5, "max_hz": 20.0},
    {"kind": "static_deflection", "load": "weight", "max_mm": [INF, INF, 5.0]},
]


def _paper_problem(paper_problem_path, objective):
    data = tomllib.loads(paper_problem_path("4cyl").read_text(encoding="utf-8"))
    data.pop("optimize", None)
    data["optimize"] = {
        "starts": 1, "tolerance": 1e-10,
        "variables": [
            {"mount": "1", "stiffness_N_per_mm": {"lower": [50, 50, 20], "upper": [400, 300, 200]}},
            {"mount": "2", "stiffness_N_per_mm": {"lower": [50, 50, 20], "upper": [400, 300, 200]}},
            {"mount": "3 (torque rod)", "stiffness_N_per_mm": {"lower": [20, 0, 0],
                                                               "upper": [400, 0, 0]}},
        ],
        "constraints": CONSTRAINTS,
        "objectives": [{"kind": objective}],
    }
    return design_problem(parse_problem(data, str(paper_problem_path("4cyl"))))


@pytest.mark.parametrize("objective", ["baseline_distance", "total_stiffness"])
def test_sdp_optimum_equals_ipopt_on_the_fixed_geometry(paper_problem_path, objective):
    from mountopt.nlp import solve_layout

    problem = _paper_problem(paper_problem_path, objective)
    assert problem.space.size == 7  # stiffness only: the geometry is the paper's
    sdp = solve_stiffness(problem, problem.space.baseline)
    ipopt = solve_layout(problem, progress=False)
    assert sdp.status == "optimal", sdp.message
    assert ipopt.status == "optimal", ipopt.message
    assert sdp.verification.feasible and ipopt.verification.feasible
    assert sdp.objective == pytest.approx(ipopt.objective, rel=REL)
    # The optimum is unique here (strictly convex, or a vertex of an LP-like SDP): the designs
    # agree too, to the square root of the objective precision (1e-3 N/mm on ~200 N/mm).
    np.testing.assert_allclose(sdp.x, ipopt.x, rtol=1e-5, atol=1.0)
    active = {c.kind for c in sdp.verification.checks if abs(c.margin) < 1e-6 * max(
        1.0, abs(c.upper) if np.isfinite(c.upper) else 1.0)}
    assert {"tra_residual", "frequency_band", "static_deflection"} <= active


def test_exact_decoupling_at_the_paper_geometry_is_diagnosed(paper_problem_path):
    # At the paper's geometry and within these bounds, exact decoupling (eq. 27) needs an almost
    # singular K(e) (its minimum-stiffness solutions have modes near 0 Hz), so it cannot carry
    # the powerplant's weight within 5 mm: Clarabel proves it, the diagnosis names the pair and
    # that only the TRA condition, relaxed alone, restores feasibility (the ρ ≤ 0.3 case above).
    problem = _paper_problem(paper_problem_path, "baseline_distance")
    exact = dataclasses.replace(problem, constraints=(TRAResidualLimit(0.0),)
                                + problem.constraints[1:])
    result = solve_stiffness(exact, exact.space.baseline)
    assert result.status == "infeasible" and result.solver_status == "PrimalInfeasible"
    assert result.conflicts == ("optimize.constraints[0]", "optimize.constraints[2]")
    assert "relaxing optimize.constraints[0] alone makes the whole problem feasible" in (
        result.message)
