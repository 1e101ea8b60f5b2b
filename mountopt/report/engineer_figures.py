"""Figures an engineer reads (PNG, Agg, no pyplot state; matplotlib imported lazily).

* :func:`mode_map_png`: every mode's frequency, label and purity per system, the target bands,
  the idle firing frequency and its isolation limit f_firing/√2, and the wheel-hop band;
* :func:`mode_shape_pngs`: one picture per grounded mode: the powerplant as the box of its
  equivalent inertia, the mounts with their local axes, G, the TRA and the eTRA, and the mode's
  shape (the box displaced);
* :func:`frequency_bands_png`, :func:`frf_split_png`, :func:`transmitted_png`: the solve
  figures — frequencies with mode names over the constraint bands, the grounded FRF split by
  unit (m and rad on separate axes), transmitted mount forces and chassis acceleration under
  the idle torque.

Documented, with the committed examples, in ``docs/figures.md``.
"""

from __future__ import annotations

import textwrap

import numpy as np

from ..conventions import DOF_SYMBOLS
from .plotting import fixed_title_builder, leader_labels, log_minor_ticks, new_figure, png_bytes

__all__ = ["mode_map_png", "mode_shape_pngs", "frequency_bands_png", "frf_split_png",
           "transmitted_png", "equivalent_box", "design_bands", "SYSTEM_TITLES"]

SYSTEM_TITLES = {"grounded": "grounded powerplant", "blocked_chassis": "blocked chassis",
                 "coupled": "coupled vehicle"}


def _figure(width: float, height: float, *, left=0.75, right=0.15, bottom=0.5, top=0.3,
            columns: int = 1, gap: float = 0.0, rows: int = 1, row_gap: float = 0.0):
    """A figure of ``width`` × ``height`` inches with fixed margins given in inches.

    Fixed margins (``report/plotting.py``) instead of ``layout="constrained"``, which draws
    every figure several times to measure it (most of the figures' cost). ``gap`` and
    ``row_gap`` are the space [in] between the ``columns`` and ``rows`` of axes.
    """
    span_x = width - left - right
    span_y = height - bottom - top
    axis_w = (span_x - (columns - 1) * gap) / columns
    axis_h = (span_y - (rows - 1) * row_gap) / rows
    return new_figure((width, height), left=left / width, right=1.0 - right / width,
                      bottom=bottom / height, top=1.0 - top / height,
                      wspace=gap / axis_w, hspace=row_gap / axis_h)


_png = png_bytes


def design_bands(design) -> list:
    """``(system, mode description or None, min_hz, max_hz, kind)`` of every frequency constraint.

    Read by duck typing (``min_hz``/``max_hz``), so any constraint kind that bounds a frequency
    is drawn; ``None`` gives no bands.
    """
    if design is None:
        return []
    bands = []
    for c in design.constraints:
        if not (hasattr(c, "min_hz") and hasattr(c, "max_hz")):
            continue
        kind = type(c).__name__
        mode = getattr(c, "mode", None)
        if kind.startswith("TRA"):
            what = "TRA mode"
        elif mode is None:
            what = None
        else:
            what = mode.label if mode.label is not None else f"mode {mode.index + 1}"
        bands.append((getattr(c, "system", "grounded"), what, float(c.min_hz), float(c.max_hz),
                      kind))
    return bands


def _purity_colour(share: float):
    from matplotlib import colormaps

    return colormaps["RdYlGn"](np.clip((share - 50.0) / 50.0, 0.0, 1.0))


