"""Exact local sensitivities of the grounded frequencies (docs/robust.md).

For a mass-normalised mode φ (``φᵀ M φ = 1``) and a parameter that does not move ``M``,
``∂λ/∂p = φᵀ (∂K/∂p) φ``. A rate: ``∂K/∂k_j = b_j b_jᵀ``; a position component ``c`` of mount
*i*: ``∂K/∂p_c = Σ_a k_a (∂b_a b_aᵀ + b_a ∂b_aᵀ)`` with ``∂b_aᵀ = π_a [0 | ∂A/∂r_c]``; an angle
about the mount's local axis c (``Π' = exp([α]×) Π``, at α = 0): ``∂Π = [e_c]× Π``, so
``∂b_aᵀ = ([e_c]× Π)_a T``. In both, ``∂λ = 2 Σ_a k_a (b_aᵀφ)(∂b_aᵀφ)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..units import DEG, MM
from .batch import batched_modes, mount_rows, nominal

__all__ = ["Sensitivities", "sensitivities"]


@dataclass(frozen=True)
class Sensitivities:
    """Sensitivities of the 6 grounded frequencies (sorted modes).

    Attributes
    ----------
    frequencies_hz : (6,) array [Hz]
    labels : list of str
        Mode labels at the nominal point (dominant dof index names).
    rate_percent_per_percent : (n, 3, 6) array [%/%]
        ``(k / f) ∂f/∂k`` for mount i, local axis a, mode r.
    position_hz_per_mm : (n, 3, 6) array [Hz/mm]
        ``∂f/∂p`` for mount i, global component c, mode r.
    angle_hz_per_deg : (n, 3, 6) array [Hz/deg]
        ``∂f/∂α`` for mount i, rotation about its local axis c, mode r.
    """

    frequencies_hz: np.ndarray
    rate_percent_per_percent: np.ndarray
    position_hz_per_mm: np.ndarray
    angle_hz_per_deg: np.ndarray

    def table(self, mount_names) -> str:
        """The normalised table: one row per parameter, one column per mode."""
        head = "parameter".ljust(24) + "".join(f"   mode {r + 1:>2}" for r in range(6))
        lines = [head, "".ljust(24) + "".join(f"{f:10.3f}" for f in self.frequencies_hz)
                 + "  Hz"]
        for i, m in enumerate(mount_names):
            for a, axis in enumerate("uvw"):
                lines.append(f"{m} k_{axis} [%/%]".ljust(24) + "".join(
                    f"{v:10.4f}" for v in self.rate_percent_per_percent[i, a]))
        for i, m in enumerate(mount_names):
            for c, axis in enumerate("xyz"):
                lines.append(f"{m} {axis} [Hz/mm]".ljust(24) + "".join(
                    f"{v:10.4f}" for v in self.position_hz_per_mm[i, c]))
        for i, m in enumerate(mount_names):
            for c, axis in enumerate("uvw"):
                lines.append(f"{m} angle {axis} [Hz/deg]".ljust(24) + "".join(
                    f"{v:10.4f}" for v in self.angle_hz_per_deg[i, c]))
        return "\n".join(lines)

    def to_dict(self, mount_names) -> dict:
        return {"frequencies_hz": self.frequencies_hz.tolist(),
                "rate_percent_per_percent": {m: self.rate_percent_per_percent[i].tolist()
                                             for i, m in enumerate(mount_names)},
                "position_hz_per_mm": {m: self.position_hz_per_mm[i].tolist()
                                       for i, m in enumerate(mount_names)},
                "angle_hz_per_deg": {m: self.angle_hz_per_deg[i].tolist()
                                     for i, m in enumerate(mount_names)}}


def _lever_derivatives() -> np.ndarray:
    """``∂A/∂r_c`` (3, 3, 3) of eq. (5)'s ``A(r)`` (linear in r)."""
    dA = np.zeros((3, 3, 3))
    for c in range(3):
        e = np.zeros(3)
        e[c] = 1.0
        dA[c] = mount_rows(e, np.eye(3))[:, 3:]
    return dA


def sensitivities(vehicle) -> Sensitivities:
    """Exact ``∂f/∂k`` (normalised) and ``∂f/∂p`` of the grounded modes of a vehicle."""
    nom = nominal(vehicle)
    r = nom.positions - nom.cg
    B = mount_rows(r, nom.rotations)  # (n, 3, 6)
    K = np.einsum("nai,na,naj->ij", B, nom.stiffness, B)
    modes = batched_modes(K[None], nom.M)
    lam, phi = modes.eigenvalues[0], modes.shapes[0]
    f = np.sqrt(lam) / (2.0 * np.pi)
    bphi = np.einsum("nai,ir->nar", B, phi)  # b_aᵀ φ_r
    dlam_dk = bphi**2
    rate = nom.stiffness[:, :, None] * dlam_dk / (2.0 * lam)  # (k/f) df/dk = (k/2λ) dλ/dk
    dA = _lever_derivatives()
    # ∂b_aᵀ φ = π_a ∂A/∂r_c φ_rot;  ∂λ = Σ_a k_a 2 (b_aᵀφ)(∂b_aᵀφ)
    dbphi = np.einsum("nab,cbd,dr->ncar", nom.rotations, dA, phi[3:, :])
    dlam_dp = 2.0 * np.einsum("na,nar,ncar->ncr", nom.stiffness, bphi, dbphi)
    position = dlam_dp / (8.0 * np.pi**2 * f) * MM  # df = dλ / (8π² f), per mm
    E = np.array([[[0, 0, 0], [0, 0, -1], [0, 1, 0]], [[0, 0, 1], [0, 0, 0], [-1, 0, 0]],
                  [[0, -1, 0], [1, 0, 0], [0, 0, 0]]], dtype=float)  # [e_c]×
    dB = mount_rows(r[:, None, :], np.einsum("cab,nbd->ncad", E, nom.rotations))  # (n,c,3,6)
    dlam_da = 2.0 * np.einsum("na,nar,ncai,ir->ncr", nom.stiffness, bphi, dB, phi)
    angle = dlam_da / (8.0 * np.pi**2 * f) * DEG
    return Sensitivities(f, rate, position, angle)
