"""The ``[report]`` section of a problem file: what the engineer's figures mark.

.. code-block:: toml

    [report]
    wheel_hop_hz = [10.0, 15.0]   # band shaded on the mode map (default 10-15 Hz)
    idle_rpm = 750                # idle speed: firing frequency = cylinders/strokes·2 · rpm/60
    cylinders = 4
    strokes = 4                   # or 2

Without ``idle_rpm`` and ``cylinders`` the idle firing frequency comes from
``[excitation.idle_torque]`` (rpm, cylinders) or from the ``[optimize]`` idle excitation, and is
left out when none gives it. Documented in ``docs/figures.md``.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..io.validate import FileReader

__all__ = ["ReportSettings", "read_report_settings", "DEFAULT_WHEEL_HOP_HZ"]

DEFAULT_WHEEL_HOP_HZ = (10.0, 15.0)
"""Typical wheel-hop (unsprung-mass) band of a passenger car [Hz]."""

_KEYS = ("wheel_hop_hz", "idle_rpm", "cylinders", "strokes")


@dataclass(frozen=True)
class ReportSettings:
    """What the figures mark.

    Attributes
    ----------
    wheel_hop_hz : (float, float) [Hz]
    firing_hz : float or None [Hz]
        Idle firing frequency; its isolation limit is ``firing_hz / √2``.
    """

    wheel_hop_hz: tuple = DEFAULT_WHEEL_HOP_HZ
    firing_hz: float | None = None

    @property
    def isolation_limit_hz(self) -> float | None:
        """``f_firing / √2`` [Hz]: above it a mount isolates (transmissibility < 1)."""
        return None if self.firing_hz is None else self.firing_hz / 2.0**0.5


def _firing(cylinders: int, rpm: float, strokes: int) -> float:
    return cylinders * rpm / 60.0 / (strokes / 2.0)


def read_report_settings(problem) -> ReportSettings:
    """Validate ``[report]`` (one-line :class:`~mountopt.errors.ProblemFileError` if bad).

    Parameters
    ----------
    problem : Problem
    """
    reader = FileReader(str(problem.source))
    table = problem.sections.get("report", {})
    reader.table(table, "report", _KEYS)
    wheel_hop = DEFAULT_WHEEL_HOP_HZ
    if "wheel_hop_hz" in table:
        values = reader.vector(table["wheel_hop_hz"], "report.wheel_hop_hz", length=2)
        if not 0.0 < values[0] < values[1] < 1e4:
            raise reader.error("report.wheel_hop_hz", table["wheel_hop_hz"],
                               "expected [min, max] in Hz with 0 < min < max < 10000")
        wheel_hop = (float(values[0]), float(values[1]))
    firing = None
    if ("idle_rpm" in table) != ("cylinders" in table):
        given = "idle_rpm" if "idle_rpm" in table else "cylinders"
        other = "cylinders" if given == "idle_rpm" else "idle_rpm"
        raise reader.error(f"report.{other}", None, f"give it with report.{given}")
    if "idle_rpm" in table:
        rpm = reader.number(table["idle_rpm"], "report.idle_rpm", exclusive_minimum=0.0,
                            maximum=2e4)
        cylinders = reader.integer(table["cylinders"], "report.cylinders", minimum=1, maximum=24)
        strokes = reader.integer(table.get("strokes", 4), "report.strokes", minimum=2, maximum=4)
        if strokes not in (2, 4):
            raise reader.error("report.strokes", strokes, "expected 2 or 4")
        firing = _firing(cylinders, rpm, strokes)
    else:
        idle = problem.sections.get("excitation", {}).get("idle_torque", {})
        if isinstance(idle, dict) and "rpm" in idle and "cylinders" in idle:
            try:
                firing = _firing(int(idle["cylinders"]), float(idle["rpm"]),
                                 int(idle.get("strokes", 4)))
            except (TypeError, ValueError):
                firing = None  # [excitation] is validated, with its own message, where it is used
        optimize_idle = problem.sections.get("optimize", {}).get("idle")
        if firing is None and isinstance(optimize_idle, dict):
            try:
                firing = _firing(int(optimize_idle["cylinders"]), float(optimize_idle["rpm"]),
                                 int(optimize_idle.get("strokes", 4)))
            except (KeyError, TypeError, ValueError):
                firing = None
    return ReportSettings(wheel_hop_hz=wheel_hop, firing_hz=firing)
