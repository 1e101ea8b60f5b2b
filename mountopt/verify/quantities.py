"""Numeric evaluation of every design quantity, with NumPy and SciPy only.

This is the verifier's own arithmetic: eigenvalues from :func:`scipy.linalg.eigh` and
responses from direct solves on the final numbers (the textbook loops of
:mod:`mountopt.coupling.naive`), independent of how the NLP or the SDP formulated them.
"""

from __future__ import annotations

import numpy as np

from ..analysis.tra import tra_direction
from ..coupling import naive
from ..coupling.model import coupling_model
from ..model.assembly import mount_global_matrix
from ..model.kinematics import transfer_matrix
from ..model.systems import VehicleMatrices
from ..units import rad_s_from_hz
from ..design.kinds.chassis_coupling import chassis_excitation as _excitation
from ..design.kinds.fields import static_load
from ..design.kinds.mount_deflection import mount_local_deflection

__all__ = [
    "static_load",
    "static_deflection",
    "mount_deflections",
    "idle_force",
    "idle_response",
    "neumann_response",
    "coupling_order",
    "chassis_response",
    "transmitted_force",
    "chassis_excitation",
    "chassis_excitation_magnitude",
    "chassis_excitation_scale",
    "EXCITATION_FLOOR",
    "chassis_coupling",
    "chassis_energy",
]


def static_deflection(matrices: VehicleMatrices, load_vector: np.ndarray) -> np.ndarray:
    """Static deflection of the grounded powerplant at G: ``K(e)⁻¹ F`` [m, rad]."""
    return np.linalg.solve(matrices.K_e, load_vector)


def mount_deflections(vehicle, deflection: np.ndarray) -> dict:
    """Local (u, v, w) deflection of each mount for a powerplant deflection at G [m].

    ``δ_i = Π_i T_i(e) q(e)`` (eq. 7 with the chassis held fixed).
    """
    cg = vehicle.powerplant.cg
    return {m.name: mount_local_deflection(m.rotation, m.position, cg, deflection)
            for m in vehicle.mounts}


def idle_force(vehicle, torque_N_m: float) -> np.ndarray:
    """The 12-dof force of the idle torque about the crankshaft, on the powerplant (eq. 25)."""
    force = np.zeros(12)
    force[3:6] = torque_N_m * vehicle.conventions.torque_axis
    return force


def idle_response(vehicle, matrices: VehicleMatrices, frequency_hz: float, torque_N_m: float):
    """Exact coupled response at the idle frequency (eq. 14): a direct 12×12 solve.

    Returns
    -------
    (12,) complex array [m, rad]
    """
    omega = rad_s_from_hz(frequency_hz)
    return naive.exact_response_loop(coupling_model(vehicle), [omega],
                                     idle_force(vehicle, torque_N_m))[0]


def neumann_response(vehicle, matrices, frequency_hz, torque_N_m, order: int):
    """Order-N response ``Σ_{n=0..N} Dⁿ q0`` (eq. 24) with the 12×12 D, by direct solves."""
    omega = rad_s_from_hz(frequency_hz)
    return naive.order_n_response_loop(coupling_model(vehicle), [omega],
                                       idle_force(vehicle, torque_N_m), order)[0]


def _kinetic_norm(x: np.ndarray, M: np.ndarray) -> float:
    return float(np.sqrt(np.real(np.conj(x) @ M @ x)))


def coupling_order(vehicle, matrices, frequency_hz, torque_N_m, tolerance=0.01, max_order=50):
    """Smallest N whose order-N response is within ``tolerance`` (relative) of the exact one.

    Each body's error is measured in its kinetic-energy norm ``√(xᴴ M(b) x)``, as in
    :mod:`mountopt.coupling.order`, independent of the units of length and angle.

    Returns
    -------
    dict
        ``{"powerplant": N or None, "chassis": N or None}``; None when no N ≤ ``max_order``
        reaches the tolerance (the Neumann series may diverge where ‖D‖ ≥ 1).
    """
    model = coupling_model(vehicle)
    omega = rad_s_from_hz(frequency_hz)
    force = idle_force(vehicle, torque_N_m)
    exact = naive.exact_response_loop(model, [omega], force)[0]
    # The partial sums of eq. (24), one term more per order: D and q0 are built once.
    D = naive.coupling_matrix_at(model, omega)
    term = naive.blocked_response_loop(model, [omega], force)[0]
    approx = term.copy()
    found = {"powerplant": None, "chassis": None}
    masses = {"powerplant": matrices.M_e, "chassis": matrices.M_c}
    for order in range(1, max_order + 1):
        term = D @ term
        approx = approx + term
        for body, part in (("powerplant", slice(0, 6)), ("chassis", slice(6, 12))):
            if found[body] is None:
                M = masses[body]
                error = _kinetic_norm(approx[part] - exact[part], M)
                if error <= tolerance * _kinetic_norm(exact[part], M):
                    found[body] = order
        if None not in found.values():
            break
    return found


