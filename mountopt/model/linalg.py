"""Dense linear algebra the analyses share, in NumPy alone (no SciPy import on the hot path).

``mountopt analyze`` needs one generalized symmetric eigenproblem per system; importing
:mod:`scipy.linalg` for it would cost more than the whole analysis (docs/performance.md).
"""

from __future__ import annotations

import numpy as np

__all__ = ["generalized_eigh"]


def generalized_eigh(K: np.ndarray, M: np.ndarray) -> tuple:
    """Solve ``K φ = λ M φ`` for symmetric K and symmetric positive-definite M.

    The textbook reduction LAPACK's ``dsygvd`` (SciPy's ``eigh(K, M)``) performs: the Cholesky
    factor ``M = L Lᵀ``, the standard problem ``L⁻¹ K L⁻ᵀ v = λ v`` (``numpy.linalg.eigh``,
    LAPACK ``dsyevd``), ``φ = L⁻ᵀ v``. The results agree with SciPy's to round-off.

    Parameters
    ----------
    K : (n, n) array
        Symmetric (e.g. stiffness [N/m, N·m/rad]).
    M : (n, n) array
        Symmetric positive definite (e.g. mass [kg, kg·m²]).

    Returns
    -------
    eigenvalues : (n,) array
        Ascending (e.g. ω² [rad²/s²]).
    vectors : (n, n) array
        M-orthonormal columns, ``φᵀ M φ = I``.

    Raises
    ------
    numpy.linalg.LinAlgError
        If M is not positive definite.
    """
    L = np.linalg.cholesky(M)
    L_inv = np.linalg.inv(L)  # triangular; n ≤ 12 here
    A = L_inv @ K @ L_inv.T
    values, v = np.linalg.eigh(0.5 * (A + A.T))
    return values, L_inv.T @ v
