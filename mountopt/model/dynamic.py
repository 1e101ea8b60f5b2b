"""Frequency-dependent mount models: the complex dynamic stiffness K*(f) of one local axis.

A mount axis that is not a constant complex spring carries a :class:`DynamicStiffness`
(``Mount.dynamic``, one entry per local axis u, v, w). Every model answers

* ``complex_stiffness(frequency_hz)`` → ``K*(f) = K'(f) + j K''(f)`` [N/m], vectorised over a
  1-D array of frequencies in **Hz** (the one non-SI quantity at this API's boundary, because
  every caller speaks in Hz; ω = 2πf inside);
* ``rational()`` → the exact state-space form :class:`RationalModel` when the model has one
  (constant rate with viscous damping, Prony, hydraulic, a fitted table), else None (a
  hysteretic loss factor, a raw table). The analysis's state-space augmentation uses it.

The models (docs/dynamic-mounts.md derives each and states its limits):

========================  ==================================================================
:class:`ConstantStiffness`  ``K* = k (1 + jη) + jωc``: today's rate with loss factor or viscous
                            damping
:class:`RationalModel`      ``K*(s) = d0 + d1 s + c (sI − a)⁻¹ b`` at ``s = jω``, ``a`` stable
:class:`TabulatedStiffness` measured frequency [Hz], ``|K*|`` [N/m], loss angle [rad], linear
                            interpolation in frequency; outside the band refused, or held at the
                            end values when built with ``extrapolation="hold"`` (and then said so)
:class:`HydraulicMount`     the lumped-parameter hydraulic mount (main rubber, two chambers, an
                            inertia track, an optional linear decoupler)
:class:`PronyElastomer`     generalised Maxwell: ``k0 + Σ kᵢ jωτᵢ / (1 + jωτᵢ)``
:class:`FittedStiffness`    a table and its stable, passive rational fit
                            (:func:`mountopt.model.dynamic_fit.fit_rational`)
========================  ==================================================================

The hydraulic and Prony formulas are written once with arithmetic operators and
:mod:`mountopt.model.backend`, on real and imaginary parts (CasADi has no complex type), so the
same expression gives NumPy numbers and CasADi expressions: :func:`hydraulic_parts`,
:func:`hydraulic_loss_peak_omega`. The design layer (kinds ``loss_peak_frequency`` and
``dynamic_stiffness``) gets exact derivatives from them.

Passivity (docs/dynamic-mounts.md): a mount axis is passive when it never delivers energy over a
cycle, i.e. ``K''(ω) = Im K*(jω) ≥ 0`` for every ω > 0 (equivalently the mechanical impedance
``K*(s)/s`` is positive real). :func:`passivity_violation` tests it exactly on a rational model
(the sign of the polynomial ``Im(N(jω) D(−jω))``) and :func:`dense_passivity_check` samples it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import ModelError
from . import backend as bk

__all__ = [
    "DynamicStiffness",
    "RationalModel",
    "ConstantStiffness",
    "TabulatedStiffness",
    "HydraulicMount",
    "PronyElastomer",
    "FittedStiffness",
    "HYDRAULIC_PARAMETERS",
    "hydraulic_parts",
    "hydraulic_loss_peak_omega",
    "passivity_violation",
    "dense_passivity_check",
    "loss_angle",
]

TWO_PI = 2.0 * math.pi


def _frequencies(frequency_hz) -> np.ndarray:
    f = np.asarray(frequency_hz, dtype=float)
    if f.ndim > 1 or not np.all(np.isfinite(f)) or np.any(f < 0.0):
        raise ModelError(f"frequencies must be a 1-D array of finite values ≥ 0 Hz, got {f!r}.")
    return np.atleast_1d(f)


def _positive(owner: str, name: str, value, *, zero_ok: bool = False) -> float:
    value = float(value)
    if not math.isfinite(value) or value < 0.0 or (value == 0.0 and not zero_ok):
        bound = "≥ 0" if zero_ok else "> 0"
        raise ModelError(f"{owner}: {name} must be finite and {bound}, got {value!r}.")
    return value


def loss_angle(K) -> np.ndarray:
    """Loss angle ``φ = atan2(K'', K')`` [rad] of complex stiffnesses."""
    K = np.asarray(K)
    return np.arctan2(K.imag, K.real)


class DynamicStiffness:
    """Base class of the frequency-dependent models of one mount axis.

    Subclasses are frozen dataclasses in SI; they implement :meth:`complex_stiffness` and
    :meth:`rational`, and name themselves in ``model`` (the problem file's ``model =`` value).
    """

    model: str = ""

    def complex_stiffness(self, frequency_hz) -> np.ndarray:
        """``K*(f)`` [N/m] at each frequency.

        Parameters
        ----------
        frequency_hz : float or (n,) array [Hz]

        Returns
        -------
        (n,) complex array [N/m]
        """
        raise NotImplementedError

    def rational(self) -> "RationalModel | None":
        """The exact state-space form, or None when the model has none."""
        return None

    def describe(self) -> str:
        """One line for reports."""
        return self.model


# --- the rational (state-space) form --------------------------------------------------------------
@dataclass(frozen=True)
class RationalModel(DynamicStiffness):
    """``K*(s) = d0 + d1 s + c (sI − a)⁻¹ b`` (evaluated at ``s = jω``).

    Parameters
    ----------
    a : (n, n) array [1/s]
        State matrix; every eigenvalue has a negative real part (checked).
    b : (n,) array
    c : (n,) array [N/m/s-scaled so that ``c (sI − a)⁻¹ b`` is in N/m]
    d0 : float [N/m]
        Direct stiffness.
    d1 : float [N·s/m]
        Direct viscous term (≥ 0).

    Notes
    -----
    ``n = 0`` (empty ``a``) is a spring–dashpot ``d0 + d1 s``. The augmentation of the analysis
    adds the ``n`` states per mount axis: force ``F = d0 x + d1 ẋ + c z``, ``ż = a z + b x``.
    """

    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    d0: float
    d1: float = 0.0
    model: str = field(default="rational", init=False, repr=False)

    def __post_init__(self):
        a = np.array(self.a, dtype=float).reshape(-1, int(np.sqrt(np.size(self.a)))) \
            if np.size(self.a) else np.zeros((0, 0))
        n = a.shape[0]
        b = np.array(self.b, dtype=float).reshape(n)
        c = np.array(self.c, dtype=float).reshape(n)
        for name, value in (("a", a), ("b", b), ("c", c)):
            if not np.all(np.isfinite(value)):
                raise ModelError(f"rational model: {name} must be finite.")
            value.setflags(write=False)
        if n and np.max(np.linalg.eigvals(a).real) >= 0.0:
            raise ModelError("rational model: a must be stable (every eigenvalue with a negative "
                             f"real part); its eigenvalues are {np.linalg.eigvals(a).tolist()}.")
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)
        object.__setattr__(self, "c", c)
        object.__setattr__(self, "d0", float(self.d0))
        object.__setattr__(self, "d1", _positive("rational model", "d1", self.d1, zero_ok=True))

    @property
    def order(self) -> int:
        """Number of internal states ``n``."""
        return self.a.shape[0]

    def poles(self) -> np.ndarray:
        """Eigenvalues of ``a`` [1/s]."""
        return np.linalg.eigvals(self.a)

    def complex_stiffness(self, frequency_hz) -> np.ndarray:
        s = 1j * TWO_PI * _frequencies(frequency_hz)
        K = self.d0 + self.d1 * s
        if self.order:
            eye = np.eye(self.order)
            # A batched direct solve of (sI − a) z = b per frequency: exact, no eigenbasis.
            z = np.linalg.solve(s[:, None, None] * eye - self.a, np.broadcast_to(
                self.b.astype(complex), (s.size, self.order))[..., None])[..., 0]
            K = K + z @ self.c
        return K

    def rational(self) -> "RationalModel":
        return self

    def polynomials(self) -> tuple[np.ndarray, np.ndarray]:
        """``K*(s) = N(s) / D(s)``: the coefficient arrays (highest power first).

        ``D`` is the characteristic polynomial of ``a``; ``c (sI − a)⁻¹ b · D(s) =
        det(sI − a + b c) − D(s)`` (the matrix determinant lemma), so ``N = (d0 + d1 s) D +
        det(sI − a + b c) − D``.
        """
        D = np.poly(self.a) if self.order else np.array([1.0])
        N = np.polyadd(np.polymul([self.d1, self.d0], D),
                       np.polysub(np.poly(self.a - np.outer(self.b, self.c)), D)
                       if self.order else [0.0])
        return np.real_if_close(N), np.real_if_close(D)

    def describe(self) -> str:
        return f"rational, order {self.order}"


