"""What the target frequencies pin down: uncertainty of each parameter from the measurement accuracy.

At the identified point, with ``J = ∂r/∂s`` the exact Jacobian of the residuals (weighted,
relative, in units of the measurement accuracy ``a``: ``r_i = w_i e_i / a``, see
:mod:`mountopt.identify.nlp`) with respect to the scaled parameters ``s``:

* each free parameter is measured *relative to its own value*: ``q_j = Δp_j / ref_j`` with
  ``ref_j = max(|p_j|, 0.1 · max(|lower_j|, |upper_j|))`` (the floor keeps a coordinate near
  the origin, such as a centre of gravity at ``y = 0``, from being measured against zero);
  ``J_q = J · diag(ref_j / (upper_j − lower_j))`` is the *scaled Jacobian*;
* every target frequency carries an independent relative error of standard deviation ``a``
  (``identify.frequency_accuracy_percent``; ``a / w`` for a target of weight ``w``), so the
  residuals ``r_a = J_q q`` are in units of one standard deviation. The bounds are a uniform
  prior (standard deviation ``span / √12``), which keeps a direction the data do not see at
  the spread the bounds allow instead of infinity. The linearised posterior covariance is
  ``cov(q) = (J_qᵀ J_q + P)⁻¹``, ``P = diag(12 ref_j² / span_j²)``; the **standard deviation**
  of parameter j is ``√cov_jj`` of its reference value (also given from the data alone,
  ``std_data``: infinite when the parameter touches the null space of ``J_q``, singular values
  at or below :data:`NULL` σ_max);
* **verdict**: *determined* when that standard deviation is at most
  ``identify.determined_percent`` (1 % by default) of the value, *not determined* otherwise;
  *fixed by the bounds* when the bounds alone (their prior) already meet the threshold; *at
  bound* when the parameter rests on a bound (scaled distance < :data:`AT_BOUND`): the bound
  holds it, not the data, and its column leaves the analysis;
* **undetermined directions**: from the SVD ``J_q = U Σ Vᵀ``, the right singular vectors along
  which the data alone leave a standard deviation ``1 / σ_k`` above the threshold (the null
  space included). Each is named by its members, e.g. "front
  suspension.y +1, rear suspension.y −0.98": moving the parameters so leaves every frequency
  unchanged to first order, within the accuracy. For a direction of two members, the
  orthogonal combination (their weighted sum) is reported with its own standard deviation.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["ParameterIdentifiability", "Direction", "Identifiability", "identifiability",
           "NULL", "AT_BOUND", "MEMBER", "REFERENCE_FLOOR"]

NULL = 1e-9
"""σ_k / σ_max of the scaled Jacobian at or below which a direction is null (infinite std).

