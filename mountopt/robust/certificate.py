"""The rate certificate and the position/angle outer bound (docs/robust.md).

* :func:`certified_ranges`: every sorted natural frequency of every system over the rate box,
  exactly, from the two vertices ``k_lo`` and ``k_hi`` (Courant–Fischer: each sorted eigenvalue
  of ``(K, M)`` is non-decreasing in every rate).
* :func:`weyl_bound`: a certified bound ``ε ≥ ‖ΔK̃‖₂`` over the position/angle (and rate) box
  of any system (grounded, blocked chassis, coupled), so
  ``λ_i ∈ [λ_i(k_lo) − ε, λ_i(k_hi) + ε]`` (Weyl's inequality).
* :func:`geometry_worst_case`: attained extremes of every frequency of a system over the whole
  box, by batched sampling and L-BFGS-B refinement (exact gradients), with the gap to the outer
  bound.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.run import analyze
from ..design.robust import Perturbation, perturbed
from ..units import hz_from_rad_s
from .batch import (batched_modes, nominal, sampled_modes, system_mount_rows,
                    system_rows, system_stiffness, whitening)
from .derivatives import modal_derivatives, stiffness_derivatives
from .search import refine

__all__ = ["perturbed_vehicle", "CertifiedRange", "certified_ranges", "weyl_bound",
           "WorstCase", "geometry_worst_case", "ked_worst_case", "box_samples", "unpack"]


def perturbed_vehicle(vehicle, rate_factor, position_delta=None, angle=None):
    """The vehicle with every mount's rates, positions and angles perturbed.

    Parameters
    ----------
    vehicle : Vehicle
    rate_factor : (n, 3) array [-]
        ``k = k₀ (1 + rate_factor)``.
    position_delta : (n, 3) array [m], optional
    angle : (n, 3) array [rad], optional
        Rotation about the mount's local axes, ``Π' = exp([α]×) Π``.
    """
    return perturbed(vehicle, Perturbation(rate_factor, position_delta, angle))


def unpack(u: np.ndarray, n_mounts: int):
    """A flat parameter vector (or stack) of the box → (rates, positions, angles), each
    ``(..., n, 3)`` (order of :meth:`Tolerances.lower`)."""
    u = np.asarray(u, dtype=float).reshape(u.shape[:-1] + (n_mounts, 9))
    return u[..., 0:3], u[..., 3:6], u[..., 6:9]


@dataclass(frozen=True)
class CertifiedRange:
    """The exact range of every sorted frequency of one system over the rate box.

    Attributes
    ----------
    system : str
    nominal_hz, lower_hz, upper_hz : (n,) arrays [Hz]
        Nominal frequencies and the certified range ``[f_i(k_lo), f_i(k_hi)]``.
    labels_nominal, labels_lower, labels_upper : tuple of str
        Dominant-energy labels at the nominal rates and at the two vertices.
    """

    system: str
    nominal_hz: np.ndarray
    lower_hz: np.ndarray
    upper_hz: np.ndarray
    labels_nominal: tuple
    labels_lower: tuple
    labels_upper: tuple

    @property
    def label_changes(self) -> list:
        """Mode indices (0-based) whose label differs between the vertices or the nominal."""
        return [i for i, (a, b, c) in enumerate(zip(self.labels_nominal, self.labels_lower,
                                                    self.labels_upper)) if not a == b == c]

    def to_dict(self) -> dict:
        return {"system": self.system, "nominal_hz": self.nominal_hz.tolist(),
                "lower_hz": self.lower_hz.tolist(), "upper_hz": self.upper_hz.tolist(),
                "labels_nominal": list(self.labels_nominal),
                "labels_lower": list(self.labels_lower),
                "labels_upper": list(self.labels_upper),
                "label_changes": [i + 1 for i in self.label_changes]}


def certified_ranges(vehicle, tolerances) -> dict:
    """Exact range of every sorted natural frequency over the rate box: two evaluations.

    Parameters
    ----------
    vehicle : Vehicle
    tolerances : Tolerances

    Returns
    -------
    dict
        System name → :class:`CertifiedRange` (every system the vehicle has).
    """
    base = analyze(vehicle)
    lo = analyze(perturbed_vehicle(vehicle, tolerances.rate_lo))
    hi = analyze(perturbed_vehicle(vehicle, tolerances.rate_hi))
    out = {}
    for name, modal in base.systems.items():
        out[name] = CertifiedRange(name, modal.frequencies_hz, lo.systems[name].frequencies_hz,
                                   hi.systems[name].frequencies_hz, modal.labels,
                                   lo.systems[name].labels, hi.systems[name].labels)
    return out


def weyl_bound(vehicle, tolerances, system: str = "grounded") -> float:
    """A certified ``ε ≥ max ‖K̃(box point) − K̃(same rates, nominal geometry)‖₂`` [rad²/s²].

    ``K̃ = W K W``, ``W = M^{-1/2}`` of the system (``"grounded"``, ``"blocked_chassis"`` or
    ``"coupled"``; :func:`~mountopt.robust.batch.system_rows`). Per mount, with ``A = T W``
    (``T`` the mount's rows with ``Π = I``) and ``G = Πᵀ diag(k) Π``: ``‖ΔA‖ ≤ |δ|₂ ‖D W‖₂``
    (``D`` the rotation rows the lever arms act on), ``‖ΔG‖ ≤ 2 k_max · 2 sin(|α|₂/2)`` and
    ``‖A'ᵀG'A' − AᵀGA‖ ≤ k_max ‖ΔA‖ (2‖A‖ + ‖ΔA‖) + ‖A‖² ‖ΔG‖`` (docs/robust.md). The
    suspensions do not move, so they drop out of ``ΔK̃``.
    """
    nom = nominal(vehicle)
    rows = system_rows(vehicle, system, nom)
    W = whitening(rows.M)
    w_rot = np.linalg.norm(rows.rotation_rows @ W, 2)
    T = system_mount_rows(rows, nom.positions, np.broadcast_to(np.eye(3), nom.rotations.shape))
    eps = 0.0
    for i in range(len(vehicle.mounts)):
        a_norm = np.linalg.norm(T[i] @ W, 2)
        k_max = float(np.max(nom.stiffness[i] * (1.0 + tolerances.rate_hi[i])))
        d_a = np.linalg.norm(tolerances.position[i]) * w_rot
        d_pi = 2.0 * np.sin(min(np.linalg.norm(tolerances.angle[i]), np.pi) / 2.0)
        d_g = 2.0 * k_max * d_pi
        eps += k_max * d_a * (2.0 * a_norm + d_a) + a_norm**2 * d_g
    return float(eps)


@dataclass(frozen=True)
class WorstCase:
    """Extremes of every frequency of one system over the whole box (rates, positions, angles).

    Attributes
    ----------
    found_lower_hz, found_upper_hz : (N,) arrays [Hz]
        Attained extremes (sampling and L-BFGS-B with exact gradients from several starts): the
        true extreme is at or beyond them.
    bound_lower_hz, bound_upper_hz : (N,) arrays [Hz]
        Certified outer bound (rate vertices widened by Weyl's ``ε``).
    epsilon : float [rad²/s²]
    samples : int
        Box points evaluated by the sampling stage.
    system : str
        ``"grounded"``, ``"blocked_chassis"`` or ``"coupled"``.
    """

    found_lower_hz: np.ndarray
    found_upper_hz: np.ndarray
    bound_lower_hz: np.ndarray
    bound_upper_hz: np.ndarray
    epsilon: float
    samples: int
    system: str = "grounded"

    @property
    def gap_hz(self) -> np.ndarray:
        """Largest gap between the outer bound and the attained extreme, per mode [Hz]."""
        return np.maximum(self.found_lower_hz - self.bound_lower_hz,
                          self.bound_upper_hz - self.found_upper_hz)

    def to_dict(self) -> dict:
        return {"found_lower_hz": self.found_lower_hz.tolist(),
                "found_upper_hz": self.found_upper_hz.tolist(),
                "bound_lower_hz": self.bound_lower_hz.tolist(),
                "bound_upper_hz": self.bound_upper_hz.tolist(),
                "gap_hz": self.gap_hz.tolist(), "epsilon_rad2_s2": self.epsilon,
                "samples": self.samples, "system": self.system}


def _hz(lam):
    return hz_from_rad_s(np.sqrt(np.clip(lam, 0.0, None)))


def box_samples(tolerances, samples: int, seed: int) -> np.ndarray:
    """Uniform points of the box, a quarter with the rates at the low vertex and a quarter at
    the high one (random geometry): the flat parameters of :meth:`Tolerances.lower`."""
    n = tolerances.n_mounts
    lo, hi = tolerances.lower(), tolerances.upper()
    u = lo + (hi - lo) * np.random.default_rng(seed).random((samples, lo.size))
    u3 = u.reshape(samples, n, 9)  # a view
    u3[0::4, :, 0:3] = tolerances.rate_lo
    u3[1::4, :, 0:3] = tolerances.rate_hi
    return u


def ked_worst_case(vehicle, tolerances, samples: int = 4000, starts: int = 2,
                   seed: int = 1) -> np.ndarray:
    """Lowest KED purity [%] of every sorted grounded mode over the box, attained (sampling and
    L-BFGS-B with exact gradients from the ``starts`` worst samples): the true worst is at or
    below it. Per sorted index; :func:`mountopt.robust.worstcase.label_worst_case` follows each
    labelled mode instead."""
    nom = nominal(vehicle)
    W = whitening(nom.M)
    n = len(vehicle.mounts)

    def purity(points):
        rates, pos, ang = unpack(points, n)
        return sampled_modes(nom, rates, pos, ang, W).dominant_share

    def evaluate(p):
        md = modal_derivatives(*stiffness_derivatives(nom, p), nom.M, W)
        dof = md.energy.argmax(axis=0)  # the purity is the share of the dominant dof
        modes = np.arange(dof.size)
        return md.energy[dof, modes], md.d_energy[:, dof, modes].T

    u = box_samples(tolerances, samples, seed)
    return 100.0 * refine(evaluate, u, purity(u), tolerances.lower(), tolerances.upper(),
                          starts, sign=1.0)[0]


def geometry_worst_case(vehicle, tolerances, samples: int = 4000, starts: int = 2,
                        seed: int = 1, system: str = "grounded") -> WorstCase:
    """Attained and certified extremes of every frequency of one system over the whole box.

    Sampling: the two rate vertices with random geometry and ``samples`` uniform points, in one
    batch (the system's stiffness of every sample from its rows, one batched eigen-solve of the
    whitened stack); then, for each mode and side, L-BFGS-B (bounded, from the ``starts`` best
    samples, exact gradients ``∂λ_i = φ_iᵀ ∂K φ_i``) maximises or minimises λ_i. ``system``:
    ``"grounded"``, ``"blocked_chassis"`` or ``"coupled"`` (the last two need a chassis).
    """
    nom = nominal(vehicle)
    rows = system_rows(vehicle, system, nom)
    W = whitening(rows.M)
    n = len(vehicle.mounts)
    lo, hi = tolerances.lower(), tolerances.upper()
    u = box_samples(tolerances, samples, seed)

    def lams(points):
        rates, pos, ang = unpack(points, n)
        if system == "grounded":  # the Monte Carlo's path (compiled when allowed)
            return sampled_modes(nom, rates, pos, ang, W).eigenvalues
        return batched_modes(system_stiffness(nom, rows, rates, pos, ang), rows.M, W).eigenvalues

    def evaluate(p):
        md = modal_derivatives(*stiffness_derivatives(nom, p, rows), rows.M, W)
        return md.eigenvalues, md.d_eigenvalues.T

    lam = lams(u)
    found_lo = refine(evaluate, u, lam, lo, hi, starts, sign=1.0)[0]
    found_hi = refine(evaluate, u, lam, lo, hi, starts, sign=-1.0)[0]
    eps = weyl_bound(vehicle, tolerances, system)
    rate_lo = lams(np.concatenate([tolerances.rate_lo, 0 * tolerances.position,
                                   0 * tolerances.angle], 1).ravel()[None, :])[0]
    rate_hi = lams(np.concatenate([tolerances.rate_hi, 0 * tolerances.position,
                                   0 * tolerances.angle], 1).ravel()[None, :])[0]
    return WorstCase(_hz(found_lo), _hz(found_hi), _hz(rate_lo - eps), _hz(rate_hi + eps), eps,
                     samples, system)
