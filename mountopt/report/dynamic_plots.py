"""The figure of the frequency-dependent mounts: ``|K*|`` and loss angle against frequency.

One curve per dynamic mount axis (``Mount.dynamic``), on a log frequency axis, with the mode
frequencies (dotted) and the engine firing orders (dashed) marked. The CLI calls
:func:`dynamic_stiffness_png` (``mountopt analyze`` writes it as ``dynamic-stiffness.png`` for a
problem with a dynamic mount: that wiring is the analysis's); :func:`dynamic_stiffness_curves`
gives the numbers drawn, for tables and tests.

A table that refuses extrapolation is drawn over its measured band only; one that holds its end
values is drawn everywhere, the held part dashed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.dynamic import TabulatedStiffness, loss_angle
from ..units import N_PER_MM
from .plotting import fixed_title_builder, log_minor_ticks, new_figure, png_bytes

__all__ = ["AxisCurve", "dynamic_stiffness_curves", "dynamic_stiffness_figure",
           "dynamic_stiffness_png"]

AXES = "uvw"


@dataclass(frozen=True)
class AxisCurve:
    """The dynamic stiffness of one mount axis on a frequency grid.

    Attributes
    ----------
    mount : str
    axis : str
        ``"u"``, ``"v"`` or ``"w"``.
    description : str
        The model's one-line description (``DynamicStiffness.describe``).
    frequency_hz : (n,) array [Hz]
    magnitude_N_per_mm : (n,) array [N/mm]
        ``|K*|``; NaN where the model refuses the frequency (outside a table's band).
    loss_angle_deg : (n,) array [deg]
        NaN where ``magnitude_N_per_mm`` is.
    held : (n,) bool array
        True where a table holds its end values (outside its band).
    """

    mount: str
    axis: str
    description: str
    frequency_hz: np.ndarray
    magnitude_N_per_mm: np.ndarray
    loss_angle_deg: np.ndarray
    held: np.ndarray

    @property
    def label(self) -> str:
        """``"mount 2 u: hydraulic"``, the legend entry."""
        return f"mount {self.mount} {self.axis}: {self.description}"


def _table_of(model):
    table = getattr(model, "table", None)
    return model if isinstance(model, TabulatedStiffness) else table


def dynamic_stiffness_curves(vehicle, frequency_hz) -> list:
    """Every dynamic mount axis of ``vehicle`` on the grid ``frequency_hz`` [Hz].

    Parameters
    ----------
    vehicle : Vehicle
    frequency_hz : (n,) array [Hz]

    Returns
    -------
    list of AxisCurve
        In mount order, then u, v, w; empty without a dynamic axis.
    """
    f = np.asarray(frequency_hz, dtype=float)
    curves = []
    for mount in vehicle.mounts:
        for a, model in enumerate(mount.dynamic or ()):
            if model is None:
                continue
            K = np.full(f.size, np.nan + 0j)
            held = np.zeros(f.size, dtype=bool)
            inside = np.ones(f.size, dtype=bool)
            if isinstance(model, TabulatedStiffness):
                lo, hi = model.band
                inside = (f >= lo) & (f <= hi)
                if model.extrapolation == "hold":
                    held, inside = ~inside, np.ones(f.size, dtype=bool)
            if np.any(inside):
                K[inside] = model.complex_stiffness(f[inside])
            curves.append(AxisCurve(mount.name, AXES[a], model.describe(), f,
                                    np.abs(K) / N_PER_MM, np.degrees(loss_angle(K)), held))
    return curves


@fixed_title_builder
def dynamic_stiffness_figure(vehicle, *, modes_hz=(), firing_hz=(), fmin_hz: float = 0.5,
                             fmax_hz: float = 200.0, points: int = 600, title: str | None = None):
    """``|K*|`` [N/mm] (top) and loss angle [deg] (bottom) of every dynamic mount axis.

    Parameters
    ----------
    vehicle : Vehicle
    modes_hz : sequence of (label, frequency [Hz])
        Mode frequencies to mark (dotted, grey), e.g. the grounded modes of the analysis.
    firing_hz : sequence of (label, frequency [Hz])
        Firing orders to mark (dashed, red), e.g. ``("idle 2nd order", 25.0)``.
    fmin_hz, fmax_hz : float [Hz]
        The log frequency axis (``0 < fmin_hz < fmax_hz``).
    points : int
        Grid points, log-spaced.
    title : str, optional

    Returns
    -------
    matplotlib.figure.Figure

    Raises
    ------
    ValueError
        Without a dynamic mount axis, or for a bad frequency range.
    """
    if not 0.0 < fmin_hz < fmax_hz:
        raise ValueError(f"expected 0 < fmin_hz < fmax_hz, got {fmin_hz!r} and {fmax_hz!r}")
    curves = dynamic_stiffness_curves(vehicle, np.geomspace(fmin_hz, fmax_hz, points))
    if not curves:
        raise ValueError(f"vehicle {vehicle.name!r} has no dynamic mount axis to plot")
    fig = new_figure((8, 6.5), left=0.1, right=0.98, bottom=0.08, top=0.93, hspace=0.12)
    top, bottom = fig.add_subplot(2, 1, 1), fig.add_subplot(2, 1, 2)
    for i, curve in enumerate(curves):
        color = f"C{i % 10}"
        for ax, values in ((top, curve.magnitude_N_per_mm), (bottom, curve.loss_angle_deg)):
            measured = np.where(curve.held, np.nan, values)
            ax.plot(curve.frequency_hz, measured, color=color,
                    label=curve.label if ax is top else None)
            if np.any(curve.held):
                ax.plot(curve.frequency_hz, np.where(curve.held, values, np.nan), color=color,
                        linestyle="--", linewidth=0.8)
    for ax in (top, bottom):
        ax.set_xscale("log")
        ax.set_xlim(fmin_hz, fmax_hz)
        for _label, f in modes_hz:
            if fmin_hz <= f <= fmax_hz:
                ax.axvline(f, color="0.5", linestyle=":", linewidth=0.9)
        for _label, f in firing_hz:
            if fmin_hz <= f <= fmax_hz:
                ax.axvline(f, color="tab:red", linestyle="--", linewidth=0.9)
        ax.grid(True, which="major", alpha=0.3)
        log_minor_ticks(ax, "x")
    transform = top.get_xaxis_transform()
    for label, f in list(modes_hz) + list(firing_hz):
        if fmin_hz <= f <= fmax_hz:
            top.text(f, 0.98, f" {label}", transform=transform, rotation=90, va="top",
                     ha="right", fontsize=7, color="0.3")
    top.set_ylabel("|K*| [N/mm]")
    bottom.set_ylabel("loss angle [deg]")
    bottom.set_xlabel("frequency [Hz]")
    top.tick_params(labelbottom=False)
    top.legend(loc="lower right", fontsize=7)
    top.set_title(title or f"{vehicle.name}: dynamic stiffness of the frequency-dependent mounts "
                  "(dotted: modes, dashed: firing orders)", fontsize=9)
    return fig


def dynamic_stiffness_png(vehicle, **kwargs) -> bytes:
    """:func:`dynamic_stiffness_figure` as PNG bytes (same keyword arguments)."""
    return png_bytes(dynamic_stiffness_figure(vehicle, **kwargs))
