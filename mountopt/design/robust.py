"""Robust design over production rate scatter: the box and its scenarios, below the solvers.

``[optimize] robust`` (docs/robust-design.md) asks that every constraint hold for **every**
mount rate in the tolerance box ``k₀ (1 + lower) ≤ k ≤ k₀ (1 + upper)`` of ``[tolerances]``.
The solvers (``nlp/``, ``convex/``) and the verifier see only this module's plain description:
a :class:`RateBox` of relative rate factors per mount and local axis, and the
:class:`Scenario` s at which each constraint is posed besides the nominal rates:

* a kind whose rows are non-decreasing in every mount rate (:meth:`ConstraintKind.rate_sides`:
  the sorted frequencies and the TRA's Rayleigh frequency, by Courant–Fischer) is posed
  **exactly** at the two vertices: its lower bounds at ``k_lo``, its upper bounds at ``k_hi``;
* every other kind (energy shares, the TRA residual, deflections, …) is posed at the exchange
  scenarios: the worst box points found so far (``mountopt.robust.optimize``).

The box is built from ``[tolerances]`` by the layer above (``solve_api``/``robust``), which
owns that section.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..model import backend as bk
from .kinds import kind_of

__all__ = ["ROBUST_TOLERANCES", "RobustSettings", "RateBox", "Scenario", "RobustDesign",
           "with_rates", "scaled_fields", "scenarios"]

ROBUST_TOLERANCES = ("rates",)
"""The tolerances of ``[tolerances]`` a robust design can be asked to hold over."""


@dataclass(frozen=True)
class RobustSettings:
    """What ``[optimize] robust`` asks for (docs/optimize.md).

    Attributes
    ----------
    tolerances : tuple of str
        Which tolerances of ``[tolerances]`` the design must hold over (:data:`ROBUST_TOLERANCES`).
    max_exchanges : int
        Most worst-case points the exchange method adds (0: vertices only).
    search_samples : int
        Random box points of each worst-case search (besides the vertices and corners).
    reliability_samples : int
        Monte Carlo samples of the reliability of the nominal and the robust optimum.
    corner_limit : int
        Every corner of the box is searched and checked when there are at most this many
        (2ⁿ for n scattered rates), else only the two vertices and the samples.
    """

    tolerances: tuple = ("rates",)
    max_exchanges: int = 4
    search_samples: int = 256
    reliability_samples: int = 100_000
    corner_limit: int = 1024


@dataclass(frozen=True, eq=False)  # arrays: compared and hashed by identity
class RateBox:
    """Relative rate factors of every mount's local axes: ``k = k₀ (1 + f)``, ``lower ≤ f ≤ upper``.

    Attributes
    ----------
    lower, upper : (n_mounts, 3) arrays [-]
        ``-1 < lower ≤ 0 ≤ upper``, in the vehicle's mount order, local axes u, v, w.
    """

    lower: np.ndarray
    upper: np.ndarray

    def __post_init__(self):
        lo, hi = np.array(self.lower, dtype=float), np.array(self.upper, dtype=float)
        if lo.shape != hi.shape or lo.ndim != 2 or lo.shape[1] != 3:
            raise ValueError(f"rate box: lower and upper must be (n, 3); got {lo.shape}, "
                             f"{hi.shape}")
        if np.any(lo <= -1.0) or np.any(lo > 0.0) or np.any(hi < 0.0):
            raise ValueError("rate box: expected -1 < lower ≤ 0 ≤ upper")
        lo.setflags(write=False)
        hi.setflags(write=False)
        object.__setattr__(self, "lower", lo)
        object.__setattr__(self, "upper", hi)

    @property
    def empty(self) -> bool:
        """True when no rate scatters."""
        return not (np.any(self.lower != 0.0) or np.any(self.upper != 0.0))

    def scattered(self, vehicle) -> np.ndarray:
        """Flat indices (mount × 3 + axis) of the rates that scatter and are not zero."""
        k = np.array([m.stiffness for m in vehicle.mounts]).ravel()
        return np.flatnonzero((self.upper.ravel() > self.lower.ravel()) & (k != 0.0))

    def corners(self, vehicle, limit: int) -> np.ndarray | None:
        """Every corner of the box over the scattered rates, ``(2ⁿ, n_mounts, 3)``; None when
        ``2ⁿ > limit``. A rate that is zero is left at its nominal factor (it scales nothing)."""
        free = self.scattered(vehicle)
        if 2 ** free.size > limit:
            return None
        bits = (np.arange(2 ** free.size)[:, None] >> np.arange(free.size)) & 1
        out = np.zeros((bits.shape[0], self.lower.size))
        out[:, free] = np.where(bits == 1, self.upper.ravel()[free], self.lower.ravel()[free])
        return out.reshape(-1, *self.lower.shape)

    def samples(self, count: int, seed: int) -> np.ndarray:
        """``count`` uniform points of the box, ``(count, n_mounts, 3)``."""
        rng = np.random.default_rng(seed)
        return self.lower + (self.upper - self.lower) * rng.random((count, *self.lower.shape))


@dataclass(frozen=True, eq=False)
class Scenario:
    """Rate factors at which some constraints are posed besides the nominal rates.

    Attributes
    ----------
    name : str
        ``"k_lo"``, ``"k_hi"`` or ``"worst #j"``; suffixes the rows' labels.
    factor : (n_mounts, 3) array [-]
    constraints : tuple of (int, constraint)
        The constraints posed there, each with its index in the problem (its title): for a
        vertex, one side of each monotone constraint.
    """

    name: str
    factor: np.ndarray
    constraints: tuple


@dataclass(frozen=True, eq=False)  # holds arrays: compared and hashed by identity
class RobustDesign:
    """The robust part of a :class:`~mountopt.design.spec.DesignProblem`.

    Attributes
    ----------
    settings : RobustSettings
    box : RateBox or None
        None until the layer that reads ``[tolerances]`` fills it; the solvers pose nothing
        robust without it.
    points : tuple of (n_mounts, 3) arrays
        The exchange points found so far: every non-monotone constraint is posed there.
    """

    settings: RobustSettings = dataclasses.field(default_factory=RobustSettings)
    box: RateBox | None = None
    points: tuple = ()


def with_rates(vehicle, factor):
    """The vehicle with every mount's local rates multiplied by ``1 + factor`` (``(n, 3)``)."""
    factor = np.asarray(factor, dtype=float)
    return dataclasses.replace(vehicle, mounts=tuple(
        dataclasses.replace(m, stiffness=m.stiffness * (1.0 + factor[i]))
        for i, m in enumerate(vehicle.mounts)))


