"""The coupling matrix D(ω) of eq. (17), its eigenvalues (18), norms (23) and eq. (19).

With the blocked dynamic stiffnesses ``Z(b) = K̄(b) − ω² M(b)`` (eq. 16),

    D(ω) = [[0, A], [B, 0]],   A = Z(e)⁻¹ K̄(ec),   B = Z(c)⁻¹ K̄(ce),   K̄(ce) = K̄(ec)ᵀ,

so that ``q = q0 + D q`` (eq. 17). Because D is block off-diagonal:

* its 12 eigenvalues are ``±√μ_k`` for the 6 eigenvalues μ_k of the 6×6 product ``A B``
  (``D² = blockdiag(AB, BA)``), hence ``ρ(D) = √ρ(AB)``: one 6×6 eigenproblem per frequency;
* ``‖D‖_F² = ‖A‖_F² + ‖B‖_F²`` and ``‖D‖₂ = max(‖A‖₂, ‖B‖₂)`` (``DᴴD = blockdiag(BᴴB, AᴴA)``);
* ``det D = det A det B = det K̄(ec) det K̄(ce) / (det Z(e) det Z(c)) = Π_r λ_r`` (eq. 19, the
  sign ``(−1)^{6·6} = +1``).

ρ(D) is invariant to the units of length and angle (a similarity transformation); the norms
are not — they are computed in SI (m, rad), as the paper's Figure 5.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from ..units import hz_from_rad_s
from .kernels import spectral_radius_of
from .model import CouplingModel

__all__ = [
    "NORMS",
    "CouplingSpectrum",
    "coupling_blocks",
    "assemble_coupling_matrix",
    "coupling_spectrum",
    "coupling_norms",
    "spectral_radius",
    "determinant_identity",
    "bands_below_one",
    "onset_frequency",
]

NORMS = ("frobenius", "2")
"""Matrix norms of D offered for the Neumann-series criterion (eq. 23)."""

PARALLEL_MIN = 1000
"""Batches of at least this many matrices have their eigenvalues computed on several threads.

NumPy's batched LAPACK calls release the GIL, so the frequency batch can be split across the
cores; below this size the thread start-up costs more than it saves."""


THREADS: int | None = None
"""Threads for the batched eigenvalue problems: None uses every CPU this process may use, 1
runs on the calling thread only (the benchmark measures both)."""


def _threads() -> int:
    if THREADS is not None:
        return max(1, int(THREADS))
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:  # pragma: no cover - not on Linux
        return max(1, os.cpu_count() or 1)


def batched(function, stack: np.ndarray, threads: int | None = None) -> np.ndarray:
    """Apply a batched NumPy linear-algebra ``function`` to a (n_f, n, n) stack, on threads.

    Parameters
    ----------
    function : callable
        E.g. :func:`numpy.linalg.eigvals`; it must act on each matrix independently.
    stack : (n_f, n, n) array
    threads : int, optional
        Number of threads (default :data:`THREADS`; always 1 for batches under
        :data:`PARALLEL_MIN`).

    Returns
    -------
    array
        ``function(stack)``, identical whatever the number of threads.
    """
    threads = _threads() if threads is None else int(threads)
    if threads <= 1 or stack.shape[0] < PARALLEL_MIN:
        return function(stack)
    parts = np.array_split(stack, threads)
    with ThreadPoolExecutor(threads) as pool:
        return np.concatenate(list(pool.map(function, parts)))


def coupling_blocks(model: CouplingModel, omegas) -> tuple:
    """The off-diagonal blocks of D (eq. 17) for every frequency.

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s]

    Returns
    -------
    A, B : (n_f, 6, 6) complex arrays
        ``A = Z(e)⁻¹ K̄(ec)`` [m/m, m/rad, …] and ``B = Z(c)⁻¹ K̄(ce)``.
    """
    omegas = np.asarray(omegas, dtype=float)
    A = B = 0.0
    # K̄(ec)(ω) = Σ_k c_k(ω) (S_k + jω C_k): each shared S_k is one product of the factorised
    # inverse (frequency-dependent mounts add a term K*_t(ω) U_t per axis).
    for weight, S, C in model.coupling_terms(omegas):
        A_k = model.resolvents["powerplant"].solve(omegas, S, C)
        B_k = model.resolvents["chassis"].solve(omegas, S.T, None if C is None else C.T)
        if weight is not None:
            A_k, B_k = weight[:, None, None] * A_k, weight[:, None, None] * B_k
        A, B = A + A_k, B + B_k
    return A, B


def assemble_coupling_matrix(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``D = [[0, A], [B, 0]]``: (n_f, 12, 12) complex."""
    n_f, n = A.shape[0], A.shape[1]
    D = np.zeros((n_f, 2 * n, 2 * n), dtype=complex)
    D[:, :n, n:] = A
    D[:, n:, :n] = B
    return D


