"""The published numbers of Courteille et al. (2005), in one place.

Source: Tables 3–4 and sections 3–4 of the paper, as cleaned up in
``shared/reference/paper-data.md``. Tests and the reproduction report read them from here.
"""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["VEHICLES", "TABLE3_POWERPLANT_HZ", "TABLE3_CHASSIS_HZ", "TABLE4_COUPLED_HZ",
           "REPRODUCES_WITHIN_PERCENT",
           "IDLE", "CLAIMS"]

VEHICLES = ("3cyl", "4cyl", "6cyl")

TABLE3_POWERPLANT_HZ = MappingProxyType({
    "3cyl": (4.12, 4.92, 6.55, 9.14, 10.73, 14.89),
    "4cyl": (3.28, 5.99, 6.57, 8.80, 12.58, 12.67),
    "6cyl": (4.47, 5.25, 7.69, 9.06, 9.52, 12.90),
})
"""Table 3, blocked uncoupled powerplant (chassis held fixed) [Hz]."""

TABLE3_CHASSIS_HZ = MappingProxyType({
    "3cyl": (3.48, 4.89, 5.01, 5.32, 5.62, 7.07),
    "4cyl": (3.72, 4.72, 5.05, 5.58, 5.76, 6.64),
    "6cyl": (3.43, 3.98, 4.54, 4.86, 5.45, 7.76),
})
"""Table 3, blocked uncoupled chassis (powerplant held fixed) [Hz]."""

TABLE4_COUPLED_HZ = MappingProxyType({
    "3cyl": (3.01, 3.78, 4.39, 4.84, 5.98, 6.11, 6.34, 6.55, 8.09, 9.54, 11.41, 15.34),
    "4cyl": (2.58, 3.39, 3.78, 4.01, 4.88, 5.02, 5.43, 7.15, 7.97, 9.28, 12.67, 12.95),
    "6cyl": (2.28, 2.67, 3.02, 3.39, 4.07, 4.14, 5.31, 6.68, 7.85, 9.35, 11.93, 13.28),
})
"""Table 4, coupled powerplant + chassis (12 dof) [Hz]."""

IDLE = MappingProxyType({
    "3cyl": {"cylinders": 3, "rpm": 700.0, "frequency_hz": 17.5},
    "4cyl": {"cylinders": 4, "rpm": 750.0, "frequency_hz": 25.0},
    "6cyl": {"cylinders": 6, "rpm": 800.0, "frequency_hz": 40.0},
})
"""Section 4.2: idle firing frequencies (order × rpm / 60)."""

CLAIMS = MappingProxyType({
    "spectral_radius_peak_band_hz": (3.0, 16.0),
    "norm_below_one_from_hz": {"3cyl": 30.0, "4cyl": 22.0, "6cyl": 22.0},
    "stiffness_inertia_ratio_4cyl_25hz": 0.05,
    "neumann_band_hz": (20.0, 30.0),
    "neumann_tolerance": 0.01,
    "powerplant_order": 2,
    "chassis_order": 1,
})
"""Quantitative statements of sections 3.2–4.2 (Figures 4–5, 8–9, eq. 32)."""

REPRODUCES_WITHIN_PERCENT = MappingProxyType({
    ("grounded", "6cyl"): 1.5,
    ("blocked_chassis", "6cyl"): 1.0,
    ("coupled", "6cyl"): 1.0,
})
"""Rows claimed to reproduce, with their tolerance [%] (issues 2 and 4). Every other row is a
documented deviation, stated with its measured size."""
