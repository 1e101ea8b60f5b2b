"""Tables, terminal text and figures of the analysis with frequency-dependent mounts.

* the complex-mode table of each system: natural frequency and damping ratio of each complex
  mode beside the mode at the reference frequency (``complex-modes-<system>.csv``);
* the idle isolation table (``idle-isolation.csv``) and figure (``idle-isolation.png``): each
  mount's transmitted force and the chassis vertical acceleration against idle speed, one line
  per firing-order harmonic;
* the engine shake table (``engine-shake.csv``) and figure (``engine-shake.png``);
* ``dynamic-stiffness.png``: the figure of :mod:`.dynamic_plots` (each dynamic axis' |K*| and
  loss angle against frequency) with the complex modes' frequencies and the firing orders over
  the idle range marked.
"""

from __future__ import annotations

import numpy as np

from ..units import MM
from .plotting import fixed_titles, new_figure, png_bytes
from .tables import Table

__all__ = ["complex_mode_table", "idle_table", "shake_table", "format_dynamic",
           "dynamic_tables", "dynamic_files", "PLOT_FILES"]

PLOT_FILES = ("dynamic-stiffness.png", "idle-isolation.png", "engine-shake.png")

_SYSTEM_TITLES = {"grounded": "grounded powerplant", "blocked_chassis": "blocked chassis",
                  "coupled": "coupled vehicle"}


def complex_mode_table(modes) -> Table:
    """The complex modes of one system beside its reference modes."""
    ref = "reference" if modes.reference_hz is None else f"at {modes.reference_hz:g} Hz"
    rows = []
    for i, m in enumerate(modes.modes, start=1):
        rows.append((i, m.kind, m.label, m.reference_hz, m.frequency_hz, m.damping_ratio,
                     m.damped_frequency_hz,
                     None if m.reference_hz is None
                     else 100.0 * (m.frequency_hz / m.reference_hz - 1.0),
                     m.iterations if m.kind == "structural" else None))
    return Table(
        f"Complex modes of the {_SYSTEM_TITLES.get(modes.system, modes.system)} "
        f"({modes.method}; reference modes {ref})",
        (("mode", ""), ("kind", ""), ("label", ""), ("reference frequency", "Hz"),
         ("natural frequency", "Hz"), ("damping ratio", "-"), ("damped frequency", "Hz"),
         ("shift", "%"), ("iterations", "")),
        tuple(rows))


def idle_table(idle) -> Table:
    """Idle isolation: one row per speed and harmonic."""
    columns = [("speed", "rpm"), ("harmonic", ""), ("engine order", "/rev"), ("frequency", "Hz")]
    columns += [(f"force {n}", "N") for n in idle.mount_names]
    columns += [("total force", "N"), ("chassis vertical acceleration", "m/s2")]
    rows = []
    for h, harmonic in enumerate(idle.harmonics):
        for k, rpm in enumerate(idle.speeds_rpm):
            rows.append((float(rpm), harmonic, idle.engine_orders[h],
                         float(idle.frequencies_hz[h, k]))
                        + tuple(float(x) for x in idle.mount_force_N[h, k])
                        + (float(idle.total_force_N[h, k]),
                           float(idle.chassis_vertical_acceleration[h, k])))
    return Table("Idle isolation (firing-order harmonics)", tuple(columns), tuple(rows))


def shake_table(shake) -> Table:
    """Engine shake: one row per frequency."""
    columns = [("frequency", "Hz"), ("powerplant relative vertical", "mm"),
               ("chassis vertical acceleration", "m/s2")]
    columns += [(f"force {n}", "N") for n in shake.mount_names]
    rows = tuple((float(f), float(abs(z) / MM), float(a)) + tuple(float(x) for x in forces)
                 for f, z, a, forces in zip(shake.frequencies_hz, shake.powerplant_relative_z,
                                            shake.chassis_vertical_acceleration,
                                            shake.mount_force_N))
    return Table(f"Engine shake ({shake.amplitude_m / MM:g} mm vertical at "
                 f"{', '.join(shake.suspensions)})", tuple(columns), rows)


def dynamic_tables(result) -> list:
    """``(file name, Table)`` of every table of a :class:`DynamicAnalysis`."""
    out = [(f"complex-modes-{name.replace('_', '-')}.csv", complex_mode_table(m))
           for name, m in result.complex_modes.items()]
    if result.idle is not None:
        out.append(("idle-isolation.csv", idle_table(result.idle)))
    if result.shake is not None:
        out.append(("engine-shake.csv", shake_table(result.shake)))
    return out


