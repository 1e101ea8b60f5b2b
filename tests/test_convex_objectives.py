"""Each objective of the stiffness SDP against a closed form (layouts in convex_layouts.py).

Tolerances as in test_convex_constraints.py: Clarabel resolves the scaled problem to ~1e-8, the
tests ask for 1e-6 relative.
"""

from __future__ import annotations

import numpy as np
import pytest

from convex_layouts import PLANE_MOUNTS, PLANE_Y, AXIS_MOUNT_Y, box_problem, plane_problem
from mountopt.convex import solve_stiffness
from mountopt.convex.basis import stiffness_basis
from mountopt.units import N_PER_MM

REL = 1e-6  # see the module docstring
CHASSIS_CG = np.array([1.2, 0.0, 0.25])  # convex_layouts._chassis [m]
CHASSIS_MASS, CHASSIS_INERTIA = 1000.0, np.array([400.0, 1600.0, 1800.0])
FIXED = {"A": (100e3, 100e3), "B": (None, 200e3)}  # (k_x, k_z) of the plane layout [N/m]


def _solve(problem, x=None):
    result = solve_stiffness(problem, problem.space.baseline if x is None else x)
    assert result.status == "optimal", result.message
    # The SDP's own objective is the verifier's, to solver precision.
    assert result.sdp_objective == pytest.approx(result.objective, rel=REL, abs=1e-12)
    return result


def _free_k_xB(objectives, upper=400.0, constraints=(), normalize=False, chassis=True):
    variables = [{"mount": "B", "stiffness_N_per_mm": {"lower": [0, 50, 200],
                                                       "upper": [upper, 50, 200]}}]
    return plane_problem(variables, constraints, objectives, normalize=normalize,
                         chassis=chassis)


def _eq36_coupling(k_xB):
    """``f = K(ce) e_5`` of the plane layout, term by term (eqs. 33, 36), axis-aligned mounts.

    Mount translation under θ_y is ``θ_y (z_e, 0, −x_e)``; the chassis sees the force
    ``(k_x z_e, 0, −k_z x_e)`` and its moment about G(c): ``(−k_z x_e y_c,
    k_x z_e z_c + k_z x_e x_c, −k_x z_e y_c)``.
    """
    f = np.zeros(6)
    stiff = {"A": FIXED["A"], "B": (k_xB, FIXED["B"][1])}
    for name, (x, z) in PLANE_MOUNTS.items():
        k_x, k_z = stiff[name]
        p = np.array([x, PLANE_Y, z])
        xe, _, ze = p
        xc, yc, zc = p - CHASSIS_CG
        f += [k_x * ze, 0.0, -k_z * xe, -k_z * xe * yc, k_x * ze * zc + k_z * xe * xc,
              -k_x * ze * yc]
    return f


def _coupling_value(k_xB):
    """``fᵀ M(c)⁻¹ f / m_c`` with the diagonal chassis mass matrix."""
    f = _eq36_coupling(k_xB)
    diagonal = np.concatenate([[CHASSIS_MASS] * 3, CHASSIS_INERTIA])
    return float(f @ (f / diagonal)) / CHASSIS_MASS


def test_chassis_coupling_sums_are_eq_36():
    problem = _free_k_xB([{"kind": "chassis_coupling"}])
    basis = stiffness_basis(problem.space, problem.space.baseline)
    for k in (0.0, 123e3, 400e3):
        f = basis.K_ec([k]).T @ np.eye(6)[4]
        np.testing.assert_allclose(f, _eq36_coupling(k), rtol=1e-12, atol=1e-9)  # round-off
    assert AXIS_MOUNT_Y != 0.0  # mount C sits on the Y axis through G(e): it adds no term


def test_chassis_coupling_minimum_is_the_least_squares_point():
    # f(k) = a + b k, so the coupling Σ w_i f_i² / m_c is minimal at k* = −Σ w a b / Σ w b².
    a, b = _eq36_coupling(0.0), _eq36_coupling(1.0) - _eq36_coupling(0.0)
    w = 1.0 / np.concatenate([[CHASSIS_MASS] * 3, CHASSIS_INERTIA])
    k_star = -float(w @ (a * b)) / float(w @ (b * b))
    assert 0.0 < k_star < 400e3  # interior: the bounds do not decide it
    result = _solve(_free_k_xB([{"kind": "chassis_coupling"}]))
    assert result.x[0] == pytest.approx(k_star, rel=REL)
    assert result.objective == pytest.approx(_coupling_value(k_star), rel=REL)


