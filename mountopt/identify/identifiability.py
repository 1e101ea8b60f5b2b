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

Parameters resting on a bound (scaled distance < 10⁻⁴) are held by the bound, not by the
data: their columns are left out of the SVD and their verdict is ``"at bound"``. For the others,
with the standard deviation counted over the visible directions (``std_visible``, as a fraction
of the bound range) and the weak share: ``"determined"`` when both are ≤ 0.05, ``"weak"`` when
both are ≤ 0.5, else ``"not determined"`` (mostly invisible, or a 1 % error in the frequencies
moves it across half its plausible range).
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

AT_BOUND = 1e-4
"""Scaled distance to a bound below which a parameter counts as resting on it."""


@dataclass(frozen=True)
class ParameterIdentifiability:
    """Identifiability of one parameter.

    Attributes
    ----------
    name : str
    std : float [engineer's unit]
        Standard deviation for 1 % frequency errors (inf when the parameter has a component
        along a direction the data cannot see at all).
    std_visible : float [engineer's unit]
        The same, counting only the visible directions (σ_k ≥ 10⁻³ σ_max).
    std_fraction_of_range : float [-]
        ``std_visible`` as a fraction of the bound range.
    weak_share : float [-]
    at_bound : bool
    verdict : str
    """

    name: str
    std: float
    std_visible: float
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
    directions : (n_free, n_free) array
        V: combinations of the free parameters, one per column, in order of
        ``singular_values``.
    free : tuple of str
        The parameters not resting on a bound (the columns of the SVD).
    parameters : tuple of ParameterIdentifiability
    """

    singular_values: np.ndarray
    condition: float
    rank: int
    directions: np.ndarray
    free: tuple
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
    scaled = np.asarray(scaled, dtype=float)
    at_bound = (scaled < AT_BOUND) | (scaled > 1.0 - AT_BOUND)
    # A parameter resting on a bound is held by the bound, not by the data: leave its column
    # out, so that the directions the data must pin down are those of the free parameters.
    J = np.asarray(jacobian, dtype=float)[:, ~at_bound]
    free = np.flatnonzero(~at_bound)
    n = J.shape[1]
    std_scaled_full = np.zeros(len(parameters))
    std_scaled_visible = np.zeros(len(parameters))
    weak_share = np.zeros(len(parameters))
    sigma, V = np.zeros(0), np.zeros((n, 0))
    if n:
        U, sigma, Vt = np.linalg.svd(J, full_matrices=True)
        V = Vt.T
        s_max = float(sigma[0]) if sigma.size else 0.0
        full = np.zeros(n)
        full[: sigma.size] = sigma
        # Round-off level (or beyond the number of residuals): unbounded standard deviation.
        finite = full > max(s_max, 1e-300) * 1e-12
        visible = full >= _INVISIBLE * max(s_max, 1e-300)
        w = np.asarray(weights, dtype=float)

        def spread(mask):
            k = int(np.sum(mask))
            UtW = U[:, :k].T * w[None, :]
            VD = V[:, :k] / full[:k][None, :]
            return NOISE * np.sqrt(np.maximum(np.einsum("pi,ij,pj->p", VD, UtW @ UtW.T, VD),
                                              0.0))

        unbounded = np.any(np.abs(V[:, ~finite]) > 1e-8, axis=1)
        std_scaled_full[free] = np.where(unbounded, np.inf, spread(finite))
        std_scaled_visible[free] = spread(visible)
        weak_share[free] = np.sum(V[:, ~visible] ** 2, axis=1)
    rows = []
    for j, p in enumerate(parameters):
        fraction = float(std_scaled_visible[j])
        if at_bound[j]:
            verdict = "at bound"
        elif weak_share[j] > WEAK or fraction > WEAK:
            verdict = "not determined"
        elif weak_share[j] > DETERMINED or fraction > DETERMINED:
            verdict = "weak"
        else:
            verdict = "determined"
        rows.append(ParameterIdentifiability(
            name=p.name,
            std=float(std_scaled_full[j]) * (p.upper - p.lower) / abs(p.scale),
            std_visible=fraction * (p.upper - p.lower) / abs(p.scale),
            std_fraction_of_range=fraction,
            weak_share=float(weak_share[j]),
            at_bound=bool(at_bound[j]),
            verdict=verdict,
        ))
    full = np.zeros(n)
    full[: sigma.size] = sigma
    s_max = float(full.max()) if n else 0.0
    condition = float(s_max / full.min()) if n and full.min() > 0.0 else float("inf")
    return Identifiability(
        singular_values=sigma,
        condition=condition,
        rank=int(np.sum(full >= _INVISIBLE * s_max)) if s_max > 0 else 0,
        free=tuple(parameters[j].name for j in free),
        directions=V,
        parameters=tuple(rows),
    )
