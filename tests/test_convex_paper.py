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

import numpy as np
import pytest

from mountopt.convex import solve_stiffness
from mountopt.design import TRAResidualLimit
from convex_layouts import PAPER_4CYL_CONSTRAINTS, paper_4cyl_fixed_geometry

INF = float("inf")
REL = 1e-6  # the requirement; both solvers resolve to ~1e-9 here
CONSTRAINTS = list(PAPER_4CYL_CONSTRAINTS)


def _paper_problem(paper_problem_path, objective):
    return paper_4cyl_fixed_geometry(paper_problem_path("4cyl"), objective)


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
    assert result.conflicts == ("constraint #1", "constraint #3")
    assert "relaxing constraint #1 alone makes the whole problem feasible" in (
        result.message)