def test_weighted_normalised_sum_of_coupling_and_total_stiffness():
    # J = w1 C(k)/C(k0) + w2 T(k)/T(k0) with T linear in k: dJ/dk = 0 in closed form.
    w1, w2 = 1.0, 0.5
    problem = _free_k_xB([{"kind": "chassis_coupling", "weight": w1},
                          {"kind": "total_stiffness", "weight": w2}], normalize=True)
    k0 = 200e3
    fixed_total = sum(m.stiffness.sum() for m in problem.space.base.mounts) - k0
    s1, s2 = _coupling_value(k0), fixed_total + k0
    a, b = _eq36_coupling(0.0), _eq36_coupling(1.0) - _eq36_coupling(0.0)
    w = 1.0 / np.concatenate([[CHASSIS_MASS] * 3, CHASSIS_INERTIA])
    k_star = -(float(w @ (a * b)) + w2 * s1 * CHASSIS_MASS / (2 * w1 * s2)) / float(w @ (b * b))
    result = _solve(problem)
    assert result.x[0] == pytest.approx(k_star, rel=REL)
    expected = w1 * _coupling_value(k_star) / s1 + w2 * (fixed_total + k_star) / s2
    assert result.objective == pytest.approx(expected, rel=REL)


def test_tra_residual_objective_reaches_exact_decoupling():
    # ρ(k) = 0 at k_xB = 2 k_xA = 200 N/mm (Σ k_x z = 0), inside the bounds.
    result = _solve(_free_k_xB([{"kind": "tra_residual"}], chassis=False))
    assert result.x[0] == pytest.approx(200e3, rel=REL)
    assert result.verification.analysis.tra.residual < REL


def test_tra_residual_objective_at_the_bound_is_the_ratio_minimum():
    # Below 2 k_xA, ρ decreases in k (its numerator falls, the Rayleigh quotient rises), so the
    # exact minimiser of the ratio (Charnes–Cooper) is the upper bound 150 N/mm.
    from test_convex_constraints import _plane_residual

    result = _solve(_free_k_xB([{"kind": "tra_residual"}], upper=150.0, chassis=False))
    assert result.x[0] == pytest.approx(150e3, rel=REL)
    assert result.objective == pytest.approx(_plane_residual(150e3), rel=REL)


def test_tra_residual_objective_with_exact_decoupling_is_the_constant_zero():
    variables = [{"mount": name, "stiffness_N_per_mm": {"lower": [0, 50, 0],
                                                        "upper": [500, 50, 500]}}
                 for name in ("A", "B")]
    constraints = [{"kind": "tra_residual", "max": 0.0}, {"kind": "tra_frequency",
                                                          "min_hz": 6.0}]
    both = _solve(plane_problem(variables, constraints, [{"kind": "tra_residual"},
                                                         {"kind": "total_stiffness"}]))
    alone = _solve(plane_problem(variables, constraints, [{"kind": "total_stiffness"}]))
    np.testing.assert_allclose(both.x, alone.x, rtol=REL, atol=REL * np.abs(alone.x).max())
    assert both.verification.terms["tra_residual"] < REL


def test_baseline_distance_counts_the_fixed_geometry():
    # No constraint: the stiffnesses stay at the baseline, and the geometry variable, held at
    # x_geo ≠ baseline, contributes ((x_geo − x0) / width)² with width = 2 × delta.
    problem = box_problem({
        "normalize": False,
        "variables": [{"mount": "m1", "position_mm": {"delta": [0, 0, 20]},
                       "stiffness_N_per_mm": {"lower": [1, 1, 1], "upper": [300, 300, 300]}}],
        "objectives": [{"kind": "baseline_distance"}],
    })
    x = problem.space.baseline.copy()
    geometry = [j for j, v in enumerate(problem.space.variables) if v.field.endswith("position")]
    x[geometry[0]] += 0.01  # 10 mm up
    result = _solve(problem, x)
    stiff = [j for j in range(x.size) if j not in geometry]
    np.testing.assert_allclose(result.x[stiff], 100.0 * N_PER_MM, rtol=REL)
    assert result.x[geometry[0]] == x[geometry[0]]  # geometry is held, not optimised
    assert result.objective == pytest.approx((0.01 / 0.04) ** 2, rel=REL)
