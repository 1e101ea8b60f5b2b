"""Static force–deflection characteristics of the mounts, per local axis (u, v, w).

A mount axis is either **linear** (the rate of today's model) or **tabulated**: a measured
force–deflection curve, snubber (bump stop) included, interpolated by a monotone C¹ piecewise
cubic. The interpolant is written once over :mod:`mountopt.model.backend`, so the same function,
with its exact slope, runs on NumPy arrays (equilibrium, verifier) and on CasADi symbols (the
layout NLP).

The interpolant (Fritsch & Carlson 1980, with the weighted harmonic slopes of Fritsch & Butland
1984, as in SciPy's ``PchipInterpolator`` at interior knots):

* on each interval ``[x_k, x_k+1]`` the cubic Hermite polynomial through ``(x_k, F_k)`` and
  ``(x_k+1, F_k+1)`` with slopes ``d_k`` and ``d_k+1``;
* interior slopes ``d_k = (w1 + w2) / (w1/Δ_k−1 + w2/Δ_k)``, ``w1 = 2h_k + h_k−1``,
  ``w2 = h_k + 2h_k−1`` (``Δ`` the secants, ``h`` the intervals); end slopes the end secants
  (SciPy's three-point end formula can give a zero end slope, which would make the
  extrapolation flat);
* outside the table, the straight line with the end slope (C¹; a load beyond the table is
  reported by :mod:`mountopt.loads.equilibrium`, never silently used).

For strictly increasing forces every slope is positive and ``d_k ≤ 3 Δ`` on both adjacent
intervals, inside the Fritsch–Carlson monotonicity square, so the tangent rate is positive
everywhere: the mount's potential energy is strictly convex, which is what lets Newton's method
converge from rest (``docs/loads.md``).

Each axis also carries ``dynamic_to_static`` (the dynamic rate used by the modal analysis is that
factor times the static tangent rate) and a preload offset ``s0``: the model's deflection δ = 0
(the positions of the file) is the curve's deflection ``s0``, so ``f(δ) = F(δ + s0)``.
All values SI: m, N, N/m.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ModelError
from . import backend as bk

__all__ = ["AXES", "MIN_POINTS", "MIN_SPACING", "AxisLaw", "MountCharacteristic", "curve_problem",
           "pchip_slopes", "piece_polynomial"]

AXES = ("u", "v", "w")
"""The mount's local axes, the rows of Π."""

MIN_POINTS = 3
"""Fewest points of a tabulated curve (two points are a straight line: give a linear rate)."""


MIN_SPACING = 1e-9
"""Smallest gap between consecutive deflections of a table, relative to its span."""


def curve_problem(deflection, force) -> tuple[int | None, str, str] | None:
    """Why a tabulated curve cannot be used, or None if it can.

    Parameters
    ----------
    deflection, force : sequences of float
        The table, any consistent units.

    Returns
    -------
    tuple or None
        ``(index, which, reason)``: the 0-based index of the offending point (None when the
        problem is the table as a whole, e.g. too few points), ``"deflection"`` or ``"force"``
        (the list at fault) and the reason in words.
    """
    x = np.asarray(deflection, dtype=float)
    y = np.asarray(force, dtype=float)
    if x.ndim != 1 or y.ndim != 1 or x.size != y.size:
        return None, "force", (f"deflection and force must be lists of the same length, got "
                      f"{x.size} and {y.size} values")
    if x.size < MIN_POINTS:
        return None, "deflection", (f"a curve needs at least {MIN_POINTS} points (the monotone cubic "
                      f"interpolant), got {x.size}; two points are a linear rate")
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        bad = int(np.flatnonzero(~(np.isfinite(x) & np.isfinite(y)))[0])
        return bad, "deflection", "every deflection and force must be finite"
    for k in range(1, x.size):
        if x[k] == x[k - 1]:
            return k, "deflection", f"deflection {x[k]:g} is repeated (points {k - 1} and {k})"
        if x[k] < x[k - 1]:
            return k, "deflection", (f"deflections must increase: point {k} ({x[k]:g}) comes after "
                       f"point {k - 1} ({x[k - 1]:g})")
    span = float(x[-1] - x[0])
    for k in range(1, x.size):
        # Breaks closer than this make the secants and the cubic's coefficients (÷ h, ÷ h²)
        # overflow or lose every digit; no measured curve is that fine.
        if x[k] - x[k - 1] < MIN_SPACING * span:
            return k, "deflection", (f"points {k - 1} and {k} ({x[k - 1]:g} and {x[k]:g}) are "
                       f"closer than {MIN_SPACING:g} of the table's span ({span:g})")
    for k in range(1, y.size):
        if y[k] <= y[k - 1]:
            return k, "force", (f"force must increase strictly with deflection (a monotone curve): "
                       f"point {k} (deflection {x[k]:g}, force {y[k]:g}) is not above point "
                       f"{k - 1} (deflection {x[k - 1]:g}, force {y[k - 1]:g})")
    return None


