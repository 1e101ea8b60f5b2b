"""Exact derivatives over the tolerance box, in closed form (docs/robust.md, "Exact derivatives").

At any point ``u`` of the box (per mount: 3 rate factors, 3 position offsets [m], 3 rotation
angles [rad], the order of :meth:`Tolerances.lower`), :func:`stiffness_derivatives` gives the
``K`` of any system (grounded by default; :func:`~mountopt.robust.batch.system_rows`) and
``∂K/∂u_j`` for every parameter; :func:`modal_derivatives` turns them into
the derivatives of every eigenvalue, mass-normalised mode shape and kinetic-energy share
(first-order perturbation of a simple eigenvalue, ``M`` fixed); :func:`tra_derivatives` into
those of eq. (27)'s residual and of the TRA–eTRA misalignment. No finite differences: the tests
check these against central differences (``tests/test_robust_worstcase.py``).

NumPy only; the values themselves come from the analysis' own formulas
(:func:`~mountopt.analysis.tra.tra_parts`, :func:`~mountopt.analysis.decoupling.etra_displacement`,
:func:`~mountopt.analysis.decoupling.misalignment_components`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.decoupling import etra_displacement, misalignment_components
from ..analysis.tra import tra_parts
from .batch import mount_rows, rotation_vectors, system_mount_rows, system_rows

__all__ = ["cross_matrices", "left_jacobians", "stiffness_derivatives", "ModalDerivatives",
           "modal_derivatives", "TRADerivatives", "tra_derivatives"]


def cross_matrices(v: np.ndarray) -> np.ndarray:
    """``[v]×`` (``[v]× x = v × x``) for a stack of vectors ``(..., 3)`` → ``(..., 3, 3)``."""
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    zero = np.zeros_like(x)
    return np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                     np.stack([-y, x, zero], -1)], -2)


def left_jacobians(alpha: np.ndarray) -> np.ndarray:
    """Left Jacobian of SO(3), ``J(α) = I + (1 − cos θ)/θ² [α]× + (θ − sin θ)/θ³ [α]×²``.

    ``exp([α + δ]×) = exp([J(α) δ]×) exp([α]×) + O(|δ|²)``, so
    ``∂ exp([α]×) / ∂α_c = [J(α) e_c]× exp([α]×)``. Stack ``(..., 3)`` → ``(..., 3, 3)``.
    """
    alpha = np.asarray(alpha, dtype=float)
    theta = np.linalg.norm(alpha, axis=-1)[..., None, None]
    S = cross_matrices(alpha)
    small = theta < 1e-6  # the series to θ²: truncation θ⁴/720 < 1e-27
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    b = np.where(small, 1.0 / 6.0 - theta**2 / 120.0, (safe - np.sin(safe)) / safe**3)
    return np.eye(3) + a * S + b * (S @ S)


def _lever_derivatives() -> np.ndarray:
    """``∂A/∂r_c`` (3, 3, 3) of eq. (5)'s ``A(r)`` (linear in r)."""
    return np.stack([mount_rows(e, np.eye(3))[:, 3:] for e in np.eye(3)])


