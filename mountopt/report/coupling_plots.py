"""Plots of the coupling analysis (PNG, Agg, no pyplot state).

* ``coupling-spectral-radius.png``: ρ(D) against frequency, log scale, with the blocked bodies'
  natural frequencies where it peaks (paper Figure 4);
* ``coupling-norm.png``: ‖D‖_F and ‖D‖₂ against frequency, log scale, with the bands where the
  Neumann series is valid (Figure 5);
* ``coupling-frf-powerplant.png`` and ``coupling-frf-chassis.png``: response amplitudes of each
  CG, exact (N → ∞) against the coupling orders N = 1 and 2 (Figures 7–9);
* ``coupling-order.png``: coupling order per body and the excitation-free bound;
* ``coupling-energy.png``: kinetic-energy distribution of the coupled modes and of the forced
  response at the excitation frequency, as bar charts.
"""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..conventions import DOF_SYMBOLS
from ..io.atomic import write_bytes_atomic

__all__ = ["write_coupling_plots", "PLOT_FILES"]

PLOT_FILES = (
    "coupling-spectral-radius.png",
    "coupling-norm.png",
    "coupling-frf-powerplant.png",
    "coupling-frf-chassis.png",
    "coupling-order.png",
    "coupling-energy.png",
)

_UNITS = ("m", "m", "m", "rad", "rad", "rad")


def _save(figure: Figure, path: Path) -> Path:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=110)
    return write_bytes_atomic(path, buffer.getvalue())


def _mark_excitation(ax, sweep) -> None:
    f = sweep.excitation.frequency_hz
    if f is not None and sweep.frequencies_hz[0] <= f <= sweep.frequencies_hz[-1]:
        ax.axvline(f, color="tab:red", linestyle="--", linewidth=1.0,
                   label=f"excitation {f:g} Hz")


def _title(sweep, what: str) -> str:
    return f"{what} — {sweep.vehicle_name}"


def _spectral_radius(sweep) -> Figure:
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.add_subplot()
    f = sweep.frequencies_hz
    ax.semilogy(f, sweep.spectrum.spectral_radius, color="black", label="ρ(D)")
    for name, style, color in (("blocked_powerplant", ":", "tab:blue"),
                               ("blocked_chassis", "-.", "tab:orange")):
        freqs = sweep.modes[name].frequencies_hz
        shown = freqs[(freqs >= f[0]) & (freqs <= f[-1])]
        for i, fr in enumerate(shown):
            ax.axvline(fr, color=color, linestyle=style, linewidth=0.8,
                       label=f"{name.replace('_', ' ')} modes" if i == 0 else None)
    ax.axhline(1.0, color="grey", linewidth=0.8)
    _mark_excitation(ax, sweep)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("spectral radius ρ(D) [-]")
    ax.set_title(_title(sweep, "Spectral radius of the coupling matrix (eq. 18, paper Fig. 4)"))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _norm(sweep) -> Figure:
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.add_subplot()
    f = sweep.frequencies_hz
    ax.semilogy(f, sweep.spectrum.norm_frobenius, color="black", label="‖D‖_F (Frobenius)")
    ax.semilogy(f, sweep.spectrum.norm_2, color="tab:green", label="‖D‖₂ (induced 2-norm)")
    ax.semilogy(f, sweep.spectrum.spectral_radius, color="grey", linewidth=0.8,
                linestyle=":", label="ρ(D) (lower bound, eq. 23)")
    ax.axhline(1.0, color="grey", linewidth=0.8)
    for i, (a, b) in enumerate(sweep.bands_hz):
        ax.axvspan(a, b, color="tab:green", alpha=0.08,
                   label=f"‖D‖ < 1 ({sweep.settings.norm})" if i == 0 else None)
    if sweep.onset_hz is not None:
        ax.axvline(sweep.onset_hz, color="tab:green", linestyle="--", linewidth=1.0,
                   label=f"onset {sweep.onset_hz:.2f} Hz")
    _mark_excitation(ax, sweep)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("norm of D [-] (SI units)")
    ax.set_title(_title(sweep, "Norm of the coupling matrix (eq. 23, paper Fig. 5)"))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _frf(sweep, body: str) -> Figure:
    offset = 0 if body == "powerplant" else 6
    fig = Figure(figsize=(11, 6.5), layout="constrained")
    axes = fig.subplots(2, 3, sharex=True)
    f = sweep.frequencies_hz
    curves = [("exact (N → ∞, eq. 14)", sweep.exact, "black", "-", 1.6)]
    styles = {1: ("tab:orange", "--"), 2: ("tab:blue", ":")}
    for n, q in sorted(sweep.orders.items()):
        color, style = styles.get(n, ("tab:purple", "-."))
        curves.append((f"N = {n} (eq. 24)", q, color, style, 1.3))
    for k, ax in enumerate(axes.flat):
        for label, q, color, style, width in curves:
            ax.semilogy(f, np.abs(q[:, offset + k]), color=color, linestyle=style,
                        linewidth=width, label=label)
        _mark_excitation(ax, sweep)
        ax.set_title(f"{body} {DOF_SYMBOLS[k]}", fontsize=9)
        ax.set_ylabel(f"|{DOF_SYMBOLS[k]}| [{_UNITS[k]}]")
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("frequency [Hz]")
    axes[0, 0].legend(fontsize=7)
    fig.suptitle(_title(sweep, f"{body.capitalize()} CG response, {sweep.excitation.description}"),
                 fontsize=10)
    return fig


