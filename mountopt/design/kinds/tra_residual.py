"""``tra_residual``: the decoupling residual ρ of eq. (27), as a constraint and as an objective.

ρ and its parts are :mod:`mountopt.analysis.tra` (eq. 27 written once); the contexts evaluate
them. The NLP poses ``ρ = 0`` as the independent linear equations of eq. (27) and ``ρ ≤ max``
as the quadratic ``‖L⁻¹r‖² ≤ max² ‖L⁻¹Kq‖²``; the SDP poses ``r = 0`` (linear) and ``ρ ≤ max``
as the second-order cone ``‖r‖ ≤ tan(arcsin max) λ̃`` (docs/convex.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...model import backend as bk
from .base import ConstraintKind, ConvexForm, NamedConstraint, ObjectiveKind, Posed, Row, \
    register, row_label

__all__ = ["TRAResidualLimit", "TRA_SMOOTHING", "exact_tra"]

TRA_SMOOTHING = 1e-5
"""The ``tra_residual`` *objective* is minimised as ``√(ρ² + ε²)`` with ``ε = TRA_SMOOTHING × s``
(``s`` its normalisation): ρ itself is not differentiable at 0, its target. The value differs
from ρ by at most ε; the verifier reports ρ. The *constraint* ``ρ ≤ tol`` needs no smoothing
(``ρ = 0`` is the five linear equations of eq. 27, ``ρ ≤ tol`` a quadratic inequality)."""


@dataclass(frozen=True)
class TRAResidualLimit(NamedConstraint):
    """TRA decoupling residual of eq. (27) at most ``max_residual`` (0 means eq. 27 exactly)."""

    max_residual: float


def exact_tra(problem) -> bool:
    """True if ``problem`` imposes eq. (27) exactly (a ``tra_residual`` constraint with max 0)."""
    return any(isinstance(c, TRAResidualLimit) and c.max_residual == 0.0
               for c in problem.constraints)


@register
class TRAResidualKind(ConstraintKind):
    kind = "tra_residual"
    doc_order = 40
    spec = TRAResidualLimit
    keys = ("max",)
    doc_keys = "`max` (0; 0–1)"
    doc_meaning = "residual of eq. (27) ≤ `max`; `max = 0` is eq. (27) **exactly**"

    def parse(self, reader, problem, entry, key):
        return TRAResidualLimit(reader.number(entry.get("max", 0.0), f"{key}.max", minimum=0.0,
                                              maximum=1.0), name=entry.get("name"))

    def rows(self, c, ctx):
        value = ctx.tra_residual()
        tol = c.max_residual

        def posed():
            residual, image, _ = ctx.tra_whitened()
            size = ctx.tra_image_size()
            if tol == 0.0:
                # L⁻¹r ⊥ Lᵀq identically (qᵀr = 0), so its 5 components in an orthonormal
                # basis of the complement are independent linear equations (eq. 27).
                rows = ctx.independent_equations(residual, ctx.tra_mass_direction(), size) / size
                return Posed(rows, 0.0, 0.0, design_equation=True)
            g = (bk.dot(residual, residual) - tol**2 * bk.dot(image, image)) / size**2
            return Posed(g, -np.inf, 0.0)

        return [Row(row_label(c, "TRA residual (eq. 27)"), value, -math.inf, tol, "-", posed)]

    def convex_refusal(self, c, problem):
        return None

    def convex_form(self, c, ctx):
        tra = ctx.tra
        if c.max_residual == 0.0:
            return ConvexForm("tra_residual: eq. (27) exactly (TRA decoupled)",
                              (ctx.linear_cone("zero", tra.res_A, tra.res_b),))
        if c.max_residual < 1.0:
            t = math.tan(math.asin(c.max_residual))
            return ConvexForm(f"tra_residual: ρ ≤ {c.max_residual:g} (eq. 27)",
                              (ctx.linear_cone("soc", np.vstack([t * tra.lam_a, tra.res_A]),
                                               np.concatenate([[t * tra.lam_b], tra.res_b])),))
        return None  # ρ ≤ 1 always holds: no piece.


@register
class TRAResidualObjective(ObjectiveKind):
    kind = "tra_residual"
    doc_order = 30
    doc_term = "ρ of eq. (27) [-]"

    def value(self, objective, ctx):
        return ctx.tra_residual()

    def limit(self, objective, limit):
        # ρ ≤ max as the constraint poses it (the quadratic form; kept > 0 so that it never
        # becomes the equations of eq. 27, which a problem may already pose).
        return TRAResidualLimit(min(max(float(limit), 1e-12), 1.0))

    def minimised(self, objective, ctx):
        residual, image, _ = ctx.tra_whitened()
        squared = bk.dot(residual, residual) / bk.dot(image, image)
        eps = TRA_SMOOTHING * ctx.objective_scale(self.key(objective))
        return bk.sqrt(squared + eps**2)

    def convex_refusal(self, objective, problem, active):
        if not exact_tra(problem) and active > 1:
            return ("the TRA residual ratio of eq. (27) is quasi-convex, so the SDP minimises it "
                    "only as the sole objective term (or bound it with a tra_residual constraint)")
        return None

    def convex_term(self, objective, ctx, weight):
        if exact_tra(ctx.problem):
            return  # ρ = 0 on the whole feasible set: a constant 0 term
        tra = ctx.tra
        ctx.objective.ratio = (tra.res_A, tra.res_b, tra.lam_a, tra.lam_b)
        ctx.objective.ratio_weight = weight