def stiffness_derivatives(nom, u, system=None) -> tuple:
    """A system's ``K`` at a box point and its derivative with respect to every parameter.

    Parameters
    ----------
    nom : Nominal
        :func:`mountopt.robust.batch.nominal`.
    u : (9 n,) array
        Box point, :meth:`Tolerances.lower` order: per mount rate factors [-] (``k = k₀(1 + ρ)``),
        elastic-centre offsets [m], rotations about the local axes [rad] (``Π' = exp([α]×) Π``).
    system : SystemRows, optional
        :func:`mountopt.robust.batch.system_rows`; default the grounded system.

    Returns
    -------
    K : (N, N) array [SI]
    dK : (9 n, N, N) array
        ``∂K/∂u_j`` [N/m, N/rad per unit of u_j]. A rate: ``k₀ b bᵀ``; a position or an angle:
        ``Σ_a k_a (∂b_a b_aᵀ + b_a ∂b_aᵀ)`` with, per body b of the system (sign ``s_b``),
        ``∂b_aᵀ = s_b π_a [0 | ∂A/∂r_c]`` (eqs. 5–6; an offset moves every lever arm alike) or
        ``∂b_aᵀ = ([J(α) e_c]× Π')_a T`` (:func:`left_jacobians`). ``K_fixed`` (suspensions)
        does not move.
    """
    system = system_rows(None, "grounded", nom) if system is None else system
    n = nom.positions.shape[0]
    u = np.asarray(u, dtype=float).reshape(n, 9)
    rates, pos, ang = u[:, 0:3], u[:, 3:6], u[:, 6:9]
    k = nom.stiffness * (1.0 + rates)
    rot = rotation_vectors(ang) @ nom.rotations
    B = system_mount_rows(system, nom.positions, rot, pos)  # (n, 3, N): rows b_aᵀ
    N = B.shape[-1]
    K = system.K_fixed + np.einsum("nai,na,naj->ij", B, k, B)
    dK = np.empty((n, 9, N, N))
    dK[:, 0:3] = nom.stiffness[:, :, None, None] * B[:, :, :, None] * B[:, :, None, :]
    lever = np.zeros((n, 3, 3, 6))
    lever[..., 3:] = np.einsum("nab,cbd->ncad", rot, _lever_derivatives())
    dB_pos = np.concatenate([lever if sign == 1.0 else sign * lever
                             for _, sign in system.bodies], axis=-1)
    axes = left_jacobians(ang).transpose(0, 2, 1)  # [n, c] = J(α_n) e_c
    dB_ang = system_mount_rows(system, nom.positions[:, None, :],
                               cross_matrices(axes) @ rot[:, None], pos[:, None, :])
    for group, dB in ((slice(3, 6), dB_pos), (slice(6, 9), dB_ang)):
        half = np.einsum("na,ncai,naj->ncij", k, dB, B)
        dK[:, group] = half + half.transpose(0, 1, 3, 2)
    return K, dK.reshape(9 * n, N, N)


