"""Robust design over production scatter: the tolerance box and its scenarios, below the solvers.

``[optimize] robust`` (docs/robust-design.md) asks that every constraint hold at **every** point
of the tolerance box of ``[tolerances]`` that ``[optimize.robust] tolerances`` names: mount
rates ``k₀ (1 + lower) ≤ k ≤ k₀ (1 + upper)``, elastic-centre offsets ``|δ| ≤ position`` [m] and
rotations ``|α| ≤ angle`` [rad] about the mount's local axes (``Π' = exp([α]×) Π``: the
convention of :func:`rotation_vectors` and :func:`perturbed`, which every layer uses). The
solvers (``nlp/``, ``convex/``) and the verifier see only this module's plain description: a
:class:`RateBox`, the :class:`Perturbation` of one box point, and the :class:`Scenario` s at
which each constraint is posed besides the nominal point:

* a kind whose rows are non-decreasing in every mount rate (:meth:`ConstraintKind.rate_sides`:
  the sorted frequencies and the TRA's Rayleigh frequency, by Courant–Fischer) is posed at the
  two rate vertices: its lower bounds at ``k_lo``, its upper bounds at ``k_hi`` (nominal
  geometry) — **exact** over the box when no position or angle scatters;
* every other kind (energy shares, the TRA residual, deflections, …), and with position or
  angle scatter every kind, is posed at the exchange scenarios: the worst box points found so
  far (``mountopt.robust.optimize``).

The box is built from ``[tolerances]`` by the layer above (``solve_api``/``robust``), which
owns that section.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..model import backend as bk
from .kinds import kind_of

__all__ = ["ROBUST_TOLERANCES", "ROBUST_SHORTHANDS", "RobustSettings", "RateBox", "Perturbation",
           "Scenario", "RobustDesign", "rotation_vectors", "perturbed", "with_rates",
           "perturbed_fields", "turns", "scenarios"]

ROBUST_TOLERANCES = ("rates", "positions", "angles")
"""The tolerances of ``[tolerances]`` a robust design can be asked to hold over."""

ROBUST_SHORTHANDS = {"rates": ("rates",), "box": ROBUST_TOLERANCES}
"""``[optimize] robust = "…"``: the tolerances each string value names (``"none"``: not robust)."""


@dataclass(frozen=True)
class RobustSettings:
    """What ``[optimize] robust`` asks for (docs/robust-design.md).

    Attributes
    ----------
    tolerances : tuple of str
        Which tolerances of ``[tolerances]`` the design must hold over: a non-empty subset of
        :data:`ROBUST_TOLERANCES`.
    max_exchanges : int
        Most exchange rounds (0: rate vertices only).
    search_samples : int
        Random box points of each worst-case search (besides the vertices and corners).
    reliability_samples : int
        Monte Carlo samples of the reliability of the nominal and the robust optimum.
    corner_limit : int
        Every corner of the rate box is searched and checked when there are at most this many
        (2ⁿ for n scattered rates), else only the two vertices and the samples.
    """

    tolerances: tuple = ("rates",)
    max_exchanges: int = 4
    search_samples: int = 256
    reliability_samples: int = 100_000
    corner_limit: int = 1024


@dataclass(frozen=True, eq=False)  # arrays: compared and hashed by identity
class RateBox:
    """The tolerance box: relative rate factors of every mount's local axes (``k = k₀ (1 + f)``,
    ``lower ≤ f ≤ upper``) and, optionally, ± half-widths of its position and angles.

    Attributes
    ----------
    lower, upper : (n_mounts, 3) arrays [-]
        ``-1 < lower ≤ 0 ≤ upper``, in the vehicle's mount order, local axes u, v, w.
    position : (n_mounts, 3) array [m]
        ``|δ| ≤ position`` per global component of each elastic centre (default 0).
    angle : (n_mounts, 3) array [rad]
        ``|α| ≤ angle`` per rotation about each local axis (default 0).
    """

    lower: np.ndarray
    upper: np.ndarray
    position: np.ndarray | None = None
    angle: np.ndarray | None = None

    def __post_init__(self):
        lo, hi = np.array(self.lower, dtype=float), np.array(self.upper, dtype=float)
        if lo.shape != hi.shape or lo.ndim != 2 or lo.shape[1] != 3:
            raise ValueError(f"rate box: lower and upper must be (n, 3); got {lo.shape}, "
                             f"{hi.shape}")
        if np.any(lo <= -1.0) or np.any(lo > 0.0) or np.any(hi < 0.0):
            raise ValueError("rate box: expected -1 < lower ≤ 0 ≤ upper")
        arrays = {"lower": lo, "upper": hi}
        for name in ("position", "angle"):
            value = getattr(self, name)
            value = np.zeros(lo.shape) if value is None else np.array(value, dtype=float)
            if value.shape != lo.shape or np.any(value < 0.0):
                raise ValueError(f"tolerance box: {name} must be (n, 3) and ≥ 0; got "
                                 f"{value.shape}")
            arrays[name] = value
        for name, value in arrays.items():
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def empty(self) -> bool:
        """True when nothing scatters."""
        return not (np.any(self.lower != 0.0) or np.any(self.upper != 0.0) or self.has_geometry)

    @property
    def has_geometry(self) -> bool:
        """True when a position or an angle scatters (no kind is then exact at the vertices)."""
        return bool(np.any(self.position > 0.0) or np.any(self.angle > 0.0))

    @property
    def scattered_names(self) -> tuple:
        """The tolerances that scatter, of ``("rates", "positions", "angles")``."""
        flags = (bool(np.any(self.lower != 0.0) or np.any(self.upper != 0.0)),
                 bool(np.any(self.position > 0.0)), bool(np.any(self.angle > 0.0)))
        return tuple(n for n, on in zip(("rates", "positions", "angles"), flags) if on)

    def checked_points(self, every_corner: bool) -> str:
        """The box points the verifier checks a robust design at, in words (the solve's
        message and report; docs/robust-design.md)."""
        names = self.scattered_names
        parts = []
        if "rates" in names:
            parts.append("both vertex rate vectors")
            if every_corner:
                parts.append("every corner of the rate box"
                             + (" (nominal positions and angles)" if self.has_geometry else ""))
        parts.append("the exchange points")
        parts.append(f"random samples of the box ({', '.join(names)})")
        if self.has_geometry:
            parts.append("the worst cases of the grounded frequencies, TRA metrics and KED "
                         "purities found by the exact-gradient inner search")
        return ", ".join(parts[:-1]) + " and " + parts[-1]

    @property
    def n_mounts(self) -> int:
        return self.lower.shape[0]

    def scattered(self, vehicle) -> np.ndarray:
        """Flat indices (mount × 3 + axis) of the rates that scatter and are not zero."""
        k = np.array([m.stiffness for m in vehicle.mounts]).ravel()
        return np.flatnonzero((self.upper.ravel() > self.lower.ravel()) & (k != 0.0))

    def bounds(self) -> tuple:
        """``(lo, hi)`` of the flat parameters of :attr:`Perturbation.flat` (per mount: three
        rate factors, three offsets [m], three angles [rad])."""
        lo = np.concatenate([self.lower, -self.position, -self.angle], axis=1).ravel()
        hi = np.concatenate([self.upper, self.position, self.angle], axis=1).ravel()
        return lo, hi

    def free(self, vehicle) -> np.ndarray:
        """Flat indices (:meth:`bounds` order) of every parameter that scatters (a zero rate
        does not: it scales nothing)."""
        lo, hi = self.bounds()
        k = np.array([m.stiffness for m in vehicle.mounts], dtype=float)
        moves = np.concatenate([k != 0.0, np.ones(k.shape, bool), np.ones(k.shape, bool)],
                               axis=1).ravel()
        return np.flatnonzero((hi > lo) & moves)

    def corners(self, vehicle, limit: int) -> np.ndarray | None:
        """Every corner of the box over the scattered rates, ``(2ⁿ, n_mounts, 3)``; None when
        ``2ⁿ > limit``. A rate that is zero is left at its nominal factor (it scales nothing).
        (Rate factors only: positions and angles at nominal.)"""
        free = self.scattered(vehicle)
        if 2 ** free.size > limit:
            return None
        bits = (np.arange(2 ** free.size)[:, None] >> np.arange(free.size)) & 1
        out = np.zeros((bits.shape[0], self.lower.size))
        out[:, free] = np.where(bits == 1, self.upper.ravel()[free], self.lower.ravel()[free])
        return out.reshape(-1, *self.lower.shape)

    def samples(self, count: int, seed: int) -> np.ndarray:
        """``count`` uniform rate factors of the box, ``(count, n_mounts, 3)``."""
        rng = np.random.default_rng(seed)
        return self.lower + (self.upper - self.lower) * rng.random((count, *self.lower.shape))

    def point_samples(self, count: int, seed: int) -> list:
        """``count`` uniform :class:`Perturbation` s of the whole box (rates, positions, angles).

        The rate factors are drawn first, as :meth:`samples` draws them (so a box without
        geometry gives the same points), then the offsets and the angles."""
        rng = np.random.default_rng(seed)
        shape = (count, *self.lower.shape)
        rates = self.lower + (self.upper - self.lower) * rng.random(shape)
        if not self.has_geometry:
            return [Perturbation(r) for r in rates]
        offsets = self.position * (2.0 * rng.random(shape) - 1.0)
        angles = self.angle * (2.0 * rng.random(shape) - 1.0)
        return [Perturbation(*p) for p in zip(rates, offsets, angles)]


@dataclass(frozen=True, eq=False)  # arrays: compared and hashed by identity
class Perturbation:
    """One point of the tolerance box: every mount's rate factors, offset and angles.

    Attributes
    ----------
    rate : (n_mounts, 3) array [-]
        ``k = k₀ (1 + rate)`` per local axis.
    position : (n_mounts, 3) array [m] or None
        Offset of each elastic centre (global components); None: 0.
    angle : (n_mounts, 3) array [rad] or None
        Rotation vector about each mount's local axes, ``Π' = exp([α]×) Π``; None: 0.
    """

    rate: np.ndarray
    position: np.ndarray | None = None
    angle: np.ndarray | None = None

    def __post_init__(self):
        rate = np.array(self.rate, dtype=float)
        object.__setattr__(self, "rate", rate)
        for name in ("position", "angle"):
            value = getattr(self, name)
            value = np.zeros(rate.shape) if value is None else np.array(value, dtype=float)
            object.__setattr__(self, name, value)

    @property
    def flat(self) -> np.ndarray:
        """Per mount: three rate factors, three offsets [m], three angles [rad] (the order of
        :meth:`mountopt.robust.Tolerances.lower`)."""
        return np.concatenate([self.rate, self.position, self.angle], axis=1).ravel()

    @classmethod
    def from_flat(cls, u) -> "Perturbation":
        """The point of a flat parameter vector (:attr:`flat`)."""
        u = np.asarray(u, dtype=float).reshape(-1, 9)
        return cls(u[:, 0:3], u[:, 3:6], u[:, 6:9])

    @property
    def has_geometry(self) -> bool:
        return bool(np.any(self.position != 0.0) or np.any(self.angle != 0.0))

    def to_dict(self) -> dict:
        return {"rate_factor": self.rate.tolist(), "position_offset_m": self.position.tolist(),
                "angle_rad": self.angle.tolist()}


def as_perturbation(p) -> Perturbation:
    """A :class:`Perturbation`, or the rate factors ``(n, 3)`` of one."""
    return p if isinstance(p, Perturbation) else Perturbation(p)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A box point at which some constraints are posed besides the nominal point.

    Attributes
    ----------
    name : str
        ``"k_lo"``, ``"k_hi"`` or ``"worst #j"``; suffixes the rows' labels.
    point : Perturbation
    constraints : tuple of (int, constraint)
        The constraints posed there, each with its index in the problem (its title): for a
        vertex, one side of each monotone constraint.
    """

    name: str
    point: Perturbation
    constraints: tuple

    @property
    def factor(self) -> np.ndarray:
        """The rate factors ``(n_mounts, 3)`` of the point."""
        return self.point.rate