# --- passivity -------------------------------------------------------------------------------------
def passivity_violation(model: RationalModel, rtol: float = 1e-9):
    """The exact passivity test of a rational model: None, or the frequency [Hz] of a violation.

    ``K''(ω) · |D(jω)|² = Im(N(jω) D(−jω)) = ω P(ω²)`` with ``P`` a real polynomial. The model
    is passive (``K'' ≥ 0`` for every ω > 0) iff ``P(u) ≥ 0`` for every ``u ≥ 0`` and
    ``d1 ≥ 0``; ``P`` can change sign only at its real positive roots, so it is evaluated at
    0, between and beyond them. The limit ω → 0 adds the static condition
    ``K(0) = d0 − c a⁻¹ b ≥ 0`` (the residue of ``K*(s)/s`` at ``s = 0``, which positive realness
    requires to be ≥ 0); a violation there is reported at 0 Hz.

    Parameters
    ----------
    model : RationalModel
    rtol : float
        A value of ``P`` below ``−rtol · max|coefficients| · (1 + v)^deg`` (in the scaled
        variable ``v = u / u_s``, ``u_s`` the squared largest pole magnitude) counts as a
        violation; smaller ones are round-off of the polynomial products, not a physical loss.

    Returns
    -------
    float or None
        A frequency [Hz] where ``K''`` is negative (0.0 for a negative static rate), or None
        when the model is passive.
    """
    # ω → 0: K''(ω)/ω → the residue of K*/s at s = 0, which must be ≥ 0 too, i.e. the static rate
    # K(0) = d0 − c a⁻¹ b ≥ 0 (a pole of K/s on the axis with a negative residue is not positive
    # real, and a negative static rate delivers energy quasi-statically).
    terms = (model.c * np.linalg.solve(model.a, model.b)) if model.order else np.zeros(0)
    if model.d0 - float(np.sum(terms)) < -rtol * (abs(model.d0) + float(np.sum(np.abs(terms)))):
        return 0.0
    N, D = model.polynomials()
    Dm = D * (-1.0) ** np.arange(len(D) - 1, -1, -1)  # D(−s), highest power first
    Q = np.polymul(N, Dm)[::-1]  # ascending powers of s
    # Odd powers: (jω)^k = j (−1)^((k−1)/2) ω^k, so Im part = Σ q_k (−1)^((k−1)/2) ω^k.
    P = np.array([Q[k] * (-1.0) ** ((k - 1) // 2) for k in range(1, len(Q), 2)])  # ascending u
    if P.size == 0 or not np.any(P):
        return None
    # u = u_s v with u_s the squared largest pole magnitude, so that the coefficients compare;
    # a leading coefficient below 1e-15 of the largest only decides the sign beyond
    # v ≈ 1e15, i.e. above ~3e7 times the model's fastest pole: it is dropped.
    poles = np.abs(model.poles()) if model.order else np.array([1.0])
    u_s = float(np.max(poles)) ** 2 or 1.0
    scaled = P * u_s ** np.arange(P.size)
    scale = float(np.max(np.abs(scaled)))
    keep = np.nonzero(np.abs(scaled) > 1e-15 * scale)[0]
    scaled = scaled[:keep[-1] + 1]
    roots = np.roots(scaled[::-1]) if scaled.size > 1 else np.array([])
    positive = np.sort([r.real for r in roots if abs(r.imag) <= 1e-9 * max(1.0, abs(r))
                        and r.real > 0.0])
    probes = [0.0]
    edges = [0.0, *positive]
    probes += [0.5 * (lo + hi) for lo, hi in zip(edges[:-1], edges[1:])]
    probes.append(2.0 * edges[-1] + 1.0)
    for v in probes:
        value = float(np.polyval(scaled[::-1], v))
        if value < -rtol * scale * (1.0 + v) ** (scaled.size - 1):
            return math.sqrt(v * u_s) / TWO_PI
    return None


def dense_passivity_check(model: DynamicStiffness, frequency_hz) -> float:
    """The smallest ``K''/|K*|`` (the sine of the loss angle) on a grid of frequencies [Hz]."""
    K = model.complex_stiffness(frequency_hz)
    return float(np.min(K.imag / np.abs(K)))


# --- constant --------------------------------------------------------------------------------------
@dataclass(frozen=True)
class ConstantStiffness(DynamicStiffness):
    """Today's constant complex spring: ``K* = k (1 + jη) + jωc``.

    Parameters
    ----------
    rate : float [N/m]
    loss_factor : float [-]
        Hysteretic η (≥ 0).
    damping : float [N·s/m]
        Viscous c (≥ 0). The problem file gives at most one of η and c; the model takes both.
    """

    rate: float
    loss_factor: float = 0.0
    damping: float = 0.0
    model: str = field(default="constant", init=False, repr=False)

    def __post_init__(self):
        owner = "constant model"
        object.__setattr__(self, "rate", _positive(owner, "rate", self.rate, zero_ok=True))
        object.__setattr__(self, "loss_factor",
                           _positive(owner, "loss_factor", self.loss_factor, zero_ok=True))
        object.__setattr__(self, "damping", _positive(owner, "damping", self.damping, zero_ok=True))

    def complex_stiffness(self, frequency_hz) -> np.ndarray:
        omega = TWO_PI * _frequencies(frequency_hz)
        return self.rate + 1j * (self.loss_factor * self.rate + omega * self.damping)

    def rational(self) -> RationalModel | None:
        # A hysteretic loss k η (constant in ω) is not a rational function of s.
        if self.loss_factor:
            return None
        return RationalModel(a=np.zeros((0, 0)), b=np.zeros(0), c=np.zeros(0),
                             d0=self.rate, d1=self.damping)

    def describe(self) -> str:
        return "constant"


# --- a measured table ------------------------------------------------------------------------------
EXTRAPOLATION = ("refuse", "hold")


@dataclass(frozen=True)
class TabulatedStiffness(DynamicStiffness):
    """A measured dynamic stiffness, interpolated linearly in frequency.

    Parameters
    ----------
    frequency_hz : (n,) array [Hz]
        Strictly increasing, n ≥ 2.
    magnitude : (n,) array [N/m]
        ``|K*|`` (> 0).
    loss_angle : (n,) array [rad]
        ``φ = atan(K''/K')`` in ``[0, π/2)``: a passive mount has φ ≥ 0.
    extrapolation : str
        ``"refuse"`` (default: a frequency outside the band raises) or ``"hold"`` (the end values
        are held outside the band; :meth:`describe` says so).

    Notes
    -----
    ``|K*|`` and φ are interpolated (not K' and K''), as a datasheet is read; the interpolant
    stays passive because φ stays between its neighbours.
    """

    frequency_hz: np.ndarray
    magnitude: np.ndarray
    loss_angle: np.ndarray
    extrapolation: str = "refuse"
    model: str = field(default="table", init=False, repr=False)

    def __post_init__(self):
        f = np.array(self.frequency_hz, dtype=float)
        arrays = {"frequency_hz": f, "magnitude": np.array(self.magnitude, dtype=float),
                  "loss_angle": np.array(self.loss_angle, dtype=float)}
        for name, value in arrays.items():
            if value.ndim != 1 or value.size != f.size or value.size < 2:
                raise ModelError(f"table: {name} must be a 1-D array of the same length ≥ 2 as "
                                 f"frequency_hz, got shape {value.shape}.")
            if not np.all(np.isfinite(value)):
                raise ModelError(f"table: {name} must be finite.")
        if np.any(np.diff(f) <= 0.0) or f[0] < 0.0:
            raise ModelError(f"table: frequency_hz must be ≥ 0 and strictly increasing, got "
                             f"{f.tolist()}.")
        if np.any(arrays["magnitude"] <= 0.0):
            raise ModelError("table: magnitude must be > 0.")
        phi = arrays["loss_angle"]
        if np.any(phi < 0.0) or np.any(phi >= 0.5 * math.pi):
            raise ModelError("table: loss_angle must lie in [0, 90°) (a passive mount with a "
                             f"positive rate), got {np.degrees(phi).round(3).tolist()} deg.")
        if self.extrapolation not in EXTRAPOLATION:
            raise ModelError(f"table: extrapolation must be one of {EXTRAPOLATION}, got "
                             f"{self.extrapolation!r}.")
        for name, value in arrays.items():
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    @property
    def band(self) -> tuple[float, float]:
        """``(first, last)`` measured frequency [Hz]."""
        return float(self.frequency_hz[0]), float(self.frequency_hz[-1])

    def refuse_outside(self, f: np.ndarray, held: str = "to hold the end values"):
        """Raise :class:`ModelError` if ``extrapolation = "refuse"`` and a frequency [Hz] of ``f``
        lies outside the band (the one check of the table and of its fit)."""
        lo, hi = self.band
        outside = (f < lo) | (f > hi)
        if np.any(outside) and self.extrapolation == "refuse":
            bad = f[outside]
            raise ModelError(
                f"table: frequency {float(bad[0]):g} Hz is outside the measured band "
                f"[{lo:g}, {hi:g}] Hz; extrapolation is refused (set extrapolation = \"hold\" "
                f"{held})")

    def complex_stiffness(self, frequency_hz) -> np.ndarray:
        f = _frequencies(frequency_hz)
        self.refuse_outside(f)
        magnitude = np.interp(f, self.frequency_hz, self.magnitude)
        phi = np.interp(f, self.frequency_hz, self.loss_angle)
        return magnitude * np.exp(1j * phi)

    def describe(self) -> str:
        lo, hi = self.band
        held = "; end values held outside the band" if self.extrapolation == "hold" else ""
        return f"table {lo:g}–{hi:g} Hz{held}"


# --- the hydraulic mount ---------------------------------------------------------------------------
HYDRAULIC_PARAMETERS = ("main_rate", "main_damping", "upper_compliance", "lower_compliance",
                        "track_inertia", "track_resistance", "piston_area")
"""The hydraulic mount's design-variable parameters (field names, SI), in the order of
:func:`hydraulic_parts`'s ``p`` (docs/dynamic-mounts.md)."""


def hydraulic_parts(p, omega, decoupler=None):
    """``(K', K'')`` [N/m] of the lumped hydraulic mount at ω [rad/s]: numbers or CasADi.

    Parameters
    ----------
    p : sequence of 7 scalars
        ``(k_r, b_r, C1, C2, I, R, A)`` in the order of :data:`HYDRAULIC_PARAMETERS`: main-rubber
        rate [N/m] and damping [N·s/m], upper and lower chamber compliances [m⁵/N], inertia-track
        inertia [kg/m⁴] and resistance [N·s/m⁵], effective piston area [m²].
    omega : float, array or CasADi scalar [rad/s]
    decoupler : (I_d, R_d) or None
        A linear decoupler path in parallel with the track [kg/m⁴, N·s/m⁵].

    Returns
    -------
    (K', K'')
        Same type as the inputs.

    Notes
    -----
    With the flow paths' admittance ``Y(jω) = Σ 1/(R + jωI) = G + jB`` and ``W = jω/Y = X + jY``
    (``X = ωB/(G²+B²)``, ``Y = ωG/(G²+B²)``), docs/dynamic-mounts.md derives
    ``K* = k_r + jωb_r + A²/C1 − (A²/C1²) / (W + 1/C1 + 1/C2)``. Without a decoupler
    ``W = −Iω² + jRω``.
    """
    k_r, b_r, C1, C2, inertia, resistance, area = (p[i] for i in range(7))
    kappa = 1.0 / C1 + 1.0 / C2
    if decoupler is None:
        X = -inertia * omega * omega
        Y = resistance * omega
    else:
        G = 0.0
        B = 0.0
        for I_path, R_path in ((inertia, resistance), tuple(decoupler)):
            den = R_path * R_path + omega * omega * I_path * I_path
            G = G + R_path / den
            B = B - omega * I_path / den
        mag = G * G + B * B
        X = omega * B / mag
        Y = omega * G / mag
    beta = area * area / (C1 * C1)
    re = X + kappa
    den = re * re + Y * Y
    return k_r + area * area / C1 - beta * re / den, b_r * omega + beta * Y / den


def _poly_mul(p, q):
    """Product of two polynomials given as lists of scalars (ascending powers)."""
    out = [0.0] * (len(p) + len(q) - 1)
    for i, pi in enumerate(p):
        for j, qj in enumerate(q):
            out[i + j] = out[i + j] + pi * qj
    return out


def _poly_add(p, q):
    n = max(len(p), len(q))
    return [(p[i] if i < len(p) else 0.0) + (q[i] if i < len(q) else 0.0) for i in range(n)]


def _poly_scale(p, factor):
    return [factor * c for c in p]


def _poly_derivative(p):
    return [k * p[k] for k in range(1, len(p))] or [0.0]


def _poly_value(p, u):
    value = 0.0
    for coefficient in reversed(p):
        value = value * u + coefficient
    return value


HYDRAULIC_PEAK_STAGES = 8
"""Continuation stages in the rubber damping b_r (:func:`hydraulic_loss_peak_omega`): each
moves the root by a fraction of its total shift, so each stage's Newton steps start close."""

HYDRAULIC_PEAK_NEWTON_STEPS = 6
"""Newton steps per continuation stage; quadratic convergence from a start a few per cent off
makes 6 more than double precision needs, and a fixed count keeps the CasADi graph fixed."""


def hydraulic_loss_peak_omega(p):
    """ω [rad/s] of the loss-angle peak of a hydraulic mount without decoupler: numbers or CasADi.

    ``tan φ = ω P_i(u) / P_r(u)`` with ``u = ω²``, ``P_i = b_r |D|² + βR``,
    ``P_r = K∞ |D|² − β b``, ``b = κ − I u``, ``|D|² = b² + R² u``, ``β = A²/C1²``,
    ``K∞ = k_r + A²/C1``, ``κ = 1/C1 + 1/C2``. Its stationary points are the roots of
    ``g(u) = (P_i + 2u P_i') P_r − 2u P_i P_r'``. At ``b_r = 0``, ``g`` is the quadratic
    ``3αu² + γu − δ`` (α = K∞I², γ = K∞(R² − 2κI) + βI, δ = κ(K∞κ − β)) whose positive root

        u* = (−γ + √(γ² + 12αδ)) / (6α)

    is the closed form; with ``b_r > 0`` it starts a continuation in ``b_r``
    (:data:`HYDRAULIC_PEAK_STAGES` stages of :data:`HYDRAULIC_PEAK_NEWTON_STEPS` Newton steps on
    ``g`` with the damping ``b_r t``, t = 1/S … 1). The derivative of a converged Newton iterate
    with respect to ``p`` is the implicit-function derivative of the root, so the result has
    exact derivatives in CasADi.

    On numbers the result is **checked** after the Newton steps, on the loss angle's slope
    ``h = K' dK''/dω − K'' dK'/dω`` written term by term (no cancelling polynomial
    coefficients, ``dφ/dω = h/|K*|²``): ``|h(ω)|`` below :data:`HYDRAULIC_PEAK_RESIDUAL` of its
    terms, and ``h > 0`` just below and ``h < 0`` just above (:data:`HYDRAULIC_PEAK_PROBE`), a maximum;
    else :class:`~mountopt.errors.ModelError` says the mount has no loss-angle peak there (with
    heavy rubber damping the loss angle may rise steadily: no local maximum at all). On CasADi
    symbols the expression is returned unchecked; the verifier re-checks the final numbers.

    Returns
    -------
    omega : scalar [rad/s]
        The local maximum of the loss angle next to the fluid resonance.

    Raises
    ------
    ModelError
        On numbers, when the converged point is not a loss-angle maximum.
    """
    k_r, b_r, C1, C2, inertia, resistance, area = (p[i] for i in range(7))
    symbolic = bk.is_symbolic(*(p[i] for i in range(7)))
    kappa = 1.0 / C1 + 1.0 / C2
    beta = area * area / (C1 * C1)
    k_inf = k_r + area * area / C1
    alpha = k_inf * inertia * inertia
    gamma = k_inf * (resistance * resistance - 2.0 * kappa * inertia) + beta * inertia
    delta = kappa * (k_inf * kappa - beta)
    u = (-gamma + bk.sqrt(gamma * gamma + 12.0 * alpha * delta)) / (6.0 * alpha)
    if not symbolic:
        u = np.float64(u)  # IEEE arithmetic: a zero slope gives inf/nan, refused below
    b_poly = [kappa, -inertia]
    d2 = _poly_add(_poly_mul(b_poly, b_poly), [0.0, resistance * resistance])
    P_r = _poly_add(_poly_scale(d2, k_inf), _poly_scale(b_poly, -beta))
    u_poly = [0.0, 2.0]

    def stationarity(P_i):
        return _poly_add(
            _poly_mul(_poly_add(P_i, _poly_mul(u_poly, _poly_derivative(P_i))), P_r),
            _poly_scale(_poly_mul(_poly_mul(u_poly, P_i), _poly_derivative(P_r)), -1.0))

    # g is linear in b_r: g = g_fluid + b_r g_rubber. The root is followed from b_r = 0 (the
    # closed form) along b_r·t, t = 1/S … 1 (S = HYDRAULIC_PEAK_STAGES), so that Newton stays on
    # the peak's branch even when the rubber's damping moves it far from the closed form.
    g_fluid = stationarity([beta * resistance])
    g_rubber = stationarity(d2)
    if symbolic or float(b_r) != 0.0:  # at b_r = 0 the closed form is the root itself
        with np.errstate(all="ignore"):
            for stage in range(1, HYDRAULIC_PEAK_STAGES + 1):
                g = _poly_add(g_fluid, _poly_scale(g_rubber, b_r * stage / HYDRAULIC_PEAK_STAGES))
                dg = _poly_derivative(g)
                for _ in range(HYDRAULIC_PEAK_NEWTON_STEPS):
                    u = u - _poly_value(g, u) / _poly_value(dg, u)
    if not symbolic:
        _check_loss_peak(float(u), p)
    return bk.sqrt(u)


HYDRAULIC_PEAK_RESIDUAL = 1e-8
"""Largest ``|h(ω)|`` (the slope of the loss angle, :func:`_loss_slope`) relative to its two terms'
size at an accepted peak: a converged Newton iterate reaches ~1e-15; a polynomial root of
round-off (``g``'s coefficients cancel when the fluid term is tiny beside ``b_r ω``) does not."""

HYDRAULIC_PEAK_PROBE = 1e-6
"""Relative distance ``ε`` of the two probes of the curvature test: the loss angle's slope must
be > 0 at ``ω(1 − ε)`` and < 0 at ``ω(1 + ε)``, each by more than round-off of its terms."""


def _loss_slope(p, omega: float) -> tuple[float, float]:
    """``h = K' dK''/dω − K'' dK'/dω`` (the sign of ``d tan φ/dω``) and the size of its terms.

    Written from the closed form without decoupler (docs/dynamic-mounts.md), term by term, with
    no polynomial coefficients to cancel: ``b = κ − Iω²``, ``d = b² + R²ω²``.
    """
    k_r, b_r, C1, C2, inertia, resistance, area = (float(p[i]) for i in range(7))
    kappa, beta = 1.0 / C1 + 1.0 / C2, area * area / (C1 * C1)
    b = kappa - inertia * omega * omega
    d = b * b + resistance * resistance * omega * omega
    dd = -4.0 * inertia * omega * b + 2.0 * resistance * resistance * omega
    re = k_r + area * area / C1 - beta * b / d
    im = b_r * omega + beta * resistance * omega / d
    dre = -beta * (-2.0 * inertia * omega * d - b * dd) / (d * d)
    dim = b_r + beta * resistance * (d - omega * dd) / (d * d)
    return re * dim - im * dre, abs(re * dim) + abs(im * dre)


def _check_loss_peak(u: float, p):
    """Refuse a Newton iterate ``u = ω²`` that is not a loss-angle maximum (numbers only)."""
    with np.errstate(all="ignore"):
        ok = math.isfinite(u) and u > 0.0
        if ok:
            omega = math.sqrt(u)
            h, scale = _loss_slope(p, omega)
            below, below_scale = _loss_slope(p, omega * (1.0 - HYDRAULIC_PEAK_PROBE))
            above, above_scale = _loss_slope(p, omega * (1.0 + HYDRAULIC_PEAK_PROBE))
            ok = (abs(h) <= HYDRAULIC_PEAK_RESIDUAL * scale
                  and below > HYDRAULIC_PEAK_RESIDUAL * below_scale
                  and above < -HYDRAULIC_PEAK_RESIDUAL * above_scale)
    if not ok:
        names = ", ".join(f"{name} = {float(value):.6g}" for name, value in
                          zip(HYDRAULIC_PARAMETERS, (p[i] for i in range(7))))
        raise ModelError(f"hydraulic model: no loss-angle peak (the loss angle has no local "
                         f"maximum next to the fluid resonance) for {names} (SI).")


@dataclass(frozen=True)
class HydraulicMount(DynamicStiffness):
    """The lumped-parameter hydraulic mount (docs/dynamic-mounts.md).

    Parameters
    ----------
    main_rate : float [N/m]
        Main rubber (spring) rate k_r.
    main_damping : float [N·s/m]
        Main rubber viscous damping b_r (≥ 0).
    upper_compliance, lower_compliance : float [m⁵/N]
        Volumetric compliances C1, C2 of the upper (pumping) and lower (bellows) chambers.
    track_inertia : float [kg/m⁴]
        Inertia-track fluid inertia I = ρ L / a_t (ρ density, L length, a_t cross-section).
    track_resistance : float [N·s/m⁵]
        Inertia-track resistance R (> 0; the model is then strictly stable).
    piston_area : float [m²]
        Effective pumping area A.
    decoupler : (float, float) or None
        ``(inertia [kg/m⁴], resistance [N·s/m⁵])`` of a linear decoupler in parallel with the
        track (its small-amplitude, open-decoupler behaviour), or None.
    """

    main_rate: float
    main_damping: float
    upper_compliance: float
    lower_compliance: float
    track_inertia: float
    track_resistance: float
    piston_area: float
    decoupler: tuple | None = None
    model: str = field(default="hydraulic", init=False, repr=False)

    def __post_init__(self):
        owner = "hydraulic model"
        for name in HYDRAULIC_PARAMETERS:
            object.__setattr__(self, name, _positive(owner, name, getattr(self, name),
                                                     zero_ok=name in ("main_damping",)))
        name = self._overflowing_compliance()
        if name is not None:
            error = ModelError(
                f"{owner}: {name} = {getattr(self, name)!r} m⁵/N with piston_area = "
                f"{self.piston_area!r} m² makes the chamber terms 1/C, A²/C² or A²/(C1·C2) of "
                "K* overflow; expected a compliance that keeps them finite")
            error.parameter = name  # the io layer names its file key
            raise error
        if self.decoupler is not None:
            inertia, resistance = self.decoupler
            object.__setattr__(self, "decoupler", (
                _positive(owner, "decoupler inertia", inertia),
                _positive(owner, "decoupler resistance", resistance)))

    def _overflowing_compliance(self) -> str | None:
        """The smaller compliance when K* is not finite, or None.

        K* holds ``κ = 1/C1 + 1/C2``, ``β = A²/C1²`` and ``A²/(C1·C2)`` (docs/dynamic-mounts.md),
        and its denominator ``(κ + X)² + Y²`` and ``β·κ`` overflow sooner still (from about
        1e-130 m⁵/N): a compliance that small would make K* NaN or infinite, not a stiff chamber.
        K* is evaluated from 0 to 1 MHz, decades apart, in NumPy doubles (an overflow gives inf,
        not Python's ZeroDivisionError)."""
        omega = TWO_PI * np.concatenate([[0.0], np.logspace(-3.0, 6.0, 28)])
        with np.errstate(all="ignore"):
            parts = hydraulic_parts(np.array(self.parameters, dtype=float), omega,
                                    self.decoupler)
        if np.all(np.isfinite(parts)):
            return None
        return ("upper_compliance" if self.upper_compliance <= self.lower_compliance
                else "lower_compliance")

    @property
    def parameters(self) -> tuple:
        """``(k_r, b_r, C1, C2, I, R, A)`` in the order of :data:`HYDRAULIC_PARAMETERS`."""
        return tuple(getattr(self, name) for name in HYDRAULIC_PARAMETERS)

    def complex_stiffness(self, frequency_hz) -> np.ndarray:
        omega = TWO_PI * _frequencies(frequency_hz)
        re, im = hydraulic_parts(self.parameters, omega, self.decoupler)
        return re + 1j * im

    # Closed forms (docs/dynamic-mounts.md); exact without decoupler.
    @property
    def static_rate(self) -> float:
        """``K*(0) = k_r + A² / (C1 + C2)`` [N/m]: the fluid is pushed through the track freely."""
        return self.main_rate + self.piston_area ** 2 / (self.upper_compliance
                                                         + self.lower_compliance)

    @property
    def high_frequency_rate(self) -> float:
        """``lim Re K* = k_r + A²/C1`` [N/m] as ω → ∞: the track is blocked by its inertia."""
        return self.main_rate + self.piston_area ** 2 / self.upper_compliance

    @property
    def fluid_zero_frequency_hz(self) -> float:
        """``f_z = 1 / (2π √(I C2))`` [Hz]: the zero of the fluid branch alone when R = 0.

        There the fluid's force ``A p1`` vanishes and ``K' = k_r``; it is *not* the notch of
        ``|K*|`` (:attr:`notch_frequency_hz`), which lies between ``f_z`` and ``f_p``.
        """
        self._no_decoupler("the fluid branch's zero")
        return 1.0 / (TWO_PI * math.sqrt(self.track_inertia * self.lower_compliance))

    @property
    def notch_frequency_hz(self) -> float:
        """The anti-resonance (dynamic-stiffness notch) ``f_a`` [Hz]: the zero of ``K*`` at b_r = R = 0.

        ``K*(jω) = K∞ − β / (κ − Iω²)`` vanishes at
        ``f_a = (1/2π) √((k_r κ + A²/(C1 C2)) / (I (k_r + A²/C1)))``, with
        ``f_z < f_a < f_p``; with small damping it is the minimum of ``|K*|``.
        """
        self._no_decoupler("the notch frequency")
        k_r, C1, C2 = self.main_rate, self.upper_compliance, self.lower_compliance
        area, inertia = self.piston_area, self.track_inertia
        kappa = 1.0 / C1 + 1.0 / C2
        numerator = k_r * kappa + area ** 2 / (C1 * C2)
        return math.sqrt(numerator / (inertia * (k_r + area ** 2 / C1))) / TWO_PI

    @property
    def resonance_frequency_hz(self) -> float:
        """``f_p = √((1/C1 + 1/C2) / I) / (2π)`` [Hz]: the track's fluid resonance (pole)."""
        self._no_decoupler("the resonance frequency")
        kappa = 1.0 / self.upper_compliance + 1.0 / self.lower_compliance
        return math.sqrt(kappa / self.track_inertia) / TWO_PI

    @property
    def loss_peak_frequency_hz(self) -> float:
        """Frequency [Hz] of the loss-angle peak (:func:`hydraulic_loss_peak_omega`)."""
        self._no_decoupler("the loss-angle peak frequency")
        return float(hydraulic_loss_peak_omega(self.parameters)) / TWO_PI

    def _no_decoupler(self, what: str):
        if self.decoupler is not None:
            raise ModelError(f"hydraulic model: {what} has a closed form only without decoupler.")

    def rational(self) -> RationalModel:
        # K* = k_r + b_r s + A²/C1 − β / (s Z(s) + κ), with Z the flow paths' impedance.
        C1, C2, area = self.upper_compliance, self.lower_compliance, self.piston_area
        kappa = 1.0 / C1 + 1.0 / C2
        beta = area ** 2 / C1 ** 2
        paths = [(self.track_inertia, self.track_resistance)]
        if self.decoupler is not None:
            paths.append(self.decoupler)
        # s Z + κ = s / Σ 1/(I s + R) + κ = (s + κ Σ Π_{other}) / Σ ...: write -β/(sZ+κ) = -β Y/(s + κ Y)
        # with Y = n(s)/d(s): -β n / (s d + κ n).
        num = np.array([0.0])
        den = np.array([1.0])
        for inertia, resistance in paths:
            num = np.polyadd(np.polymul(num, [inertia, resistance]), den)
            den = np.polymul(den, [inertia, resistance])
        strictly = np.polyadd(np.polymul([1.0, 0.0], den), kappa * num)  # s d + κ n
        return _realise(-beta * num, strictly, self.main_rate + area ** 2 / C1,
                        self.main_damping)

    def describe(self) -> str:
        return "hydraulic" + (" with decoupler" if self.decoupler else "")


def _realise(num, den, d0, d1) -> RationalModel:
    """``d0 + d1 s + num(s)/den(s)`` (deg num < deg den) in controllable canonical form."""
    den = np.trim_zeros(np.asarray(den, dtype=float), "f")
    num = np.asarray(num, dtype=float)
    lead = den[0]
    den = den / lead
    num = num / lead
    n = den.size - 1
    num = np.concatenate([np.zeros(n - num.size), num])[-n:] if num.size < n else num[-n:]
    a = np.zeros((n, n))
    a[:-1, 1:] = np.eye(n - 1)
    a[-1, :] = -den[1:][::-1]
    b = np.zeros(n)
    b[-1] = 1.0
    c = num[::-1].copy()
    return RationalModel(a=a, b=b, c=c, d0=d0, d1=d1)


# --- the generalised Maxwell elastomer -------------------------------------------------------------
@dataclass(frozen=True)
class PronyElastomer(DynamicStiffness):
    """Generalised Maxwell elastomer: ``K* = k0 + Σ kᵢ jωτᵢ / (1 + jωτᵢ)``.

    Parameters
    ----------
    equilibrium_rate : float [N/m]
        ``k0``, the rate as ω → 0.
    rates : (m,) array [N/m]
        Maxwell-branch rates ``kᵢ`` (≥ 0).
    relaxation_times : (m,) array [s]
        ``τᵢ`` (> 0).

    Notes
    -----
    ``K*(0) = k0``, ``K*(∞) = k0 + Σ kᵢ``; branch i contributes its largest loss at ``ω = 1/τᵢ``.
    Each branch is a spring in series with a dashpot, so the model is passive and stable.
    """

    equilibrium_rate: float
    rates: np.ndarray
    relaxation_times: np.ndarray
    model: str = field(default="prony", init=False, repr=False)

    def __post_init__(self):
        owner = "prony model"
        object.__setattr__(self, "equilibrium_rate",
                           _positive(owner, "equilibrium_rate", self.equilibrium_rate, zero_ok=True))
        rates = np.array(self.rates, dtype=float).ravel()
        taus = np.array(self.relaxation_times, dtype=float).ravel()
        if rates.size != taus.size or rates.size == 0:
            raise ModelError(f"{owner}: rates and relaxation_times need the same length ≥ 1, got "
                             f"{rates.size} and {taus.size}.")
        if not np.all(np.isfinite(rates)) or np.any(rates < 0.0):
            raise ModelError(f"{owner}: rates must be finite and ≥ 0.")
        if not np.all(np.isfinite(taus)) or np.any(taus <= 0.0):
            raise ModelError(f"{owner}: relaxation_times must be finite and > 0.")
        for name, value in (("rates", rates), ("relaxation_times", taus)):
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def parts(self, omega):
        """``(K', K'')`` [N/m] at ω [rad/s] (numbers or CasADi, one formula)."""
        re = self.equilibrium_rate
        im = 0.0
        for k, tau in zip(self.rates, self.relaxation_times):
            wt = omega * float(tau)
            share = float(k) / (1.0 + wt * wt)
            re = re + share * wt * wt
            im = im + share * wt
        return re, im

    def complex_stiffness(self, frequency_hz) -> np.ndarray:
        re, im = self.parts(TWO_PI * _frequencies(frequency_hz))
        return re + 1j * im

    def rational(self) -> RationalModel:
        # kᵢ jωτᵢ/(1 + jωτᵢ) = kᵢ − (kᵢ/τᵢ) / (s + 1/τᵢ).
        taus = self.relaxation_times
        return RationalModel(a=np.diag(-1.0 / taus), b=np.ones(taus.size),
                             c=-self.rates / taus,
                             d0=self.equilibrium_rate + float(np.sum(self.rates)))

    def describe(self) -> str:
        return f"prony, {self.rates.size} branches"


# --- a table with its fit --------------------------------------------------------------------------
@dataclass(frozen=True)
class FittedStiffness(DynamicStiffness):
    """A measured table represented by its stable, passive rational fit.

    Parameters
    ----------
    table : TabulatedStiffness
        The measurement (kept for reports and the fit error).
    fit : RationalModel
        The fit (:func:`mountopt.model.dynamic_fit.fit_rational`). :meth:`complex_stiffness`
        applies the table's ``extrapolation``: ``"refuse"`` raises for a frequency outside the
        band; ``"hold"`` evaluates the fit there (a rational model cannot hold end values; the
        description says the fit is extrapolated). The state-space analysis uses :meth:`rational`
        on the whole axis (docs/dynamic-mounts.md, "Fitting a table").
    magnitude_error : float [-]
        Largest relative ``| |K_fit| − |K_table| | / |K_table|`` over the table's points.
    loss_angle_error : float [rad]
        Largest ``|φ_fit − φ_table|`` over the table's points.
    """

    table: TabulatedStiffness
    fit: RationalModel
    magnitude_error: float
    loss_angle_error: float
    model: str = field(default="fitted", init=False, repr=False)

    @property
    def band(self) -> tuple[float, float]:
        """The table's ``(first, last)`` measured frequency [Hz]."""
        return self.table.band

    @property
    def extrapolation(self) -> str:
        """The table's policy outside its band (``"refuse"`` or ``"hold"``)."""
        return self.table.extrapolation

    def complex_stiffness(self, frequency_hz) -> np.ndarray:
        f = _frequencies(frequency_hz)
        self.table.refuse_outside(f, "to use the fit's extrapolation")
        return self.fit.complex_stiffness(f)

    def rational(self) -> RationalModel:
        return self.fit

    def describe(self) -> str:
        lo, hi = self.table.band
        extrapolated = ("; the fit extrapolated outside the band"
                        if self.extrapolation == "hold" else "")
        return (f"table {lo:g}–{hi:g} Hz fitted to order {self.fit.order} "
                f"(max error {100 * self.magnitude_error:.2f} % in |K*|, "
                f"{math.degrees(self.loss_angle_error):.2f}° in loss angle{extrapolated})")
