"""The spectral radius of a stack of small complex matrices, optionally compiled (numba).

``ρ(D) = √ρ(A B)`` needs the largest eigenvalue modulus of one 6×6 matrix per frequency.
LAPACK's ``zgeev`` pays a fixed cost per matrix that dominates at this size (about 10 µs for a
complex 6×6, 87 % of a fast ρ(D) sweep). With the optional extra ``mountopt[fast]`` (numba),
:func:`spectral_radius_of` solves each matrix X by its characteristic polynomial instead:

1. **balance** X by a diagonal similarity with powers of two (Osborne; exact in floating
   point, the eigenvalues are unchanged) so that ``‖X‖_F`` is close to ``ρ(X)``;
2. the **power sums** ``p_k = tr(X^k)``, k = 1..n, from the powers up to ``⌈n/2⌉``
   (``tr(X^{a+b}) = Σ_ij (X^a)_ij (X^b)_ji``), and the coefficients of ``det(λI − X)`` by
   **Newton's identities** ``k e_k = Σ_{i=1..k} (−1)^{i−1} e_{k−i} p_i``;
3. all n roots by **Aberth–Ehrlich** iteration (simultaneous Newton with implicit deflation);
4. a **root-conditioning check**: a first-order bound on the error of the largest root,
   ``|δz| ≤ Σ_j |δc_j| |z|^{n−j} / |p'(z)|``, from bounds on the rounding errors of the power
   sums (``2 k n ε ‖X‖_F^k``) carried through Newton's identities. A matrix whose bound exceeds
   :data:`ROOT_TOLERANCE` relative, or whose iteration does not converge, is sent back to
   LAPACK. On the benchmark vehicle that is 1–2 % of the frequencies, all below 2 Hz, where the
   largest eigenvalues of A B form a close cluster.

Without numba, for a real stack (undamped: the real ``dgeev`` is cheaper), or below
:data:`COMPILED_MIN_MATRICES` matrices (where importing numba and loading the compiled kernel,
0.6–1.1 s, costs more than it saves), the LAPACK path (:func:`numpy.linalg.eigvals`) is used.
Both paths agree to 1e-9 relative (tested, including the ill-conditioned frequencies and the
fallback).
"""

from __future__ import annotations

import importlib.util

import numpy as np

__all__ = ["COMPILED", "COMPILED_MIN_MATRICES", "ROOT_TOLERANCE", "compiled_available",
           "spectral_radius_of", "spectral_radius_lapack", "spectral_radius_compiled"]

COMPILED: bool | None = None
"""Use the compiled kernel for complex stacks: None = when numba is installed and the stack has
at least :data:`COMPILED_MIN_MATRICES` matrices; True = whenever numba is installed; False =
never."""

COMPILED_MIN_MATRICES = 100_000
"""Smallest stack for which ``COMPILED = None`` takes the compiled kernel. Importing numba and
loading the cached kernel costs 0.6–1.1 s CPU once per process; the kernel saves ≈ 7–10 µs per
complex 6×6 against LAPACK, so it pays from about 100,000 matrices (benchmarks/bench_coupling.py
measures both; docs/performance.md)."""

ROOT_TOLERANCE = 1e-11
"""Largest accepted bound on the relative error of the largest root (of ``A B``: ρ(D) is its
square root, so its error is half of this). Above it, LAPACK solves that matrix."""

MAX_ITERATIONS = 60
"""Aberth–Ehrlich iterations before a matrix is declared not converged (sent to LAPACK)."""

BALANCE_SWEEPS = 6
"""Sweeps of the diagonal balancing (each changes a scale only by a power of two)."""


def compiled_available() -> bool:
    """Whether numba is installed (without importing it)."""
    return importlib.util.find_spec("numba") is not None


def spectral_radius_lapack(X: np.ndarray, eigvals=np.linalg.eigvals) -> np.ndarray:
    """``max |eig(X[f])|`` for each matrix, by LAPACK (real arithmetic for a real stack).

    ``eigvals`` is the batched eigenvalue function (e.g. one that splits the stack over threads,
    :func:`mountopt.coupling.coupling_matrix.batched`)."""
    X = np.asarray(X)
    if np.iscomplexobj(X) and not np.any(X.imag):
        # Undamped: real LAPACK is several times faster than complex on a 6×6.
        X = np.ascontiguousarray(X.real)
    if X.shape[0] == 0:
        return np.zeros(0)
    return np.abs(eigvals(X)).max(axis=1)


_KERNEL = None


def _kernel():
    """The compiled kernel (numba, cached on disk), built on first use."""
    global _KERNEL
    if _KERNEL is None:
        from ._compiled import largest_root_modulus

        _KERNEL = largest_root_modulus
    return _KERNEL


def spectral_radius_compiled(X: np.ndarray, tolerance: float = ROOT_TOLERANCE,
                             eigvals=np.linalg.eigvals) -> tuple:
    """``max |eig(X[f])|`` by the characteristic polynomial, LAPACK where it is ill conditioned.

    Parameters
    ----------
    X : (n_f, n, n) array
        Real or complex.
    tolerance : float
        :data:`ROOT_TOLERANCE`.
    eigvals : callable
        Batched eigenvalues of the fallback (as :func:`spectral_radius_lapack`).

    Returns
    -------
    radius : (n_f,) array
    fallback : (n_f,) bool array
        True where LAPACK gave the value (root ill conditioned or iteration not converged).

    Raises
    ------
    ImportError
        Without numba.
    """
    X = np.ascontiguousarray(X, dtype=complex)
    radius = np.empty(X.shape[0])
    ok = np.empty(X.shape[0], dtype=np.bool_)
    _kernel()(X, float(tolerance), MAX_ITERATIONS, BALANCE_SWEEPS, radius, ok)
    fallback = ~ok
    if fallback.any():
        radius[fallback] = spectral_radius_lapack(X[fallback], eigvals)
    return radius, fallback


def _use_compiled(X: np.ndarray) -> bool:
    # A real stack (undamped) goes to the real LAPACK dgeev, about 3× cheaper than zgeev and
    # faster than the kernel there (conjugate pairs of equal modulus need the check of both).
    if COMPILED is False or not np.iscomplexobj(X) or not np.any(X.imag):
        return False
    if not compiled_available():
        return False
    return COMPILED is True or X.shape[0] >= COMPILED_MIN_MATRICES


def spectral_radius_of(X: np.ndarray, eigvals=np.linalg.eigvals) -> np.ndarray:
    """``max |eig(X[f])|`` for a stack of square matrices: (n_f, n, n) → (n_f,).

    The compiled kernel when :data:`COMPILED` allows it (see the module docstring), else LAPACK
    (``eigvals``, as :func:`spectral_radius_lapack`).
    """
    X = np.asarray(X)
    if X.ndim != 3 or X.shape[1] != X.shape[2]:
        raise ValueError(f"expected a stack of square matrices (n_f, n, n), got {X.shape}")
    if _use_compiled(X):
        try:
            return spectral_radius_compiled(X, eigvals=eigvals)[0]
        except ImportError:
            # numba is installed but does not import (e.g. built for another NumPy): the
            # automatic choice falls back to LAPACK; an explicit COMPILED = True says why.
            if COMPILED is True:
                raise
    return spectral_radius_lapack(X, eigvals)
