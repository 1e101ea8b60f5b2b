"""Inner maximisation over the tolerance box: the best samples refined by bounded
quasi-Newton steps with exact gradients (L-BFGS-B, ``jac`` from :mod:`.derivatives`)."""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize

__all__ = ["refine"]


def refine(evaluate, points: np.ndarray, values: np.ndarray, lo: np.ndarray, hi: np.ndarray,
           starts: int, sign: float, maxiter: int = 40) -> tuple:
    """Extreme of every column of a quantity over the box ``[lo, hi]``, attained.

    Parameters
    ----------
    evaluate : callable
        ``evaluate(point) -> (values (m,), gradients (m, P))``: the quantity's ``m`` columns and
        their exact gradients at one box point.
    points : (S, P) array
        Samples of the box; ``values`` ``(S, m)`` the quantity at them.
    lo, hi : (P,) arrays
    starts : int
        L-BFGS-B runs per column, from the best samples of that column.
    sign : float
        ``1``: minimum, ``-1``: maximum.

    Returns
    -------
    best : (m,) array
        The extreme found for each column (at least as extreme as every sample).
    where : (m, P) array
        The box point of each.
    """
    free = hi > lo
    order = np.argsort(sign * values, axis=0)
    best = sign * values[order[0], np.arange(values.shape[1])]
    where = points[order[0]].copy()
    if not free.any():
        return sign * best, where
    for i in range(values.shape[1]):
        for start in points[order[:starts, i]]:
            def f(z, start=start, i=i):
                p = start.copy()
                p[free] = z
                v, g = evaluate(p)
                return sign * float(v[i]), sign * g[i][free]
            res = minimize(f, start[free], jac=True, method="L-BFGS-B",
                           bounds=list(zip(lo[free], hi[free])), options={"maxiter": maxiter})
            if np.isfinite(res.fun) and res.fun < best[i]:
                best[i] = res.fun
                where[i] = start
                where[i][free] = np.clip(res.x, lo[free], hi[free])
    return sign * best, where
