"""What the target frequencies can pin down: SVD of the weighted residual Jacobian.

With ``J = ∂r/∂s`` the exact Jacobian of the weighted relative residuals with respect to the
scaled parameters (each normalised to its bounds) at the identified point, ``J = U Σ Vᵀ``:

* the **singular values** σ_k say how strongly each parameter combination (column v_k of V)
  moves the frequencies; a σ_k near zero is a combination the data cannot see;
* the **weak share** of parameter p is ``Σ_{k: σ_k < 10⁻³ σ_max} V_pk²`` (0 to 1): how much of
  the parameter lies in those invisible combinations;
* the **1 % standard deviation** of parameter p is the linearised (Cramér–Rao) standard
  deviation of the weighted least-squares estimate when every target frequency carries an
  independent relative error of 1 %: ``cov(s) = 0.01² B Bᵀ`` with ``B = V Σ⁻¹ Uᵀ W`` (W the
  weights); it is given in the engineer's unit and as a fraction of the bound range.

Verdict per parameter, from the 1 % standard deviation as a fraction of the bound range:
``"determined"`` (≤ 0.05), ``"weak"`` (≤ 0.5) or ``"not determined"`` (> 0.5: a 1 % error in
the frequencies moves it across half its plausible range). A parameter held at a bound is
flagged: the bound, not the data, fixes it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ParameterIdentifiability", "Identifiability", "identifiability",
           "DETERMINED", "WEAK"]

DETERMINED = 0.05
"""Largest 1 % standard deviation, as a fraction of the bound range, of a determined parameter."""

WEAK = 0.5
"""Largest one of a weakly determined parameter."""

_INVISIBLE = 1e-3
"""σ_k / σ_max below which a direction counts as invisible in the weak share."""

NOISE = 0.01
"""Relative frequency error [-] the standard deviations are quoted for."""


@dataclass(frozen=True)
class ParameterIdentifiability:
    """Identifiability of one parameter.

    Attributes
    ----------
    name : str
    std : float [engineer's unit]
        Standard deviation for 1 % frequency errors (inf if not determined at all).
    std_fraction_of_range : float [-]
    weak_share : float [-]
    at_bound : bool
    verdict : str
    """

    name: str
    std: float
    std_fraction_of_range: float
    weak_share: float
    at_bound: bool
    verdict: str


@dataclass(frozen=True)
class Identifiability:
    """SVD of the weighted Jacobian and the per-parameter indicators.

    Attributes
    ----------
    singular_values : (k,) array [-]
        Of ``∂r/∂s``, descending.
    condition : float
        σ_max / σ_min (inf when rank deficient).
    rank : int
        Number of σ_k ≥ 10⁻³ σ_max.
    directions : (n, k) array
        V: parameter combinations, one per column, in order of ``singular_values``.
    parameters : tuple of ParameterIdentifiability
    """

    singular_values: np.ndarray
    condition: float
    rank: int
    directions: np.ndarray
    parameters: tuple

    def verdict(self, name: str) -> str:
        """Verdict of the parameter called ``name``."""
        for p in self.parameters:
            if p.name == name:
                return p.verdict
        raise KeyError(f"no parameter {name!r}")


def identifiability(jacobian: np.ndarray, weights: np.ndarray, scaled: np.ndarray,
                    parameters) -> Identifiability:
    """Identifiability of the parameters at a point.

    Parameters
    ----------
    jacobian : (m, n) array
        ``∂r/∂s`` of the weighted residuals w.r.t. the scaled parameters.
    weights : (m,) array
        Weight of each residual (``r_i = w_i e_i``).
    scaled : (n,) array
        The point, in scaled parameters (to flag bounds).
    parameters : sequence of Parameter
        For names, ranges and units.
    """
    J = np.asarray(jacobian, dtype=float)
    m, n = J.shape
    U, sigma, Vt = np.linalg.svd(J, full_matrices=True)
    V = Vt.T
    s_max = float(sigma[0]) if sigma.size else 0.0
    full = np.zeros(n)
    full[: sigma.size] = sigma
    # A direction at round-off level (or beyond the number of residuals) is invisible: any
    # parameter with a component along it has an unbounded standard deviation.
    finite = full > max(s_max, 1e-300) * 1e-12
    k = int(np.sum(finite))
    UtW = U[:, :k].T * np.asarray(weights, dtype=float)[None, :]
    G = UtW @ UtW.T
    VD = V[:, :k] / full[:k][None, :]
    variance = np.einsum("pi,ij,pj->p", VD, G, VD)
    unbounded = np.any(np.abs(V[:, ~finite]) > 1e-8, axis=1)
    std_scaled = np.where(unbounded, np.inf, NOISE * np.sqrt(np.maximum(variance, 0.0)))
    invisible = full < _INVISIBLE * s_max
    weak_share = np.sum(V[:, invisible] ** 2, axis=1)
    rows = []
    for j, p in enumerate(parameters):
        fraction = float(std_scaled[j])
        verdict = ("determined" if fraction <= DETERMINED else
                   "weak" if fraction <= WEAK else "not determined")
        rows.append(ParameterIdentifiability(
            name=p.name,
            std=fraction * (p.upper - p.lower) / abs(p.scale),
            std_fraction_of_range=fraction,
            weak_share=float(weak_share[j]),
            at_bound=bool(scaled[j] < 1e-6 or scaled[j] > 1.0 - 1e-6),
            verdict=verdict,
        ))
    condition = float(s_max / full.min()) if full.min() > 0.0 else float("inf")
    return Identifiability(
        singular_values=sigma,
        condition=condition,
        rank=int(np.sum(full >= _INVISIBLE * s_max)) if s_max > 0 else 0,
        directions=V,
        parameters=tuple(rows),
    )
