"""Generalized eigenvalues of ``(K, M)`` as a CasADi function with exact first derivatives.

CasADi has no symbolic symmetric eigensolver, so the eigenvalues come from the LAPACK driver
of :func:`scipy.linalg.eigh` (``mountopt.lapack.eigh``) inside a :class:`casadi.Callback`, and
their Jacobian is supplied analytically: for a simple eigenvalue with mass-normalised mode
φ_r (``φ_rᵀ M φ_r = 1``),

    dλ_r = φ_rᵀ (dK − λ_r dM) φ_r,

so ``∂λ_r/∂K = φ_r φ_rᵀ`` and ``∂λ_r/∂M = −λ_r φ_r φ_rᵀ``. These are exact derivatives (no
finite differences). The eigenvalues are returned in ascending order; where two cross, the
sorted values stay continuous but lose smoothness, and the derivative is that of the branch
currently in each slot. Callers that need smoothness through a crossing track modes (see
``docs/optimize.md``).

Only first derivatives are provided; an NLP using this function runs IPOPT with a limited-memory
Hessian approximation.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..lapack import eigh  # scipy.linalg.eigh's LAPACK driver, without importing scipy.linalg

__all__ = ["generalized_eigenvalues", "eigenvalue_function"]


def _solve(K, M):
    K = 0.5 * (K + K.T)
    M = 0.5 * (M + M.T)
    return eigh(K, M)


class _EigenvalueJacobian(ca.Callback):
    def __init__(self, name: str, n: int):
        ca.Callback.__init__(self)
        self.n = n
        self.construct(name, {})

    def get_n_in(self):
        return 3

    def get_n_out(self):
        return 2

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.n, 1) if i == 2 else ca.Sparsity.dense(self.n, self.n)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.n, self.n * self.n)

    def eval(self, arg):
        values, shapes = _solve(np.array(arg[0]), np.array(arg[1]))
        # Row r: vec(φ_r φ_rᵀ) (symmetric, so column-major vec is the same as row-major).
        outer = np.einsum("ir,jr->rji", shapes, shapes).reshape(self.n, self.n * self.n)
        return [ca.DM(outer), ca.DM(-values[:, None] * outer)]


class _Eigenvalues(ca.Callback):
    def __init__(self, name: str, n: int):
        ca.Callback.__init__(self)
        self.n = n
        self._jacobians = []
        self.construct(name, {})

    def get_n_in(self):
        return 2

    def get_n_out(self):
        return 1

    def get_name_in(self, i):
        return ("K", "M")[i]

    def get_name_out(self, i):
        return "eigenvalues"

    def get_sparsity_in(self, i):
        return ca.Sparsity.dense(self.n, self.n)

    def get_sparsity_out(self, i):
        return ca.Sparsity.dense(self.n, 1)

    def eval(self, arg):
        values, _ = _solve(np.array(arg[0]), np.array(arg[1]))
        return [ca.DM(values)]

    def has_jacobian(self):
        return True

    def get_jacobian(self, name, inames, onames, opts):
        # Keep a reference to every Jacobian made: CasADi does not own Python callbacks, and
        # casadi 3.6 asks again for each new graph (a cached callback serves many NLPs), so
        # replacing the previous one deletes a callback an earlier NLP still calls.
        jacobian = _EigenvalueJacobian(f"{name}_eval", self.n)
        self._jacobians.append(jacobian)
        K = ca.MX.sym("K", self.n, self.n)
        M = ca.MX.sym("M", self.n, self.n)
        nominal = ca.MX.sym("eigenvalues", self.n, 1)
        dK, dM = jacobian(K, M, nominal)
        return ca.Function(name, [K, M, nominal], [dK, dM], inames, onames, opts)


_CACHE: dict[int, _Eigenvalues] = {}


def eigenvalue_function(n: int) -> ca.Function:
    """The CasADi function ``(K, M) ↦ λ`` (ascending) for ``n × n`` matrices, cached per size."""
    if n not in _CACHE:
        _CACHE[n] = _Eigenvalues(f"generalized_eigenvalues_{n}", n)
    return _CACHE[n]


def generalized_eigenvalues(K: ca.MX, M: ca.MX) -> ca.MX:
    """Ascending generalized eigenvalues ``λ = ω²`` [rad²/s²] of symbolic ``(K, M)``.

    Parameters
    ----------
    K, M : casadi.MX
        Square symmetric matrices; M positive definite.

    Returns
    -------
    casadi.MX
        Column of the n eigenvalues.
    """
    n = K.shape[0]
    return eigenvalue_function(n)(K, M)
