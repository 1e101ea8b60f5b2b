"""Low-cost figures for every PNG mountopt writes (Agg canvas, fixed layout, no pyplot).

Rendering, not computing, is what the user waits for in ``analyze --coupling``, ``solve`` and
``reproduce``: matplotlib's layout engines draw each figure several times to measure it, and an
axes title positions itself by measuring every tick label. Every plot of mountopt is built here:

* :func:`new_figure`: a :class:`~matplotlib.figure.Figure` on an Agg canvas with fixed margins
  (``subplots_adjust`` fractions chosen per figure) instead of ``constrained_layout`` or
  ``bbox_inches="tight"``;
* :func:`fixed_titles`: a context in which axes titles sit at ``y = 1`` (``axes.titley``)
  instead of being re-positioned by measuring the tick labels at each draw (the axes of
  mountopt have no labels above them, so the position is the same);
* :func:`leader_labels`: labels joined to their points by thin leader lines, drawn as one
  line collection instead of one ``annotate`` arrow each (whose clipping to the label's box
  and shrinking by Bézier bisection was a quarter of drawing the mode figures);
* :func:`png_bytes`: one draw, written as PNG.

matplotlib is imported only when a figure is made.
"""

from __future__ import annotations

import functools
import io
import math
from contextlib import contextmanager

__all__ = ["DPI", "MINOR_TICK_DECADES", "new_figure", "fixed_titles", "fixed_title_builder",
           "log_minor_ticks", "leader_labels", "png_bytes"]

DPI = 110
"""Resolution of every PNG [dots per inch]."""


MINOR_TICK_DECADES = 4.0
"""A log axis spanning more decades than this has no minor ticks (nor minor grid lines): at
eight per decade they are a dense hatching there, and creating the tick objects is the largest
cost of drawing such a figure."""


@contextmanager
def fixed_titles():
    """Build axes under this context: their titles are not auto-positioned at draw time."""
    import matplotlib

    with matplotlib.rc_context({"axes.titley": 1.0}):
        yield


def fixed_title_builder(function):
    """Decorate a function that builds a figure so that it runs under :func:`fixed_titles`."""
    @functools.wraps(function)
    def build(*args, **kwargs):
        with fixed_titles():
            return function(*args, **kwargs)
    return build


def new_figure(size, *, left=0.08, right=0.98, bottom=0.11, top=0.9, wspace=0.2, hspace=0.2):
    """A figure of ``size`` inches with fixed subplot margins (figure fractions).

    Parameters
    ----------
    size : (float, float)
        Width and height [in].
    left, right, bottom, top, wspace, hspace : float
        As :meth:`matplotlib.figure.Figure.subplots_adjust`.

    Returns
    -------
    matplotlib.figure.Figure
        With an Agg canvas attached.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    figure = Figure(figsize=size, dpi=DPI)
    FigureCanvasAgg(figure)
    figure.subplots_adjust(left=left, right=right, bottom=bottom, top=top, wspace=wspace,
                           hspace=hspace)
    return figure


_SUPERSCRIPT = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")


def _power_of_ten(value, _position=None) -> str:
    """``10ⁿ`` in plain text (Unicode superscripts) for a decade tick of a log axis.

    The same label as matplotlib's default ``$10^{n}$``, without the cost of typesetting it
    as mathtext at every draw."""
    if value <= 0.0:
        return ""
    exponent = math.log10(value)
    if abs(exponent - round(exponent)) > 1e-9:  # not a decade (not placed by LogLocator)
        return f"{value:g}"
    return "10" + str(int(round(exponent))).translate(_SUPERSCRIPT)


def log_minor_ticks(ax, axis: str = "y") -> None:
    """Make a log ``axis`` of ``ax`` cheap to draw; nothing for a linear axis.

    Decade labels in plain text (:func:`_power_of_ten`), and no minor ticks when the axis spans
    more than :data:`MINOR_TICK_DECADES`. Call it once the data are plotted (it reads the
    autoscaled limits), again after new data on a reused axes.
    """
    from matplotlib.ticker import FuncFormatter, LogLocator, NullLocator

    which = ax.yaxis if axis == "y" else ax.xaxis
    if which.get_scale() != "log":
        return
    which.set_major_formatter(FuncFormatter(_power_of_ten))
    low, high = sorted(ax.get_ylim() if axis == "y" else ax.get_xlim())
    wide = low > 0.0 and math.log10(high / low) > MINOR_TICK_DECADES
    which.set_minor_locator(NullLocator() if wide else LogLocator(10.0, None))  # None: default


LEADER_PAD_PT = 2.0
"""Gap [pt] between a leader line and its label's box, and between the line and its point:
``annotate``'s defaults (``pad`` 4 pt around the text, ``shrinkA = shrinkB = 2`` pt), so that
the lines sit where its arrows did."""


def leader_labels(ax, labels, *, fontsize, color="0.6", linewidth=0.5, **text_kwargs) -> None:
    """Texts at ``xytext`` with a straight leader line to ``xy`` each, all in data coordinates.

    The same picture as ``ax.annotate(text, xy, xytext=..., arrowprops={"arrowstyle": "-"})``
    per label: each line runs from the centre of its label's box towards ``xy``, starts
    :data:`LEADER_PAD_PT` outside the box padded by as much and stops as far short of ``xy``.
    The geometry is computed once, in pixels, from the axes' final limits and the labels'
    measured boxes (the figure's layout is fixed, see :func:`new_figure`); all the lines are one
    :class:`~matplotlib.collections.LineCollection`, under the markers (``zorder`` 2.5).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
        With its limits set: call it once everything else is plotted.
    labels : iterable of (str, (float, float), (float, float))
        ``(text, xy, xytext)``.
    fontsize : float
        Of the texts [pt].
    color, linewidth
        Of the leader lines (linewidth [pt]).
    **text_kwargs
        Passed on to :meth:`~matplotlib.axes.Axes.text` (``va``, ``ha``, ``color`` …).
    """
    import numpy as np
    from matplotlib.collections import LineCollection

    labels = list(labels)
    if not labels:
        return
    texts = [ax.text(*xytext, text, fontsize=fontsize, **text_kwargs)
             for text, _, xytext in labels]
    renderer = ax.figure.canvas.get_renderer()  # the same renderer (and text cache) as the draw
    boxes = np.array([t.get_window_extent(renderer).extents for t in texts])  # x0 y0 x1 y1 [px]
    points = ax.transData.transform(np.array([xy for _, xy, _ in labels], dtype=float))
    pad = LEADER_PAD_PT * ax.figure.dpi / 72.0
    centre = 0.5 * (boxes[:, :2] + boxes[:, 2:])
    half = 0.5 * (boxes[:, 2:] - boxes[:, :2]) + pad
    step = points - centre
    length = np.hypot(step[:, 0], step[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        # where the ray from the centre leaves the padded box, as a distance along it [px]
        leave = length * np.nanmin(np.where(step != 0.0, half / np.abs(step), np.inf), axis=1)
        unit = step / length[:, None]
    start, end = leave + pad, length - pad
    keep = np.isfinite(leave) & (end > start)  # a point inside or next to its box: no line
    segments = np.stack([centre + start[:, None] * unit, centre + end[:, None] * unit], axis=1)
    segments = ax.transData.inverted().transform(segments[keep].reshape(-1, 2)).reshape(-1, 2, 2)
    ax.add_collection(LineCollection(segments, colors=color, linewidths=linewidth, zorder=2.5),
                      autolim=False)


def png_bytes(figure) -> bytes:
    """``figure`` drawn once and encoded as PNG (:data:`DPI`)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    return buffer.getvalue()
