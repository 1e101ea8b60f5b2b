"""The terminal report of ``mountopt analyze``."""

from __future__ import annotations

import numpy as np

from ..conventions import DOF_SYMBOLS

__all__ = ["format_analysis"]

_TITLES = {
    "grounded": "Grounded powerplant (chassis held fixed, 6 dof)",
    "blocked_chassis": "Blocked chassis (powerplant held fixed, 6 dof)",
    "coupled": "Coupled powerplant + chassis (12 dof)",
}


def _frequency_table(result) -> list[str]:
    lines = [f"  {'mode':>4}  {'f [Hz]':>8}  {'energy [%]':>10}  label"]
    for i, (f, label, share) in enumerate(
        zip(result.frequencies_hz, result.labels, result.dominant_energy_percent), start=1
    ):
        lines.append(f"  {i:>4}  {f:8.3f}  {share:10.1f}  {label}")
    return lines


def _energy_table(result) -> list[str]:
    n = result.energy_percent.shape[1]
    header = "  " + f"{'dof':<16}" + "".join(f"{i:>7}" for i in range(1, n + 1))
    lines = ["  Kinetic-energy distribution [%] (rows: dofs, columns: modes)", header]
    for label, row in zip(result.dof_labels, result.energy_percent):
        lines.append("  " + f"{label:<16}" + "".join(f"{v:7.1f}" for v in row))
    return lines


def format_analysis(analysis) -> str:
    """Human-readable report: frequencies with labels, energy distribution and TRA."""
    vehicle = analysis.vehicle
    conv = vehicle.conventions
    lines = [
        f"mountopt analysis of '{vehicle.name}'",
        f"  conventions: Euler {conv.euler_sequence}, products of inertia "
        f"'{conv.product_of_inertia}', torque axis {np.round(conv.torque_axis, 4).tolist()}",
    ]
    if getattr(analysis, "operating_point", None) is not None:
        lines.append(f"  mount rates: dynamic rates at the equilibrium of load case "
                     f"'{analysis.operating_point}' (docs/loads.md)")
    for name, result in analysis.systems.items():
        lines += ["", _TITLES[name]]
        lines += _frequency_table(result)
        lines += [""] + _energy_table(result)
    tra = analysis.tra
    rot = ", ".join(f"{s}={v:+.3f}" for s, v in zip(DOF_SYMBOLS[3:], tra.axis))
    lines += [
        "",
        "Torque roll axis (eqs. 26-27)",
        f"  direction (rotation part): {rot}",
        f"  decoupling residual: {tra.residual:.3e}  (0 = TRA is a mode)",
        f"  TRA mode: #{tra.mode_index + 1} at {tra.mode_frequency_hz:.3f} Hz, "
        f"{100 * tra.energy_fraction:.1f} % of its energy along the TRA",
        f"  Rayleigh frequency along the TRA: {tra.rayleigh_frequency_hz:.3f} Hz",
    ]
    return "\n".join(lines) + "\n"
