"""One figure per mount: its three force–deflection laws and every load case's operating point.

``loads-<mount>.png``: a panel per local axis (u, v, w) with the curve (its table points marked,
its straight continuation dashed), the travel and force limits, and one marker per load case at
the case's equilibrium (PNG, Agg, no pyplot state).
"""

from __future__ import annotations

import io
import re

import numpy as np
from matplotlib.figure import Figure

from ..model.curves import AXES
from ..units import MM, N_PER_MM

__all__ = ["mount_figure", "load_plot_files", "plot_name"]

_MARKERS = "osD^v<>pP*Xh"


def plot_name(mount: str) -> str:
    """``loads-<mount>.png``, the mount name made safe for a file name."""
    return "loads-" + re.sub(r"[^A-Za-z0-9_.-]+", "_", mount) + ".png"


def _span(law, deflections) -> tuple[float, float]:
    points = list(deflections)
    low, high = law.table_range
    if np.isfinite(low):
        points += [low, high]
    low, high = min(points + [-1 * MM]), max(points + [1 * MM])
    pad = 0.15 * (high - low)
    return low - pad, high + pad


def mount_figure(vehicle, mount_name: str, equilibria) -> Figure:
    """The figure of one mount.

    Parameters
    ----------
    vehicle : Vehicle
    mount_name : str
    equilibria : sequence of Equilibrium
        Of this vehicle; each case's operating point is marked.
    """
    from ..loads.equilibrium import characteristic_of

    mount = vehicle.mount(mount_name)
    laws = characteristic_of(mount)
    fig = Figure(figsize=(12, 4.2), layout="constrained")
    axes = fig.subplots(1, 3)
    for a, (ax, law) in enumerate(zip(axes, laws.axes)):
        states = [eq.mount(mount_name) for eq in equilibria]
        low, high = _span(law, [s.deflection[a] for s in states])
        d = np.linspace(low, high, 400)
        f = law.force_at(d)
        inside = (d >= law.table_range[0]) & (d <= law.table_range[1])
        ax.plot(d[inside] / MM, f[inside], color="black", linewidth=1.5, label="curve")
        ax.plot(np.where(inside, np.nan, d) / MM, np.where(inside, np.nan, f), color="black",
                linestyle=":", linewidth=1.0, label="beyond the table")
        if not law.is_linear:
            ax.plot((law.deflection - law.preload_offset) / MM, law.force, "o", color="gray",
                    markersize=3, label="table points")
        travel, force = laws.travel_limit[a], laws.force_limit[a]
        if np.isfinite(travel):
            for side in (-1, 1):
                ax.axvline(side * travel / MM, color="tab:red", linestyle="--", linewidth=0.8,
                           label="travel limit" if side > 0 else None)
        if np.isfinite(force):
            for side in (-1, 1):
                ax.axhline(side * force, color="tab:purple", linestyle="--", linewidth=0.8,
                           label="force limit" if side > 0 else None)
        for i, (eq, state) in enumerate(zip(equilibria, states)):
            ax.plot(state.deflection[a] / MM, state.force[a], _MARKERS[i % len(_MARKERS)],
                    markersize=7, markerfacecolor="none", markeredgewidth=1.5,
                    label=eq.case.name)
        kind = "linear" if law.is_linear else "curve"
        rate = ("" if not law.is_linear
                else f", k_dyn/k_stat = {law.dynamic_to_static:g}")
        if law.is_linear:
            rate = f", k = {law.dynamic_rate / N_PER_MM:g} N/mm dynamic"
        ax.set_title(f"axis {AXES[a]} ({kind}{rate})", fontsize=10)
        ax.set_xlabel(f"deflection δ_{AXES[a]} [mm]")
        ax.set_ylabel(f"force f_{AXES[a]} [N]")
        ax.axhline(0.0, color="gray", linewidth=0.5)
        ax.axvline(0.0, color="gray", linewidth=0.5)
        ax.grid(True, alpha=0.3)
    handles, labels = axes[-1].get_legend_handles_labels()
    seen = dict(zip(labels, handles))
    fig.legend(seen.values(), seen.keys(), loc="outside right center", fontsize=8)
    fig.suptitle(f"mount '{mount_name}' of {vehicle.name}: force–deflection and load-case "
                 "operating points")
    return fig


def load_plot_files(vehicle, equilibria) -> dict:
    """``{file name: PNG bytes}``, one figure per mount."""
    files = {}
    for mount in vehicle.mounts:
        buffer = io.BytesIO()
        mount_figure(vehicle, mount.name, equilibria).savefig(buffer, format="png", dpi=100)
        files[plot_name(mount.name)] = buffer.getvalue()
    return files
