"""Unit conversions at the problem-file boundary.

mountopt computes in base SI units (m, kg, s, N, rad). Problem files and reports use the
engineer's units of the paper (mm, N/mm, kg·m², deg); every conversion happens once, here.
"""

from __future__ import annotations

import math

MM = 1e-3
"""One millimetre [m]."""

N_PER_MM = 1e3
"""One newton per millimetre [N/m]."""

N_S_PER_MM = 1e3
"""One newton-second per millimetre [N·s/m]."""

DEG = math.pi / 180.0
"""One degree [rad]."""


def hz_from_rad_s(omega):
    """Convert an angular frequency [rad/s] to a frequency [Hz]."""
    return omega / (2.0 * math.pi)


def rad_s_from_hz(frequency):
    """Convert a frequency [Hz] to an angular frequency [rad/s]."""
    return 2.0 * math.pi * frequency

G0 = 9.80665
"""Standard gravity [m/s²]: the weight (along −Z of R) and the unit of the load cases'
``acceleration_g``; defined here only."""
