"""The numba kernels of :mod:`mountopt.robust.batch` (imported only when they are used).

See :mod:`mountopt.robust.batch` for the method. ``cache=True`` keeps the compiled code on disk
(``__pycache__``), so a process pays numba's import and a cache load, not a compile.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["modes_from_stiffness", "modes_from_samples"]

EPS = float(np.finfo(float).eps)
N = 6
"""Size of the grounded system (rigid body): a compile-time constant, so the small loops unroll."""


@numba.njit(cache=True)
def _jacobi(a, v, max_sweeps):  # pragma: no cover - compiled
    """Cyclic Jacobi on the symmetric ``a`` (n×n, overwritten: its diagonal becomes the
    eigenvalues); ``v`` (n×n) receives the eigenvectors (columns). True when converged.

    Rutishauser's rotation formulas (as in Numerical Recipes' ``jacobi``). An off-diagonal
    entry is set to zero rather than rotated when it is below ``ε √|a_pp a_qq|`` (Demmel and
    Veselić's relative criterion: it moves an eigenvalue by a second-order amount and a vector
    by ε times the relative gap) or below ε/100 of both diagonal entries (Numerical Recipes';
    it covers a zero diagonal entry); the iteration ends when every off-diagonal entry is
    exactly zero. Started in the nominal modal basis the matrix is nearly diagonal and this
    takes 3–4 sweeps (quadratic convergence).
    """
    n = N
    for i in range(n):
        for j in range(n):
            v[i, j] = 0.0
        v[i, i] = 1.0
    for _ in range(max_sweeps):
        if _diagonal(a):
            return True
        for p in range(n - 1):
            for q in range(p + 1, n):
                apq = a[p, q]
                if apq == 0.0:
                    continue
                g = 100.0 * abs(apq)
                app = a[p, p]
                aqq = a[q, q]
                if (abs(apq) <= EPS * math.sqrt(abs(app * aqq))
                        or (abs(app) + g == abs(app) and abs(aqq) + g == abs(aqq))):
                    a[p, q] = 0.0
                    a[q, p] = 0.0
                    continue
                h = aqq - app
                if abs(h) + g == abs(h):
                    t = apq / h
                else:
                    theta = 0.5 * h / apq
                    t = 1.0 / (abs(theta) + math.sqrt(1.0 + theta * theta))
                    if theta < 0.0:
                        t = -t
                c = 1.0 / math.sqrt(1.0 + t * t)
                s = t * c
                tau = s / (1.0 + c)
                a[p, p] = app - t * apq
                a[q, q] = aqq + t * apq
                a[p, q] = 0.0
                a[q, p] = 0.0
                for r in range(n):
                    if r != p and r != q:
                        g1 = a[r, p]
                        h1 = a[r, q]
                        x = g1 - s * (h1 + g1 * tau)
                        y = h1 + s * (g1 - h1 * tau)
                        a[r, p] = x
                        a[p, r] = x
                        a[r, q] = y
                        a[q, r] = y
                for r in range(n):
                    g1 = v[r, p]
                    h1 = v[r, q]
                    v[r, p] = g1 - s * (h1 + g1 * tau)
                    v[r, q] = h1 + s * (g1 - h1 * tau)
    return _diagonal(a)  # the last allowed sweep may have ended it


@numba.njit(cache=True)
def _diagonal(a):  # pragma: no cover - compiled
    """True when every off-diagonal entry of ``a`` (n×n) is exactly zero."""
    for p in range(N - 1):
        for q in range(p + 1, N):
            if a[p, q] != 0.0:
                return False
    return True


@numba.njit(cache=True)
def _finish(s, a, v, C, D, order, lam, phi, energy):  # pragma: no cover - compiled
    """Sort the converged ``a``, ``v`` of sample ``s`` ascending and write its eigenvalues,
    shapes ``φ = C v`` and energy shares ``φ ∘ (D v)`` (columns normalised to sum 1)."""
    n = N
    for i in range(n):
        order[i] = i
    for i in range(1, n):  # insertion sort: nearly sorted already in the nominal basis
        j = i
        while j > 0 and a[order[j - 1], order[j - 1]] > a[order[j], order[j]]:
            tmp = order[j - 1]
            order[j - 1] = order[j]
            order[j] = tmp
            j -= 1
    for m in range(n):
        col = order[m]
        lam[s, m] = a[col, col]
        total = 0.0
        for d in range(n):
            x = 0.0
            y = 0.0
            for e in range(n):
                x += C[d, e] * v[e, col]
                y += D[d, e] * v[e, col]
            phi[s, d, m] = x
            energy[s, d, m] = x * y
            total += x * y
        for d in range(n):
            energy[s, d, m] /= total


@numba.njit(cache=True)
def modes_from_stiffness(K, C, D, max_sweeps, lam, phi, energy, ok):  # pragma: no cover
    """Modes of every ``K[s]`` by Jacobi on ``Cᵀ K[s] C``; ``ok[s]`` False if not converged.

    Parameters
    ----------
    K : (S, 6, 6) array [N/m, N m/rad]
    C : (6, 6) array
        ``W Q₀``: the M-orthonormal basis the Jacobi starts in.
    D : (6, 6) array
        ``M C`` (so that ``M φ = D v``).
    max_sweeps : int
    lam, phi, energy, ok : (S, 6), (S, 6, 6), (S, 6, 6), (S,) arrays
        Outputs: ``λ`` [rad²/s²] ascending, mass-normalised shapes, energy shares [-] (columns
        sum to 1), converged flags.
    """
    S = K.shape[0]
    n = N
    a = np.empty((n, n))
    t = np.empty((n, n))
    v = np.empty((n, n))
    order = np.empty(n, np.int64)
    for s in range(S):
        for i in range(n):
            for j in range(n):
                x = 0.0
                for e in range(n):
                    x += K[s, i, e] * C[e, j]
                t[i, j] = x
        for i in range(n):
            for j in range(i, n):
                x = 0.0
                for e in range(n):
                    x += C[e, i] * t[e, j]
                a[i, j] = x
                a[j, i] = x
        ok[s] = _jacobi(a, v, max_sweeps)
        _finish(s, a, v, C, D, order, lam, phi, energy)


@numba.njit(cache=True)
def modes_from_samples(stiffness, lever, rotations, rate_factor, position_delta, angle,
                       C, D, max_sweeps, lam, phi, energy, ok):  # pragma: no cover
    """Assemble ``Cᵀ K(e_s) C = Σ k c cᵀ`` (``c = Cᵀ b``) of every sample and solve it.

    Parameters
    ----------
    stiffness : (n, 3) array [N/m]
        Nominal local rates.
    lever : (n, 3) array [m]
        Nominal ``p − G`` of every mount.
    rotations : (n, 3, 3) array
        Nominal Π (rows: local u, v, w).
    rate_factor : (S, n, 3) array [-]
        ``k = k₀ (1 + rate_factor)``.
    position_delta, angle : (S, n, 3) arrays [m], [rad], or (0, n, 3)
        Lever-arm offsets and rotations about the local axes (``Π' = exp([α]×) Π``); zero
        rows: no scatter of that kind.
    C, D, max_sweeps, lam, phi, energy, ok
        As :func:`modes_from_stiffness`.
    """
    S = rate_factor.shape[0]
    n_mounts = stiffness.shape[0]
    n = N
    has_pos = position_delta.shape[0] > 0
    has_ang = angle.shape[0] > 0
    a = np.empty((n, n))
    v = np.empty((n, n))
    b = np.empty(n)
    c = np.empty(n)
    P = np.empty((3, 3))
    R = np.empty((3, 3))
    order = np.empty(n, np.int64)
    for s in range(S):
        for i in range(n):
            for j in range(n):
                a[i, j] = 0.0
        for i in range(n_mounts):
            rx = lever[i, 0]
            ry = lever[i, 1]
            rz = lever[i, 2]
            if has_pos:
                rx += position_delta[s, i, 0]
                ry += position_delta[s, i, 1]
                rz += position_delta[s, i, 2]
            if has_ang:
                # Π' = exp([α]×) Π (Rodrigues), the small-angle series below 1e-8 rad as in
                # mountopt.robust.batch.rotation_vectors.
                x = angle[s, i, 0]
                y = angle[s, i, 1]
                z = angle[s, i, 2]
                th2 = x * x + y * y + z * z
                th = math.sqrt(th2)
                if th < 1e-8:
                    f1 = 1.0 - th2 / 6.0
                    f2 = 0.5 - th2 / 24.0
                else:
                    f1 = math.sin(th) / th
                    f2 = (1.0 - math.cos(th)) / th2
                # exp = I + f1 S + f2 S², S = [α]×, S² = ααᵀ − θ² I
                R[0, 0] = 1.0 + f2 * (x * x - th2)
                R[1, 1] = 1.0 + f2 * (y * y - th2)
                R[2, 2] = 1.0 + f2 * (z * z - th2)
                R[0, 1] = -f1 * z + f2 * x * y
                R[1, 0] = f1 * z + f2 * x * y
                R[0, 2] = f1 * y + f2 * x * z
                R[2, 0] = -f1 * y + f2 * x * z
                R[1, 2] = -f1 * x + f2 * y * z
                R[2, 1] = f1 * x + f2 * y * z
                for p in range(3):
                    for q in range(3):
                        P[p, q] = (R[p, 0] * rotations[i, 0, q] + R[p, 1] * rotations[i, 1, q]
                                   + R[p, 2] * rotations[i, 2, q])
            else:
                for p in range(3):
                    for q in range(3):
                        P[p, q] = rotations[i, p, q]
            for ax in range(3):
                # b = [π, r × π] (eqs. 5-6: the row π T(r), T = [I | A(r)], A θ = θ × r)
                px = P[ax, 0]
                py = P[ax, 1]
                pz = P[ax, 2]
                b[0] = px
                b[1] = py
                b[2] = pz
                b[3] = ry * pz - rz * py
                b[4] = rz * px - rx * pz
                b[5] = rx * py - ry * px
                k = stiffness[i, ax] * (1.0 + rate_factor[s, i, ax])
                for j in range(n):
                    x = 0.0
                    for e in range(n):
                        x += C[e, j] * b[e]
                    c[j] = x
                for p in range(n):
                    kc = k * c[p]
                    for q in range(p, n):
                        a[p, q] += kc * c[q]
        for p in range(n):
            for q in range(p + 1, n):
                a[q, p] = a[p, q]
        ok[s] = _jacobi(a, v, max_sweeps)
        _finish(s, a, v, C, D, order, lam, phi, energy)
