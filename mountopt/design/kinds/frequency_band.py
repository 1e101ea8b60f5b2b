"""``frequency_band``: ``min_hz ≤ f ≤ max_hz`` for one mode, or for every mode of a system.

Convex in the stiffnesses (geometry fixed) only where it is an LMI: every frequency ≥ f_lo is
``K − ω_lo² M ⪰ 0``, every frequency ≤ f_hi is ``ω_hi² M − K ⪰ 0``; so the lowest mode's lower
bound and the highest mode's upper bound are LMIs too, and nothing else is (docs/convex.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...units import rad_s_from_hz
from . import fields
from .base import ConstraintKind, rate_band_sides, ConvexForm, ModeSelector, NamedConstraint, frequency_row, \
    register, row_label

__all__ = ["FrequencyBand", "band_sides"]


@dataclass(frozen=True)
class FrequencyBand(NamedConstraint):
    """``min_hz ≤ f ≤ max_hz`` for one mode, or for every mode when ``mode`` is None."""

    mode: ModeSelector | None
    min_hz: float = 0.0
    max_hz: float = np.inf
    system: str = "grounded"


def band_sides(c: FrequencyBand, size: int):
    """(lower_all, upper_all, problem): which LMIs a band gives, or why it is not convex."""
    lo, hi = c.min_hz > 0.0, math.isfinite(c.max_hz)
    if c.mode is None:
        return lo, hi, None
    if c.mode.label is not None:
        return False, False, (f"a band on the mode labelled '{c.mode.label}' (which mode carries a "
                              "label depends on the stiffnesses)")
    index = c.mode.index
    if index == 0 and not hi:
        return lo, False, None
    if index == size - 1 and not lo:
        return False, hi, None
    if index == 0:
        return False, False, ("an upper bound on the lowest mode (λ_min ≤ ω² is not a convex set "
                              "of stiffnesses; only its lower bound is an LMI)")
    if index == size - 1:
        return False, False, ("a lower bound on the highest mode (λ_max ≥ ω² is not convex; only "
                              "its upper bound is an LMI)")
    return False, False, (f"a band on the middle mode #{index + 1} (only the lowest mode's lower "
                          "bound and the highest mode's upper bound are LMIs)")


def _band_label(c: FrequencyBand, lower: bool, upper: bool) -> str:
    which = f"every {c.system} mode" if c.mode is None else str(c.mode)
    parts = []
    if lower:
        parts.append(f"≥ {c.min_hz:g} Hz")
    if upper:
        parts.append(f"≤ {c.max_hz:g} Hz")
    return f"frequency_band: {which} {' and '.join(parts)}"


@register
class FrequencyBandKind(ConstraintKind):
    kind = "frequency_band"
    doc_order = 10
    spec = FrequencyBand
    keys = ("system", "mode", "mode_index", "min_hz", "max_hz")
    doc_keys = "`system`, `mode` or `mode_index` or neither, `min_hz` (0), `max_hz` (inf)"
    doc_meaning = ("`min_hz ≤ f ≤ max_hz` for the mode, or for **every** mode of the system when "
                   "neither is given")

    def parse(self, reader, problem, entry, key):
        lo, hi = fields.band(reader, entry, key)
        system, mode = fields.mode(reader, problem, entry, key, required=False)
        return FrequencyBand(mode=mode, min_hz=lo, max_hz=hi, system=system, name=entry.get("name"))

    def rows(self, c, ctx):
        if c.mode is None:
            modes = ctx.modes(c.system)
            return [frequency_row(row_label(c, f"{c.system} mode #{i + 1} in band"),
                                  modes.frequency_hz(i), c.min_hz, c.max_hz,
                                  lambda i=i: (modes.eigenvalue(i), modes.eigenvalue_scale))
                    for i in range(modes.count)]
        mode = ctx.mode(c.mode, str(c.mode))
        return [frequency_row(row_label(c, f"{c.mode} in band"), mode.frequency_hz, c.min_hz,
                              c.max_hz, lambda: (mode.eigenvalue, mode.eigenvalue_scale))]

    def plot_bands(self, c):
        return [(c.system, c.min_hz, c.max_hz)] if c.mode is None else []

    def rate_sides(self, c):
        return rate_band_sides(c)

    def convex_refusal(self, c, problem):
        why = band_sides(c, fields.SYSTEM_SIZES[c.system])[2]
        return None if why is None else f"frequency_band: {why}"

    def convex_form(self, c, ctx):
        lower, upper, _ = band_sides(c, fields.SYSTEM_SIZES[c.system])
        sc = ctx.scalings[c.system]
        cones = []
        if lower:
            w2 = rad_s_from_hz(c.min_hz) ** 2 / sc.lam_ref
            cones.append(ctx.matrix_cone(sc.K, -w2, 1.0))
        if upper:
            w2 = rad_s_from_hz(c.max_hz) ** 2 / sc.lam_ref
            cones.append(ctx.matrix_cone(sc.K, -w2, -1.0))
        return ConvexForm(_band_label(c, lower, upper), tuple(cones))