@fixed_title_builder
def mode_map_png(analysis, settings, design=None, title: str | None = None) -> bytes:
    """The mode map: frequency, label and purity of every mode of every system.

    Parameters
    ----------
    analysis : Analysis
    settings : ReportSettings
        Wheel-hop band and idle firing frequency.
    design : DesignProblem, optional
        Its frequency constraints are drawn as target bands on their system's row.
    """
    from ..analysis.decoupling import coincident_modes

    systems = list(analysis.systems.items())
    fig = _figure(11.0, 1.9 * len(systems) + 1.6, left=1.65, right=0.1, bottom=0.5, top=0.3)
    ax = fig.add_subplot()
    top = max(float(m.frequencies_hz.max()) for _, m in systems)
    if settings.firing_hz is not None:
        top = max(top, settings.firing_hz)
    top = max(top, settings.wheel_hop_hz[1]) * 1.08
    lo, hi = settings.wheel_hop_hz
    ax.axvspan(lo, hi, color="0.85", zorder=0, label=f"wheel hop {lo:g}–{hi:g} Hz")
    if settings.firing_hz is not None:
        ax.axvline(settings.firing_hz, color="tab:red", linewidth=1.5,
                   label=f"idle firing {settings.firing_hz:.3g} Hz")
        ax.axvline(settings.isolation_limit_hz, color="tab:red", linestyle="--", linewidth=1.2,
                   label=f"isolation limit f_firing/√2 = {settings.isolation_limit_hz:.3g} Hz")
    rows = {name: len(systems) - 1 - k for k, (name, _) in enumerate(systems)}
    band_labelled = False
    for system, what, fmin, fmax, _kind in design_bands(design):
        if system not in rows:
            continue
        y = rows[system]
        right = fmax if np.isfinite(fmax) else top
        ax.fill_between([fmin, right], y - 0.42, y + 0.42, color="tab:green", alpha=0.15,
                        zorder=1, label=None if band_labelled else "target band")
        band_labelled = True
        ax.text(fmin, y - 0.40, f" {what or 'all modes'}: {fmin:g}–{fmax:g} Hz", fontsize=6.5,
                color="darkgreen", va="bottom")
    char = 0.0068 * top  # width of one 7-pt character in Hz on this 11-inch axis (estimate)
    labels = []  # (text, point, label position), drawn once the limits are set
    for name, modal in systems:
        y = rows[name]
        groups = {i: g for g in coincident_modes(modal) for i in g.indices}
        ends = []  # right end [Hz] of the last label on each text level of this row
        for i, (f, label, share) in enumerate(zip(modal.frequencies_hz, modal.labels,
                                                  modal.dominant_energy_percent)):
            if i in groups:
                others = "+".join(str(j + 1) for j in groups[i].indices if j != i)
                text, colour = f"{i + 1} = mode {others} (coincide)", "0.5"
            else:
                text, colour = f"{i + 1} {label} {share:.0f} %", _purity_colour(share)
            ax.plot([f], [y], marker="o", markersize=9, color=colour, markeredgecolor="black",
                    zorder=3)
            # Greedy levels: the first level (above, then below the row) where the label fits.
            level = next((k for k, end in enumerate(ends) if end < f), len(ends))
            if level == len(ends):
                ends.append(0.0)
            ends[level] = f + char * (len(text) + 1)
            offset = 0.13 + 0.12 * (level // 2) if level % 2 == 0 else -0.13 - 0.12 * (level // 2)
            labels.append((text, (f, y), (f, y + offset)))
    ax.set_yticks(list(rows.values()), [SYSTEM_TITLES.get(n, n) for n in rows])
    ax.set_ylim(-0.6, len(systems) - 0.1 + 0.5)
    ax.set_xlim(0.0, top)
    leader_labels(ax, labels, fontsize=7, va="center")
    ax.set_xlabel("frequency [Hz]  (marker colour: purity, the mode's dominant energy share; "
                  "red 50 % → green 100 %)")
    ax.grid(axis="x", alpha=0.3)
    ax.legend(fontsize=7.5, loc="upper right", framealpha=0.9)
    ax.set_title(title or f"Mode map — {analysis.vehicle.name}")
    return _png(fig)


# --- mode shapes ----------------------------------------------------------------------------
def equivalent_box(mass: float, inertia: np.ndarray) -> tuple:
    """The uniform box with the body's mass and inertia: ``(half_sizes [m], axes)``.

    For a box of sides a, b, c: ``I₁ = m (b² + c²) / 12`` …, so ``a² = 6 (I₂ + I₃ − I₁) / m``.
    ``axes`` holds the principal directions as columns. A side is 0 where the inertia is at the
    triangle-inequality limit (a flat body).
    """
    moments, axes = np.linalg.eigh(np.asarray(inertia, dtype=float))
    i1, i2, i3 = moments
    squares = 6.0 / mass * np.array([i2 + i3 - i1, i1 + i3 - i2, i1 + i2 - i3])
    return 0.5 * np.sqrt(np.clip(squares, 0.0, None)), axes


def _box_edges(centre, half, axes, q=None, cg=None):
    """The 12 edges of a box, optionally displaced by the small rigid motion ``q`` at ``cg``."""
    corners = []
    for sx in (-1, 1):
        for sy in (-1, 1):
            for sz in (-1, 1):
                corners.append(centre + axes @ (half * np.array([sx, sy, sz])))
    corners = np.array(corners)
    if q is not None:
        corners = corners + q[:3] + np.cross(q[3:], corners - cg)
    pairs = [(a, b) for a in range(8) for b in range(a + 1, 8)
             if bin(a ^ b).count("1") == 1]
    return [(corners[a], corners[b]) for a, b in pairs]


def _scene(ax, analysis, decoupling, half, axes, reach):
    """Mounts, local axes, G, TRA and eTRA (mm)."""
    vehicle = analysis.vehicle
    cg = vehicle.powerplant.cg
    for k, (a, b) in enumerate(_box_edges(cg, half, axes)):
        ax.plot(*np.column_stack([a, b]) * 1e3, color="0.6", linewidth=0.8,
                label="equivalent-inertia box at rest" if k == 0 else None)
    ax.scatter(*(cg * 1e3), color="black", s=30, label="G (CG)")
    arrow = 0.25 * reach
    shown = set()
    for m in vehicle.mounts:
        p = m.position
        ax.scatter(*(p * 1e3), color="tab:purple", s=28, marker="s",
                   label=None if shown else "mount")
        ax.text(*(p * 1e3), f" {m.name}", fontsize=7)
        for row, colour, k, axis in zip(m.rotation, ("tab:red", "tab:green", "tab:blue"),
                                        m.stiffness, "uvw"):
            if k > 0.0:
                ax.plot(*np.column_stack([p, p + arrow * row]) * 1e3, color=colour,
                        linewidth=1.2, label=None if axis in shown else f"mount {axis} axis")
                shown.add(axis)
        shown.add("mount")
    for screw, colour, name in ((decoupling.tra, "tab:orange", "TRA"),
                                (decoupling.etra, "tab:cyan", "eTRA")):
        if screw is None:
            continue
        ends = np.column_stack([screw.point - 1.2 * reach * screw.direction,
                                screw.point + 1.2 * reach * screw.direction]) * 1e3
        ax.plot(*ends, color=colour, linewidth=2.0, linestyle="-" if name == "TRA" else "--",
                label=name)


def mode_shape_pngs(analysis) -> dict:
    """One PNG per grounded mode, keyed ``mode-shape-<n>.png`` (n from 1).

    Each shows the undisplaced box (grey), the box displaced by the mass-normalised mode shape
    scaled to a visible amplitude (colour), the mounts with their local u, v, w axes (red,
    green, blue; an axis of zero stiffness is not drawn), G, the TRA (solid) and the eTRA
    (dashed), viewed from the front-left-top.
    """
    from ..analysis.decoupling import coincident_modes

    vehicle = analysis.vehicle
    body = vehicle.powerplant
    half, axes = equivalent_box(body.mass, body.inertia)
    points = np.array([m.position for m in vehicle.mounts] + [body.cg])
    reach = max(float(np.ptp(points, axis=0).max()), 2.0 * float(half.max()), 1e-3)
    decoupling = analysis.decoupling
    modal = analysis.grounded
    coincident = {i: g for g in coincident_modes(modal) for i in g.indices}
    files = {}
    for i in range(modal.frequencies_hz.size):
        fig = _figure(6.4, 5.6, left=0.0, right=0.0, bottom=0.0, top=0.4)
        ax = fig.add_subplot(projection="3d")
        _scene(ax, analysis, decoupling, half, axes, reach)
        q = modal.shapes[:, i]
        # Scale so that the largest point displacement of the box corners is 15 % of the reach.
        corners = np.array([c for edge in _box_edges(body.cg, half, axes) for c in edge] +
                           [m.position for m in vehicle.mounts])
        moved = q[:3] + np.cross(q[3:], corners - body.cg)
        scale = 0.15 * reach / max(float(np.linalg.norm(moved, axis=1).max()), 1e-300)
        for k, (a, b) in enumerate(_box_edges(body.cg, half, axes, scale * q, body.cg)):
            ax.plot(*np.column_stack([a, b]) * 1e3, color="navy", linewidth=1.6,
                    label="mode shape (scaled)" if k == 0 else None)
        if i in coincident:
            head = (f"mode {i + 1}: {modal.frequencies_hz[i]:.3f} Hz — coincides with mode "
                    f"{'+'.join(str(j + 1) for j in coincident[i].indices if j != i)}: "
                    "shape not determined")
        else:
            head = (f"mode {i + 1}: {modal.frequencies_hz[i]:.3f} Hz, {modal.labels[i]}, "
                    f"{modal.dominant_energy_percent[i]:.0f} % pure")
        # A figure title: a 3-D axes' own title sits inside its (large) bounding box.
        fig.suptitle(f"{vehicle.name} — grounded powerplant\n{head}", fontsize=9, y=0.985)
        ax.set_xlabel("X [mm]")
        ax.set_ylabel("Y [mm]")
        ax.set_zlabel("Z [mm]")
        lo = (body.cg - 0.8 * reach) * 1e3
        hi = (body.cg + 0.8 * reach) * 1e3
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_zlim(lo[2], hi[2])
        ax.set_box_aspect((1, 1, 1))
        ax.view_init(elev=22, azim=-125)
        ax.legend(fontsize=7, loc="upper left")
        files[f"mode-shape-{i + 1}.png"] = _png(fig)
    return files


# --- solve figures --------------------------------------------------------------------------
def _spread(values, gap: float) -> np.ndarray:
    """Label positions near ascending ``values``, at least ``gap`` apart (pushed upwards)."""
    out = np.array(values, dtype=float)
    for i in range(1, out.size):
        out[i] = max(out[i], out[i - 1] + gap)
    return out


@fixed_title_builder
def frequency_bands_png(design, baseline, optimum) -> bytes:
    """Frequencies of each system, baseline and optimum, labelled with mode names, over the
    constraint bands (green: all modes; hatched: a band on one named mode)."""
    systems = list(optimum.systems)
    fig = _figure(5.2 * len(systems), 4.8, left=0.7, right=0.1, bottom=0.35, top=0.3,
                  columns=len(systems), gap=0.75)
    axes = fig.subplots(1, len(systems), squeeze=False)[0]
    bands = design_bands(design)
    for ax, name in zip(axes, systems):
        top = 1.15 * max(a.systems[name].frequencies_hz.max() for a in (baseline, optimum))
        for system, what, fmin, fmax, _ in bands:
            if system != name:
                continue
            hi = fmax if np.isfinite(fmax) else top
            if what is None:
                ax.axhspan(fmin, hi, color="tab:green", alpha=0.12)
                ax.text(-0.28, fmin, f"all modes {fmin:g}–{fmax:g} Hz", fontsize=7,
                        color="darkgreen", va="bottom")
            else:
                ax.axhspan(fmin, hi, xmin=0.5, xmax=1.0, facecolor="none", hatch="//",
                           edgecolor="tab:olive", linewidth=0.0)
                ax.text(2.05, hi, f"{what}: {fmin:g}–{fmax:g} Hz", fontsize=7, color="olive",
                        va="top", ha="right")
        labels = []
        for x, analysis, marker, colour in ((0.0, baseline, "o", "tab:grey"),
                                            (1.0, optimum, "s", "tab:blue")):
            modal = analysis.systems[name]
            ys = _spread(modal.frequencies_hz, 0.028 * top)
            for i, (f, label) in enumerate(zip(modal.frequencies_hz, modal.labels)):
                ax.plot([x], [f], marker, color=colour)
                labels.append((f"{i + 1} {label}", (x, f), (x + 0.08, ys[i])))
        ax.set_xticks([0.0, 1.0], ["baseline", "optimum"])
        ax.set_xlim(-0.3, 2.1)
        ax.set_ylim(0.0, top)
        leader_labels(ax, labels, fontsize=6.5, color="0.7", va="center")
        ax.set_ylabel("frequency [Hz]")
        ax.set_title(SYSTEM_TITLES.get(name, name))
        ax.grid(axis="y", alpha=0.3)
    return _png(fig)


DYNAMIC_RANGE = 1e-12
"""Curves below this fraction of an axis' largest value are not drawn: they are zero by
symmetry (round-off), and a log axis would otherwise spread them over 20 decades."""


def _visible(values, peak: float) -> np.ndarray:
    values = np.abs(np.asarray(values))
    return np.where(values >= DYNAMIC_RANGE * peak, values, np.nan)


def _range_note(ax, hidden: list) -> None:
    if hidden:  # wrapped to the axes' width (about 80 characters of 6.5 pt on 4.6 in)
        ax.text(0.01, 0.01, textwrap.fill("not drawn (< 1e-12 × max, zero by symmetry): "
                                          + ", ".join(hidden), 80),
                transform=ax.transAxes, fontsize=6.5, color="0.35", va="bottom")


@fixed_title_builder
def frf_split_png(frequencies_hz, responses: dict, title: str) -> bytes:
    """|q| per dof, translations [m] and rotations [rad] on separate axes.

    ``responses`` maps a curve-set name (``"baseline"``, ``"optimum"``) to an ``(n_f, 6)``
    complex response at G.
    """
    fig = _figure(11.0, 4.2, top=0.55, columns=2, gap=0.9)
    ax_m, ax_r = fig.subplots(1, 2)
    styles = {0: "-", 1: "--", 2: ":"}
    peaks = [max(float(np.abs(q[:, s]).max()) for q in responses.values()) or 1.0
             for s in (slice(0, 3), slice(3, 6))]
    hidden = ([], [])
    for k, (name, q) in enumerate(responses.items()):
        for dof in range(6):
            ax, side = (ax_m, 0) if dof < 3 else (ax_r, 1)
            y = _visible(q[:, dof], peaks[side])
            if np.all(np.isnan(y)):
                hidden[side].append(f"{DOF_SYMBOLS[dof]} ({name})")
                continue
            ax.semilogy(frequencies_hz, y, linestyle=styles.get(k, "-"), color=f"C{dof % 3}",
                        label=f"{DOF_SYMBOLS[dof]} ({name})")
    _range_note(ax_m, hidden[0])
    _range_note(ax_r, hidden[1])
    ax_m.set_ylabel("|u| [m]")
    ax_r.set_ylabel("|θ| [rad]")
    for ax, what in ((ax_m, "translations of G"), (ax_r, "rotations")):
        ax.set_xlabel("frequency [Hz]")
        ax.set_title(what)
        ax.grid(alpha=0.3, which="both")
        log_minor_ticks(ax)
        if ax.lines:
            ax.legend(fontsize=7)
    fig.suptitle(title)
    return _png(fig)


@fixed_title_builder
def transmitted_png(frequencies_hz, forces: dict, chassis_acc: dict, mount_names,
                    firing_hz=None, title: str = "") -> bytes:
    """Transmitted mount forces |f_i| [N] and chassis CG acceleration [m/s²] against frequency.

    ``forces`` maps a curve-set name to ``(n_f, n_mounts, 3)`` complex forces; ``chassis_acc``
    to ``(n_f, 3)`` complex accelerations (empty without a chassis).
    """
    fig = _figure(11.0, 4.2, top=0.55, columns=2, gap=0.9)
    ax_f, ax_a = fig.subplots(1, 2)
    styles = {0: "-", 1: "--"}
    peak = max([float(np.abs(a).max()) for a in chassis_acc.values()] + [0.0]) or 1.0
    hidden = []
    for k, (name, f) in enumerate(forces.items()):
        for i, mount in enumerate(mount_names):
            ax_f.semilogy(frequencies_hz, np.linalg.norm(f[:, i, :], axis=1),
                          linestyle=styles.get(k, "-"), color=f"C{i}", label=f"{mount} ({name})")
    for k, (name, a) in enumerate(chassis_acc.items()):
        for j, axis in enumerate("XYZ"):
            y = _visible(a[:, j], peak)
            if np.all(np.isnan(y)):
                hidden.append(f"a_{axis} ({name})")
                continue
            ax_a.semilogy(frequencies_hz, y, linestyle=styles.get(k, "-"), color=f"C{j}",
                          label=f"a_{axis} ({name})")
    _range_note(ax_a, hidden)
    if not chassis_acc:
        ax_a.text(0.5, 0.5, "no [chassis]: the powerplant sits on a fixed ground,\n"
                  "so there is no chassis acceleration to plot", ha="center", va="center",
                  transform=ax_a.transAxes, fontsize=9)
    for ax in (ax_f, ax_a):
        if firing_hz is not None:
            ax.axvline(firing_hz, color="tab:red", linewidth=1.0, label=f"firing {firing_hz:.3g} Hz")
        ax.set_xlabel("frequency [Hz]")
        ax.grid(alpha=0.3, which="both")
        log_minor_ticks(ax)
        if ax.lines:
            ax.legend(fontsize=7)
    ax_f.set_ylabel("|f_i| transmitted to the chassis [N]")
    ax_f.set_title("mount forces")
    ax_a.set_ylabel("|a| at the chassis CG [m/s²]")
    ax_a.set_title("chassis acceleration")
    fig.suptitle(title)
    return _png(fig)
