"""Complex modes of a system with frequency-dependent mounts: frequency and damping ratio.

A mode is a pole ``s = −ζ ω_n + j ω_n √(1 − ζ²)`` of ``(s² M + K̄(s)) q = 0``: natural frequency
``f_n = |s| / 2π``, damping ratio ``ζ = −Re s / |s|``. Two ways of finding them:

* **state space** (every model rational): the eigenvalues of the augmented matrix of
  :func:`~mountopt.analysis.dynamic_system.augmented_state_space` are *all* the poles, exactly.
  Each structural mode is the pole matched to the per-mode iteration below started from a
  reference mode (an assignment, so no pole is used twice); the other poles are the mounts'
  internal states (a hydraulic mount's fluid column, a Maxwell branch's relaxation), named by
  the mount axis holding most of their eigenvector.
* **per-mode iteration** (any model, a table too): from the reference mode r (every K*(ω)
  frozen at the reference frequency), freeze each mount term's K* at the mode's own frequency,
  solve the quadratic problem ``(s² M + s C₀ + K₀ + jH₀ + Σ K*_t U_t) φ = 0`` (the constant
  viscous damping C₀ kept exact), follow mode r by its shape (MAC) and repeat until the
  frequency at which the K*_t were frozen is the mode's own (secant steps on the mismatch). On
  a table K* is known on the jω axis only, so it is frozen at ``j Im s``
  (``evaluation="real"``), which differs from the exact pole by a term of first order in ζ
  times the slope of K*(ω); for rational models ``evaluation="complex"`` freezes it at ``s``
  itself and converges to the exact pole (the test that the two methods agree).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..units import hz_from_rad_s
from .dynamic_system import FrequencyDependentSystem, rational_at
from .modal import ModalResult, modal_analysis

__all__ = ["ComplexMode", "ComplexModes", "complex_modes", "iterate_mode", "EVALUATIONS",
           "ITERATION_TOLERANCE", "MAX_ITERATIONS"]

EVALUATIONS = ("real", "complex")

ITERATION_TOLERANCE = 1e-11
"""Relative change of the pole at which the per-mode iteration stops."""

MAX_ITERATIONS = 60


@dataclass(frozen=True)
class ComplexMode:
    """One pole of the frequency-dependent system.

    Attributes
    ----------
    pole : complex [rad/s]
        ``s`` (the one of a conjugate pair with ``Im s ≥ 0``).
    kind : str
        ``"structural"`` (a mode of the bodies) or ``"mount internal"``.
    label : str
        The reference mode's label, or the mount axis (``"front w"``) of an internal state.
    reference_hz : float or None [Hz]
        The matching reference mode's frequency (structural modes).
    iterations : int
        Per-mode iterations (0 for an internal state).
    converged : bool
    """

    pole: complex
    kind: str
    label: str
    reference_hz: float | None
    iterations: int
    converged: bool

    @property
    def frequency_hz(self) -> float:
        """Natural frequency ``|s| / 2π`` [Hz]."""
        return float(hz_from_rad_s(abs(self.pole)))

    @property
    def damped_frequency_hz(self) -> float:
        """Damped frequency ``|Im s| / 2π`` [Hz] (≈ 0 for a real pole, whose sign means nothing)."""
        return float(hz_from_rad_s(abs(self.pole.imag)))

    @property
    def damping_ratio(self) -> float:
        """``ζ = −Re s / |s|`` [-] (1 for a real, decaying pole)."""
        return float(-self.pole.real / abs(self.pole)) if self.pole != 0 else 0.0

    def to_dict(self) -> dict:
        return {"kind": self.kind, "label": self.label,
                "frequency_hz": _round(self.frequency_hz),
                "damped_frequency_hz": _round(self.damped_frequency_hz),
                "damping_ratio": _round(self.damping_ratio),
                "reference_frequency_hz": None if self.reference_hz is None
                else _round(self.reference_hz),
                "pole_rad_s": [_round(self.pole.real), _round(self.pole.imag)],
                "iterations": self.iterations, "converged": self.converged}


def _round(x: float) -> float:
    return float(f"{x:.10g}")


@dataclass(frozen=True)
class ComplexModes:
    """The complex modes of one system beside its modes at the reference frequency.

    Attributes
    ----------
    system : str
    method : str
        ``"state space"`` (exact, rational models) or ``"iteration"``.
    reference_hz : float or None [Hz]
        The common reference frequency of the terms (None if they differ).
    reference : ModalResult
        Undamped modes with every K*(ω) frozen at ``reference_hz``.
    modes : tuple of ComplexMode
        Structural modes in the order of the reference modes, then internal states by
        frequency.
    """

    system: str
    method: str
    reference_hz: float
    reference: ModalResult
    modes: tuple

    @property
    def structural(self) -> tuple:
        return tuple(m for m in self.modes if m.kind == "structural")

    @property
    def internal(self) -> tuple:
        return tuple(m for m in self.modes if m.kind != "structural")

    def to_dict(self) -> dict:
        return {"system": self.system, "method": self.method,
                "reference_hz": self.reference_hz, "modes": [m.to_dict() for m in self.modes]}


def _mac(M, phi, psi) -> float:
    num = abs(np.conj(phi) @ M @ psi) ** 2
    den = np.real(np.conj(phi) @ M @ phi) * np.real(np.conj(psi) @ M @ psi)
    return float(num / den) if den > 0 else 0.0


def _frozen(system: FrequencyDependentSystem, s_eval: complex, evaluation: str):
    """The poles and shapes of ``s² M + s C₀ + K_f`` with the terms' K* frozen at ``s_eval``.

    Only the mount terms are frozen; the constant viscous damping C₀ (suspensions, viscous
    mounts) stays ``s C₀``, exactly, through the companion form of the quadratic problem.
    """
    b = system.base
    if evaluation == "complex":
        k = np.array([rational_at(t.rational, s_eval)[0] for t in system.terms], dtype=complex)
    else:
        k = system.axis_stiffness([abs(s_eval.imag) / (2.0 * np.pi)])[0]
    K = b.K + 1j * b.H + np.tensordot(k, system.units, axes=([0], [0]))
    n = system.size
    M_inv = np.linalg.inv(system.M)
    companion = np.zeros((2 * n, 2 * n), dtype=complex)
    companion[:n, n:] = np.eye(n)
    companion[n:, :n] = -M_inv @ K
    companion[n:, n:] = -M_inv @ b.C
    from scipy.linalg import eig  # here: `analyze` without dynamic mounts never imports it

    poles, vectors = eig(companion)
    return poles, vectors[:n]


def iterate_mode(system: FrequencyDependentSystem, start_hz: float, shape: np.ndarray,
                 evaluation: str = "real") -> tuple:
    """Follow one mode from a reference mode to a self-consistent pole.

    Parameters
    ----------
    system : FrequencyDependentSystem
    start_hz : float [Hz]
        The reference mode's frequency.
    shape : (n,) array
        The reference mode's shape (the mode is followed by MAC against the last shape).
    evaluation : {"real", "complex"}
        Freeze K̄ at ``j Im s`` (tables) or at ``s`` (rational models: exact).

    Returns
    -------
    pole : complex [rad/s]
    iterations : int
    converged : bool
    """
    if evaluation not in EVALUATIONS:
        raise ValueError(f"Bad value of evaluation: {evaluation!r}. Valid options are "
                         f"{EVALUATIONS}.")
    current = {"shape": np.asarray(shape, dtype=complex)}

    def follow(s_eval: complex) -> complex:
        poles, V = _frozen(system, s_eval, evaluation)
        macs = [_mac(system.M, current["shape"], V[:, k]) if poles[k].imag > 0.0 else -1.0
                for k in range(V.shape[1])]
        k = int(np.argmax(macs))
        current["shape"] = V[:, k]
        return complex(poles[k])

    def point(s: complex) -> complex:  # where K̄ is frozen for a pole s
        return s if evaluation == "complex" else complex(0.0, s.imag)

    # Secant steps on the mismatch F(x) = point(σ(x)) − x (purely imaginary for "real"), from
    # the reference frequency and one fixed-point step.
    x0 = complex(0.0, 2.0 * np.pi * start_hz)
    s = follow(x0)
    F0 = point(s) - x0
    x1 = x0 + F0
    for iteration in range(1, MAX_ITERATIONS + 1):
        s = follow(x1)
        F1 = point(s) - x1
        if abs(F1) <= ITERATION_TOLERANCE * abs(s):
            return s, iteration, True
        denominator = F1 - F0
        step = -F1 * (x1 - x0) / denominator if denominator != 0 else F1
        x0, F0 = x1, F1
        x1 = x1 + step
        if x1.imag <= 0.0:  # a wild secant step: fall back to the fixed-point step
            x1 = x0 + F1
    return s, MAX_ITERATIONS, False


REAL_POLE = 1e-3
"""A pole with ``|Im s| ≤ REAL_POLE · |s|`` counts as real (an internal relaxation; hysteretic
damping elsewhere, which is not causal, moves such poles slightly off the real axis)."""


def _positive_half(poles: np.ndarray) -> np.ndarray:
    """Indices of one pole per conjugate pair (``Im s > 0``) and of each real pole once.

    With hysteretic damping the mirror of a mode is not its conjugate (``−jω + ωη/2`` against
    ``jω − ωη/2``), so the pair is recognised by the sign of ``Im s`` alone.
    """
    size = np.maximum(np.abs(poles), 1e-300)
    real = np.abs(poles.imag) <= REAL_POLE * size
    kept = list(np.flatnonzero(~real & (poles.imag > 0.0)))
    taken: list = []
    for i in np.flatnonzero(real):
        if any(abs(poles[i] - np.conj(poles[j])) <= 1e-6 * size[i] and abs(poles[i].imag) > 0
               for j in taken):
            continue  # the conjugate of a real pole already kept
        taken.append(i)
    return np.array(sorted(kept + taken), dtype=int)


def complex_modes(system: FrequencyDependentSystem, conventions, method: str = "auto",
                  evaluation: str | None = None) -> ComplexModes:
    """The complex modes of a system beside its reference modes (module docstring).

    Parameters
    ----------
    system : FrequencyDependentSystem
    conventions : Conventions
        For the mode labels.
    method : {"auto", "state space", "iteration"}
        ``"auto"``: the state space when every model is rational.
    evaluation : {"real", "complex"}, optional
        Of the iteration; default ``"complex"`` for rational models, else ``"real"``.

    Returns
    -------
    ComplexModes
    """
    reference = modal_analysis(system.reference(), conventions)
    if method == "auto":
        method = "state space" if system.is_rational else "iteration"
    if evaluation is None:
        evaluation = "complex" if system.is_rational else "real"
    iterated = [iterate_mode(system, f, reference.shapes[:, r], evaluation)
                for r, f in enumerate(reference.frequencies_hz)]
    if method == "iteration":
        modes = tuple(ComplexMode(s, "structural", reference.labels[r],
                                  float(reference.frequencies_hz[r]), it, ok)
                      for r, (s, it, ok) in enumerate(iterated))
        return ComplexModes(system.name, method, system.common_reference_hz, reference, modes)
    if method != "state space":
        raise ValueError(f"Bad value of method: {method!r}. Valid options are 'auto', "
                         "'state space', 'iteration'.")
    ss = system.state_space()
    poles, W = np.linalg.eig(ss.A)
    keep = _positive_half(poles)
    cost = np.abs(np.array([s for s, _, _ in iterated])[:, None] - poles[keep][None, :])
    from scipy.optimize import linear_sum_assignment  # here, as eig above: imported on use

    rows, cols = linear_sum_assignment(cost)
    structural = {int(keep[c]): r for r, c in zip(rows, cols)}
    modes = []
    for r in range(len(iterated)):
        index = next(i for i, rr in structural.items() if rr == r)
        _, it, ok = iterated[r]
        modes.append(ComplexMode(complex(poles[index]), "structural", reference.labels[r],
                                 float(reference.frequencies_hz[r]), it, ok))
    internal = []
    for i in keep:
        if int(i) in structural:
            continue
        shares = np.abs(W[:, i]) ** 2
        owned = [shares[ss.owner == t].sum() for t in range(len(system.terms))]
        label = system.terms[int(np.argmax(owned))].label if owned else "?"
        internal.append(ComplexMode(complex(poles[i]), "mount internal", label, None, 0, True))
    internal.sort(key=lambda m: m.frequency_hz)
    return ComplexModes(system.name, method, system.common_reference_hz, reference,
                        tuple(modes) + tuple(internal))
