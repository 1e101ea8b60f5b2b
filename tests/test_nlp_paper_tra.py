"""problems/paper-4cyl-tra.toml: TRA decoupling of the 4-cylinder (paper section 4.3).

What the issue asks the verified solution to show: eq. (27) to 1e-6 relative, and a grounded
response to the crank torque in θ_y only (Figure 6), other dofs ≤ 1e-6 of θ_y.
"""

from __future__ import annotations

import numpy as np
import pytest

from mountopt import load_problem
from mountopt.report.solve_report import FRF_HZ, grounded_frf, torque_purity
from mountopt.units import rad_s_from_hz

pytest.importorskip("casadi")
from mountopt.nlp import solve_layout  # noqa: E402
from mountopt.design import design_problem  # noqa: E402


@pytest.fixture(scope="module")
def solved(repo_root):
    problem = load_problem(repo_root / "problems" / "paper-4cyl-tra.toml")
    design = design_problem(problem)
    return design, solve_layout(design, progress=False)


def test_verified_solution_meets_eq_27(solved):
    design, result = solved
    assert result.status == "optimal" and result.verification.feasible
    tra = result.verification.analysis.tra
    assert tra.residual <= 1e-6  # the requirement (measured: ~1e-14)
    assert 8.0 - 1e-6 <= tra.rayleigh_frequency_hz <= 12.0 + 1e-6
    assert tra.energy_fraction == pytest.approx(1.0, abs=1e-12)


def test_eq_35_holds_in_closed_form(solved):
    """RHM/LHM at x(e) = 0, axes along R, LTR in X only: Σ k z = 0, Σ k y z = 0 and
    Σ k z² = ω_TRA² I_yy (eq. 35, with the paper's sign convention for the last)."""
    _, result = solved
    vehicle = result.vehicle
    G = vehicle.powerplant.cg
    k = np.array([m.stiffness[0] for m in vehicle.mounts])  # k_xx (Π = I)
    y, z = (np.array([(m.position - G)[i] for m in vehicle.mounts]) for i in (1, 2))
    assert [m.position[0] - G[0] for m in vehicle.mounts[:2]] == [0.0, 0.0]
    scale = np.abs(k * z).sum()
    assert abs(k @ z) <= 1e-10 * scale              # relative to the sum of |terms|
    assert abs(k @ (y * z)) <= 1e-10 * np.abs(k * y * z).sum()
    omega = rad_s_from_hz(result.verification.analysis.tra.rayleigh_frequency_hz)
    iyy = vehicle.powerplant.inertia[1, 1]
    assert k @ z**2 == pytest.approx(omega**2 * iyy, rel=1e-10)


def test_grounded_response_to_crank_torque_is_theta_y_only(solved):
    _, result = solved
    vehicle = result.vehicle
    frf = grounded_frf(vehicle)
    purity = torque_purity(vehicle, frf)
    assert purity["dof"] == "θ_y"
    assert purity["max_other_to_dominant"] <= 1e-6  # the criterion, 1-40 Hz
    # Eq. (29) with the mounts' loss factor η: θ_y = T / (I_yy (ω_TRA² (1 + jη) − ω²)).
    omega_tra = rad_s_from_hz(result.verification.analysis.tra.rayleigh_frequency_hz)
    eta = vehicle.mounts[0].loss_factor
    w = rad_s_from_hz(FRF_HZ)
    expected = 1.0 / (vehicle.powerplant.inertia[1, 1] * (omega_tra**2 * (1 + 1j * eta) - w**2))
    np.testing.assert_allclose(frf[:, 4], expected, rtol=1e-9)
    baseline = torque_purity(result.baseline.analysis.vehicle,
                             grounded_frf(result.baseline.analysis.vehicle))
    assert baseline["max_other_to_dominant"] > 0.1  # the baseline layout is not decoupled


def test_coupling_orders_between_20_and_30_hz_on_the_identified_chassis(solved):
    """Paper section 4.2 (Figures 8-9): N = 2 for the powerplant and N = 1 for the chassis are
    within 1 % of N → ∞ between 20 and 30 Hz. On the identified chassis (not the paper's) the
    powerplant finding holds; the chassis one does not below 23.8 Hz (documented deviation,
    docs/optimize.md): pinned here with its measured size, not hidden by a loose tolerance."""
    from mountopt.report.solve_report import coupling_errors

    _, result = solved
    assert result.vehicle.has_chassis
    errors = coupling_errors(result.vehicle)
    f = np.array(errors["frequencies_hz"])
    chassis = np.array(errors["chassis_order_1"])
    # Errors in each body's kinetic-energy norm (mountopt.coupling, as REPRODUCTION.md).
    assert errors["max_powerplant_order_2"] < 0.01          # reproduced (measured 0.028 %)
    assert errors["max_chassis_order_1"] == pytest.approx(0.0371, abs=5e-4)  # measured 3.71 %
    above = f[chassis > 0.01]
    assert (above.min(), above.max()) == (20.0, pytest.approx(23.8))  # where it is not reproduced
    assert chassis[np.argmin(abs(f - 25.0))] < 0.01          # at the 25 Hz idle frequency
