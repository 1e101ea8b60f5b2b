"""Torque roll axis (TRA): direction, decoupling residual and TRA mode (paper eqs. 25–29).

An idle torque of amplitude T about the crankshaft axis ``a`` (eq. 25) is the generalized force
``T_A = [0, 0, 0, T a]``. At frequencies well above the rigid-body modes the powerplant rotates
about the TRA, ``q_TRA ∝ M(e)⁻¹ T_A`` (eq. 26), which depends on inertia only. The TRA is
*decoupled* when it is also a mode of the grounded powerplant (eq. 27):
``K(e) q_TRA = ω_TRA² M(e) q_TRA``.

The decoupling residual is the mass-weighted relative residual of eq. (27),

    ρ_TRA = ‖M^{-1/2} (K q − λ M q)‖ / ‖M^{-1/2} K q‖,   λ = qᵀKq / qᵀMq,

which is the sine of the angle between ``M^{1/2} q`` and its image under the mass-normalised
stiffness. It is 0 exactly when ``q_TRA`` is a mode and never exceeds 1; it is invariant to the
scaling of K, M and q and to the units of length. ``tra_residual`` runs on NumPy arrays or on
CasADi expressions of K (M numeric), so the optimiser uses the same formula.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import backend as bk
from ..units import hz_from_rad_s
from .modal import ModalResult

__all__ = ["TRAResult", "tra_direction", "tra_parts", "tra_residual", "tra_rayleigh_omega",
           "tra_analysis"]


@dataclass(frozen=True)
class TRAResult:
    """The torque roll axis of a grounded powerplant.

    Attributes
    ----------
    direction : (6,) array
        ``q_TRA`` of eq. (26), scaled so that its rotation part is a unit vector [rad].
    axis : (3,) array
        Unit vector of the TRA in R (the rotation part of ``direction``).
    residual : float [-]
        Decoupling residual of eq. (27), 0 when perfectly decoupled, at most 1.
    rayleigh_frequency_hz : float [Hz]
        ``√(qᵀKq / qᵀMq) / 2π``: ω_TRA of eq. (27) when decoupled.
    mode_index : int
        Index (0-based, ascending frequency) of the grounded mode closest to the TRA.
    mode_frequency_hz : float [Hz]
        Frequency of that mode.
    energy_fraction : float [-]
        Share of that mode's kinetic energy along the TRA, ``(φᵀ M q)² / (qᵀ M q)`` for the
        mass-normalised shape φ; 1 when the mode is a pure rotation about the TRA.
    """

    direction: np.ndarray
    axis: np.ndarray
    residual: float
    rayleigh_frequency_hz: float
    mode_index: int
    mode_frequency_hz: float
    energy_fraction: float


def tra_direction(M_e: np.ndarray, torque_axis) -> np.ndarray:
    """``q_TRA ∝ M(e)⁻¹ T_A`` (eq. 26), with a unit rotation part.

    Parameters
    ----------
    M_e : (6, 6) array
        Powerplant mass matrix (eq. 13).
    torque_axis : (3,) array
        Crankshaft direction in R.
    """
    torque = np.concatenate([np.zeros(3), np.asarray(torque_axis, dtype=float)])
    q = np.linalg.solve(M_e, torque)
    return q / np.linalg.norm(q[3:])


def tra_rayleigh_omega(K_e, M_e: np.ndarray, q: np.ndarray):
    """``√(qᵀ K q / qᵀ M q)`` [rad/s]: ω_TRA when eq. (27) holds. NumPy or CasADi ``K_e``."""
    return bk.sqrt(tra_parts(K_e, M_e, q)[1])


def tra_parts(K_e, M_e: np.ndarray, q: np.ndarray) -> tuple:
    """The parts of eq. (27): ``(K q, λ, r)`` with ``λ = qᵀKq / qᵀMq`` and ``r = K q − λ M q``.

    The one definition of eq. (27): :func:`tra_residual` (the analysis and the verifier), the
    NLP's rows and the SDP's affine pieces are built on it. NumPy or CasADi ``K_e`` (M and q
    numeric); ``r = 0`` exactly when ``q`` is a mode of ``(K_e, M_e)``, with ``ω_TRA² = λ``.

    A NumPy stack ``K_e`` of shape ``(s, 6, 6)`` (the variants of a study) gives ``(s, 6)``,
    ``(s,)`` and ``(s, 6)``: the same formula, row by row.

    Returns
    -------
    (Kq, lam, r) : arrays or casadi expressions [N/rad, rad²/s², N/rad]
    """
    Kq = bk.matmul(K_e, q)
    if isinstance(K_e, np.ndarray) and K_e.ndim == 3:
        lam = (Kq @ q) / float(q @ M_e @ q)
        return Kq, lam, Kq - lam[:, None] * (M_e @ q)
    lam = bk.dot(q, Kq) / float(q @ M_e @ q)
    return Kq, lam, Kq - lam * (M_e @ q)


def tra_residual(K_e, M_e: np.ndarray, q: np.ndarray):
    """Normalised residual of eq. (27); 0 when ``q`` is a mode of ``(K_e, M_e)``.

    Parameters
    ----------
    K_e : (6, 6) array or casadi matrix
        Powerplant stiffness.
    M_e : (6, 6) array
        Powerplant mass matrix (numeric).
    q : (6,) array
        The TRA direction (:func:`tra_direction`).

    Returns
    -------
    float or casadi scalar [-]
        For a NumPy stack ``K_e`` of shape ``(s, 6, 6)``, an ``(s,)`` array, NaN where
        ``K_e q = 0`` (where a single ``K_e`` raises ZeroDivisionError).
    """
    W = np.linalg.inv(M_e)
    Kq, _, r = tra_parts(K_e, M_e, q)
    if isinstance(K_e, np.ndarray) and K_e.ndim == 3:
        scale = np.einsum("si,ij,sj->s", Kq, W, Kq)
        with np.errstate(divide="ignore", invalid="ignore"):
            ratio = np.einsum("si,ij,sj->s", r, W, r) / scale
        return np.where(scale == 0.0, np.nan, np.sqrt(ratio))
    return bk.sqrt(bk.quadratic_form(r, W) / bk.quadratic_form(Kq, W))


def tra_analysis(K_e: np.ndarray, M_e: np.ndarray, torque_axis, grounded: ModalResult) -> TRAResult:
    """The TRA of a grounded powerplant and the mode that realises it.

    Parameters
    ----------
    K_e, M_e : (6, 6) arrays
        Powerplant stiffness and mass (eqs. 10, 13).
    torque_axis : (3,) array
        Crankshaft direction in R.
    grounded : ModalResult
        Modes of the grounded powerplant, mass-normalised.
    """
    q = tra_direction(M_e, torque_axis)
    norm_sq = float(q @ M_e @ q)
    fractions = (grounded.shapes.T @ (M_e @ q)) ** 2 / norm_sq
    index = int(np.argmax(fractions))
    try:
        residual = float(tra_residual(K_e, M_e, q))
    except ZeroDivisionError:  # K(e) q_TRA = 0: eq. (27)'s relative residual is undefined
        residual = float("nan")
    return TRAResult(
        direction=q,
        axis=q[3:].copy(),
        residual=residual,
        rayleigh_frequency_hz=float(hz_from_rad_s(tra_rayleigh_omega(K_e, M_e, q))),
        mode_index=index,
        mode_frequency_hz=float(grounded.frequencies_hz[index]),
        energy_fraction=float(fractions[index]),
    )
