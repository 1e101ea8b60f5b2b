"""A tiny explicit namespace of array operations that run on NumPy or CasADi.

The mount assembly (paper eqs. 1–13) is written once against these functions. Each one checks
whether any argument is a CasADi type and dispatches, in the spirit of AeroSandbox's
``aerosandbox.numpy``. CasADi is imported lazily, and never through NumPy's bridge: CasADi 3.8
warns when NumPy functions are applied to its types.

Conventions: a vector is a NumPy 1-D array or a CasADi column; a matrix is 2-D in both.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "is_symbolic",
    "matrix",
    "column",
    "matmul",
    "transpose",
    "cos",
    "sin",
    "diag",
    "block",
    "zeros",
    "eye",
    "outer",
    "sqrt",
    "dot",
    "quadratic_form",
    "cross",
    "solve",
    "atan2",
    "where",
    "lookup",
    "absolute",
]


def _is_casadi(value) -> bool:
    return type(value).__module__.startswith("casadi")


def is_symbolic(*values) -> bool:
    """Return True if any value is a CasADi object (SX, MX or DM)."""
    return any(_is_casadi(v) for v in values)


def _casadi():
    import casadi

    return casadi


def matrix(rows):
    """Build a matrix from a nested list of scalars (numbers or CasADi scalars)."""
    flat = [entry for row in rows for entry in row]
    if is_symbolic(*flat):
        ca = _casadi()
        return ca.vertcat(*[ca.horzcat(*row) for row in rows])
    return np.array(rows, dtype=float)


def column(entries):
    """Build a vector from a list of scalars."""
    if is_symbolic(*entries):
        return _casadi().vertcat(*entries)
    return np.array(entries, dtype=float)


def matmul(a, b):
    """Matrix product ``a @ b``."""
    if is_symbolic(a, b):
        return _casadi().mtimes(a, b)
    return np.asarray(a) @ np.asarray(b)


def transpose(a):
    """Transpose of a matrix."""
    if is_symbolic(a):
        return a.T
    return np.asarray(a).T


def cos(a):
    """Elementwise cosine."""
    return _casadi().cos(a) if is_symbolic(a) else np.cos(a)


def sin(a):
    """Elementwise sine."""
    return _casadi().sin(a) if is_symbolic(a) else np.sin(a)


def diag(v):
    """Diagonal matrix from a vector (length 3 in the assembly)."""
    if is_symbolic(v):
        return _casadi().diag(v)
    return np.diag(np.asarray(v, dtype=float))


def block(blocks):
    """Assemble a block matrix from a nested list of equally-shaped-by-row blocks."""
    flat = [b for row in blocks for b in row]
    if is_symbolic(*flat):
        return _casadi().blockcat(blocks)
    return np.block([[np.asarray(b) for b in row] for row in blocks])


def zeros(n: int, m: int, like=None):
    """An ``n × m`` zero matrix of ``like``'s type (SX, MX, a CasADi DM constant, or NumPy)."""
    if like is not None and is_symbolic(like):
        ca = _casadi()
        if isinstance(like, ca.SX):
            return ca.SX.zeros(n, m)
        return ca.MX.zeros(n, m) if isinstance(like, ca.MX) else ca.DM.zeros(n, m)
    return np.zeros((n, m))


def eye(n: int):
    """The ``n × n`` identity (numeric; it mixes freely with CasADi matrices)."""
    return np.eye(n)


def outer(u, v):
    """Outer product ``u vᵀ`` of two vectors."""
    if is_symbolic(u, v):
        return _casadi().mtimes(u, v.T if hasattr(v, "T") else v)
    return np.outer(u, v)


def sqrt(a):
    """Elementwise square root."""
    return _casadi().sqrt(a) if is_symbolic(a) else np.sqrt(a)


def dot(u, v):
    """Inner product of two vectors (a scalar)."""
    if is_symbolic(u, v):
        ca = _casadi()
        return ca.dot(ca.DM(u) if isinstance(u, np.ndarray) else u,
                      ca.DM(v) if isinstance(v, np.ndarray) else v)
    return float(np.dot(u, v))


def quadratic_form(u, W):
    """``uᵀ W u`` for a vector ``u`` and a matrix ``W``."""
    return dot(u, matmul(W, u))


def cross(u, v):
    """Cross product ``u × v`` of two 3-vectors."""
    if is_symbolic(u, v):
        ca = _casadi()
        return ca.cross(ca.DM(u) if isinstance(u, np.ndarray) else u,
                        ca.DM(v) if isinstance(v, np.ndarray) else v)
    return np.cross(u, v)


def solve(A, b):
    """``A⁻¹ b`` for a square matrix ``A`` and a vector ``b`` (no explicit inverse)."""
    if is_symbolic(A, b):
        ca = _casadi()
        return ca.solve(A, ca.DM(b) if isinstance(b, np.ndarray) else b)
    return np.linalg.solve(np.asarray(A), np.asarray(b))



def atan2(y, x):
    """Elementwise ``atan2(y, x)`` [rad]."""
    return _casadi().atan2(y, x) if is_symbolic(y, x) else np.arctan2(y, x)


# --- added for the mount characteristics (mountopt.model.curves) ---------------------------------
def where(condition, if_true, if_false):
    """Elementwise ``if_true`` where ``condition`` holds, else ``if_false``.

    NumPy: :func:`numpy.where`. CasADi: ``if_else``, whose derivative is the derivative of the
    branch taken, so a piecewise function keeps exact derivatives.
    """
    if is_symbolic(condition, if_true, if_false):
        return _casadi().if_else(condition, if_true, if_false)
    return np.where(condition, if_true, if_false)


def lookup(value, breaks, columns):
    """The entries of ``columns`` for the interval of ``value`` among ``breaks``.

    With ``n`` increasing ``breaks``, interval ``j`` (``0 ≤ j ≤ n``) is the number of breaks
    ``≤ value``; each column has ``n + 1`` entries, one per interval.

    Parameters
    ----------
    value : float, array or casadi expression
    breaks : (n,) array
    columns : sequence of (n + 1,) arrays

    Returns
    -------
    list
        One selected entry (or array of entries) per column. NumPy: a binary search; CasADi: a
        chain of ``if_else``, so a function built from the entries has exact derivatives.
    """
    if is_symbolic(value):
        ca = _casadi()
        selected = []
        for column in columns:
            entry = ca.DM(float(column[-1]))
            for k in range(len(breaks) - 1, -1, -1):
                entry = ca.if_else(value < float(breaks[k]), float(column[k]), entry)
            selected.append(entry)
        return selected
    index = np.searchsorted(breaks, value, side="right")
    return [np.asarray(column)[index] for column in columns]


def absolute(a):
    """Elementwise ``|a|``."""
    return _casadi().fabs(a) if is_symbolic(a) else np.abs(a)