def pchip_slopes(deflection: np.ndarray, force: np.ndarray) -> np.ndarray:
    """Knot slopes of the monotone cubic (weighted harmonic means, end secants) [N/m].

    Parameters
    ----------
    deflection : (n,) array [m], strictly increasing
    force : (n,) array [N], strictly increasing
    """
    h = np.diff(deflection)
    secant = np.diff(force) / h
    slopes = np.empty(deflection.size)
    w1 = 2.0 * h[1:] + h[:-1]
    w2 = h[1:] + 2.0 * h[:-1]
    slopes[1:-1] = (w1 + w2) / (w1 / secant[:-1] + w2 / secant[1:])
    slopes[0], slopes[-1] = secant[0], secant[-1]
    return slopes


def piece_polynomial(what: str, s, a, b, c, d, e):
    """Force, rate or energy of a piece at ``s = z − origin`` (NumPy or CasADi).

    Parameters
    ----------
    what : {"force", "rate", "energy"}
    s : float, array or casadi expression [m]
    a, b, c, d, e : coefficients of :attr:`AxisLaw.pieces`
    """
    if what == "force":
        return a + s * (b + s * (c + s * d))
    if what == "rate":
        return b + s * (2.0 * c + s * (3.0 * d))
    return e + s * (a + s * (b / 2.0 + s * (c / 3.0 + s * d / 4.0)))


def _frozen(value) -> np.ndarray:
    array = np.array(value, dtype=float)
    array.setflags(write=False)
    return array


