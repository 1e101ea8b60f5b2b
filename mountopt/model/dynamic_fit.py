"""Fit a measured dynamic-stiffness table to a stable, passive rational model (vector fitting).

:func:`fit_rational` returns a :class:`~mountopt.model.dynamic.FittedStiffness`: the table, its
fit ``K*(s) = d0 + d1 s + Σ rᵢ / (s − pᵢ)`` as a :class:`~mountopt.model.dynamic.RationalModel`
(real block form: one state per real pole, two per complex pair) and the fit error over the
table's points. The method is Gustavsen & Semlyen's vector fitting (IEEE Trans. Power Delivery
14(3), 1999) with relative weighting, on frequencies scaled by the band's top:

1. start from ``order`` poles, twice: complex pairs ``−β/100 ± jβ`` with β log-spaced over the
   band (and one real pole in the middle of the band for an odd order), which suits a resonant
   (hydraulic) table; and real poles log-spaced over the band, which suits an elastomer's
   smooth stiffening. The passive fit with the smaller largest relative error ``|K_fit − K|/|K|``
   over the table's points is kept;
2. relocate them: solve the linear least-squares problem ``(σ K)(s) ≈ σ(s) K_meas`` with
   ``σ(s) = 1 + Σ c̃ᵢ / (s − pᵢ)``; the new poles are the zeros of σ, ``eig(A − b c̃ᵀ)``; an
   unstable pole is reflected into the left half plane, so the fit is **stable** by construction;
3. with the poles fixed, fit the residues, ``d0`` and ``d1 ≥ 0`` by weighted linear least squares.

Passivity is then **checked**, not assumed: the exact test
(:func:`~mountopt.model.dynamic.passivity_violation`, the sign of ``Im N(jω) D(−jω)`` on the
whole axis) and a dense sample of the band. A fit that fails it is refused with the frequency of
the violation; the caller may try another order. NumPy only (least squares and eigenvalues).
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ModelError
from .dynamic import (
    TWO_PI,
    FittedStiffness,
    RationalModel,
    TabulatedStiffness,
    loss_angle,
    passivity_violation,
)

__all__ = ["fit_rational", "FIT_ITERATIONS"]

FIT_ITERATIONS = 30
"""Pole-relocation steps; vector fitting converges in a handful on smooth data, and the
relocation is a fixed point once converged, so extra steps only cost time."""


def _split(poles: np.ndarray, tol: float = 1e-10):
    """Real poles and the upper member of each complex pair, sorted by magnitude."""
    real = sorted(p.real for p in poles if abs(p.imag) <= tol * max(1.0, abs(p)))
    pairs = sorted((p for p in poles if p.imag > tol * max(1.0, abs(p))), key=abs)
    return np.array(real, dtype=float), np.array(pairs, dtype=complex)


def _basis(s: np.ndarray, real: np.ndarray, pairs: np.ndarray) -> np.ndarray:
    """Columns ``1/(s − p)`` per real pole, then ``φ1, φ2`` per pair (real coefficients)."""
    columns = [1.0 / (s - p) for p in real]
    for p in pairs:
        a, b = 1.0 / (s - p), 1.0 / (s - np.conj(p))
        columns += [a + b, 1j * a - 1j * b]
    return np.stack(columns, axis=1) if columns else np.zeros((s.size, 0), dtype=complex)


def _realisation(real: np.ndarray, pairs: np.ndarray):
    """``(A, B)`` whose ``c (sI − A)⁻¹ B`` is ``Σ cᵢ · column i`` of :func:`_basis`."""
    n = real.size + 2 * pairs.size
    A = np.zeros((n, n))
    B = np.zeros(n)
    for i, p in enumerate(real):
        A[i, i], B[i] = p, 1.0
    for k, p in enumerate(pairs):
        i = real.size + 2 * k
        A[i:i + 2, i:i + 2] = [[p.real, p.imag], [-p.imag, p.real]]
        B[i] = 2.0
    return A, B


def _solve_real(rows: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    """Least squares of a complex system with real unknowns (real and imaginary parts stacked)."""
    M = np.vstack([rows.real, rows.imag])
    y = np.concatenate([rhs.real, rhs.imag])
    scale = np.linalg.norm(M, axis=0)
    scale[scale == 0.0] = 1.0
    x = np.linalg.lstsq(M / scale, y, rcond=None)[0]
    return x / scale


def _starting_poles(order: int, band: tuple[float, float], resonant: bool) -> np.ndarray:
    lo, hi = band
    if not resonant:
        return -np.geomspace(lo, hi, order).astype(complex)
    pairs = order // 2
    betas = np.geomspace(lo, hi, pairs) if pairs else np.array([])
    poles = [complex(-b / 100.0, b) for b in betas]
    poles += [np.conj(p) for p in poles]
    if order % 2:
        poles.append(complex(-math.sqrt(lo * hi), 0.0))
    return np.array(poles)


def fit_rational(table: TabulatedStiffness, order: int = 4, *,
                 iterations: int = FIT_ITERATIONS) -> FittedStiffness:
    """Fit ``table`` to a stable, passive rational model of ``order`` poles.

    Parameters
    ----------
    table : TabulatedStiffness
        At least ``order + 2`` points (the unknowns are ``order`` residues, d0 and d1).
    order : int
        Number of poles (states), 1 ≤ order ≤ 20.
    iterations : int
        Pole-relocation steps.

    Returns
    -------
    FittedStiffness
        The table, the fit, and the largest relative magnitude error and loss-angle error [rad]
        over the table's points.

    Raises
    ------
    ModelError
        For a bad order, too few points, or a fit that is not passive (the message gives the
        frequency of the violation).
    """
    if not isinstance(order, int) or not 1 <= order <= 20:
        raise ModelError(f"fit: order must be an integer from 1 to 20, got {order!r}.")
    f = table.frequency_hz
    if f.size < order + 2:
        raise ModelError(f"fit: order {order} needs at least {order + 2} table points, the table "
                         f"has {f.size}.")
    measured = table.complex_stiffness(f)
    fits, refusals = [], []
    for resonant in (True, False):
        model = _vector_fit(f, measured, order, iterations, resonant)
        violation = passivity_violation(model)
        if violation is None:
            dense = model.complex_stiffness(np.linspace(f[0], f[-1], 20 * f.size))
            if np.min(dense.imag) < 0.0:  # pragma: no cover - the exact test decides first
                violation = float(f[0])
        if violation is not None:
            refusals.append(violation)
            continue
        error = np.max(np.abs(model.complex_stiffness(f) - measured) / np.abs(measured))
        fits.append((float(error), model))
    if not fits:
        raise ModelError(f"fit: the order-{order} fit is not passive (K'' < 0 near "
                         f"{refusals[0]:.4g} Hz); try another order.")
    model = min(fits, key=lambda pair: pair[0])[1]
    fitted = model.complex_stiffness(f)
    magnitude_error = float(np.max(np.abs(np.abs(fitted) - np.abs(measured)) / np.abs(measured)))
    angle_error = float(np.max(np.abs(loss_angle(fitted) - loss_angle(measured))))
    return FittedStiffness(table=table, fit=model, magnitude_error=magnitude_error,
                           loss_angle_error=angle_error)


def _vector_fit(f, measured, order, iterations, resonant) -> RationalModel:
    """One vector fit from the resonant or the real starting poles (see the module docstring)."""
    omega_scale = TWO_PI * float(f[-1])
    s = 1j * TWO_PI * f / omega_scale
    weight = 1.0 / np.abs(measured)
    lo = max(float(f[0]), 1e-3 * float(f[-1])) * TWO_PI / omega_scale
    poles = _starting_poles(order, (lo, 1.0), resonant)
    for _ in range(iterations):
        real, pairs = _split(poles)
        Phi = _basis(s, real, pairs)
        n = Phi.shape[1]
        rows = np.hstack([Phi, np.ones((s.size, 1)), s[:, None], -measured[:, None] * Phi])
        x = _solve_real(rows * weight[:, None], measured * weight)
        A, B = _realisation(real, pairs)
        poles = np.linalg.eigvals(A - np.outer(B, x[n + 2:]))
        poles = np.where(poles.real > 0.0, -poles.real + 1j * poles.imag, poles)
        # A pole on the imaginary axis would be an undamped resonance: give it a small damping.
        poles = np.where(poles.real == 0.0, -1e-6 + 1j * poles.imag, poles)
    real, pairs = _split(poles)
    Phi = _basis(s, real, pairs)
    n = Phi.shape[1]
    x = _solve_real(np.hstack([Phi, np.ones((s.size, 1)), s[:, None]]) * weight[:, None],
                    measured * weight)
    if x[n + 1] < 0.0:  # a negative high-frequency dashpot is not passive: fit without it
        x = np.concatenate([_solve_real(np.hstack([Phi, np.ones((s.size, 1))]) * weight[:, None],
                                        measured * weight), [0.0]])
    A, B = _realisation(real, pairs)
    # Back to unscaled s: (s̃I − Ã)⁻¹ = ω_s (sI − ω_s Ã)⁻¹.
    model = RationalModel(a=A * omega_scale, b=B * omega_scale, c=x[:n], d0=x[n],
                          d1=x[n + 1] / omega_scale)
    return model
