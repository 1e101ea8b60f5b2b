"""The numba kernel of :mod:`mountopt.coupling.kernels` (imported only when it is used).

See :mod:`mountopt.coupling.kernels` for the method. ``cache=True`` keeps the compiled code
on disk (``__pycache__``), so a process pays numba's import and a cache load, not a compile.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["largest_root_modulus"]

_EPS = float(np.finfo(float).eps)


@numba.njit(cache=True)
def _abs2(z):
    return z.real * z.real + z.imag * z.imag


# error_model="numpy": a division by zero gives inf/NaN (caught below) instead of raising.
@numba.njit(cache=True, error_model="numpy")
def largest_root_modulus(X, tolerance, max_iterations, sweeps, out, ok):  # pragma: no cover
    """For each ``X[f]`` (n×n complex): ``out[f] = max |eig|``, ``ok[f]`` = trusted.

    ``ok[f]`` is False when the iteration did not converge or when the first-order error bound
    of a root that could be the largest exceeds ``tolerance`` relative (the caller then uses
    LAPACK for that matrix). Numba compiles it; the body is plain loops over small arrays.
    """
    n_f = X.shape[0]
    n = X.shape[1]
    h = (n + 1) // 2
    Y = np.empty((n, n), np.complex128)
    P = np.empty((h + 1, n, n), np.complex128)
    p = np.zeros(n + 1, np.complex128)
    dp = np.zeros(n + 1)
    e = np.zeros(n + 1, np.complex128)
    de = np.zeros(n + 1)
    c = np.zeros(n + 1, np.complex128)
    z = np.zeros(n, np.complex128)
    err = np.zeros(n)
    done = np.zeros(n, np.bool_)
    warm = False
    for f in range(n_f):
        for i in range(n):
            for j in range(n):
                Y[i, j] = X[f, i, j]
        # 1. Balancing by powers of two (a similarity: the eigenvalues are unchanged).
        for _ in range(sweeps):
            changed = False
            for i in range(n):
                col = 0.0
                row = 0.0
                for j in range(n):
                    if j != i:
                        col += _abs2(Y[j, i])
                        row += _abs2(Y[i, j])
                if col == 0.0 or row == 0.0:
                    continue
                d = 2.0 ** round(0.25 * math.log2(row / col))
                if d != 1.0:
                    changed = True
                    for j in range(n):
                        Y[i, j] = Y[i, j] / d
                        Y[j, i] = Y[j, i] * d
            if not changed:
                break
        norm2 = 0.0
        for i in range(n):
            for j in range(n):
                norm2 += _abs2(Y[i, j])
        norm = math.sqrt(norm2)
        if norm == 0.0:
            out[f] = 0.0
            ok[f] = True
            warm = False
            continue
        # 2. Power sums p_k = tr(Y^k) from the powers up to h, and their error bounds.
        for i in range(n):
            for j in range(n):
                P[1, i, j] = Y[i, j]
        for k in range(2, h + 1):
            for i in range(n):
                for j in range(n):
                    s = 0j
                    for m in range(n):
                        s += P[k - 1, i, m] * Y[m, j]
                    P[k, i, j] = s
        for k in range(1, n + 1):
            a = min(k, h)
            b = k - a
            s = 0j
            if b == 0:
                for i in range(n):
                    s += P[a, i, i]
            else:
                for i in range(n):
                    for j in range(n):
                        s += P[a, i, j] * P[b, j, i]
            p[k] = s
            dp[k] = 2.0 * k * n * _EPS * norm ** k
        # Newton's identities: k e_k = sum_{i=1..k} (-1)^(i-1) e_{k-i} p_i, with error bounds.
        e[0] = 1.0
        de[0] = 0.0
        for k in range(1, n + 1):
            s = 0j
            ds = 0.0
            for i in range(1, k + 1):
                term = e[k - i] * p[i]
                if i % 2 == 1:
                    s += term
                else:
                    s -= term
                ds += de[k - i] * abs(p[i]) + abs(e[k - i]) * dp[i] + (k + 1) * _EPS * abs(term)
            e[k] = s / k
            de[k] = ds / k
        # det(λI − Y) = Σ_j c_j λ^(n−j), c_j = (−1)^j e_j.
        radius = 0.0
        for j in range(n + 1):
            c[j] = e[j] if j % 2 == 0 else -e[j]
            if j > 0:
                radius = max(radius, abs(c[j]) ** (1.0 / j))
        radius = max(2.0 * radius, 1e-300)
        # 3. Aberth–Ehrlich, started from the previous matrix's roots when it converged (a
        # frequency sweep changes them little: 2–4 iterations), else from points on a circle
        # enclosing every root.
        if not warm:
            for k in range(n):
                angle = 2.0 * math.pi * k / n + 0.4
                z[k] = radius * complex(math.cos(angle), math.sin(angle))
        converged = False
        for k in range(n):
            done[k] = False
        for _ in range(max_iterations):
            remaining = 0
            for k in range(n):
                if done[k]:
                    continue
                value = c[0]
                slope = 0j
                az = abs(z[k])
                size = abs(c[0])
                for j in range(1, n + 1):
                    slope = slope * z[k] + value
                    value = value * z[k] + c[j]
                    size = size * az + abs(c[j])
                # Converged when p(z) is at the level of its own rounding error.
                if abs(value) <= 8.0 * n * _EPS * size:
                    done[k] = True
                    continue
                w = value / slope
                S = 0j
                for j in range(n):
                    if j != k:
                        S += 1.0 / (z[k] - z[j])
                a = w / (1.0 - w * S)
                z[k] -= a
                if not (abs(z[k]) < np.inf):  # NaN or overflow
                    remaining = -1
                    break
                remaining += 1
            if remaining <= 0:
                converged = remaining == 0
                break
        warm = converged
        if not converged:
            out[f] = np.nan
            ok[f] = False
            continue
        # 4. First-order error bound of each root: Σ_j |δc_j| |z|^(n−j) / |p'(z)|.
        top = 0
        for k in range(n):
            slope = 0j
            value = c[0]
            for j in range(1, n + 1):
                slope = slope * z[k] + value
                value = value * z[k] + c[j]
            az = abs(z[k])
            bound = 0.0
            for j in range(n + 1):
                bound += de[j] * az ** (n - j)
            err[k] = bound / abs(slope) if slope != 0j else np.inf
            if az > abs(z[top]):
                top = k
        largest = abs(z[top])
        trusted = err[top] <= tolerance * largest
        for k in range(n):  # no other root may, within its bound, be the largest
            if abs(z[k]) + err[k] > largest * (1.0 + tolerance) and k != top:
                trusted = False
        out[f] = largest
        ok[f] = trusted