@dataclass(frozen=True)
class AxisLaw:
    """The static law of one mount axis: ``f(δ) = F(δ + s0)``.

    Build with :meth:`linear` or :meth:`tabulated`.

    Parameters
    ----------
    dynamic_rate : float or None [N/m]
        Linear axis: the dynamic rate (the file's ``stiffness_N_per_mm``); the static rate is
        ``dynamic_rate / dynamic_to_static``. None for a tabulated axis.
    deflection, force : (n,) arrays or None [m], [N]
        Tabulated axis: the curve's points (deflection along the local axis, force the mount
        exerts against it, both signed). None for a linear axis.
    dynamic_to_static : float [-]
        Dynamic rate / static tangent rate (≥ 1 for rubber; 1 by default).
    preload_offset : float [m]
        ``s0``: the curve's deflection at the model's δ = 0.
    scale : float [-]
        Tabulated axis: multiplies the whole curve (forces, rates, energy), the way a harder
        rubber scales a mount's curve; 1 for the table as measured. See :meth:`scaled`.
    """

    dynamic_rate: float | None = None
    deflection: np.ndarray | None = None
    force: np.ndarray | None = None
    dynamic_to_static: float = 1.0
    preload_offset: float = 0.0
    scale: float = 1.0
    slopes: np.ndarray | None = field(default=None, repr=False, compare=False)
    _pieces: tuple | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        if not np.isfinite(self.dynamic_to_static) or self.dynamic_to_static <= 0.0:
            raise ModelError(f"dynamic_to_static must be > 0, got {self.dynamic_to_static!r}.")
        if not np.isfinite(self.preload_offset):
            raise ModelError("preload_offset must be finite.")
        object.__setattr__(self, "dynamic_to_static", float(self.dynamic_to_static))
        object.__setattr__(self, "preload_offset", float(self.preload_offset))
        if not np.isfinite(self.scale) or self.scale <= 0.0:
            raise ModelError(f"a curve scale must be > 0, got {self.scale!r}.")
        object.__setattr__(self, "scale", float(self.scale))
        if (self.dynamic_rate is None) == (self.deflection is None):
            raise ModelError("an axis law is either linear (dynamic_rate) or tabulated "
                             "(deflection, force), not both or neither.")
        if self.dynamic_rate is not None:
            if not np.isfinite(self.dynamic_rate) or self.dynamic_rate < 0.0:
                raise ModelError(f"a linear rate must be ≥ 0, got {self.dynamic_rate!r} N/m.")
            object.__setattr__(self, "dynamic_rate", float(self.dynamic_rate))
            return
        problem = curve_problem(self.deflection, self.force)
        if problem is not None:
            raise ModelError(f"bad curve: {problem[2]}.")
        x, y = _frozen(self.deflection), _frozen(self.force)
        object.__setattr__(self, "deflection", x)
        object.__setattr__(self, "force", y)
        object.__setattr__(self, "slopes", _frozen(pchip_slopes(x, y)))
        object.__setattr__(self, "_pieces", tuple(_frozen(p) for p in self.pieces))


    # --- construction --------------------------------------------------------------------------
    @classmethod
    def linear(cls, dynamic_rate, dynamic_to_static=1.0, preload_offset=0.0) -> "AxisLaw":
        """A linear axis of dynamic rate ``dynamic_rate`` [N/m]."""
        return cls(dynamic_rate=dynamic_rate, dynamic_to_static=dynamic_to_static,
                   preload_offset=preload_offset)

    @classmethod
    def tabulated(cls, deflection, force, dynamic_to_static=1.0, preload_offset=0.0,
                  scale=1.0) -> "AxisLaw":
        """A tabulated axis through the points ``(deflection [m], force [N])`` × ``scale``."""
        return cls(deflection=deflection, force=force, dynamic_to_static=dynamic_to_static,
                   preload_offset=preload_offset, scale=scale)

    @property
    def is_linear(self) -> bool:
        """True for a linear axis."""
        return self.dynamic_rate is not None

    @property
    def static_rate(self) -> float:
        """Static rate of a linear axis [N/m] (``dynamic_rate / dynamic_to_static``)."""
        if not self.is_linear:
            raise ModelError("a tabulated axis has no single static rate; use rate_at(δ).")
        return self.dynamic_rate / self.dynamic_to_static

    @property
    def table_rate(self) -> float:
        """Dynamic rate at δ = 0 of the table as measured (scale 1) [N/m]; linear: its rate.

        A mount's ``stiffness`` on a tabulated axis is ``scale × table_rate``: the rate
        variables of the optimiser scale the whole curve (:func:`mountopt.loads.equilibrium.
        characteristic_of`).
        """
        if self.is_linear:
            return self.dynamic_rate
        return self.dynamic_to_static * float(piece_polynomial(
            "rate", *self._slice(self.preload_offset, self._pieces)))

    def _slice(self, z, pieces):
        origin, a, b, c, d, e = bk.lookup(z, self.breaks, pieces)
        return z - origin, a, b, c, d, e

    def scaled(self, scale: float) -> "AxisLaw":
        """The same axis with the table scaled by ``scale`` (absolute, not relative)."""
        if self.is_linear:
            raise ModelError("a linear axis is scaled through its rate, not a curve scale.")
        if scale == self.scale:
            return self
        return AxisLaw.tabulated(self.deflection, self.force, self.dynamic_to_static,
                                 self.preload_offset, scale=scale)

    @property
    def table_range(self) -> tuple[float, float]:
        """The model deflections ``(δ_min, δ_max)`` the table covers [m] (±inf when linear)."""
        if self.is_linear:
            return -np.inf, np.inf
        return (float(self.deflection[0] - self.preload_offset),
                float(self.deflection[-1] - self.preload_offset))

    # --- the law, over the backend -------------------------------------------------------------
    @property
    def breaks(self) -> np.ndarray:
        """Where the pieces change, in curve deflection z = δ + s0 [m] (one at 0 when linear)."""
        return np.zeros(1) if self.is_linear else self.deflection

    @property
    def pieces(self) -> tuple:
        """Power-form coefficients of the pieces between and beyond :attr:`breaks`.

        A tabulated axis has ``n + 1`` pieces (left line, ``n − 1`` cubics, right line), a
        linear one two equal lines.

        Returns
        -------
        tuple of arrays
            ``(origin, a, b, c, d, e)``: on piece ``j``, with ``s = z − origin_j``, the force is
            ``a + b s + c s² + d s³`` and the energy ``e + a s + b s²/2 + c s³/3 + d s⁴/4``
            (``e`` continuous; 0 at the first point, or at z = 0 when linear).
        """
        if self._pieces is not None:
            if self.scale == 1.0:
                return self._pieces
            origin, *rest = self._pieces
            return (origin, *(self.scale * column for column in rest))
        if self.is_linear:
            zero, rate = np.zeros(2), np.full(2, self.static_rate)
            return zero, zero, rate, zero, zero, zero
        x, y, slope = self.deflection, self.force, self.slopes
        h = np.diff(x)
        secant = np.diff(y) / h
        c = np.concatenate([[0.0], (3.0 * secant - 2.0 * slope[:-1] - slope[1:]) / h, [0.0]])
        d = np.concatenate([[0.0], (slope[:-1] + slope[1:] - 2.0 * secant) / (h * h), [0.0]])
        origin = np.concatenate([[x[0]], x])
        a = np.concatenate([[y[0]], y])
        b = np.concatenate([[slope[0]], slope])
        # Energy at each piece's origin: the integral of the cubics before it.
        work = h * (y[:-1] + h * (slope[:-1] / 2.0 + h * (c[1:-1] / 3.0 + h * d[1:-1] / 4.0)))
        e = np.concatenate([[0.0, 0.0], np.cumsum(work)])
        return origin, a, b, c, d, e

    def _evaluate(self, z, what: str):
        origin, a, b, c, d, e = bk.lookup(z, self.breaks, self.pieces)
        return piece_polynomial(what, z - origin, a, b, c, d, e)

    def force_at(self, deflection, scale=None):
        """Force of the axis at model deflection δ [N] (NumPy or CasADi).

        Parameters
        ----------
        deflection : float, array or casadi expression [m]
            δ along the local axis.
        scale : float or casadi expression, optional
            Multiplies the whole law (a curve-scaling design variable); None leaves it as is.
        """
        z = deflection + self.preload_offset
        value = self.static_rate * z if self.is_linear else self._evaluate(z, "force")
        return value if scale is None else scale * value  # (linear: the same as its pieces)

    def rate_at(self, deflection, scale=None):
        """Static tangent rate ``df/dδ`` at model deflection δ [N/m] (NumPy or CasADi)."""
        if self.is_linear:
            value = self.static_rate + 0.0 * deflection
        else:
            value = self._evaluate(deflection + self.preload_offset, "rate")
        return value if scale is None else scale * value

    def dynamic_rate_at(self, deflection, scale=None):
        """Dynamic rate ``dynamic_to_static × df/dδ`` [N/m]; a linear axis gives its rate."""
        if self.is_linear:
            value = self.dynamic_rate + 0.0 * deflection
            return value if scale is None else scale * value
        return self.dynamic_to_static * self.rate_at(deflection, scale)

    def energy_at(self, deflection, scale=None):
        """Potential energy ``∫ f dδ`` up to a constant [J] (Newton's merit function)."""
        z = deflection + self.preload_offset
        value = 0.5 * self.static_rate * z * z if self.is_linear else self._evaluate(z, "energy")
        return value if scale is None else scale * value