The eigenvalue derivatives are exact to round-off (about 1e-12 relative here), so a singular
value 1e-9 of the largest is one that the data cannot distinguish from zero.
"""

AT_BOUND = 1e-4
"""Scaled distance to a bound below which a parameter counts as resting on it."""

MEMBER = 0.2
"""A parameter takes part in a direction when its coefficient is at least this share of the
largest coefficient of the direction (both in relative parameter changes)."""

REFERENCE_FLOOR = 0.1
"""Share of the larger bound magnitude below which a value is not used as its own reference."""


@dataclass(frozen=True)
class ParameterIdentifiability:
    """Identifiability of one parameter.

    Attributes
    ----------
    name : str
    reference : float [engineer's unit]
        The value the uncertainty is relative to: ``max(|value|, 0.1 max(|lower|, |upper|))``.
    std : float [engineer's unit]
        Standard deviation of the estimate for the stated measurement accuracy (inf along a
        null direction; 0 at a bound, where the bound holds it).
    std_percent : float [%]
        ``100 std / reference``.
    std_data_percent : float [%]
        The same from the targets alone, without the bounds' prior (inf along a null
        direction).
    at_bound : bool
    verdict : str
        ``"determined"``, ``"fixed by the bounds"``, ``"not determined"`` or ``"at bound"``.
    """

    name: str
    reference: float
    std: float
    std_percent: float
    std_data_percent: float
    at_bound: bool
    verdict: str


@dataclass(frozen=True)
class Direction:
    """A combination of relative parameter changes that the targets do not fix.

    Attributes
    ----------
    std_percent : float [%]
        Standard deviation along the (unit) direction from the targets alone, ``100 / σ_k``
        (inf: null space, no frequency changes along it).
    coefficients : dict
        Member parameter name → coefficient of its relative change, the largest one +1.
    fixed : dict or None
        For a two-member direction: the orthogonal combination of the two (their weighted
        sum), name → coefficient, largest +1; None otherwise.
    fixed_std_percent : float or None [%]
        Standard deviation of that combination (as written, largest coefficient 1), with the
        bounds' prior.
    threshold_percent : float [%]
        The verdict's threshold, to say whether that combination is fixed.
    """

    std_percent: float
    coefficients: dict
    fixed: dict | None = None
    fixed_std_percent: float | None = None
    threshold_percent: float = 1.0

    def describe(self) -> str:
        """One line: which combination is not fixed (and, for two members, which one is)."""
        move = ", ".join(f"{name} {c:+.2f}" for name, c in self.coefficients.items())
        std = "null space" if not np.isfinite(self.std_percent) else \
            f"std {self.std_percent:.3g} %"
        text = f"not fixed ({std}): relative changes {move}"
        if self.fixed is not None:
            names = list(self.fixed)
            verb = ("is fixed" if self.fixed_std_percent <= self.threshold_percent
                    else "is not fixed either")
            combination = " + ".join(f"{c:.2f}·{n}" for n, c in self.fixed.items()) \
                .replace("+ -", "- ")
            text += (f"; {combination} {verb} (std {self.fixed_std_percent:.3g} %), "
                     f"the difference of {names[0]} and {names[1]} is not")
        return text


@dataclass(frozen=True)
class Identifiability:
    """Uncertainties, verdicts and undetermined directions at the identified point.

    Attributes
    ----------
    accuracy_percent : float [%]
        The stated measurement accuracy of each target frequency (one standard deviation).
    determined_percent : float [%]
        The verdict's threshold.
    singular_values : (k,) array [-]
        Of the scaled Jacobian ``J_q`` (residuals in accuracy units per relative change),
        descending; a direction with ``σ < 100 / determined_percent`` is not fixed (unit
        weights).
    condition : float
        σ_max / σ_min (inf when rank deficient).
    rank : int
        Number of singular values above :data:`NULL` σ_max.
    free : tuple of str
        The parameters not resting on a bound.
    parameters : tuple of ParameterIdentifiability
    directions : tuple of Direction
        The combinations the data do not fix, in the order of the singular values (the best
        fixed first, the null space last).
    """

    accuracy_percent: float
    determined_percent: float
    singular_values: np.ndarray
    condition: float
    rank: int
    free: tuple
    parameters: tuple
    directions: tuple

    def verdict(self, name: str) -> str:
        """Verdict of the parameter called ``name``."""
        for p in self.parameters:
            if p.name == name:
                return p.verdict
        raise KeyError(f"no parameter {name!r}")

    def names(self, verdict: str) -> list:
        """Names of the parameters with this verdict, in order."""
        return [p.name for p in self.parameters if p.verdict == verdict]


def _reference(p, value_si: float) -> float:
    """``max(|value|, 0.1 max(|lower|, |upper|))`` [SI]."""
    return max(abs(value_si), REFERENCE_FLOOR * max(abs(p.lower), abs(p.upper)))


def identifiability(jacobian: np.ndarray, scaled: np.ndarray, parameters,
                    accuracy_percent: float,
                    determined_percent: float) -> Identifiability:
    """Uncertainty, verdict and undetermined directions of the parameters at a point.

    Parameters
    ----------
    jacobian : (m, n) array
        ``∂r/∂s``: residuals in units of the accuracy (``r_i = w_i e_i / a``, weights folded in)
        w.r.t. the scaled parameters.
    scaled : (n,) array
        The point, in scaled parameters.
    parameters : sequence of Parameter
        For names, bounds and units.
    accuracy_percent : float [%]
        One standard deviation of each target frequency's relative error.
    determined_percent : float [%]
        Threshold of the verdict *determined*.
    """
    scaled = np.asarray(scaled, dtype=float)
    n_all = len(parameters)
    values = np.array([p.from_scaled(s) for p, s in zip(parameters, scaled, strict=True)])
    refs = np.array([_reference(p, v) for p, v in zip(parameters, values, strict=True)])
    at_bound = (scaled < AT_BOUND) | (scaled > 1.0 - AT_BOUND)
    free = np.flatnonzero(~at_bound)
    spans = np.array([p.upper - p.lower for p in parameters])
    # ∂r/∂q with q = Δp / ref: the scaled Jacobian over the free parameters.
    Jq = np.asarray(jacobian, dtype=float)[:, free] * (refs[free] / spans[free])[None, :]
    threshold = determined_percent / 100.0
    n = free.size
    std_rel = np.zeros(n_all)
    std_data = np.zeros(n_all)
    prior_rel = np.zeros(n_all)
    sigma = np.zeros(0)
    directions = []
    if n:
        # Posterior covariance with the bounds as a uniform prior (std = span / √12).
        prior = (spans[free] / np.sqrt(12.0)) / refs[free]
        prior_rel[free] = prior
        cov = np.linalg.inv(Jq.T @ Jq + np.diag(prior ** -2.0))
        cov = 0.5 * (cov + cov.T)
        std_rel[free] = np.sqrt(np.maximum(np.diag(cov), 0.0))
        # The data alone: SVD of the scaled Jacobian, null directions give an infinite std.
        U, sigma, Vt = np.linalg.svd(Jq, full_matrices=True)
        V = Vt.T
        full = np.zeros(n)
        full[: sigma.size] = sigma
        s_max = max(float(full.max()), 1e-300)
        finite = full > NULL * s_max
        null = V[:, ~finite]
        touches_null = np.any(np.abs(null) > 1e-8, axis=1)
        spread = np.sum((V[:, finite] / full[finite][None, :]) ** 2, axis=1)
        std_data[free] = np.where(touches_null, np.inf, np.sqrt(spread))
        names = [parameters[j].name for j in free]
        for k in range(n):
            if finite[k] and full[k] * threshold >= 1.0:
                continue
            std = 1.0 / full[k] if finite[k] else np.inf
            directions.append(_direction(std, V[:, k], names, cov, threshold))
    rows = []
    for j, p in enumerate(parameters):
        percent = 100.0 * float(std_rel[j])
        data_percent = 100.0 * float(std_data[j])
        if at_bound[j]:
            verdict = "at bound"
        elif percent > determined_percent:
            verdict = "not determined"
        elif 100.0 * float(prior_rel[j]) <= determined_percent:
            verdict = "fixed by the bounds"
        else:
            verdict = "determined"
        unit = abs(p.scale)
        rows.append(ParameterIdentifiability(
            name=p.name, reference=float(refs[j] / unit), std=float(std_rel[j] * refs[j] / unit),
            std_percent=percent, std_data_percent=data_percent, at_bound=bool(at_bound[j]),
            verdict=verdict))
    full = np.zeros(n)
    full[: sigma.size] = sigma
    s_max = float(full.max()) if n else 0.0
    condition = float(s_max / full.min()) if n and full.min() > 0.0 else float("inf")
    return Identifiability(
        accuracy_percent=float(accuracy_percent),
        determined_percent=float(determined_percent),
        singular_values=sigma,
        condition=condition,
        rank=int(np.sum(full > NULL * s_max)) if s_max > 0 else 0,
        free=tuple(parameters[j].name for j in free),
        parameters=tuple(rows),
        directions=tuple(directions),
    )


def _leading(vector: np.ndarray) -> int:
    """Index of the largest |entry|, the first one on a tie (round-off aside)."""
    size = np.abs(vector)
    return int(np.flatnonzero(size >= (1.0 - 1e-9) * size.max())[0])


def _direction(std: float, vector: np.ndarray, names: list, cov: np.ndarray,
               threshold: float) -> Direction:
    """Name a unit direction of relative changes by its members."""
    v = vector / vector[_leading(vector)]
    members = [i for i in np.argsort(-np.round(np.abs(v), 9), kind="stable")
               if abs(v[i]) >= MEMBER]
    coefficients = {names[i]: float(v[i]) for i in members}
    fixed = fixed_std = None
    if len(members) == 2:
        a, b = members
        u = np.zeros_like(vector)
        u[a], u[b] = v[b], -v[a]  # orthogonal to the direction within the pair's plane
        u = u / np.linalg.norm(u)
        fixed_std = float(np.sqrt(max(u @ cov @ u, 0.0)))
        scale = u[_leading(u)]
        fixed = {names[i]: float(u[i] / scale) for i in (a, b)}
        fixed_std = 100.0 * fixed_std / abs(scale)
    return Direction(std_percent=100.0 * std, coefficients=coefficients, fixed=fixed,
                     fixed_std_percent=fixed_std, threshold_percent=100.0 * threshold)