def chassis_response(vehicle, matrices, frequency_hz, torque_N_m, order=None) -> float:
    """Mass-weighted chassis acceleration at idle ``ω² √(q_cᴴ M(c) q_c / m_c)`` [m/s²].

    Exact (eq. 14) when ``order`` is None, else the order-N response (eq. 24).
    """
    if order is None:
        q = idle_response(vehicle, matrices, frequency_hz, torque_N_m)
    else:
        q = neumann_response(vehicle, matrices, frequency_hz, torque_N_m, order)
    q_c = q[6:]
    omega = rad_s_from_hz(frequency_hz)
    energy = np.real(np.conj(q_c) @ matrices.M_c @ q_c)
    return float(omega**2 * np.sqrt(energy / vehicle.chassis.body.mass))


def transmitted_force(vehicle, matrices, frequency_hz, torque_N_m) -> float:
    """``√(Σ_i ‖K̄_i δ_i‖²)``: the mount forces on the chassis at idle [N]."""
    q = idle_response(vehicle, matrices, frequency_hz, torque_N_m)
    omega = rad_s_from_hz(frequency_hz)
    G_e, G_c = vehicle.powerplant.cg, vehicle.chassis.body.cg
    total = 0.0
    for m in vehicle.mounts:
        delta = transfer_matrix(m.position - G_e) @ q[:6] - transfer_matrix(m.position - G_c) @ q[6:]
        local = m.stiffness * (1.0 + 1j * m.loss_factor) + 1j * omega * m.damping
        force = m.rotation.T @ (local * (m.rotation @ delta))
        total += float(np.real(np.vdot(force, force)))
    return float(np.sqrt(total))


def _needs_chassis(vehicle) -> None:
    if not vehicle.has_chassis:
        raise ValueError("the chassis excitation K(ce) q_TRA needs a chassis; this vehicle has "
                         "none")


def chassis_excitation(vehicle, matrices: VehicleMatrices) -> np.ndarray:
    """``f = K(ce) q_TRA``: the generalized force on the fixed chassis per rad of TRA rotation.

    ``K(ce) = K(ec)ᵀ`` (eq. 10) and ``q_TRA`` is eq. (26) with a unit rotation part. Column 5 of
    K(ce) when the TRA is Y: the sums of eqs. (33) and (36).

    Returns
    -------
    (6,) array
        Forces on G(c) along X, Y, Z [N/rad], moments about G(c) about X, Y, Z [N·m/rad].
    """
    _needs_chassis(vehicle)
    return _excitation(matrices.K_ec, tra_direction(matrices.M_e, vehicle.conventions.torque_axis))


def chassis_excitation_magnitude(vehicle, matrices: VehicleMatrices) -> np.ndarray:
    """``Σ_i |T_i(c)|ᵀ |K_i| |T_i(e)| |q_TRA|``: each component of f with every term made positive.

    The magnitude that ``f_r = Σ_i T_i(c)ᵀ K_i T_i(e) q_TRA`` is a cancellation of (for the
    layout of section 4.3, ``Σ |k_xx z(e) y(c)|`` beside ``f_θz = Σ −k_xx z(e) y(c)``), and the
    scale of its round-off; :func:`chassis_excitation_scale` adds a floor to it.

    Returns
    -------
    (6,) array [N/rad, N·m/rad]
    """
    _needs_chassis(vehicle)
    q = np.abs(tra_direction(matrices.M_e, vehicle.conventions.torque_axis))
    G_e, G_c = vehicle.powerplant.cg, vehicle.chassis.body.cg
    total = np.zeros(6)
    for m in vehicle.mounts:
        K_i = np.abs(mount_global_matrix(m.rotation, m.stiffness))
        total += np.abs(transfer_matrix(m.position - G_c)).T @ (
            K_i @ (np.abs(transfer_matrix(m.position - G_e)) @ q))
    return total


EXCITATION_FLOOR = 1e-6
"""Smallest scale of a component of f, relative to the largest component's magnitude: a
component that is 0 by the layout's symmetry is computed from inputs that carry round-off
(``cos 90° = 6e-17`` in a rotation), so its own magnitude is no scale at all."""


def chassis_excitation_scale(vehicle, matrices: VehicleMatrices) -> np.ndarray:
    """What an equality ``f_r = 0`` is measured against [N/rad, N·m/rad].

    ``max(m_r, EXCITATION_FLOOR × max_s m_s)`` with ``m`` the magnitudes of
    :func:`chassis_excitation_magnitude` (the floor compares N/rad with N·m/rad, i.e. uses 1 m as
    the length scale: mount levers are 0.1–3 m). 1 when every magnitude is 0.
    """
    magnitude = chassis_excitation_magnitude(vehicle, matrices)
    largest = float(magnitude.max())
    if largest <= 0.0:
        return np.ones(6)
    return np.maximum(magnitude, EXCITATION_FLOOR * largest)


def chassis_coupling(vehicle, matrices: VehicleMatrices) -> float:
    """``fᵀ M(c)⁻¹ f / m_c`` with ``f = K(ce) q_TRA`` [m²/s⁴ per rad²] (eqs. 32–33, 36)."""
    return chassis_energy(vehicle, matrices, chassis_excitation(vehicle, matrices))


def chassis_energy(vehicle, matrices: VehicleMatrices, f) -> float:
    """``fᵀ M(c)⁻¹ f / m_c`` of a generalized force ``f`` on the chassis [m²/s⁴ per rad²]."""
    return float(f @ np.linalg.solve(matrices.M_c, f) / vehicle.chassis.body.mass)