def _limits(value, name) -> np.ndarray:
    array = np.array(np.inf if value is None else value, dtype=float) * np.ones(3)
    if array.shape != (3,) or np.any(np.isnan(array)) or np.any(array <= 0.0):
        raise ModelError(f"{name} must be three positive numbers (inf = no limit), got "
                         f"{np.asarray(value).tolist()}.")
    return _frozen(array)


@dataclass(frozen=True)
class MountCharacteristic:
    """The static laws of a mount's three local axes, and its limits.

    Parameters
    ----------
    axes : tuple of 3 AxisLaw
        Laws along u, v, w.
    travel_limit : (3,) array [m]
        Largest allowed |δ| per axis (inf: none).
    force_limit : (3,) array [N]
        Largest allowed |f| per axis (inf: none).
    """

    axes: tuple
    travel_limit: np.ndarray = field(default_factory=lambda: np.full(3, np.inf))
    force_limit: np.ndarray = field(default_factory=lambda: np.full(3, np.inf))

    def __post_init__(self):
        axes = tuple(self.axes)
        if len(axes) != 3 or not all(isinstance(a, AxisLaw) for a in axes):
            raise ModelError("a mount characteristic needs three AxisLaw (u, v, w).")
        object.__setattr__(self, "axes", axes)
        object.__setattr__(self, "travel_limit", _limits(self.travel_limit, "travel_limit"))
        object.__setattr__(self, "force_limit", _limits(self.force_limit, "force_limit"))

    @classmethod
    def linear(cls, dynamic_rates, dynamic_to_static=1.0, preload_offset=(0.0, 0.0, 0.0),
               **limits) -> "MountCharacteristic":
        """Three linear axes of dynamic rates ``dynamic_rates`` [N/m]."""
        factors = np.ones(3) * np.asarray(dynamic_to_static, dtype=float)
        return cls(tuple(AxisLaw.linear(k, f, s) for k, f, s in
                         zip(np.asarray(dynamic_rates, dtype=float), factors,
                             np.asarray(preload_offset, dtype=float))), **limits)

    @property
    def is_linear(self) -> bool:
        """True when every axis is linear (the tangent rates never change)."""
        return all(a.is_linear for a in self.axes)

    def reference_dynamic_rates(self) -> np.ndarray:
        """Dynamic rates at δ = 0 [N/m]: a linear axis's rate, a curve's ``scale × table_rate``."""
        return np.array([a.dynamic_rate if a.is_linear else a.table_rate * a.scale
                         for a in self.axes])
