"""Closed forms of the idle response for a TRA-decoupled layout (paper eqs. 29, 33, 36).

Each function checks its assumptions on the numbers and raises :class:`AssumptionError`,
naming every condition that fails, rather than return a formula outside its validity.
Off-diagonal entries count as zero when ``|X_jk| ≤ rtol √(X_jj X_kk)`` (a unit-consistent test).

* (29), grounded TRA response: torque about Y, and the θ_y column of M(e), K(e), H(e), C(e)
  decoupled (TRA ∥ Y and a mode of the grounded powerplant, eqs. 27–28). Then
  ``q0(e) = θ0y e₅`` with ``θ0y = T_y / (K̄(e)₅₅ − ω² I_yy) = T_y / (I_yy (ω̄_TRA² − ω²))``.
  Undamped, ``ω̄_TRA² = ω_TRA² = K(e)₅₅ / I_yy``.
* (33), chassis under (32): the assumptions of (29) and a diagonal chassis inertia. With
  ``r(e) = (x_e, y_e, z_e)``, ``r(c) = (x_c, y_c, z_c)`` the mount position from each CG and
  ``k`` its global complex stiffness,
  ``v_i = (k_xx z_e − k_xz x_e, k_xy z_e − k_yz x_e, k_xz z_e − k_zz x_e)`` and
  ``q(c) = −θ0y / ω² · [Σv / m_c, Σ(r(c) × v)_x / I_xx, Σ(r(c) × v)_y / I_yy,
  Σ(r(c) × v)_z / I_zz]``.
  Written out, the θ_y(c) sum is ``Σ k_xx z_e z_c − k_xz (x_e z_c + z_e x_c) + k_zz x_e x_c``;
  the paper prints ``−2 k_xz x_e z_c`` for the middle term, which holds only when
  ``x_e z_c = z_e x_c``.
* (36), the three-mount FWD layout of section 4.3: the assumptions of (33), every mount with
  its elastic axes along R (diagonal global K̄_i), and ``k_zz x_e = 0`` for every mount (eq. 34:
  RHM and LHM at ``x_e = 0``, the torque rod with ``k_zz = 0``). Then only
  ``θ_y(c) = −θ0y Σ k_xx z_e z_c / (ω² I_yy(c))`` and
  ``θ_z(c) = −θ0y Σ (−k_xx z_e y_c) / (ω² I_zz(c))`` remain; the translations and θ_x(c) vanish
  by TRA decoupling (35) and (34). The paper then also assumes that the two CGs share y and z
  to make θ_z(c) vanish; that is not needed: with ``y_c = y_e + Δy``,
  ``Σ k_xx z_e y_c = Σ k_xx z_e y_e + Δy Σ k_xx z_e = 0`` by the first and third conditions of
  (35), and likewise ``Σ k_xx z_e z_c = Σ k_xx z_e² = K(e)₅₅``, so that
  ``θ_y(c) = −θ0y K̄(e)₅₅ / (ω² I_yy(c)) = −θ0y ω_TRA² I_yy(e) / (ω² I_yy(c))`` wherever G(c)
  lies (undamped). θ_z(c) is still returned from its sum, as in (36).
"""

from __future__ import annotations

import numpy as np

from ..errors import ModelError
from .model import CouplingModel

__all__ = ["AssumptionError", "DEFAULT_RTOL", "tra_rotation", "chassis_tra_response",
           "chassis_three_mount_response"]

DEFAULT_RTOL = 1e-9
"""Relative size below which a coupling entry counts as zero (round-off of a designed layout)."""

_ROLL = 4  # index of θ_y in a body's 6 dofs
_Y = np.array([0.0, 1.0, 0.0])


class AssumptionError(ModelError):
    """A closed form was asked for a layout that does not meet its assumptions."""


def _offdiagonal_column(X: np.ndarray, column: int, rtol: float) -> list:
    """Rows j whose entry ``X[j, column]`` is not negligible."""
    d = np.abs(np.diag(X))
    bad = []
    for j in range(X.shape[0]):
        if j != column and abs(X[j, column]) > rtol * np.sqrt(d[j] * d[column]):
            bad.append(j)
    return bad


