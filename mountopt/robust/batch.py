"""Batched grounded modes over many samples of the tolerance box (docs/robust.md).

The grounded stiffness of every sample is assembled in one vectorised pass (eqs. 2, 6, 10:
``K = Σ_i Σ_a k_ia b_ia b_iaᵀ`` with ``b_ia = T_iᵀ π_ia``), whitened once by the fixed mass
matrix (``K̃ = W K W``, ``W = M^{-1/2}``) and solved by one batched :func:`numpy.linalg.eigh`
over the ``(n_samples, 6, 6)`` stack; no Python loop runs per sample.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.systems import vehicle_matrices

__all__ = ["Nominal", "nominal", "rotation_vectors", "mount_rows", "grounded_stiffness",
           "whitening", "batched_modes", "BatchedModes"]


@dataclass(frozen=True)
class Nominal:
    """The nominal data of the grounded system the samples perturb (SI).

    Attributes
    ----------
    cg : (3,) array [m]
    positions : (n, 3) array [m]
    rotations : (n, 3, 3) array
        Π of each mount (rows: local u, v, w in R).
    stiffness : (n, 3) array [N/m]
    M : (6, 6) array
        Grounded mass matrix (eq. 13); no tolerance moves it.
    """

    cg: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    stiffness: np.ndarray
    M: np.ndarray


def nominal(vehicle) -> Nominal:
    """The :class:`Nominal` data of a vehicle."""
    return Nominal(
        cg=np.asarray(vehicle.powerplant.cg, dtype=float),
        positions=np.array([m.position for m in vehicle.mounts], dtype=float),
        rotations=np.array([m.rotation for m in vehicle.mounts], dtype=float),
        stiffness=np.array([m.stiffness for m in vehicle.mounts], dtype=float),
        M=vehicle_matrices(vehicle).M_e,
    )


def rotation_vectors(alpha: np.ndarray) -> np.ndarray:
    """``exp([α]×)`` for a stack of rotation vectors (Rodrigues), shape ``(..., 3, 3)``."""
    alpha = np.asarray(alpha, dtype=float)
    theta = np.linalg.norm(alpha, axis=-1)[..., None, None]
    x, y, z = alpha[..., 0], alpha[..., 1], alpha[..., 2]
    zero = np.zeros_like(x)
    S = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                  np.stack([-y, x, zero], -1)], -2)
    small = theta < 1e-8
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + a * S + b * (S @ S)


def mount_rows(r: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The rows ``b_aᵀ = π_a T(r)`` of every mount axis, for stacks of lever arms.

    Parameters
    ----------
    r : (..., 3) array [m]
        ``p − G``: lever arm of the elastic centre.
    rotation : (..., 3, 3) array
        Π.

    Returns
    -------
    (..., 3, 6) array
        ``Π T`` with ``T = [I | A(r)]`` of eq. (6), ``A θ = θ × r`` (eq. 5).
    """
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    zero = np.zeros_like(x)
    A = np.stack([np.stack([zero, z, -y], -1), np.stack([-z, zero, x], -1),
                  np.stack([y, -x, zero], -1)], -2)
    return np.concatenate([rotation, rotation @ A], axis=-1)


def grounded_stiffness(nom: Nominal, rate_factor, position_delta=None, angle=None) -> np.ndarray:
    """Grounded stiffness ``K(e)`` of every sample, one vectorised pass.

    Parameters
    ----------
    nom : Nominal
    rate_factor : (S, n, 3) array [-]
        ``k = k₀ (1 + rate_factor)``.
    position_delta : (S, n, 3) array [m], optional
    angle : (S, n, 3) array [rad], optional
        Rotation of each mount about its own local axes: ``Π' = exp([α]×) Π``.

    Returns
    -------
    (S, 6, 6) array [SI]
    """
    rate_factor = np.asarray(rate_factor, dtype=float)
    k = nom.stiffness * (1.0 + rate_factor)
    r = nom.positions - nom.cg
    if position_delta is not None:
        r = r + position_delta
    rot = nom.rotations
    if angle is not None:
        rot = rotation_vectors(angle) @ rot
    rot = np.broadcast_to(rot, k.shape + (3,))
    r = np.broadcast_to(r, k.shape)
    B = mount_rows(r, rot)  # (S, n, 3, 6)
    S = B.shape[0]
    Bk = (B * k[..., None]).reshape(S, -1, 6)
    return np.matmul(Bk.transpose(0, 2, 1), B.reshape(S, -1, 6))


def whitening(M: np.ndarray) -> np.ndarray:
    """``W = M^{-1/2}`` (symmetric), from the eigen-decomposition of ``M ≻ 0``."""
    d, V = np.linalg.eigh(M)
    return (V / np.sqrt(d)) @ V.T


@dataclass(frozen=True)
class BatchedModes:
    """Grounded modes of every sample.

    Attributes
    ----------
    eigenvalues : (S, 6) array [rad²/s²]
        ``λ = ω²``, ascending per sample.
    shapes : (S, 6, 6) array
        Mass-normalised shapes ``φ = W ψ`` (columns).
    energy : (S, 6, 6) array [-]
        Kinetic-energy share of each dof (row) in each mode (column); columns sum to 1.
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray
    energy: np.ndarray

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(np.clip(self.eigenvalues, 0.0, None)) / (2.0 * np.pi)

    @property
    def dominant_share(self) -> np.ndarray:
        """KED purity of each mode: its largest dof share [-], ``(S, 6)``."""
        return self.energy.max(axis=-2)


def batched_modes(K: np.ndarray, M: np.ndarray, W: np.ndarray | None = None) -> BatchedModes:
    """Modes of ``(K_s, M)`` for a stack of stiffnesses, one batched symmetric eigen-solve.

    Parameters
    ----------
    K : (S, n, n) array
    M : (n, n) array
        The fixed mass matrix.
    W : (n, n) array, optional
        ``M^{-1/2}`` (:func:`whitening`), computed once when omitted.
    """
    W = whitening(M) if W is None else W
    lam, psi = np.linalg.eigh(W @ K @ W)
    phi = W @ psi
    per_dof = phi * (M @ phi)
    energy = per_dof / per_dof.sum(axis=-2, keepdims=True)
    return BatchedModes(lam, phi, energy)
