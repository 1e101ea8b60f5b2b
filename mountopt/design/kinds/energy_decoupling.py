"""``energy_decoupling``: a mode's dominant dof holds at least ``min_percent`` of its kinetic
energy; and the ``energy_decoupling`` objective, the mean over the grounded modes of
``1 − dominant share``. Neither is convex in the stiffnesses.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...io.validate import MISSING
from . import fields
from .base import ConstraintKind, ModeSelector, NamedConstraint, ObjectiveKind, Posed, Row, \
    register, row_label

__all__ = ["EnergyDecoupling", "FRACTION_LIMIT_PERCENT"]

FRACTION_LIMIT_PERCENT = 1.0
"""An energy-decoupling ``min_percent`` ≤ 1 suggests a fraction (0.85 for 85 %): the dominant
share of a mode's kinetic energy is never below 100/n % (the n shares sum to 100 %: 16.7 % for
the 6-dof systems, 8.3 % for the coupled 12), so such a limit constrains nothing."""


@dataclass(frozen=True)
class EnergyDecoupling(NamedConstraint):
    """The mode's dominant dof holds at least ``min_percent`` of its kinetic energy [%]."""

    mode: ModeSelector
    min_percent: float


@register
class EnergyDecouplingKind(ConstraintKind):
    kind = "energy_decoupling"
    doc_order = 30
    spec = EnergyDecoupling
    keys = ("system", "mode", "mode_index", "min_percent")
    doc_keys = "`system`, `mode` or `mode_index` (required), `min_percent` (required, 0–100)"
    doc_meaning = "the mode's dominant dof holds ≥ `min_percent` of its kinetic energy"

    def parse(self, reader, problem, entry, key):
        _, mode = fields.mode(reader, problem, entry, key, required=True)
        if "min_percent" not in entry:
            raise reader.error(f"{key}.min_percent", MISSING, "give the minimum share in %")
        share = reader.number(entry["min_percent"], f"{key}.min_percent", minimum=0.0,
                              maximum=100.0)
        return EnergyDecoupling(mode=mode, min_percent=share, name=entry.get("name"))

    def rows(self, c, ctx):
        # By index, the NLP constrains the dof dominant at the start (docs/optimize.md).
        share = ctx.mode(c.mode, str(c.mode)).dominant_share
        # No upper bound: with products of inertia a dof's share can exceed 100 % (the cross
        # terms of other dofs are negative; see analysis/modal.py).
        return [Row(row_label(c, f"{c.mode} energy share"), share, c.min_percent, np.inf, "%",
                    lambda: Posed(share / 100.0, c.min_percent / 100.0, np.inf))]

    def convex_refusal(self, c, problem):
        return "energy_decoupling: energy shares of a mode are not convex in the stiffnesses"

    def plausibility(self, problem, entry, key):
        share = entry.get("min_percent")
        if (isinstance(share, (int, float)) and not isinstance(share, bool)
                and 0.0 < share <= FRACTION_LIMIT_PERCENT):
            return [(f"{key}.min_percent", share,
                     f"a share of {share:g} % constrains nothing (a mode's dominant share is at "
                     f"least 100/12 ≈ 8.3 %); min_percent is in percent: for {100 * share:g} % "
                     f"write {100 * share:g}")]
        return []


@register
class EnergyDecouplingObjective(ObjectiveKind):
    kind = "energy_decoupling"
    doc_order = 40
    doc_term = "mean over the grounded modes of `1 − dominant share` [-]"

    def value(self, objective, ctx):
        return ctx.mean(1.0 - ctx.dominant_shares("grounded") / 100.0)

    def convex_refusal(self, objective, problem, active):
        return "not convex in the stiffnesses"