def _check_tra(model: CouplingModel, rtol: float) -> list:
    problems = []
    axis = np.asarray(model.vehicle.conventions.torque_axis)
    if np.linalg.norm(axis - _Y) > rtol:
        problems.append(f"the torque axis must be Y, got {np.round(axis, 6).tolist()}")
    system = model.powerplant
    for name, X in (("M(e)", system.M), ("K(e)", system.K), ("H(e)", system.H),
                    ("C(e)", system.C)):
        rows = _offdiagonal_column(X, _ROLL, rtol)
        if rows:
            problems.append(f"the θ_y column of {name} must be decoupled (TRA ∥ Y a mode, eq. 27); "
                            f"rows {rows} hold {np.round(X[rows, _ROLL], 6).tolist()}")
    return problems


def _check_chassis_inertia(model: CouplingModel, rtol: float) -> list:
    J = np.asarray(model.vehicle.chassis.body.inertia)
    scale = np.sqrt(np.outer(np.diag(J), np.diag(J)))
    off = np.abs(J - np.diag(np.diag(J))) > rtol * scale
    if off.any():
        return [f"the chassis inertia must be diagonal, got {np.round(J, 6).tolist()} kg·m²"]
    return []


def _raise(what: str, problems: list) -> None:
    if problems:
        raise AssumptionError(f"{what} does not apply: " + "; ".join(problems))


def _complex_roll_stiffness(model: CouplingModel, omegas) -> np.ndarray:
    s = model.powerplant
    return s.K[_ROLL, _ROLL] + 1j * s.H[_ROLL, _ROLL] + 1j * omegas * s.C[_ROLL, _ROLL]


