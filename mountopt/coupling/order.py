"""Neumann series and coupling order (paper eqs. 20–24).

From ``q = q0 + D q`` (eq. 17), ``q = (I − D)⁻¹ q0`` (eq. 20); when the series converges,

    q_N = Σ_{n=0..N} Dⁿ q0                                               (24)

and N is the *coupling order*. Because D is block off-diagonal, ``D [x_e; x_c] = [A x_c; B x_e]``,
each term costs two 6×6 products per frequency.

Convergence: the series converges exactly when ``ρ(D) < 1``; the paper uses the sufficient
condition ``‖D‖ < 1`` (eq. 23), which also gives a bound free of any excitation,

    ‖q − q_N‖ ≤ ‖D‖^{N+1} / (1 − ‖D‖) · ‖q0‖,

in the Euclidean vector norm for the induced 2-norm (and so for the larger Frobenius norm).

The coupling order of a body for a given excitation is the smallest ``N ≥ 1`` whose response
is within a relative tolerance of the exact one. N starts at 1 as in the paper, where the
powerplant "at the first order" is q0(e). The error of a body's 6-vector is measured in its
kinetic-energy norm ``‖x‖_M = √(xᴴ M(b) x)`` by default — independent of the units of length and
angle — or in the Euclidean norm of the SI components.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "NOT_REACHED",
    "VECTOR_NORMS",
    "CouplingOrder",
    "apply_coupling",
    "partial_sums",
    "coupling_order",
    "neumann_tail_bound",
    "bound_order",
]

NOT_REACHED = -1
"""Coupling order reported where no N ≤ ``max_order`` meets the tolerance."""

VECTOR_NORMS = ("kinetic", "euclidean")


def apply_coupling(A: np.ndarray, B: np.ndarray, x: np.ndarray) -> np.ndarray:
    """``D x`` for every frequency, with ``D = [[0, A], [B, 0]]``: (n_f, 12) complex."""
    out = np.empty(x.shape, dtype=complex)
    out[:, :6] = (A @ x[:, 6:, None])[..., 0]
    out[:, 6:] = (B @ x[:, :6, None])[..., 0]
    return out


def partial_sums(A: np.ndarray, B: np.ndarray, q0: np.ndarray, orders) -> dict:
    """The order-N responses ``q_N = Σ_{n=0..N} Dⁿ q0`` (eq. 24) for the requested N.

    Parameters
    ----------
    A, B : (n_f, 6, 6) complex arrays
        Blocks of D (:func:`~mountopt.coupling.coupling_matrix.coupling_blocks`).
    q0 : (n_f, 12) complex array [m, rad]
        Blocked responses (eq. 16).
    orders : iterable of int ≥ 0

    Returns
    -------
    dict
        ``{N: (n_f, 12) complex array}``.
    """
    wanted = sorted({int(n) for n in orders})
    if wanted and wanted[0] < 0:
        raise ValueError(f"orders must be ≥ 0, got {wanted[0]}.")
    out = {}
    term = np.array(q0, dtype=complex)
    total = term.copy()
    for n in range(0, (wanted[-1] if wanted else -1) + 1):
        if n > 0:
            term = apply_coupling(A, B, term)
            total = total + term
        if n in wanted:
            out[n] = total.copy()
    return out


def _weighted_norm(x: np.ndarray, W: np.ndarray | None) -> np.ndarray:
    if W is None:
        return np.linalg.norm(x, axis=-1)
    return np.sqrt(np.clip(np.real(np.einsum("...i,ij,...j->...", np.conj(x), W, x)), 0.0, None))


def _relative(error: np.ndarray, reference: np.ndarray) -> np.ndarray:
    out = np.zeros_like(error)
    nonzero = reference > 0.0
    out[nonzero] = error[nonzero] / reference[nonzero]
    out[~nonzero & (error > 0.0)] = np.inf
    return out


@dataclass(frozen=True)
class CouplingOrder:
    """Coupling order per frequency, for a given excitation (eq. 24).

    Attributes
    ----------
    tolerance : float [-]
        Relative tolerance on each body's response.
    max_order : int
        Largest N tried.
    vector_norm : str
        ``"kinetic"`` or ``"euclidean"`` (module docstring).
    powerplant, chassis : (n_f,) int arrays
        Smallest ``N ≥ 1`` within the tolerance, :data:`NOT_REACHED` where none ≤ ``max_order``.
    errors : (max_order, n_f, 2) array [-]
        Relative error of ``q_N`` for N = 1..max_order, powerplant then chassis.
    """

    tolerance: float
    max_order: int
    vector_norm: str
    powerplant: np.ndarray
    chassis: np.ndarray
    errors: np.ndarray

    def error(self, order: int, body: str) -> np.ndarray:
        """Relative error of the order-``order`` response of ``body``: (n_f,)."""
        if not 1 <= order <= self.max_order:
            raise ValueError(f"order must lie in [1, {self.max_order}], got {order}.")
        return self.errors[order - 1, :, 0 if body == "powerplant" else 1]


def coupling_order(A, B, q0, q, M_e, M_c, tolerance: float = 0.01, max_order: int = 30,
                   vector_norm: str = "kinetic") -> CouplingOrder:
    """Smallest order N with ``‖q_N(b) − q(b)‖ ≤ tolerance ‖q(b)‖``, per body and frequency.

    Parameters
    ----------
    A, B : (n_f, 6, 6) complex arrays
        Blocks of D.
    q0, q : (n_f, 12) complex arrays [m, rad]
        Blocked (eq. 16) and exact (eq. 14) responses.
    M_e, M_c : (6, 6) arrays
        Mass matrices of the bodies (for the kinetic-energy norm).
    tolerance : float [-]
    max_order : int ≥ 1
    vector_norm : {"kinetic", "euclidean"}

    Returns
    -------
    CouplingOrder
    """
    if vector_norm not in VECTOR_NORMS:
        raise ValueError(f"Bad value of vector_norm: {vector_norm!r}. "
                         f"Valid options are {VECTOR_NORMS}.")
    if max_order < 1:
        raise ValueError(f"max_order must be ≥ 1, got {max_order}.")
    weights = (M_e, M_c) if vector_norm == "kinetic" else (None, None)
    parts = (slice(0, 6), slice(6, 12))
    reference = [_weighted_norm(q[:, p], W) for p, W in zip(parts, weights)]
    errors = np.empty((max_order, q.shape[0], 2))
    term = np.array(q0, dtype=complex)
    total = term.copy()
    for n in range(1, max_order + 1):
        term = apply_coupling(A, B, term)
        total = total + term
        for b, (p, W) in enumerate(zip(parts, weights)):
            errors[n - 1, :, b] = _relative(_weighted_norm(total[:, p] - q[:, p], W), reference[b])
    within = errors <= tolerance
    found = np.where(within.any(axis=0), np.argmax(within, axis=0) + 1, NOT_REACHED)
    return CouplingOrder(float(tolerance), int(max_order), vector_norm,
                         found[:, 0].astype(int), found[:, 1].astype(int), errors)


def neumann_tail_bound(norm_D, order: int) -> np.ndarray:
    """``‖D‖^{N+1} / (1 − ‖D‖)``: bound on ``‖q − q_N‖ / ‖q0‖`` (inf where ‖D‖ ≥ 1).

    Parameters
    ----------
    norm_D : (n_f,) array [-]
        ``‖D‖₂`` or ``‖D‖_F``.
    order : int ≥ 0
    """
    d = np.asarray(norm_D, dtype=float)
    out = np.full(d.shape, np.inf)
    ok = d < 1.0
    out[ok] = d[ok] ** (order + 1) / (1.0 - d[ok])
    return out


def bound_order(norm_D, tolerance: float, max_order: int = 30) -> np.ndarray:
    """Smallest ``N ≥ 1`` whose tail bound is ≤ ``tolerance``, without any excitation.

    The bound is relative to ‖q0‖ (not ‖q‖), so this N guarantees the tolerance for every
    excitation; it is usually larger than the coupling order of a given excitation.

    Returns
    -------
    (n_f,) int array
        :data:`NOT_REACHED` where ‖D‖ ≥ 1 or no N ≤ ``max_order`` suffices.
    """
    d = np.asarray(norm_D, dtype=float)
    out = np.full(d.shape, NOT_REACHED, dtype=int)
    for n in range(max_order, 0, -1):
        out[neumann_tail_bound(d, n) <= tolerance] = n
    return out
