"""``tra_frequency``: the Rayleigh frequency along the TRA, ``√(qᵀKq/qᵀMq)/2π``, in a band.

``λ̃ = q̂ᵀ K̃ q̂`` is linear in the stiffnesses, so the band is two linear inequalities in the SDP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...units import rad_s_from_hz
from . import fields
from .base import (ConstraintKind, ConvexForm, NamedConstraint, frequency_row, rate_band_sides,
                   register, row_label)

__all__ = ["TRAFrequencyBand"]


@dataclass(frozen=True)
class TRAFrequencyBand(NamedConstraint):
    """``min_hz ≤ f_TRA ≤ max_hz`` for the Rayleigh frequency along the TRA (eq. 27)."""

    min_hz: float = 0.0
    max_hz: float = np.inf


@register
class TRAFrequencyKind(ConstraintKind):
    kind = "tra_frequency"
    doc_order = 50
    spec = TRAFrequencyBand
    keys = ("min_hz", "max_hz")
    doc_keys = "`min_hz` (0), `max_hz` (inf)"
    doc_meaning = "Rayleigh frequency along the TRA, `√(qᵀKq/qᵀMq)/2π`, in the band"

    def parse(self, reader, problem, entry, key):
        lo, hi = fields.band(reader, entry, key)
        return TRAFrequencyBand(min_hz=lo, max_hz=hi, name=entry.get("name"))

    def rows(self, c, ctx):
        return [frequency_row(row_label(c, "TRA frequency"), ctx.tra_frequency_hz(), c.min_hz,
                              c.max_hz, lambda: (ctx.tra_whitened()[2], ctx.tra_eigenvalue_scale()))]

    def rate_sides(self, c):
        return rate_band_sides(c)

    def convex_refusal(self, c, problem):
        return None

    def convex_form(self, c, ctx):
        tra = ctx.tra
        cones = []
        if c.min_hz > 0.0:
            w2 = rad_s_from_hz(c.min_hz) ** 2 / tra.lam_ref
            cones.append(ctx.linear_cone("nonneg", tra.lam_a, tra.lam_b - w2))
        if math.isfinite(c.max_hz):
            w2 = rad_s_from_hz(c.max_hz) ** 2 / tra.lam_ref
            cones.append(ctx.linear_cone("nonneg", -tra.lam_a, w2 - tra.lam_b))
        return ConvexForm(f"tra_frequency: {c.min_hz:g} ≤ f_TRA ≤ {c.max_hz:g} Hz", tuple(cones))
