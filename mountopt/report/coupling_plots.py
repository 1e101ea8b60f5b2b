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

from pathlib import Path

import numpy as np

from ..conventions import DOF_SYMBOLS
from ..io.atomic import write_bytes_atomic
from .plotting import fixed_titles, log_minor_ticks, new_figure, png_bytes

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


def _save(figure, path: Path) -> Path:
    return write_bytes_atomic(path, png_bytes(figure))


def _mark_excitation(ax, sweep) -> None:
    f = sweep.excitation.frequency_hz
    if f is not None and sweep.frequencies_hz[0] <= f <= sweep.frequencies_hz[-1]:
        ax.axvline(f, color="tab:red", linestyle="--", linewidth=1.0,
                   label=f"excitation {f:g} Hz")


def _title(sweep, what: str) -> str:
    return f"{what} — {sweep.vehicle_name}"


# Margins of the one-panel figures (8 × 4.5 in): room for the y label and a two-line title.
_SINGLE = dict(left=0.09, right=0.98, bottom=0.11, top=0.92)


def _spectral_radius(sweep):
    fig = new_figure((8, 4.5), **_SINGLE)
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
    log_minor_ticks(ax)
    ax.legend(fontsize=8)
    return fig


def _norm(sweep):
    fig = new_figure((8, 4.5), **_SINGLE)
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
    log_minor_ticks(ax)
    ax.legend(fontsize=8)
    return fig


def _frf_figures(sweep):
    """The powerplant FRF figure, then the same figure redrawn with the chassis data.

    Reusing the figure keeps its axes, tick and text objects, which cost more to create than
    to draw; the y limits are recomputed from the new data, as for a new figure.
    """
    fig = new_figure((11, 6.5), left=0.07, right=0.99, bottom=0.08, top=0.91, wspace=0.3,
                     hspace=0.15)
    axes = fig.subplots(2, 3, sharex=True)
    f = sweep.frequencies_hz
    curves = [("exact (N → ∞, eq. 14)", sweep.exact, "black", "-", 1.6)]
    styles = {1: ("tab:orange", "--"), 2: ("tab:blue", ":")}
    for n, q in sorted(sweep.orders.items()):
        color, style = styles.get(n, ("tab:purple", "-."))
        curves.append((f"N = {n} (eq. 24)", q, color, style, 1.3))
    lines = []
    for k, ax in enumerate(axes.flat):
        lines.append([ax.semilogy(f, np.abs(q[:, k]), color=color, linestyle=style,
                                  linewidth=width, label=label)[0]
                      for label, q, color, style, width in curves])
        _mark_excitation(ax, sweep)
        ax.set_ylabel(f"|{DOF_SYMBOLS[k]}| [{_UNITS[k]}]")
        ax.grid(True, which="both", alpha=0.3)
    for ax in axes[1]:
        ax.set_xlabel("frequency [Hz]")
    axes[0, 0].legend(fontsize=7)
    title = fig.suptitle("", fontsize=10)
    for body, offset in (("powerplant", 0), ("chassis", 6)):
        for k, ax in enumerate(axes.flat):
            for line, (_, q, *_) in zip(lines[k], curves):
                line.set_ydata(np.abs(q[:, offset + k]))
            ax.relim()
            ax.autoscale_view()
            ax.set_title(f"{body} {DOF_SYMBOLS[k]}", fontsize=9)
            log_minor_ticks(ax)
        title.set_text(_title(sweep, f"{body.capitalize()} CG response, "
                                     f"{sweep.excitation.description}"))
        yield fig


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


def _order(sweep):
    fig = new_figure((8, 4.5), **_SINGLE)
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
    log_minor_ticks(ax)
    ax.legend(fontsize=8)
    return fig


def _energy(sweep):
    fig = new_figure((11, 7), left=0.06, right=0.99, bottom=0.1, top=0.83, hspace=0.5)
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
    top.legend(fontsize=6, ncol=6, loc="lower center", bbox_to_anchor=(0.5, 1.12))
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
    log_minor_ticks(bottom)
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

    def figures():  # one figure alive at a time
        with fixed_titles():
            yield _spectral_radius(sweep)
            yield _norm(sweep)
            yield from _frf_figures(sweep)
            yield _order(sweep)
            yield _energy(sweep)

    return [_save(fig, folder / name) for fig, name in zip(figures(), PLOT_FILES, strict=True)]
