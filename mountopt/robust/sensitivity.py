"""Exact local sensitivities of the grounded modes, KED shares and TRA metrics (docs/robust.md).

Every derivative comes from :mod:`.derivatives` at the nominal point (no finite differences):
``∂λ_r = φ_rᵀ ∂K φ_r``, the energy shares from the first-order shape derivative, eq. (27)'s
residual and the TRA–eTRA misalignment from ``∂(Kq)`` and ``∂(K⁻¹T_A)``. ``∂K`` with respect to
a rate ``k_j`` is ``b_j b_jᵀ``; to a position component, ``Σ_a k_a (∂b_a b_aᵀ + b_a ∂b_aᵀ)`` with
``∂b_aᵀ = π_a [0 | ∂A/∂r_c]``; to a rotation about the mount's local axis c
(``Π' = exp([α]×) Π``, at α = 0), ``∂Π = [e_c]× Π``.

Units of the table: a frequency in % per % of a rate, Hz per mm, Hz per deg; a KED share in
percentage points per % of a rate, per mm, per deg; the residual ρ [-] and the misalignment
[deg] per % of a rate, per mm, per deg.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.modal import mode_labels, system_mode_labels
from ..analysis.tra import tra_direction
from ..report.tables import Table
from ..units import DEG, MM
from .batch import nominal, whitening
from .derivatives import modal_derivatives, stiffness_derivatives, tra_derivatives
from .tolerances import Tolerances

__all__ = ["Sensitivities", "sensitivities", "PER_UNIT", "UNIT_NAMES"]

PER_UNIT = np.array([0.01] * 3 + [MM] * 3 + [DEG] * 3)
"""The step of each of a mount's 9 parameters the table is per: 1 % of a rate, 1 mm, 1 deg."""

UNIT_NAMES = ("%",) * 3 + ("mm",) * 3 + ("deg",) * 3


