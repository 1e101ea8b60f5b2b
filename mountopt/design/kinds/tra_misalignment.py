"""``tra_misalignment_deg``: the angle between the TRA and the elastic torque axis, as a
constraint and as an objective (``docs/decoupling.md``).

The eTRA turns by ``e``, the rotation part of ``q_s = K(e)⁻¹ T_A`` (a unit static torque about
the crank); the TRA points along ``d`` (eq. 26, numeric: it depends on the inertia only). The
angle is ``atan2(‖d × e‖, d · e)``, written once in :mod:`mountopt.analysis.decoupling`
(:func:`~mountopt.analysis.decoupling.misalignment_terms`). ``q_s`` is the verifier's direct
solve, or the NLP's static-deflection variables (``K q = T_A`` as equations), so IPOPT gets
exact derivatives. The NLP poses ``angle ≤ max`` as the smooth pair ``sin² ≤ sin² max`` and
``cos ≥ 0``, and minimises the objective as a rescaled squared sine (:func:`minimised_form`):
the angle itself is not differentiable where it vanishes. The SDP refuses it: the
angle is a ratio of entries of the compliance K⁻¹, not convex in the stiffnesses.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...analysis.decoupling import misalignment_components
from ...model import backend as bk
from .base import ConstraintKind, NamedConstraint, ObjectiveKind, Posed, Row, register, row_label

__all__ = ["TRAMisalignmentLimit", "minimised_form"]

def minimised_form(sin_sq, scale_deg: float):
    """What the NLP minimises for the objective: ``s · sin²θ / sin²(s)`` with ``s`` the term's
    scale [deg] (its baseline value when normalised).

    The angle is not differentiable at 0, its target; the squared sine is smooth, quadratic at
    the optimum, equals the angle at the scale, and has the same minimisers on [0°, 90°]. The
    verifier reports the angle itself.
    """
    s = min(max(scale_deg, 1e-6), 89.0)
    return s * sin_sq / math.sin(math.radians(s)) ** 2

_REFUSAL = ("tra_misalignment_deg: the angle between the TRA and K(e)⁻¹ T_A is a ratio of "
            "entries of the compliance K(e)⁻¹, not convex in the stiffnesses, so the stiffness "
            "SDP cannot pose it; use tra_residual (eq. 27, linear in the stiffnesses) there, or "
            "the layout stage")


@dataclass(frozen=True)
class TRAMisalignmentLimit(NamedConstraint):
    """TRA–eTRA misalignment at most ``max_deg`` [deg] (0 < max_deg < 90)."""

    max_deg: float


def _terms(ctx):
    """``(‖d × e‖², d · e, ‖e‖²)`` over an evaluation context (NumPy or CasADi)."""
    q_s = ctx.static_deflection("torque", 1.0)  # K(e)⁻¹ T_A for a 1 N·m torque about the crank
    tra = np.asarray(ctx.tra_direction(), dtype=float)[3:]
    return misalignment_components(tra / np.linalg.norm(tra), q_s[3:6])


def _angle_deg(ctx):
    cross_sq, along, _ = _terms(ctx)
    return bk.atan2(bk.sqrt(cross_sq), along) * (180.0 / math.pi)


@register
class TRAMisalignmentKind(ConstraintKind):
    kind = "tra_misalignment_deg"
    doc_order = 45  # beside tra_residual
    spec = TRAMisalignmentLimit
    keys = ("max",)
    doc_keys = "`max` [deg] (0 < max < 90)"
    doc_meaning = ("angle between the TRA and the elastic torque axis K(e)⁻¹ T_A ≤ `max` "
                   "([decoupling.md](decoupling.md)); for exact alignment use `tra_residual` "
                   "with `max = 0`")

    def parse(self, reader, problem, entry, key):
        limit = reader.number(entry.get("max"), f"{key}.max", exclusive_minimum=0.0,
                              maximum=89.999)
        return TRAMisalignmentLimit(limit, name=entry.get("name"))

    def rows(self, c, ctx):
        value = _angle_deg(ctx)

        def posed():
            cross_sq, along, norm_sq = _terms(ctx)
            sin_sq = math.sin(math.radians(c.max_deg)) ** 2
            return Posed(bk.column([cross_sq / norm_sq - sin_sq, along / bk.sqrt(norm_sq)]),
                         np.array([-np.inf, 0.0]), np.array([0.0, np.inf]))

        return [Row(row_label(c, "TRA-eTRA misalignment"), value, -math.inf, c.max_deg, "deg",
                    posed)]

    def convex_refusal(self, c, problem):
        return _REFUSAL

    def convex_form(self, c, ctx):
        return None  # refused (convex_refusal)


@register
class TRAMisalignmentObjective(ObjectiveKind):
    kind = "tra_misalignment_deg"
    unit = "deg"
    doc_order = 45
    doc_term = "TRA–eTRA misalignment [deg]"

    def value(self, objective, ctx):
        return _angle_deg(ctx)

    def limit(self, objective, limit):
        # The constraint's smooth pair (sin² ≤ sin² max, cos ≥ 0), not the angle itself.
        return TRAMisalignmentLimit(min(max(float(limit), 1e-9), 89.999))

    def minimised(self, objective, ctx):
        cross_sq, _, norm_sq = _terms(ctx)
        return minimised_form(cross_sq / norm_sq, ctx.objective_scale(self.key(objective)))

    def convex_refusal(self, objective, problem, active):
        return _REFUSAL

    def convex_term(self, objective, ctx, weight):
        raise NotImplementedError(_REFUSAL)
