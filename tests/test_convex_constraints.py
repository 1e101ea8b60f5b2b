"""Each constraint of the stiffness SDP against a closed form (layouts in convex_layouts.py).

Tolerances: Clarabel stops at a relative gap and feasibility of 1e-8 on data scaled to O(1)
(docs/convex.md), so stiffnesses match the closed forms to ~1e-8 relative; the tests ask for
1e-6, the agreement the stage promises (and the verifier's feasibility tolerance).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from convex_layouts import (
    A_X, B_Y, INF, IYY, IZZ, MASS, PLANE_Y, omega2, plane_problem, shared_box,
)
from mountopt.convex import solve_stiffness
from mountopt.design import GRAVITY
from mountopt.units import DEG, MM, N_PER_MM

REL = 1e-6  # see the module docstring
TOTAL = [{"kind": "total_stiffness"}]
DISTANCE = [{"kind": "baseline_distance"}]


def _solve(problem):
    result = solve_stiffness(problem, problem.space.baseline)
    assert result.status == "optimal", result.message
    assert result.verification.feasible
    return result


def test_every_mode_above_f_lo_is_the_lmi_with_its_closed_form():
    # K − ω²M ⪰ 0 with K diagonal: 0.04 k_u ≥ ω², 0.04 k_v ≥ ω², 0.02 k_w ≥ ω² (roll about X
    # is the softest k_w mode), yaw (0.16 k_u + 0.36 k_v)/15 ≥ ω². Minimum total stiffness: k_u
    # at its own limit, k_v raised for yaw (cheaper per unit of yaw stiffness), k_w for roll.
    problem = shared_box([{"kind": "frequency_band", "min_hz": 5.0}], TOTAL)
    w2 = omega2(5.0)
    expected = np.array([25.0, (IZZ - 0.16 * 25.0) / 0.36, 50.0]) * w2
    result = _solve(problem)
    np.testing.assert_allclose(result.x, expected, rtol=REL)
    assert result.verification.analysis.grounded.frequencies_hz[0] == pytest.approx(5.0, rel=REL)
    assert result.objective == pytest.approx(4.0 * expected.sum(), rel=REL)


def test_a_lower_bound_on_the_lowest_mode_is_the_same_lmi():
    every = _solve(shared_box([{"kind": "frequency_band", "min_hz": 5.0}], TOTAL))
    lowest = _solve(shared_box([{"kind": "frequency_band", "mode_index": 1, "min_hz": 5.0}],
                               TOTAL))
    np.testing.assert_allclose(lowest.x, every.x, rtol=REL)


@pytest.mark.parametrize("band", [{"max_hz": 8.0}, {"mode_index": 6, "max_hz": 8.0}],
                         ids=["every mode", "highest mode"])
def test_every_mode_below_f_hi_is_the_lmi_with_its_closed_form(band):
    # ω²M − K ⪰ 0: 0.04 k ≤ ω² binds all three (the k_w rotations, 0.02 and 0.036, and yaw,
    # 0.52·25/15 < 1, do not); baseline_distance pulls each k down from 200 N/mm to 25 ω².
    problem = shared_box([{"kind": "frequency_band", **band}], DISTANCE,
                         stiffness=(200.0, 200.0, 200.0))
    k = 25.0 * omega2(8.0)
    result = _solve(problem)
    np.testing.assert_allclose(result.x, [k, k, k], rtol=REL)
    assert result.verification.analysis.grounded.frequencies_hz[-1] == pytest.approx(8.0, rel=REL)
    width = (300.0 - 1.0) * N_PER_MM
    assert result.objective == pytest.approx(3.0 * ((200.0 * N_PER_MM - k) / width) ** 2,
                                             rel=REL)


def test_ratio_and_shared_stiffness_ties():
    # k_v = 0.8 k_u on every mount: yaw needs (0.16 + 0.36·0.8) k_u ≥ 15 ω², which beats
    # 0.04·0.8 k_u ≥ ω² (k_u ≥ 31.25 ω²) and 0.04 k_u ≥ ω².
    problem = shared_box([{"kind": "frequency_band", "min_hz": 5.0}], TOTAL,
                         links=[{"kind": "ratio", "mount": "m1", "axes": ["v", "u"],
                                 "value": 0.8}])
    w2 = omega2(5.0)
    k_u = IZZ / (0.16 + 0.36 * 0.8) * w2
    result = _solve(problem)
    assert problem.space.size == 2
    np.testing.assert_allclose(result.x, [k_u, 50.0 * w2], rtol=REL)
    vehicle = problem.space.vehicle(result.x)
    for mount in vehicle.mounts:
        np.testing.assert_allclose(mount.stiffness, [k_u, 0.8 * k_u, 50.0 * w2], rtol=REL)


def test_exact_tra_decoupling_is_eq_28():
    # Two mounts in the plane y = 0.1: column 5 of K(e) is [Σk_x z, 0, −Σk_z x, −Σk_z x y,
    # Σ(k_x z² + k_z x²), −Σk_x y z]; eq. (28) forces k_xB = 2 k_xA and k_zB = 2 k_zA, and the
    # TRA band K_55 = ω² I_yy costs 3/0.06 per unit via k_x and 3/0.135 via k_z: all k_z.
    variables = [{"mount": name, "stiffness_N_per_mm": {"lower": [0, 50, 0],
                                                        "upper": [500, 50, 500]}}
                 for name in ("A", "B")]
    problem = plane_problem(variables, [{"kind": "tra_residual", "max": 0.0},
                                        {"kind": "tra_frequency", "min_hz": 6.0}], TOTAL)
    k_zA = omega2(6.0) * IYY / (0.3**2 + 2 * 0.15**2)
    result = _solve(problem)
    np.testing.assert_allclose(result.x, [0.0, k_zA, 0.0, 2.0 * k_zA],
                               rtol=REL, atol=REL * k_zA)
    K_e = result.verification.analysis.matrices.K_e
    np.testing.assert_allclose(np.delete(K_e[:, 4], 4), 0.0, atol=REL * K_e[4, 4])
    assert K_e[4, 4] == pytest.approx(omega2(6.0) * IYY, rel=REL)
    assert result.verification.analysis.tra.residual < REL


def _plane_one_free(constraints, objectives, upper=400.0):
    variables = [{"mount": "B", "stiffness_N_per_mm": {"lower": [0, 50, 200],
                                                       "upper": [upper, 50, 200]}}]
    return plane_problem(variables, constraints, objectives)


def _plane_residual(k):
    """ρ of eq. (27) for the plane layout with k_xB = k [N/m] (q_TRA = e_5, M diagonal)."""
    k_xA, k_zA, k_zB = 100e3, 100e3, 200e3
    coupling = 0.2 * k_xA - 0.1 * k  # Σ k_x z
    off = coupling**2 / MASS + (PLANE_Y * coupling) ** 2 / IZZ
    K55 = 0.04 * k_xA + 0.01 * k + 0.09 * k_zA + 0.0225 * k_zB
    return math.sqrt(off / (off + K55**2 / IYY))


def test_tra_residual_bound_is_a_tight_second_order_cone():
    # ρ(k) = c |2k_xA − k| / √(c²(2k_xA − k)² + K55(k)²/I_yy), c = √(1/m + y²/I_zz)·0.1:
    # ρ = ρ_max is linear in k below 2k_xA; minimum total stiffness lands on that root.
    rho_max = 0.05
    t = math.tan(math.asin(rho_max))
    c = 0.1 * math.sqrt(1.0 / MASS + PLANE_Y**2 / IZZ)
    K55_0 = 0.04 * 100e3 + 0.09 * 100e3 + 0.0225 * 200e3
    root = (2 * c * 100e3 - t * K55_0 / math.sqrt(IYY)) / (c + 0.01 * t / math.sqrt(IYY))
    assert _plane_residual(root) == pytest.approx(rho_max, rel=1e-12)  # the closed form itself
    result = _solve(_plane_one_free([{"kind": "tra_residual", "max": rho_max}], TOTAL))
    assert result.x[0] == pytest.approx(root, rel=REL)
    assert result.verification.analysis.tra.residual == pytest.approx(rho_max, rel=REL)


@pytest.mark.parametrize("band,target", [((4.0, 7.0), 7.0), ((11.0, 15.0), 11.0)],
                         ids=["pulled down", "pushed up"])
def test_tra_frequency_band_is_linear(band, target):
    # Box layout: q_TRA = e_5 by symmetry, Rayleigh quotient 4 k_w a² / I_yy = 0.036 k_w
    # (9.55 Hz at the 100 N/mm baseline); baseline_distance moves only k_w, onto the band edge.
    problem = shared_box([{"kind": "tra_frequency", "min_hz": band[0], "max_hz": band[1]}],
                         DISTANCE)
    result = _solve(problem)
    k_w = omega2(target) * IYY / (4 * A_X**2)
    np.testing.assert_allclose(result.x, [100e3, 100e3, k_w], rtol=REL)
    assert result.verification.analysis.tra.rayleigh_frequency_hz == pytest.approx(target,
                                                                                   rel=REL)


def test_static_deflection_under_weight_is_the_compliance_lmi():
    # [[K, F], [Fᵀ, c]] ⪰ 0 ⟺ Fᵀ K⁻¹ F ≤ c; with F = −m g e_z, Fᵀ K⁻¹ F = m g |d_z|, and
    # d_z = m g / (4 k_w): k_w = m g / (4 δ). k_u, k_v stay at their lower bound (1 N/mm).
    delta = 2.0 * MM
    problem = shared_box([{"kind": "static_deflection", "load": "weight",
                           "max_mm": [INF, INF, delta / MM]}], TOTAL)
    result = _solve(problem)
    np.testing.assert_allclose(result.x, [1e3, 1e3, MASS * GRAVITY / (4 * delta)], rtol=REL)
    check = next(c for c in result.verification.checks if c.kind == "static_deflection")
    assert check.value == pytest.approx(-delta / MM, rel=REL)


def test_static_rotation_under_torque_is_the_compliance_lmi():
    # Torque T about Y: θ_y = T / (4 k_w a²) ≤ δ_θ gives k_w = T / (4 a² δ_θ).
    torque, limit_deg = 100.0, 0.5
    problem = shared_box([{"kind": "static_deflection", "load": "torque", "torque_N_m": torque,
                           "max_deg": [INF, limit_deg, INF]}], TOTAL)
    result = _solve(problem)
    k_w = torque / (4 * A_X**2 * limit_deg * DEG)
    np.testing.assert_allclose(result.x, [1e3, 1e3, k_w], rtol=REL)
    assert B_Y > 0  # the box's other half-size does not enter θ_y


@pytest.mark.parametrize("system,f_hi", [("coupled", 12.0), ("blocked_chassis", 3.0)])
def test_frequency_ceilings_of_the_chassis_systems_are_lmis(system, f_hi):
    # The 12×12 coupled K of eq. (10) and K(c) (mounts + suspensions) are affine in the mount
    # stiffnesses too. From 200 N/mm, above both ceilings, the distance to the baseline is least
    # when the ceiling is active: the verifier's highest mode (eigh) lands on f_hi.
    problem = shared_box([{"kind": "frequency_band", "system": system, "max_hz": f_hi}],
                         DISTANCE, stiffness=(200.0, 200.0, 200.0), chassis=True)
    from mountopt import analyze

    before = analyze(problem.space.vehicle(problem.space.baseline)).systems[system]
    assert before.frequencies_hz[-1] > f_hi  # the ceiling binds
    result = _solve(problem)
    frequencies = result.verification.analysis.systems[system].frequencies_hz
    assert frequencies[-1] == pytest.approx(f_hi, rel=REL)
