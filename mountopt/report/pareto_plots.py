"""The figure of a Pareto front (``mountopt pareto``, ``docs/pareto.md``).

Two terms: the front as a staircase in the plane of the terms, the dominated verified points
hollow, the payoff optima marked. Three terms: the three pairwise projections, the front's
points coloured by the third term. The front's optima (payoff rows, ε-problems) are drawn
large with a black edge, its interpolated and predicted designs (verified, not optima) small.
The numbers are the verifier's (:mod:`mountopt.pareto`).
"""

from __future__ import annotations

import numpy as np

from .plotting import fixed_titles, new_figure, png_bytes

__all__ = ["front_png"]


def _label(key: str, unit: str) -> str:
    return f"{key} [{unit}]"


def _points(front, which):
    rows = [p for p in front.points if which(p)]
    return np.array([p.terms for p in rows], dtype=float).reshape(-1, len(front.keys))


def _draw_pair(ax, front, i, j, colour=None):
    on = _points(front, lambda p: p.on_front)
    kinds = (("front: optima (verified)", 40, "k",
              _points(front, lambda p: p.on_front and not p.sampled)),
             ("front: interpolated or predicted designs (verified, not optima)", 12, "none",
              _points(front, lambda p: p.on_front and p.sampled)))
    off = _points(front, lambda p: p.status in ("optimal", "feasible") and not p.on_front)
    payoff = _points(front, lambda p: p.role == "payoff" and p.status == "optimal")
    if len(off):
        ax.scatter(off[:, i], off[:, j], s=14, facecolors="none", edgecolors="0.6", lw=0.6,
                   label="verified, dominated")
    if colour is None:
        order = np.argsort(on[:, i])
        ax.step(on[order, i], on[order, j], where="post", color="C0", lw=0.8, alpha=0.6)
    scale = None if colour is None else (on[:, colour].min(), on[:, colour].max())
    art = None
    for label, size, edge, values in sorted(kinds, key=lambda kind: kind[1]):
        if not len(values):
            continue
        if colour is None:
            ax.scatter(values[:, i], values[:, j], s=size, color="C0", edgecolors=edge,
                       lw=0.6, zorder=3, label=label)
        else:  # optima last, on top of the designs around them
            art = ax.scatter(values[:, i], values[:, j], s=size, c=values[:, colour],
                             cmap="viridis", vmin=scale[0], vmax=scale[1], edgecolors=edge,
                             lw=0.6, zorder=3, label=label)
    if art is not None:
        ax.figure.colorbar(art, ax=ax, label=_label(front.keys[colour], front.units[colour]))
    ax.scatter(payoff[:, i], payoff[:, j], s=70, marker="x", color="C3", zorder=4,
               label="payoff optima")
    ax.set_xlabel(_label(front.keys[i], front.units[i]))
    ax.set_ylabel(_label(front.keys[j], front.units[j]))
    ax.grid(True, alpha=0.3)


def front_png(front, title: str) -> bytes:
    """The front's figure as PNG bytes.

    Parameters
    ----------
    front : ParetoFront
        :func:`mountopt.pareto.pareto_front`'s result.
    title : str
        The figure's title (the problem's name).
    """
    k = len(front.keys)
    with fixed_titles():
        if k == 2:
            figure = new_figure((6.4, 4.8), left=0.14, bottom=0.12, top=0.9)
            ax = figure.add_subplot(1, 1, 1)
            _draw_pair(ax, front, 0, 1)
            ax.legend(fontsize=8)
        else:
            figure = new_figure((15.0, 5.0), left=0.06, right=0.97, bottom=0.2, top=0.88,
                                wspace=0.45)
            for n, (i, j, c) in enumerate(((0, 1, 2), (0, 2, 1), (1, 2, 0))):
                ax = figure.add_subplot(1, 3, n + 1)
                _draw_pair(ax, front, i, j, colour=c)
            # one legend for the three panels, below them, where it hides no point
            figure.legend(*ax.get_legend_handles_labels(), loc="lower center", ncol=4,
                          fontsize=8, frameon=False)
    optima = sum(not p.sampled for p in front.front)
    figure.suptitle(f"{title}: Pareto front, {len(front.front)} verified non-dominated points "
                    f"({optima} optima), normalised hypervolume "
                    f"{front.hypervolume_normalised:.4f}", fontsize=10)
    return png_bytes(figure)
