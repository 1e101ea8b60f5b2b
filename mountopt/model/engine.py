"""Engine excitation at idle (paper §4.2).

A four-stroke engine with ``n`` cylinders fires ``n / 2`` times per revolution, so its firing
(combustion torque) order is ``n / 2``: 1.5 for a 3-cylinder, 2 for a 4-cylinder, 3 for a
6-cylinder, at ``f = order × rpm / 60``.
"""

from __future__ import annotations

__all__ = ["firing_order", "firing_frequency_hz"]


def firing_order(cylinders: int, strokes: int = 4) -> float:
    """Firing order [per revolution] of an engine with equally spaced firing."""
    if cylinders < 1 or strokes not in (2, 4):
        raise ValueError(f"Bad engine: {cylinders} cylinders, {strokes} strokes.")
    return cylinders * 2.0 / strokes


def firing_frequency_hz(cylinders: int, rpm: float, strokes: int = 4) -> float:
    """Firing frequency [Hz]: 4-cyl at 750 rpm → 25 Hz, 6-cyl at 800 rpm → 40 Hz."""
    return firing_order(cylinders, strokes) * rpm / 60.0