@dataclass(frozen=True)
class Sensitivities:
    """Sensitivities of the 6 grounded modes (sorted) and of the TRA metrics.

    Attributes
    ----------
    frequencies_hz : (6,) array [Hz]
    labels : tuple of str
        Nominal mode labels (dominant dof).
    purity_percent : (6,) array [%]
        Share of each mode's kinetic energy in its label's dof.
    tra_residual : float [-]
    misalignment_deg : float [deg]
    rate_percent_per_percent : (n, 3, 6) array [%/%]
        ``(k / f) ∂f/∂k`` for mount i, local axis a, mode r.
    position_hz_per_mm : (n, 3, 6) array [Hz/mm]
        ``∂f/∂p`` for mount i, global component c, mode r.
    angle_hz_per_deg : (n, 3, 6) array [Hz/deg]
        ``∂f/∂α`` for mount i, rotation about its local axis c, mode r.
    purity_per_unit : (n, 9, 6) array [percentage points per %, mm, deg]
        ``∂(purity_r)`` per :data:`PER_UNIT` of each of mount i's 9 parameters.
    residual_per_unit : (n, 9) array [- per %, mm, deg]
        ``∂ρ``; nan where ρ = 0 (not differentiable).
    misalignment_per_unit : (n, 9) array [deg per %, mm, deg]
        ``∂θ``; nan where θ = 0.
    """

    frequencies_hz: np.ndarray
    labels: tuple
    purity_percent: np.ndarray
    tra_residual: float
    misalignment_deg: float
    rate_percent_per_percent: np.ndarray
    position_hz_per_mm: np.ndarray
    angle_hz_per_deg: np.ndarray
    purity_per_unit: np.ndarray
    residual_per_unit: np.ndarray
    misalignment_per_unit: np.ndarray

    def frequency_per_unit(self) -> np.ndarray:
        """``(n, 9, 6)``: the three frequency blocks in one array (% per %, Hz/mm, Hz/deg)."""
        return np.concatenate([self.rate_percent_per_percent, self.position_hz_per_mm,
                               self.angle_hz_per_deg], axis=1)

    def tables(self, mount_names) -> list:
        """The two normalised tables (:class:`~mountopt.report.tables.Table`): frequencies,
        and the KED purities with the TRA residual and misalignment; one row per parameter."""
        names = Tolerances.parameter_names(mount_names)
        units = list(UNIT_NAMES) * len(mount_names)
        f = self.frequency_per_unit().reshape(-1, 6)
        modes = [f"mode {r + 1}" for r in range(6)]
        named = "; modes " + ", ".join(f"{r + 1} {lab}" for r, lab in enumerate(self.labels))
        f_units = ["%/%"] * 3 + ["Hz/mm"] * 3 + ["Hz/deg"] * 3
        freq = Table(
            "sensitivity of the grounded frequencies (exact; rates % per %, positions Hz per "
            "mm, angles Hz per deg); nominal " + ", ".join(f"{x:.3f}" for x in
                                                           self.frequencies_hz) + " Hz" + named,
            (("parameter", ""), ("unit", "")) + tuple((m, "") for m in modes),
            tuple((p, u, *map(float, row)) for p, u, row in
                  zip(names, f_units * len(mount_names), f)))
        purity = self.purity_per_unit.reshape(-1, 6)
        shape = Table(
            "sensitivity of the KED purities (percentage points per unit), of the TRA residual "
            "and of the TRA-eTRA misalignment (exact); nominal purity "
            + ", ".join(f"{x:.1f}" for x in self.purity_percent)
            + f" %, residual {self.tra_residual:.4f}, misalignment {self.misalignment_deg:.3f} deg"
            + named,
            (("parameter", ""), ("per", "")) + tuple((f"purity {r + 1}", "points") for r in range(6))
            + (("TRA residual", "-"), ("misalignment", "deg")),
            tuple((p, u, *map(float, row), float(a), float(b)) for p, u, row, a, b in
                  zip(names, units, purity, self.residual_per_unit.ravel(),
                      self.misalignment_per_unit.ravel())))
        return [freq, shape]

    def table(self, mount_names) -> str:
        """Both tables as terminal text."""
        return "\n".join(t.to_text(4) for t in self.tables(mount_names))

    def to_dict(self, mount_names) -> dict:
        per = lambda a: {m: a[i].tolist() for i, m in enumerate(mount_names)}  # noqa: E731
        return {"frequencies_hz": self.frequencies_hz.tolist(), "labels": list(self.labels),
                "purity_percent": self.purity_percent.tolist(),
                "tra_residual": self.tra_residual, "misalignment_deg": self.misalignment_deg,
                "rate_percent_per_percent": per(self.rate_percent_per_percent),
                "position_hz_per_mm": per(self.position_hz_per_mm),
                "angle_hz_per_deg": per(self.angle_hz_per_deg),
                "parameters_per_mount": [p.split(" ", 1)[1] for p in
                                         Tolerances.parameter_names(["m"])],
                "per": list(UNIT_NAMES),
                "purity_points_per_unit": per(self.purity_per_unit),
                "tra_residual_per_unit": per(self.residual_per_unit),
                "misalignment_deg_per_unit": per(self.misalignment_per_unit)}


def sensitivities(vehicle) -> Sensitivities:
    """Exact sensitivities of the grounded modes and TRA metrics of a vehicle (nominal point)."""
    nom = nominal(vehicle)
    n = len(vehicle.mounts)
    K, dK = stiffness_derivatives(nom, np.zeros(9 * n))
    md = modal_derivatives(K, dK, nom.M, whitening(nom.M))
    lam = md.eigenvalues
    f = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
    dlam = md.d_eigenvalues.reshape(n, 9, 6)
    rate = dlam[:, 0:3] / (2.0 * lam)  # (k/f) ∂f/∂k = (1/2λ) ∂λ/∂ρ (ρ: relative rate)
    df = dlam / (8.0 * np.pi**2 * f)  # ∂f = ∂λ / (8π² f)
    dof = md.energy.argmax(axis=0)
    modes = np.arange(6)
    purity = 100.0 * md.d_energy[:, dof, modes].reshape(n, 9, 6) * PER_UNIT[:, None]
    q = tra_direction(nom.M, vehicle.conventions.torque_axis)
    tra = tra_derivatives(K, dK, nom.M, q, np.linalg.inv(nom.M), q[3:],
                          np.asarray(vehicle.conventions.torque_axis, dtype=float))
    labels = mode_labels(100.0 * md.energy, system_mode_labels(vehicle.conventions, "grounded"))
    return Sensitivities(f, labels, 100.0 * md.energy[dof, modes], tra.residual,
                         tra.misalignment_deg, rate, df[:, 3:6] * MM, df[:, 6:9] * DEG, purity,
                         tra.d_residual.reshape(n, 9) * PER_UNIT,
                         tra.d_misalignment_deg.reshape(n, 9) * PER_UNIT)
