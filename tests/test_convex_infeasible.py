"""Infeasibility certificates of the stiffness SDP and the diagnosis that names the conflict.

A frequency ceiling and a static deflection limit under the weight exclude each other in closed
form, whatever the layout: ``K ⪯ ω² M`` gives ``Fᵀ K⁻¹ F ≥ Fᵀ M⁻¹ F / ω² = m g² / ω²``, and
``Fᵀ K⁻¹ F = m g |d_z|``, so ``|d_z| ≥ g / ω²``. With f_hi = 8 Hz, g / ω² = 3.88 mm.
"""

from __future__ import annotations

import pytest

from convex_layouts import INF, omega2, shared_box
from mountopt.convex import solve_stiffness
from mountopt.design import GRAVITY
from mountopt.units import MM

TOTAL = [{"kind": "total_stiffness"}]
CEILING = {"kind": "frequency_band", "max_hz": 8.0}


def _weight_limit(mm):
    return {"kind": "static_deflection", "load": "weight", "max_mm": [INF, INF, mm]}


def test_the_closed_form_threshold():
    assert GRAVITY / omega2(8.0) / MM == pytest.approx(3.8814, abs=1e-4)  # g / ω² [mm]


def test_a_frequency_ceiling_and_a_static_limit_that_cannot_both_hold_are_named():
    problem = shared_box([CEILING, _weight_limit(3.0)], TOTAL)
    result = solve_stiffness(problem, problem.space.baseline)
    assert result.status == "infeasible"
    assert result.solver_status == "PrimalInfeasible"
    assert result.conflicts == ("constraint #1", "constraint #2")
    assert "every grounded mode ≤ 8 Hz" in result.message
    assert "|z| ≤ 3 mm under weight" in result.message
    assert "stiffness bounds" not in result.message  # the bounds play no part
    assert "relaxing any one of them alone makes the whole problem feasible" in result.message
    assert result.verification is not None  # the input design, re-checked
    assert result.timings["diagnose"] > 0.0


@pytest.mark.parametrize("constraints", [[CEILING], [_weight_limit(3.0)],
                                         [CEILING, _weight_limit(4.0)]],
                         ids=["ceiling alone", "limit alone", "limit above g/ω²"])
def test_each_alone_and_a_looser_limit_are_feasible(constraints):
    problem = shared_box(constraints, TOTAL)
    result = solve_stiffness(problem, problem.space.baseline)
    assert result.status == "optimal", result.message


def test_a_constraint_against_the_bounds_names_the_bounds():
    # Every mode ≥ 20 Hz needs k_w ≥ 50 ω² = 790 N/mm (roll about X), above the 300 N/mm bound.
    problem = shared_box([{"kind": "frequency_band", "min_hz": 20.0}], TOTAL)
    assert 50.0 * omega2(20.0) / 1e3 > 300.0
    result = solve_stiffness(problem, problem.space.baseline)
    assert result.status == "infeasible"
    assert result.conflicts == ("stiffness bounds", "constraint #1")
    assert "every grounded mode ≥ 20 Hz" in result.message
