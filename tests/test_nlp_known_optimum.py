"""IPOPT on problems whose optimum is known in closed form, and a mode-crossing case."""

from __future__ import annotations

import numpy as np
import pytest

from mountopt import parse_problem
from mountopt.design import design_problem
from mountopt.nlp import solve_layout

from nlp_cases import crossing_problem, k_for, tra_optimum, tra_problem

pytest.importorskip("casadi")


def _design(data):
    return design_problem(parse_problem(data))


def test_tra_decoupling_matches_the_closed_form_of_eq_35():
    result = solve_layout(_design(tra_problem(9.0)), progress=False)
    assert result.status == "optimal"
    # IPOPT tol 1e-8 on O(1) scaled variables; the optimum is a vertex of linear conditions in
    # the stiffnesses, so the relative error is of the same order: 1e-6 leaves two decades.
    np.testing.assert_allclose(result.x, tra_optimum(9.0), rtol=1e-6)
    tra = result.verification.analysis.tra
    assert tra.residual < 1e-8  # eq. (27) holds as five linear equations, to IPOPT's tol
    assert tra.rayleigh_frequency_hz == pytest.approx(9.0, rel=1e-7)


def test_bounce_band_is_reached_through_mode_crossings():
    """Bounce at 5 Hz must rise into [10, 20] Hz, crossing the 8 Hz longitudinal and 9 Hz
    lateral modes: the labelled mode is tracked, not the slot of the sorted spectrum."""
    design = _design(crossing_problem(band=(10.0, 20.0), starts=3))
    result = solve_layout(design, progress=False)
    assert result.status == "optimal"
    assert all(r.feasible for r in result.starts)
    # Closed form: bounce = √(4 k_w / m) / 2π = 10 Hz at the least change of k_w.
    assert result.x[0] == pytest.approx(k_for(10.0), rel=1e-7)
    grounded = result.verification.analysis.grounded
    bounce = grounded.index_of("bounce")
    # IPOPT stops at tol ~1e-10 on a scaled problem; the frequency follows to ~1e-9 relative.
    assert grounded.frequencies_hz[bounce] == pytest.approx(10.0, rel=1e-8)
    baseline = result.baseline.analysis.grounded
    assert baseline.index_of("bounce") == 0 and bounce == 2  # crossed modes 2 and 3
    # The longitudinal and lateral modes did not move (k_u, k_v fixed).
    for label, f in (("longitudinal", 8.0), ("lateral", 9.0)):
        assert grounded.frequencies_hz[grounded.index_of(label)] == pytest.approx(f, rel=1e-9)


def test_infeasible_band_is_reported_infeasible_with_the_best_point():
    # k_w ≤ 200 N/mm caps the bounce at √(4·2e5/100)/2π = 14.2 Hz < 30 Hz.
    design = _design(crossing_problem(band=(30.0, 40.0), starts=2))
    result = solve_layout(design, progress=False)
    assert result.status == "infeasible"
    assert not result.verification.feasible
    violated = [c.name for c in result.verification.violated]
    assert violated == ["grounded mode 'bounce' in band"]
    # The best point is the closest to feasibility: k_w at its upper bound.
    assert result.x[0] == pytest.approx(200e3, rel=1e-6)
    assert "infeasible" in result.message and "bounce" in result.message
