"""Reference implementations: one frequency at a time, direct solves on the full matrices.

These are the textbook computations the fast paths of :mod:`mountopt.coupling` are checked
against (tests) and timed against (``benchmarks/bench_coupling.py``): a Python loop over the
frequencies with :func:`numpy.linalg.solve` and :func:`numpy.linalg.eigvals` on the 12×12
matrices. They share no code with the fast paths beyond the system matrices.
"""

from __future__ import annotations

import numpy as np

from .model import CouplingModel

__all__ = [
    "coupling_matrix_at",
    "spectral_radius_loop",
    "eigenvalues_loop",
    "norms_loop",
    "exact_response_loop",
    "blocked_response_loop",
    "order_n_response_loop",
]


def _blocks_at(model: CouplingModel, omega: float):
    Z = model.coupled.dynamic_stiffness(omega)
    return Z[:6, :6], Z[6:, 6:], -Z[:6, 6:]


def coupling_matrix_at(model: CouplingModel, omega: float) -> np.ndarray:
    """D(ω) of eq. (17) at one frequency, from the 12×12 dynamic stiffness: (12, 12) complex."""
    Z_e, Z_c, K_ec = _blocks_at(model, omega)
    D = np.zeros((12, 12), dtype=complex)
    D[:6, 6:] = np.linalg.solve(Z_e, K_ec)
    D[6:, :6] = np.linalg.solve(Z_c, K_ec.T)
    return D


def eigenvalues_loop(model: CouplingModel, omegas) -> np.ndarray:
    """The 12 eigenvalues of D at each frequency, by decreasing modulus: (n_f, 12) complex."""
    out = np.empty((len(omegas), 12), dtype=complex)
    for i, w in enumerate(omegas):
        lam = np.linalg.eigvals(coupling_matrix_at(model, w))
        out[i] = lam[np.argsort(-np.abs(lam))]
    return out


def spectral_radius_loop(model: CouplingModel, omegas) -> np.ndarray:
    """ρ(D) from the 12×12 eigenvalues, one frequency at a time: (n_f,)."""
    out = np.empty(len(omegas))
    for i, w in enumerate(omegas):
        out[i] = np.max(np.abs(np.linalg.eigvals(coupling_matrix_at(model, w))))
    return out


def norms_loop(model: CouplingModel, omegas) -> tuple:
    """``(‖D‖_F, ‖D‖₂)`` of the 12×12 matrix, one frequency at a time."""
    fro = np.empty(len(omegas))
    two = np.empty(len(omegas))
    for i, w in enumerate(omegas):
        D = coupling_matrix_at(model, w)
        fro[i] = np.linalg.norm(D, "fro")
        two[i] = np.linalg.norm(D, 2)
    return fro, two


def _force_at(force, i):
    force = np.asarray(force)
    return force if force.ndim == 1 else force[i]


def exact_response_loop(model: CouplingModel, omegas, force) -> np.ndarray:
    """Eq. (14): ``q = Z(ω)⁻¹ F`` by a 12×12 solve per frequency: (n_f, 12) complex.

    ``force`` is (12,) for all frequencies or (n_f, 12).
    """
    out = np.empty((len(omegas), 12), dtype=complex)
    for i, w in enumerate(omegas):
        out[i] = np.linalg.solve(model.coupled.dynamic_stiffness(w), _force_at(force, i))
    return out


def blocked_response_loop(model: CouplingModel, omegas, force) -> np.ndarray:
    """Eq. (16): the blocked bodies' responses ``q0``, 6×6 solves per frequency: (n_f, 12)."""
    out = np.empty((len(omegas), 12), dtype=complex)
    for i, w in enumerate(omegas):
        Z_e, Z_c, _ = _blocks_at(model, w)
        F = _force_at(force, i)
        out[i, :6] = np.linalg.solve(Z_e, F[:6])
        out[i, 6:] = np.linalg.solve(Z_c, F[6:])
    return out


def order_n_response_loop(model: CouplingModel, omegas, force, order: int) -> np.ndarray:
    """Eq. (24): ``Σ_{n=0..N} Dⁿ q0`` with the 12×12 D, one frequency at a time."""
    q0 = blocked_response_loop(model, omegas, force)
    out = np.empty_like(q0)
    for i, w in enumerate(omegas):
        D = coupling_matrix_at(model, w)
        term = q0[i].copy()
        total = term.copy()
        for _ in range(order):
            term = D @ term
            total += term
        out[i] = total
    return out
