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
* :func:`png_bytes`: one draw, written as PNG.

matplotlib is imported only when a figure is made.
"""

from __future__ import annotations

import functools
import io
import math
from contextlib import contextmanager

__all__ = ["DPI", "MINOR_TICK_DECADES", "new_figure", "fixed_titles", "fixed_title_builder",
           "log_minor_ticks", "png_bytes"]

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


def png_bytes(figure) -> bytes:
    """``figure`` drawn once and encoded as PNG (:data:`DPI`)."""
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI)
    return buffer.getvalue()