@dataclass(frozen=True, eq=False)  # holds arrays: compared and hashed by identity
class RobustDesign:
    """The robust part of a :class:`~mountopt.design.spec.DesignProblem`.

    Attributes
    ----------
    settings : RobustSettings
    box : RateBox or None
        None until the layer that reads ``[tolerances]`` fills it; the solvers pose nothing
        robust without it.
    points : tuple of Perturbation
        The exchange points found so far: every non-monotone constraint is posed there (every
        constraint when the box scatters positions or angles).
    """

    settings: RobustSettings = dataclasses.field(default_factory=RobustSettings)
    box: RateBox | None = None
    points: tuple = ()


def rotation_vectors(alpha: np.ndarray) -> np.ndarray:
    """``exp([α]×)`` for one rotation vector [rad] or a stack, shape ``(..., 3, 3)`` (Rodrigues).

    The turn of a mount about its own local axes, ``Π' = exp([α]×) Π`` (docs/robust.md): the
    one definition of every layer (the NLP's scenario turns, the box checks, the batched
    Monte Carlo, the tolerance analysis)."""
    alpha = np.asarray(alpha, dtype=float)
    theta = np.linalg.norm(alpha, axis=-1)[..., None, None]
    x, y, z = alpha[..., 0], alpha[..., 1], alpha[..., 2]
    zero = np.zeros_like(x)
    S = np.stack([np.stack([zero, -z, y], -1), np.stack([z, zero, -x], -1),
                  np.stack([-y, x, zero], -1)], -2)
    small = theta < 1e-8
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - theta**2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - theta**2 / 24.0, (1.0 - np.cos(safe)) / safe**2)
    return np.eye(3) + a * S + b * (S @ S)


