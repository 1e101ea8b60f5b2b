"""Closed forms (29), (33) and (36) against the general matrix computation.

On :func:`~test_coupling_vehicles.decoupled_layout` (diagonal inertias, elastic axes along R,
TRA decoupled) the closed forms must equal the general computation to round-off; on a layout
that breaks an assumption they must refuse, naming it.
"""

from __future__ import annotations

import numpy as np
import pytest

from mountopt.coupling import (
    AssumptionError,
    blocked_response,
    chassis_inertia_approximation,
    chassis_three_mount_response,
    chassis_tra_response,
    coupling_model,
    idle_torque,
    tra_rotation,
)
from mountopt.units import rad_s_from_hz
from test_coupling_vehicles import decoupled_layout, passenger_car

TORQUE = 60.0  # N·m
# Closed form and matrix route differ only by the order of floating-point operations.
ROUND_OFF = 1e-12


def _omegas():
    return rad_s_from_hz(np.linspace(2.0, 40.0, 77))


def _general_chassis(model, omegas):
    q0 = blocked_response(model, omegas, idle_torque(model, TORQUE))
    return q0, chassis_inertia_approximation(model, omegas, q0[:, :6])


@pytest.mark.parametrize("damping", ("none", "hysteretic", "viscous"))
def test_eq29_equals_the_blocked_powerplant_response(damping):
    model = coupling_model(decoupled_layout(damping))
    omegas = _omegas()
    q0, _ = _general_chassis(model, omegas)
    theta = tra_rotation(model, omegas, TORQUE)
    expected = np.zeros((len(omegas), 6), dtype=complex)
    expected[:, 4] = theta
    # The grounded powerplant responds in θ_y only (paper Fig. 6).
    scale = np.abs(q0[:, :6]).max(axis=1, keepdims=True)
    assert np.all(np.abs(q0[:, :6] - expected) <= ROUND_OFF * scale)
    if damping == "none":
        K55, I_yy = model.powerplant.K[4, 4], model.powerplant.M[4, 4]
        np.testing.assert_allclose(theta, TORQUE / (I_yy * (K55 / I_yy - omegas**2)),
                                   rtol=ROUND_OFF)


@pytest.mark.parametrize("damping", ("none", "hysteretic", "viscous"))
@pytest.mark.parametrize("shared", (False, True))
def test_eq33_and_eq36_equal_eq32(damping, shared):
    model = coupling_model(decoupled_layout(damping, shared_cg_yz=shared))
    omegas = _omegas()
    _, general = _general_chassis(model, omegas)
    scale = np.abs(general).max(axis=1, keepdims=True)
    closed_33 = chassis_tra_response(model, omegas, TORQUE)
    closed_36 = chassis_three_mount_response(model, omegas, TORQUE)
    assert np.all(np.abs(closed_33 - general) <= ROUND_OFF * scale)
    assert np.all(np.abs(closed_36 - general) <= ROUND_OFF * scale)
    # (36): only θ_y(c) and θ_z(c) remain ...
    assert np.all(np.abs(general[:, :4]) <= ROUND_OFF * scale)
    # ... and θ_z(c) ∝ Σ k_xx z_e y_c = Σ k_xx z_e y_e + Δy Σ k_xx z_e vanishes by TRA
    # decoupling (eq. 35) wherever G(c) is: the paper's y(e) = y(c) is not needed. Likewise
    # Σ k_xx z_e z_c = K(e)₅₅, so θ_y(c) = −θ0y K̄(e)₅₅ / (ω² I_yy(c)).
    assert np.all(np.abs(general[:, 5]) <= ROUND_OFF * scale[:, 0])
    theta = tra_rotation(model, omegas, TORQUE)
    K55 = model.powerplant.K[4, 4] + 1j * model.powerplant.H[4, 4] \
        + 1j * omegas * model.powerplant.C[4, 4]
    expected = -theta * K55 / (omegas**2 * model.chassis.M[4, 4])
    np.testing.assert_allclose(general[:, 4], expected, rtol=ROUND_OFF)


def test_closed_forms_refuse_a_coupled_layout():
    model = coupling_model(passenger_car("mixed"))
    omegas = _omegas()
    with pytest.raises(AssumptionError, match=r"eq\. \(29\).*θ_y column of M\(e\)") as info:
        tra_rotation(model, omegas, TORQUE)
    assert "K(e)" in str(info.value)
    with pytest.raises(AssumptionError, match=r"eq\. \(33\).*θ_y column"):
        chassis_tra_response(model, omegas, TORQUE)
    # Its mounts 1 and 2 have elastic axes along R but sit off x(e) = 0 (eq. 34).
    with pytest.raises(AssumptionError, match=r"eq\. \(36\).*mount '1' must have x\(e\) = 0"):
        chassis_three_mount_response(model, omegas, TORQUE)


def test_closed_forms_name_each_broken_assumption():
    import dataclasses

    vehicle = decoupled_layout()
    # Tilt the right-hand mount: its elastic axes leave R.
    from mountopt.model.kinematics import euler_rotation

    tilted_mount = vehicle.replace_mount("RHM", rotation=euler_rotation("ZYZ", [0.0, 0.2, 0.0]))
    with pytest.raises(AssumptionError, match="mount 'RHM' must have its elastic axes along R"):
        chassis_three_mount_response(coupling_model(tilted_mount), _omegas(), TORQUE)
    # Move the right-hand mount off x(e) = 0: breaks (34), and the TRA decoupling with it.
    rhm = vehicle.mount("RHM")
    moved = vehicle.replace_mount("RHM", position=rhm.position + [0.05, 0.0, 0.0])
    with pytest.raises(AssumptionError, match=r"x\(e\) = 0 or k_zz = 0 \(eq\. 34\)"):
        chassis_three_mount_response(coupling_model(moved), _omegas(), TORQUE)
    # A chassis with a product of inertia breaks (33), not (29).
    chassis = vehicle.chassis
    J = chassis.body.inertia.copy()
    J[0, 2] = J[2, 0] = -30.0
    tilted = dataclasses.replace(
        vehicle, chassis=dataclasses.replace(chassis, body=dataclasses.replace(chassis.body,
                                                                               inertia=J)))
    model = coupling_model(tilted)
    tra_rotation(model, _omegas(), TORQUE)  # still valid
    with pytest.raises(AssumptionError, match="chassis inertia must be diagonal"):
        chassis_tra_response(model, _omegas(), TORQUE)
    # Another torque axis breaks (29).
    rolled = dataclasses.replace(vehicle, conventions=dataclasses.replace(
        vehicle.conventions, torque_axis=np.array([1.0, 0.0, 0.0])))
    with pytest.raises(AssumptionError, match="torque axis must be Y"):
        tra_rotation(coupling_model(rolled), _omegas(), TORQUE)