def _explain_blanks(ax, sweep) -> None:
    """Shade where a curve is blank and say why: the Neumann series diverges (ρ(D) ≥ 1, eq. 18)
    or converges too slowly for any N ≤ max_order to reach the tolerance."""
    f = sweep.frequencies_hz
    missing = (np.asarray(sweep.order.powerplant) < 0) | (np.asarray(sweep.order.chassis) < 0)
    diverges = np.asarray(sweep.spectrum.spectral_radius) >= 1.0
    for mask, colour, text in (
            (missing & diverges, "tab:red", "blank: ρ(D) ≥ 1, the series (eq. 24) diverges: no "
                                            "order N exists"),
            (missing & ~diverges, "tab:purple", f"blank: no N ≤ {sweep.settings.max_order} "
                                                "reaches the tolerance (slow convergence)")):
        if not mask.any():
            continue
        edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
        for k, (start, stop) in enumerate(zip(edges[::2], edges[1::2] - 1)):
            ax.axvspan(f[start], f[stop], color=colour, alpha=0.12,
                       label=text if k == 0 else None)


def _order(sweep) -> Figure:
    fig = Figure(figsize=(8, 4.5), layout="constrained")
    ax = fig.add_subplot()
    f = sweep.frequencies_hz

    def masked(values):
        v = np.asarray(values, dtype=float)
        return np.where(v < 0, np.nan, v)

    ax.step(f, masked(sweep.order.powerplant), where="mid", color="tab:blue", label="powerplant")
    ax.step(f, masked(sweep.order.chassis), where="mid", color="tab:orange", label="chassis")
    ax.step(f, masked(sweep.bound_order), where="mid", color="grey", linestyle=":",
            label=f"bound ‖D‖^(N+1)/(1−‖D‖) ≤ tol ({sweep.settings.norm}; "
                  "blank where ‖D‖ ≥ 1 or N > max_order)")
    _explain_blanks(ax, sweep)
    _mark_excitation(ax, sweep)
    ax.set_xlabel("frequency [Hz]")
    ax.set_ylabel("coupling order N [-]")
    ax.set_yscale("log")
    ax.set_title(_title(sweep, f"Coupling order for {100 * sweep.settings.tolerance:g} % "
                               f"({sweep.settings.vector_norm} norm, eq. 24)"))
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def _energy(sweep) -> Figure:
    fig = Figure(figsize=(11, 7), layout="constrained")
    top, bottom = fig.subplots(2, 1)
    modes = sweep.modes["coupled"]
    energy = modes.energy_percent
    n_modes = energy.shape[1]
    x = np.arange(n_modes)
    colors = [*(f"C{k}" for k in range(6))] * 2
    bottom_stack = np.zeros(n_modes)
    for k in range(12):
        positive = np.clip(energy[k], 0.0, None)
        top.bar(x, positive, bottom=bottom_stack, color=colors[k],
                hatch="//" if k >= 6 else None, edgecolor="white", linewidth=0.3,
                label=modes.dof_labels[k])
        bottom_stack += positive
    top.set_xticks(x, [f"{i + 1}\n{fr:.2f} Hz" for i, fr in enumerate(modes.frequencies_hz)],
                   fontsize=7)
    top.set_ylabel("kinetic energy [%]")
    top.set_title("Kinetic-energy distribution of the coupled modes (hatched: chassis dofs)",
                  fontsize=10)
    top.legend(fontsize=6, ncol=6, loc="lower center", bbox_to_anchor=(0.5, 1.08))
    at = sweep.at_excitation
    if at is not None:
        shares = at.energy_percent[0]
        when = f"at the excitation frequency {at.frequencies_hz[0]:g} Hz"
    else:
        peak = int(np.argmax(np.sum(np.abs(sweep.exact) ** 2, axis=1)))
        shares = sweep.energy_percent[peak]
        when = f"at {sweep.frequencies_hz[peak]:.2f} Hz (largest response)"
    # Log scale: the chassis holds orders of magnitude less energy than the powerplant. Shares
    # ≤ 0 (cross terms of the inertia tensor) have no bar on it.
    bars = bottom.bar(np.arange(12), np.where(shares > 0.0, shares, np.nan), color=colors,
                      edgecolor="black", linewidth=0.3)
    for k in range(6, 12):
        bars[k].set_hatch("//")
    bottom.set_yscale("log")
    bottom.set_xticks(np.arange(12), list(modes.dof_labels), rotation=30, ha="right", fontsize=7)
    bottom.set_ylabel("kinetic energy [%]")
    bottom.set_title(f"Forced response (exact), kinetic energy per dof {when}: powerplant "
                     f"{shares[:6].sum():.4g} %, chassis {shares[6:].sum():.3g} %", fontsize=10)
    for ax in (top, bottom):
        ax.grid(True, axis="y", alpha=0.3)
    fig.suptitle(_title(sweep, "Energy distribution"), fontsize=11)
    return fig


def write_coupling_plots(sweep, folder) -> list:
    """Write the coupling plots of a sweep as PNG files.

    Parameters
    ----------
    sweep : CouplingSweep
    folder : str or Path
        Destination folder (created).

    Returns
    -------
    list of Path
        The files written, in the order of :data:`PLOT_FILES`.
    """
    folder = Path(folder)
    figures = (_spectral_radius(sweep), _norm(sweep), _frf(sweep, "powerplant"),
               _frf(sweep, "chassis"), _order(sweep), _energy(sweep))
    return [_save(fig, folder / name) for fig, name in zip(figures, PLOT_FILES, strict=True)]