def _product_eigenvalues(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """Eigenvalues of the 6×6 products ``A B`` (real arithmetic when both are real)."""
    AB = A @ B
    if not np.any(AB.imag):
        # Undamped: real LAPACK is several times faster than complex on a 6×6.
        return batched(np.linalg.eigvals, np.ascontiguousarray(AB.real)).astype(complex)
    return batched(np.linalg.eigvals, AB)


def _largest_singular_value(X: np.ndarray) -> np.ndarray:
    # σ_max² is the largest eigenvalue of the Hermitian XᴴX (cheaper than a batched SVD, and
    # accurate to round-off relative to σ_max).
    gram = np.conj(np.swapaxes(X, -1, -2)) @ X
    return np.sqrt(np.clip(batched(np.linalg.eigvalsh, gram)[..., -1], 0.0, None))


@dataclass(frozen=True)
class CouplingSpectrum:
    """Eigenvalues and norms of D(ω) over a frequency grid.

    Attributes
    ----------
    omegas : (n_f,) array [rad/s]
    product_eigenvalues : (n_f, 6) complex array [-]
        Eigenvalues μ_k of ``A B``, by decreasing modulus.
    spectral_radius : (n_f,) array [-]
        ``ρ(D) = max_r |λ_r| = √max_k |μ_k|`` (Figure 4).
    norm_frobenius : (n_f,) array [-]
        ``‖D‖_F`` (Figure 5), SI units.
    norm_2 : (n_f,) array [-]
        Induced 2-norm ``‖D‖₂``, SI units.
    """

    omegas: np.ndarray
    product_eigenvalues: np.ndarray
    spectral_radius: np.ndarray
    norm_frobenius: np.ndarray
    norm_2: np.ndarray

    @property
    def frequencies_hz(self) -> np.ndarray:
        """The grid [Hz]."""
        return hz_from_rad_s(self.omegas)

    @property
    def eigenvalues(self) -> np.ndarray:
        """The 12 coupling eigenvalues λ_r of eq. (18), ``±√μ_k``: (n_f, 12) complex."""
        root = np.sqrt(self.product_eigenvalues)
        return np.concatenate([root, -root], axis=1)

    @property
    def eigenvalue_moduli(self) -> np.ndarray:
        """``|λ_r|``, each value twice in D: the 6 distinct ones, decreasing, (n_f, 6)."""
        return np.sqrt(np.abs(self.product_eigenvalues))

    def norm(self, kind: str = "frobenius") -> np.ndarray:
        """``‖D‖`` in the norm ``kind`` (``"frobenius"`` or ``"2"``)."""
        if kind == "frobenius":
            return self.norm_frobenius
        if kind == "2":
            return self.norm_2
        raise ValueError(f"Bad value of norm: {kind!r}. Valid options are {NORMS}.")


def coupling_spectrum(model: CouplingModel, omegas,
                      blocks: tuple | None = None) -> CouplingSpectrum:
    """Coupling eigenvalues, spectral radius and norms of D at every frequency.

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s]
    blocks : (A, B), optional
        Precomputed :func:`coupling_blocks` (saves recomputing them).

    Returns
    -------
    CouplingSpectrum
    """
    omegas = np.asarray(omegas, dtype=float)
    A, B = coupling_blocks(model, omegas) if blocks is None else blocks
    mu = _product_eigenvalues(A, B)
    order = np.argsort(-np.abs(mu), axis=1)
    mu = np.take_along_axis(mu, order, axis=1)
    frobenius, two = coupling_norms(model, omegas, (A, B))
    return CouplingSpectrum(omegas, mu, np.sqrt(np.abs(mu[:, 0])), frobenius, two)


def coupling_norms(model: CouplingModel, omegas, blocks: tuple | None = None) -> tuple:
    """``(‖D‖_F, ‖D‖₂)`` from the blocks: ``√(‖A‖_F² + ‖B‖_F²)`` and ``max(‖A‖₂, ‖B‖₂)``.

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s]
    blocks : (A, B), optional

    Returns
    -------
    tuple of two (n_f,) arrays [-]
    """
    A, B = coupling_blocks(model, omegas) if blocks is None else blocks
    frobenius = np.sqrt(np.sum(np.abs(A) ** 2, axis=(1, 2)) + np.sum(np.abs(B) ** 2, axis=(1, 2)))
    two = np.maximum(_largest_singular_value(A), _largest_singular_value(B))
    return frobenius, two


def spectral_radius(model: CouplingModel, omegas, blocks: tuple | None = None) -> np.ndarray:
    """ρ(D) alone, ``√ρ(A B)``: one 6×6 eigenvalue problem per frequency.

    Large sweeps use the compiled kernel of :mod:`mountopt.coupling.kernels` when numba is
    installed (``pip install "mountopt[fast]"``); the result is the same to 1e-9 relative.

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s]
    blocks : (A, B), optional

    Returns
    -------
    (n_f,) array [-]
    """
    A, B = coupling_blocks(model, omegas) if blocks is None else blocks
    # ρ(AB) by LAPACK, or by the compiled characteristic-polynomial kernel (mountopt[fast],
    # large sweeps): mountopt.coupling.kernels.
    return np.sqrt(spectral_radius_of(A @ B, lambda X: batched(np.linalg.eigvals, X)))


def determinant_identity(model: CouplingModel, omegas) -> np.ndarray:
    """Right-hand side of eq. (19): ``det K̄(ec) det K̄(ce) / (det Z(e) det Z(c))``.

    It equals ``det D`` and the product of the 12 coupling eigenvalues; it diverges at the
    natural frequencies of the blocked bodies, which is why ρ(D) peaks there (Figure 4).

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s]

    Returns
    -------
    (n_f,) complex array [-]
    """
    omegas = np.asarray(omegas, dtype=float)
    K_ec = model.coupling_stiffness(omegas)
    det_ec = np.linalg.det(K_ec)
    numerator = det_ec * det_ec  # det K̄(ce) = det K̄(ec)ᵀ = det K̄(ec)
    Z_e = model.powerplant.dynamic_stiffness(omegas)
    Z_c = model.chassis.dynamic_stiffness(omegas)
    return numerator / (np.linalg.det(Z_e) * np.linalg.det(Z_c))


def _crossing(f0, f1, v0, v1) -> float:
    """Frequency where the straight line through (f0, v0), (f1, v1) equals 1."""
    if v1 == v0:
        return float(f0)
    return float(f0 + (1.0 - v0) * (f1 - f0) / (v1 - v0))


def bands_below_one(frequencies_hz, values) -> tuple:
    """Frequency bands where ``values < 1`` (e.g. ``‖D‖ < 1``: the Neumann series is valid).

    Band edges inside the grid are interpolated linearly to where the value crosses 1; a band
    touching either end of the grid starts or stops there.

    Parameters
    ----------
    frequencies_hz : (n_f,) array [Hz], increasing
    values : (n_f,) array

    Returns
    -------
    tuple of (float, float)
        ``(f_start, f_end)`` [Hz] of each band, in increasing order.
    """
    f = np.asarray(frequencies_hz, dtype=float)
    v = np.asarray(values, dtype=float)
    below = v < 1.0
    bands = []
    i, n = 0, len(f)
    while i < n:
        if not below[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and below[j + 1]:
            j += 1
        start = f[0] if i == 0 else _crossing(f[i - 1], f[i], v[i - 1], v[i])
        end = f[-1] if j == n - 1 else _crossing(f[j], f[j + 1], v[j], v[j + 1])
        bands.append((float(start), float(end)))
        i = j + 1
    return tuple(bands)


def onset_frequency(frequencies_hz, values) -> float | None:
    """The frequency above which ``values < 1`` up to the end of the grid, or None.

    For ``values = ‖D‖`` this is the paper's "valid from approximately 22 Hz" (section 3.2).
    """
    bands = bands_below_one(frequencies_hz, values)
    f_end = float(np.asarray(frequencies_hz, dtype=float)[-1])
    if bands and bands[-1][1] == f_end:
        return bands[-1][0]
    return None
