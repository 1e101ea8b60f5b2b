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
    from ..analysis.decoupling import coincident_modes

    groups = coincident_modes(result)
    partner = {i: g for g in groups for i in g.indices}
    lines = [f"  {'mode':>4}  {'f [Hz]':>8}  {'energy [%]':>10}  label"]
    for i, (f, label, share) in enumerate(
        zip(result.frequencies_hz, result.labels, result.dominant_energy_percent)
    ):
        if i in partner:  # a double eigenvalue: label and share are round-off, not design
            others = "+".join(str(j + 1) for j in partner[i].indices if j != i)
            lines.append(f"  {i + 1:>4}  {f:8.3f}  {'—':>10}  (coincides with mode {others})")
        else:
            lines.append(f"  {i + 1:>4}  {f:8.3f}  {share:10.1f}  {label}")
    lines += [f"  note: {g.describe(result.dof_labels)}" for g in groups]
    return lines


def _energy_table(result) -> list[str]:
    n = result.energy_percent.shape[1]
    header = "  " + f"{'dof':<16}" + "".join(f"{i:>7}" for i in range(1, n + 1))
    lines = ["  Kinetic-energy distribution [%] (rows: dofs, columns: modes)", header]
    for label, row in zip(result.dof_labels, result.energy_percent):
        lines.append("  " + f"{label:<16}" + "".join(f"{v:7.1f}" for v in row))
    return lines


def _vector(v, scale=1.0, digits=1) -> str:
    return "[" + ", ".join(f"{scale * x:.{digits}f}" for x in v) + "]"


def _decoupling_lines(d, grounded) -> list[str]:
    """The engineer's decoupling metrics (docs/decoupling.md)."""
    lines = ["", "Decoupling in engineering terms (docs/decoupling.md)"]
    if d.tra_mode_coincident:
        lines.append("  TRA mode coincides with another mode: its energy share along the TRA is "
                     "not defined separately (see the note above)")
    else:
        bound = (f" (ρ and the frequency gaps allow at most {100 * d.tra_mode_leak_bound:.3g} % "
                 "off the TRA)" if d.tra_mode_leak_bound < 1.0 else "")
        lines.append(f"  TRA mode energy along the TRA: {100 * d.tra_mode_energy_fraction:.1f} %"
                     + bound)
    if d.etra is None:
        lines.append("  elastic torque axis: undefined (K(e) is singular: a free rigid motion)")
    else:
        lines += [
            f"  elastic torque axis (eTRA): direction {_vector(d.etra.direction, digits=3)}, "
            f"through {_vector(d.etra.point, 1e3)} mm, pitch {1e3 * d.etra.pitch:.3g} mm/rad",
            f"  TRA-eTRA misalignment: {d.misalignment_deg:.2f} deg; CG to eTRA: "
            f"{1e3 * d.cg_to_etra_m:.1f} mm",
        ]
    if d.elastic_centre is None:
        lines.append("  elastic centre: undefined (the mounts' translational stiffness cannot "
                     "fix it)")
    else:
        lines.append(f"  elastic centre of the mounts: {_vector(d.elastic_centre, 1e3)} mm "
                     f"(coupling left there {d.elastic_centre_coupling_left:.3g}; 0 = a force "
                     "there only translates)")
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
    lines += _decoupling_lines(analysis.decoupling, analysis.grounded)
    return "\n".join(lines) + "\n"