def turns(vehicle, point) -> dict:
    """Mount name → ``exp([α]×)`` of every mount the point rotates."""
    point = as_perturbation(point)
    return {m.name: rotation_vectors(point.angle[i]) for i, m in enumerate(vehicle.mounts)
            if np.any(point.angle[i] != 0.0)}


def perturbed(vehicle, point, orient: bool = True):
    """The numeric vehicle at a box point: rates × ``1 + rate``, positions + δ and, with
    ``orient``, Π ← ``exp([α]×) Π`` (:func:`mountopt.robust.certificate.perturbed_vehicle`
    delegates here).

    ``orient=False`` leaves every Π alone (and so a mount's Euler angles, which may be design
    variables): the symbolic assembly then applies :func:`turns` itself.
    """
    point = as_perturbation(point)
    rotate = turns(vehicle, point) if orient else {}
    mounts = []
    for i, m in enumerate(vehicle.mounts):
        changes = {"stiffness": m.stiffness * (1.0 + point.rate[i])}
        if np.any(point.position[i] != 0.0):
            changes["position"] = m.position + point.position[i]
        if m.name in rotate:
            changes.update(rotation=rotate[m.name] @ m.rotation, euler_angles=None,
                           euler_sequence=None)
        mounts.append(dataclasses.replace(m, **changes))
    return dataclasses.replace(vehicle, mounts=tuple(mounts))


