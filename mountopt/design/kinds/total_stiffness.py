"""``total_stiffness`` objective: the sum of every local mount stiffness [N/m]; linear in the
SDP."""

from __future__ import annotations

from .base import ObjectiveKind, register


@register
class TotalStiffnessObjective(ObjectiveKind):
    kind = "total_stiffness"
    unit = "N/m"
    doc_order = 60
    doc_term = "sum of every local mount stiffness [N/m]"

    def value(self, objective, ctx):
        return ctx.scalar(sum(ctx.total(ctx.mount_stiffness(name)) for name in ctx.mount_names()))

    def convex_refusal(self, objective, problem, active):
        return None

    def convex_term(self, objective, ctx, weight):
        ctx.objective.c += weight * ctx.k_ref * ctx.basis.local_factors.sum(axis=0)
        ctx.objective.c0 += weight * float(ctx.basis.local_constant.sum())
