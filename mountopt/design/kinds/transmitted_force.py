"""``transmitted_force`` objective: ``√(Σ_i ‖K̄_i δ_i‖²)``, the mount forces on the chassis at
idle [N] (the contexts' idle response). Not convex in the stiffnesses."""

from __future__ import annotations

from .base import ObjectiveKind, register


@register
class TransmittedForceObjective(ObjectiveKind):
    kind = "transmitted_force"
    unit = "N"
    doc_order = 20
    needs_idle = True
    needs_chassis = True
    doc_term = "`√(Σ_i ‖K̄_i δ_i‖²)` over the mounts at idle [N]"

    def value(self, objective, ctx):
        return ctx.transmitted_force()

    def convex_refusal(self, objective, problem, active):
        return "not convex in the stiffnesses"
