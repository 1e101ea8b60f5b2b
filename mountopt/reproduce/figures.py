"""The paper's Figures 4–9, redrawn by mountopt on the paper's axes and ranges (PNG, Agg)."""

from __future__ import annotations

import numpy as np

from ..conventions import DOF_SYMBOLS
from ..report.plotting import fixed_title_builder, new_figure, png_bytes

__all__ = ["frequency_table_figure", "figure4", "figure5", "frf_figure", "png_bytes"]

_VEHICLE_STYLE = {"3cyl": ("3 cylinder engine", "tab:blue", "-"),
                  "4cyl": ("4 cylinder engine", "tab:orange", "--"),
                  "6cyl": ("6 cylinder engine", "tab:green", ":")}


# Fixed margins (figure fractions) of each figure size: room for the labels and titles.
_MARGINS = {(8, 4.5): dict(left=0.09, right=0.98, bottom=0.11, top=0.92),
            (12, 4): dict(left=0.06, right=0.99, bottom=0.13, top=0.91, wspace=0.22),
            (11, 6.5): dict(left=0.08, right=0.99, bottom=0.08, top=0.9, wspace=0.32,
                            hspace=0.18)}


def _figure(size=(8, 4.5)):
    return new_figure(size, **_MARGINS[size])


@fixed_title_builder
def frequency_table_figure(rows) -> object:
    """Tables 3–4 as a picture: paper against mountopt, one panel per system."""
    systems = ("grounded", "blocked_chassis", "coupled")
    titles = {"grounded": "Table 3, powerplant", "blocked_chassis": "Table 3, chassis",
              "coupled": "Table 4, coupled"}
    fig = _figure((12, 4))
    axes = fig.subplots(1, 3)
    for ax, system in zip(axes, systems):
        for row in (r for r in rows if r.system == system):
            label, colour, _ = _VEHICLE_STYLE[row.vehicle]
            modes = np.arange(1, row.paper_hz.size + 1)
            ax.plot(modes, row.paper_hz, "o", color=colour, mfc="none", label=f"{label}, paper")
            ax.plot(modes, row.computed_hz, "x", color=colour, label=f"{label}, mountopt")
        ax.set_title(titles[system])
        ax.set_xlabel("mode")
        ax.set_ylabel("frequency (Hz)")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    return fig


@fixed_title_builder
def figure4(claims: dict) -> object:
    """Figure 4: spectral radius of D, 0–25 Hz, ρ from 0 to 6 (the paper's axes)."""
    fig = _figure()
    ax = fig.add_subplot()
    for vehicle, c in claims.items():
        label, colour, style = _VEHICLE_STYLE[vehicle]
        ax.plot(c.frequencies_hz, c.spectral_radius, style, color=colour, label=label)
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set(xlim=(0, 25), ylim=(0, 6), xlabel="frequency (Hz)", ylabel="ρ(D)",
           title="Figure 4: spectral radius of the coupling matrix D (undamped)")
    ax.legend()
    return fig


@fixed_title_builder
def figure5(claims: dict) -> object:
    """Figure 5: Frobenius norm of D, 20–30 Hz, 0 to 3.5 (the paper's axes)."""
    fig = _figure()
    ax = fig.add_subplot()
    for vehicle, c in claims.items():
        label, colour, style = _VEHICLE_STYLE[vehicle]
        ax.plot(c.frequencies_hz, c.norm_frobenius, style, color=colour, label=label)
        if c.onset_frobenius_hz is not None:
            ax.axvline(c.onset_frobenius_hz, color=colour, lw=0.6, ls=style)
    ax.axhline(1.0, color="grey", lw=0.8)
    ax.set(xlim=(20, 30), ylim=(0, 3.5), xlabel="frequency (Hz)", ylabel="||D||",
           title="Figure 5: Frobenius norm of D (vertical lines: onset of ||D|| < 1)")
    ax.legend()
    return fig


@fixed_title_builder
def frf_figure(frequencies_hz, curves, title: str, body: str, xlim, ylim=None,
               ylim_rad=None) -> object:
    """Six panels |u_x| … |θ_z| of one body, several curves (label, (n, 6) array, style).

    ``xlim`` [Hz]; ``ylim`` the y-range of every panel, or of the translation panels [m] only
    when ``ylim_rad`` gives the rotation panels' [rad] (a paper figure with two axis scales).
    """
    fig = _figure((11, 6.5))
    axes = fig.subplots(2, 3, sharex=True)
    superscript = "(e)" if body == "powerplant" else "(c)"
    for dof, ax in enumerate(axes.flat):
        for label, values, (colour, style, width) in curves:
            ax.plot(frequencies_hz, np.abs(values[:, dof]), style, color=colour, lw=width,
                    label=label)
        ax.set_title(f"|{DOF_SYMBOLS[dof]}{superscript}|")
        ax.set_xlim(*xlim)
        limits = ylim_rad if dof >= 3 and ylim_rad is not None else ylim
        if limits is not None:
            ax.set_ylim(*limits)
        ax.set_ylabel("Mag (m)" if dof < 3 else "Mag (rad)")
        ax.grid(alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("frequency (Hz)")
    axes[0, 0].legend(fontsize=8)
    fig.suptitle(title)
    return fig