@dataclass(frozen=True)
class ModalDerivatives:
    """Modes of ``(K, M)`` (any system, N dofs) and their first derivatives with respect to every parameter.

    Attributes
    ----------
    eigenvalues : (N,) array [rad²/s²]
    shapes : (N, N) array
        Mass-normalised (``φᵀ M φ = I``), columns.
    energy : (N, N) array [-]
        ``E_dr = φ_dr (M φ_r)_d``: share of dof d (row) in mode r (column); columns sum to 1.
    d_eigenvalues : (P, N) array
        ``∂λ_r/∂u_j = φ_rᵀ ∂K_j φ_r``.
    d_shapes : (P, N, N) array
        ``∂φ_r/∂u_j = Σ_{s≠r} φ_s (φ_sᵀ ∂K_j φ_r) / (λ_r − λ_s)`` (``M`` fixed).
    d_energy : (P, N, N) array
        ``∂E_dr = ∂φ_dr (M φ_r)_d + φ_dr (M ∂φ_r)_d``.
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray
    energy: np.ndarray
    d_eigenvalues: np.ndarray
    d_shapes: np.ndarray
    d_energy: np.ndarray


def modal_derivatives(K: np.ndarray, dK: np.ndarray, M: np.ndarray, W: np.ndarray,
                      ) -> ModalDerivatives:
    """Eigenpairs of ``(K, M)`` and their exact first derivatives (simple eigenvalues).

    Parameters
    ----------
    K : (N, N) array
    dK : (P, N, N) array
        ``∂K/∂u_j`` (:func:`stiffness_derivatives`).
    M, W : (N, N) arrays
        The fixed mass matrix and ``M^{-1/2}`` (:func:`~mountopt.robust.batch.whitening`).

    Notes
    -----
    The shape derivative of a repeated eigenvalue does not exist; a pair closer than
    ``1e-12 λ_max`` is given no coupling term (its derivative is then meaningless, as is any).
    """
    lam, psi = np.linalg.eigh(W @ K @ W)
    phi = W @ psi
    G = np.einsum("is,pij,jr->psr", phi, dK, phi)  # φ_sᵀ ∂K φ_r
    gap = lam[None, :] - lam[:, None]  # [s, r] = λ_r − λ_s
    close = np.abs(gap) <= 1e-12 * max(abs(lam).max(), 1e-300)
    coeff = np.where(close, 0.0, G / np.where(close, 1.0, gap))
    d_phi = np.einsum("is,psr->pir", phi, coeff)
    Mphi = M @ phi
    energy = phi * Mphi
    d_energy = d_phi * Mphi + phi * np.einsum("ij,pjr->pir", M, d_phi)
    return ModalDerivatives(lam, phi, energy, np.einsum("prr->pr", G), d_phi, d_energy)


@dataclass(frozen=True)
class TRADerivatives:
    """Eq. (27)'s residual and the TRA–eTRA misalignment with their first derivatives.

    Attributes
    ----------
    residual_sq : float [-]
        ``ρ²`` of :func:`~mountopt.analysis.tra.tra_residual` (smooth where ρ is not).
    d_residual_sq : (P,) array
    cos_misalignment : float [-]
        ``cos θ = d·e / |e|`` (d the unit TRA, e the eTRA rotation), smooth where θ is not.
    d_cos_misalignment : (P,) array
    """

    residual_sq: float
    d_residual_sq: np.ndarray
    cos_misalignment: float
    d_cos_misalignment: np.ndarray

    @property
    def residual(self) -> float:
        return float(np.sqrt(max(self.residual_sq, 0.0)))

    @property
    def misalignment_deg(self) -> float:
        return float(np.degrees(np.arccos(np.clip(self.cos_misalignment, -1.0, 1.0))))

    @property
    def d_residual(self) -> np.ndarray:
        """``∂ρ = ∂ρ² / 2ρ``; nan where ρ = 0 (ρ is not differentiable there)."""
        rho = self.residual
        return self.d_residual_sq / (2.0 * rho) if rho > 0.0 else np.full_like(
            self.d_residual_sq, np.nan)

    @property
    def d_misalignment_deg(self) -> np.ndarray:
        """``∂θ = −∂cos θ / sin θ`` [deg]; nan where θ = 0."""
        s = np.sqrt(max(1.0 - self.cos_misalignment**2, 0.0))
        return np.degrees(-self.d_cos_misalignment / s) if s > 0.0 else np.full_like(
            self.d_cos_misalignment, np.nan)


def tra_derivatives(K: np.ndarray, dK: np.ndarray, M: np.ndarray, q: np.ndarray,
                    M_inv: np.ndarray, tra_axis, torque_axis) -> TRADerivatives:
    """ρ² and cos θ at ``K`` and their derivatives along every ``∂K_j``.

    Parameters
    ----------
    K, M : (6, 6) arrays
    dK : (P, 6, 6) array
    q : (6,) array
        ``q_TRA`` (:func:`~mountopt.analysis.tra.tra_direction`; inertia only, fixed).
    M_inv : (6, 6) array
        ``M⁻¹`` (the weight of eq. 27's norm).
    tra_axis, torque_axis : (3,) arrays

    Notes
    -----
    With ``r = Kq − λMq``, ``λ = qᵀKq / qᵀMq`` (eq. 27): ``∂λ = qᵀ∂Kq / qᵀMq``,
    ``∂r = ∂K q − ∂λ Mq``, ``ρ² = N/D``, ``N = rᵀM⁻¹r``, ``D = (Kq)ᵀM⁻¹Kq``. The eTRA rotation is
    the rotation part of ``x = K⁻¹T_A`` and ``∂x = −K⁻¹ ∂K x``.
    """
    Kq, _, r = tra_parts(K, M, q)
    Mq = M @ q
    dKq = dK @ q
    dlam = dKq @ q / float(q @ Mq)
    dr = dKq - dlam[:, None] * Mq
    N, D = float(r @ M_inv @ r), float(Kq @ M_inv @ Kq)
    dN, dD = 2.0 * dr @ (M_inv @ r), 2.0 * dKq @ (M_inv @ Kq)
    x = etra_displacement(K, torque_axis)
    dx = -np.linalg.solve(K, (dK @ x).T).T
    e, de = x[3:], dx[:, 3:]
    _, along, e_sq = misalignment_components(tra_axis, e)
    d = np.asarray(tra_axis, dtype=float)
    norm_e = np.sqrt(e_sq)
    cos = along / norm_e
    d_cos = de @ d / norm_e - along * (de @ e) / norm_e**3
    return TRADerivatives(N / D, (dN * D - N * dD) / D**2, float(cos), d_cos)