def format_dynamic(result) -> str:
    """The terminal report: the complex-mode tables and the idle/shake headlines."""
    axes = ", ".join(f"{t} ({m})" for t, m in zip(result.terms, result.models)) or \
        "none left (every dynamic axis is a constant spring)"
    lines = [f"\nFrequency-dependent mounts: {axes}\n"]
    for modes in result.complex_modes.values():
        lines.append(complex_mode_table(modes).to_text(5))
    if result.idle is not None:
        i = result.idle
        for h, order in enumerate(i.engine_orders):
            k = int(np.argmax(i.total_force_N[h]))
            lines.append(f"Idle isolation, engine order {order:g}: largest total mount force "
                         f"{i.total_force_N[h, k]:.4g} N at {i.speeds_rpm[k]:g} rpm "
                         f"({i.frequencies_hz[h, k]:.4g} Hz); chassis vertical acceleration "
                         f"≤ {i.chassis_vertical_acceleration[h].max():.4g} m/s²")
    if result.shake is not None:
        s = result.shake
        lines.append(f"Engine shake: powerplant motion relative to the chassis peaks at "
                     f"{s.relative_peak_hz:.4g} Hz ({np.abs(s.powerplant_relative_z).max() / MM:.4g}"
                     f" mm); chassis vertical acceleration ≤ "
                     f"{s.chassis_vertical_acceleration.max():.4g} m/s² ({s.peak_hz:.4g} Hz)")
    return "\n".join(lines) + "\n"


# --- figures ---------------------------------------------------------------------------------

def _stiffness_png(problem, result) -> bytes:
    """The dynamic-stiffness figure (:mod:`.dynamic_plots`) with the grounded powerplant's
    complex modes and the firing orders at both ends of the idle speed range marked."""
    from .dynamic_plots import dynamic_stiffness_png

    grounded = result.complex_modes["grounded"]
    modes = [(m.label, m.frequency_hz) for m in grounded.structural]
    firing = []
    if result.idle is not None:
        i = result.idle
        for h, order in enumerate(i.engine_orders):
            firing += [(f"order {order:g}, {i.speeds_rpm[0]:g} rpm", float(i.frequencies_hz[h, 0])),
                       (f"order {order:g}, {i.speeds_rpm[-1]:g} rpm",
                        float(i.frequencies_hz[h, -1]))]
    return dynamic_stiffness_png(problem.vehicle, modes_hz=modes, firing_hz=firing,
                                 title=f"{result.vehicle_name}: dynamic stiffness (dotted: "
                                       "grounded complex modes, dashed: idle firing orders)")


def _idle_png(result) -> bytes:
    idle = result.idle
    with fixed_titles():
        figure = new_figure((8.0, 6.0), left=0.1, bottom=0.09, top=0.92, hspace=0.3)
        top, bottom = figure.subplots(2, 1, sharex=True)
        for h, order in enumerate(idle.engine_orders):
            for j, name in enumerate(idle.mount_names):
                top.plot(idle.speeds_rpm, idle.mount_force_N[h, :, j], color=f"C{j}",
                         linestyle=("-", "--", ":", "-.")[h % 4],
                         label=f"{name}, order {order:g}")
            bottom.plot(idle.speeds_rpm, idle.chassis_vertical_acceleration[h],
                        linestyle=("-", "--", ":", "-.")[h % 4], color="k",
                        label=f"order {order:g}")
        top.set_ylabel("mount force [N]")
        bottom.set_ylabel("chassis |a_z| [m/s²]")
        bottom.set_xlabel("idle speed [rpm]")
        top.set_title(f"Idle isolation — {result.vehicle_name}")
        top.legend(fontsize=7, ncol=2)
        bottom.legend(fontsize=7)
        for ax in (top, bottom):
            ax.set_yscale("log")
            ax.grid(True, which="both", alpha=0.3)
        return png_bytes(figure)


def _shake_png(result) -> bytes:
    shake = result.shake
    with fixed_titles():
        figure = new_figure((8.0, 6.0), left=0.1, bottom=0.09, top=0.92, hspace=0.3)
        top, bottom = figure.subplots(2, 1, sharex=True)
        top.plot(shake.frequencies_hz, np.abs(shake.powerplant_relative_z) / MM, color="C0")
        top.axvline(shake.relative_peak_hz, color="C3", linestyle="--", linewidth=1.0,
                    label=f"peak {shake.relative_peak_hz:.3g} Hz")
        bottom.plot(shake.frequencies_hz, shake.chassis_vertical_acceleration, color="k")
        top.set_ylabel("powerplant − chassis, vertical [mm]")
        bottom.set_ylabel("chassis |a_z| [m/s²]")
        bottom.set_xlabel("frequency [Hz]")
        top.set_title(f"Engine shake, {shake.amplitude_m / MM:g} mm at the wheels — "
                      f"{result.vehicle_name}")
        top.legend(fontsize=8)
        for ax in (top, bottom):
            ax.grid(True, alpha=0.3)
        return png_bytes(figure)


def dynamic_files(problem, result, plots: bool = True) -> dict:
    """File name → bytes: ``dynamic.json`` is written by the caller; CSV tables and PNGs."""
    files = {name: table.to_csv().encode("utf-8") for name, table in dynamic_tables(result)}
    if plots:
        if result.terms:
            files["dynamic-stiffness.png"] = _stiffness_png(problem, result)
        if result.idle is not None:
            files["idle-isolation.png"] = _idle_png(result)
        if result.shake is not None:
            files["engine-shake.png"] = _shake_png(result)
    return files