def with_rates(vehicle, factor):
    """The vehicle with every mount's local rates multiplied by ``1 + factor`` (``(n, 3)``)."""
    return perturbed(vehicle, Perturbation(factor))


def perturbed_fields(vehicle, fields: dict, point) -> dict:
    """Design field values (NumPy or CasADi) at a box point: every mount stiffness field ×
    ``1 + rate``, every mount position field + δ (the angles: :func:`turns`)."""
    point = as_perturbation(point)
    out = dict(fields)
    for i, m in enumerate(vehicle.mounts):
        key = f"mounts[{m.name}].stiffness"
        if key in out:
            value = out[key]
            out[key] = bk.column([value[a] * float(1.0 + point.rate[i, a]) for a in range(3)])
        key = f"mounts[{m.name}].position"
        if key in out and np.any(point.position[i] != 0.0):
            value = out[key]
            out[key] = bk.column([value[a] + float(point.position[i, a]) for a in range(3)])
    return out


def scenarios(problem) -> list:
    """Every :class:`Scenario` of a robust design problem (empty when it is not robust).

    The monotone constraints' lower sides at ``k_lo`` and upper sides at ``k_hi`` (nominal
    geometry; exact over the box when no position or angle scatters, docs/robust-design.md);
    the other constraints — every constraint when positions or angles scatter — at each
    exchange point.
    """
    robust = getattr(problem, "robust", None)
    if robust is None or robust.box is None or robust.box.empty:
        return []
    low, high, other = [], [], []
    geometry = robust.box.has_geometry
    for i, c in enumerate(problem.constraints):
        sides = kind_of(c).rate_sides(c)
        if sides is None or geometry:
            other.append((i, c))
        if sides is None:
            continue
        if sides[0] is not None:
            low.append((i, sides[0]))
        if sides[1] is not None:
            high.append((i, sides[1]))
    out = [Scenario("k_lo", Perturbation(robust.box.lower), tuple(low)),
           Scenario("k_hi", Perturbation(robust.box.upper), tuple(high))]
    out += [Scenario(f"worst #{j + 1}", as_perturbation(p), tuple(other))
            for j, p in enumerate(robust.points) if other]
    return [s for s in out if s.constraints and (s.name.startswith("worst") or
                                                 np.any(s.point.rate != 0.0))]