def scaled_fields(vehicle, fields: dict, factor) -> dict:
    """Design field values (NumPy or CasADi) with every mount stiffness field × ``1 + factor``."""
    factor = np.asarray(factor, dtype=float)
    out = dict(fields)
    for i, m in enumerate(vehicle.mounts):
        key = f"mounts[{m.name}].stiffness"
        if key in out:
            value = out[key]
            out[key] = bk.column([value[a] * float(1.0 + factor[i, a]) for a in range(3)])
    return out


def scenarios(problem) -> list:
    """Every :class:`Scenario` of a robust design problem (empty when it is not robust).

    The monotone constraints' lower sides at ``k_lo`` and upper sides at ``k_hi`` (exact over
    the box, docs/robust-design.md); the other constraints at each exchange point.
    """
    robust = getattr(problem, "robust", None)
    if robust is None or robust.box is None or robust.box.empty:
        return []
    low, high, other = [], [], []
    for i, c in enumerate(problem.constraints):
        sides = kind_of(c).rate_sides(c)
        if sides is None:
            other.append((i, c))
            continue
        if sides[0] is not None:
            low.append((i, sides[0]))
        if sides[1] is not None:
            high.append((i, sides[1]))
    out = [Scenario("k_lo", robust.box.lower, tuple(low)),
           Scenario("k_hi", robust.box.upper, tuple(high))]
    out += [Scenario(f"worst #{j + 1}", np.asarray(p, dtype=float), tuple(other))
            for j, p in enumerate(robust.points) if other]
    return [s for s in out if s.constraints]