def tra_rotation(model: CouplingModel, omegas, torque_N_m: float,
                 rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """Eq. (29): ``θ0y = T_y / (I_yy (ω̄_TRA² − ω²))``, the grounded TRA-decoupled powerplant.

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s]
    torque_N_m : float [N·m]
        Idle torque about Y.
    rtol : float
        Relative size of a coupling entry that counts as zero.

    Returns
    -------
    (n_f,) complex array [rad]
        The only non-zero component of ``q0(e)``.

    Raises
    ------
    AssumptionError
        If the torque is not about Y or the θ_y column of M(e), K(e), H(e) or C(e) couples.
    """
    _raise("eq. (29)", _check_tra(model, rtol))
    omegas = np.asarray(omegas, dtype=float)
    I_yy = model.powerplant.M[_ROLL, _ROLL]
    omega_tra_sq = _complex_roll_stiffness(model, omegas) / I_yy
    return torque_N_m / (I_yy * (omega_tra_sq - omegas**2))


def _mount_terms(model: CouplingModel, omegas):
    """Per mount: lever arms from each CG and the global complex stiffness (n_f, 3, 3)."""
    G_e = np.asarray(model.vehicle.powerplant.cg)
    G_c = np.asarray(model.vehicle.chassis.body.cg)
    for mount in model.mounts:
        yield mount, mount.position - G_e, mount.position - G_c, mount.complex_stiffness(omegas)


def chassis_tra_response(model: CouplingModel, omegas, torque_N_m: float,
                         rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """Eq. (33): the chassis under the TRA-decoupled powerplant, by the closed-form sums.

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s], > 0
    torque_N_m : float [N·m]
    rtol : float

    Returns
    -------
    (n_f, 6) complex array [m, rad]
        ``q(c)`` of eq. (32) with ``q0(e) = θ0y e₅``.

    Raises
    ------
    AssumptionError
        If (29) does not apply or the chassis inertia is not diagonal.
    """
    _raise("eq. (33)", _check_tra(model, rtol) + _check_chassis_inertia(model, rtol))
    omegas = np.asarray(omegas, dtype=float)
    theta = tra_rotation(model, omegas, torque_N_m, rtol)
    sums = np.zeros((len(omegas), 6), dtype=complex)
    for _, (x_e, _, z_e), (x_c, y_c, z_c), k in _mount_terms(model, omegas):
        kxx, kxy, kxz = k[:, 0, 0], k[:, 0, 1], k[:, 0, 2]
        kyz, kzz = k[:, 1, 2], k[:, 2, 2]
        v_x = kxx * z_e - kxz * x_e
        v_y = kxy * z_e - kyz * x_e
        v_z = kxz * z_e - kzz * x_e
        sums[:, 0] += v_x
        sums[:, 1] += v_y
        sums[:, 2] += v_z
        sums[:, 3] += -kxy * z_e * z_c + kyz * x_e * z_c + kxz * z_e * y_c - kzz * x_e * y_c
        sums[:, 4] += kxx * z_e * z_c - kxz * (x_e * z_c + z_e * x_c) + kzz * x_e * x_c
        sums[:, 5] += -kxx * z_e * y_c + kxz * x_e * y_c + kxy * z_e * x_c - kyz * x_e * x_c
    inertia = np.diag(model.chassis.M)
    return -(theta / omegas**2)[:, None] * sums / inertia[None, :]


def chassis_three_mount_response(model: CouplingModel, omegas, torque_N_m: float,
                                 rtol: float = DEFAULT_RTOL) -> np.ndarray:
    """Eq. (36): the chassis of the section 4.3 layout, only θ_y(c) and θ_z(c).

    Parameters and returns as :func:`chassis_tra_response`.

    Raises
    ------
    AssumptionError
        If (33) does not apply, a mount's elastic axes are not along R, or ``k_zz x_e ≠ 0``
        for a mount (eq. 34).
    """
    problems = _check_tra(model, rtol) + _check_chassis_inertia(model, rtol)
    G_e = np.asarray(model.vehicle.powerplant.cg)
    for mount in model.mounts:
        for name, X in (("K", mount.K), ("H", mount.H), ("C", mount.C)):
            if _offdiagonal_entries(X, rtol):
                problems.append(f"mount '{mount.name}' must have its elastic axes along R "
                                f"(diagonal {name}), got {np.round(X, 3).tolist()}")
        x_e = mount.position[0] - G_e[0]
        reach = max(float(np.linalg.norm(mount.position - G_e)), 1e-300)
        vertical = any(X[2, 2] > rtol * np.abs(X).max() for X in (mount.K, mount.H, mount.C)
                       if np.any(X != 0.0))
        if abs(x_e) > rtol * reach and vertical:
            problems.append(f"mount '{mount.name}' must have x(e) = 0 or k_zz = 0 (eq. 34), got "
                            f"x(e) = {x_e:.6g} m and k_zz = {mount.K[2, 2]:.6g} N/m")
    _raise("eq. (36)", problems)
    omegas = np.asarray(omegas, dtype=float)
    theta = tra_rotation(model, omegas, torque_N_m, rtol)
    roll = np.zeros(len(omegas), dtype=complex)
    yaw = np.zeros(len(omegas), dtype=complex)
    for _, (_, _, z_e), (_, y_c, z_c), k in _mount_terms(model, omegas):
        roll += k[:, 0, 0] * z_e * z_c
        yaw += -k[:, 0, 0] * z_e * y_c
    inertia = np.diag(model.chassis.M)
    out = np.zeros((len(omegas), 6), dtype=complex)
    out[:, 4] = -theta * roll / (omegas**2 * inertia[4])
    out[:, 5] = -theta * yaw / (omegas**2 * inertia[5])
    return out


def _offdiagonal_entries(X: np.ndarray, rtol: float) -> bool:
    """True when a mount's 3×3 matrix (one unit throughout) is not diagonal to ``rtol``."""
    off = np.abs(X - np.diag(np.diag(X)))
    return bool(np.any(off > rtol * max(float(np.abs(X).max()), 1e-300)))
