"""``baseline_distance`` objective: ``Σ ((x − x₀)/(upper − lower))²`` over the design variables
[-]; a sum of squares in the SDP (the geometry part is a constant there)."""

from __future__ import annotations

import math

import numpy as np

from ...model import backend as bk
from .base import ObjectiveKind, register


@register
class BaselineDistanceObjective(ObjectiveKind):
    kind = "baseline_distance"
    doc_order = 50
    doc_term = "`Σ ((x − x₀)/(upper − lower))²` [-]"

    def value(self, objective, ctx):
        step = ctx.design_step()
        return bk.dot(step, step)

    def convex_refusal(self, objective, problem, active):
        return None

    def convex_term(self, objective, ctx, weight):
        space = ctx.problem.space
        scale = space.scale()
        x0 = space.baseline
        stiff = list(ctx.basis.variables)
        geometry = [j for j in range(space.size) if j not in stiff]
        step = (np.asarray(ctx.x, dtype=float)[geometry] - x0[geometry]) / scale[geometry]
        ctx.objective.c0 += weight * float(step @ step)
        root = math.sqrt(weight)
        ctx.objective.squares(np.diag(root * ctx.k_ref / scale[stiff]),
                              -root * x0[stiff] / scale[stiff])
