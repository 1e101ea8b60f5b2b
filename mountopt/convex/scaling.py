"""Non-dimensionalisation of the stiffness SDP, so that Clarabel converges at default tolerances.

Raw SI data span twelve orders of magnitude (stiffnesses ~1e5 N/m, rotational terms ~1e3 N·m/rad,
inertias ~1 kg·m², loads ~1e3 N). The SDP is posed instead in:

* **stiffness in units of k_ref**: the scaled variable is ``s = x_s / k_ref`` with ``k_ref`` the
  mean upper bound of the stiffness variables, so ``s = O(1)`` over the box;
* **mass-normalised stiffness**: with the Cholesky factor ``M = L Lᵀ`` of each system's mass
  matrix, ``K̃ = L⁻¹ K L⁻ᵀ / λ_ref``. Congruence keeps every LMI equivalent
  (``K − ω² M ⪰ 0 ⟺ K̃ − (ω²/λ_ref) I ⪰ 0``) and makes the translational and rotational dofs
  commensurate. ``λ_ref`` is the largest eigenvalue of ``(K, M)`` with every stiffness variable
  at its upper bound (the stiffest design of the box), so ``0 ⪯ K̃ ⪯ I`` roughly;
* **the objective divided by its value at the middle of the box** (a positive constant: the
  minimiser does not change).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .basis import AffineMatrix

__all__ = ["Scaling", "system_scaling", "reference_stiffness"]


def reference_stiffness(upper: np.ndarray) -> float:
    """``k_ref`` [N/m]: the mean upper bound of the stiffness variables (1 N/m if all are 0)."""
    upper = np.asarray(upper, dtype=float)
    value = float(np.mean(upper)) if upper.size else 0.0
    return value if value > 0.0 else 1.0


@dataclass(frozen=True)
class Scaling:
    """The scaled stiffness of one system.

    Attributes
    ----------
    L : (n, n) array
        Lower Cholesky factor of the mass matrix, ``M = L Lᵀ`` [kg^½, kg^½·m].
    L_inv : (n, n) array
        ``L⁻¹``.
    lam_ref : float [rad²/s²]
        Eigenvalue scale ``λ_ref``.
    K : AffineMatrix
        ``K̃(s) = L⁻¹ K(k_ref s) L⁻ᵀ / λ_ref`` as an affine function of the scaled variables.
    """

    L: np.ndarray
    L_inv: np.ndarray
    lam_ref: float
    K: AffineMatrix

    def whiten(self, v: np.ndarray) -> np.ndarray:
        """``L⁻¹ v`` (a load or a mass-weighted vector in the scaled coordinates)."""
        return self.L_inv @ v


def system_scaling(K: AffineMatrix, M: np.ndarray, k_ref: float, s_upper: np.ndarray) -> Scaling:
    """Scale the stiffness ``K(x_s)`` of one system (see the module docstring).

    Parameters
    ----------
    K : AffineMatrix
        Stiffness in SI as a function of the stiffness variables [N/m].
    M : (n, n) array
        Mass matrix [kg, kg·m²].
    k_ref : float [N/m]
    s_upper : (n_s,) array
        Upper bounds of the scaled variables (``upper / k_ref``).
    """
    per_unit = AffineMatrix(K.constant, K.coefficients * k_ref)  # in the variable s
    L = np.linalg.cholesky(M)
    # One explicit inverse of the (well-conditioned, 6×6 or 12×12) triangular factor, applied to
    # the whole stack at once: far cheaper than a LAPACK call per matrix at these sizes.
    L_inv = np.linalg.solve(L, np.eye(L.shape[0]))

    def congruence(A):
        return L_inv @ A @ L_inv.T

    stiffest = congruence(per_unit(s_upper))
    lam = float(np.linalg.eigvalsh(0.5 * (stiffest + stiffest.T))[-1])  # eigenvalues of (K, M)
    if not np.isfinite(lam) or lam <= 0.0:
        lam = k_ref / float(M[0, 0])
    K_scaled = AffineMatrix(congruence(per_unit.constant) / lam,
                            np.einsum("ij,sjk,lk->sil", L_inv, per_unit.coefficients, L_inv,
                                      optimize=True) / lam)
    return Scaling(L=L, L_inv=L_inv, lam_ref=lam, K=K_scaled)
