"""``objective_limit``: an objective term bounded from above, ``term ≤ max`` (SI).

The row's value is the objective kind's own :meth:`~.base.ObjectiveKind.value` over the
context (the verifier's numbers, the NLP's expressions), so the term is defined once, in its
objective kind's module; this kind only bounds it. It is the ε-constraint of a Pareto sweep
(:mod:`mountopt.pareto`), and a file constraint in its own right
(``kind = "objective_limit"``, ``objective = "chassis_response"``, ``max = 0.5``).
:func:`limit_constraint` asks the objective kind first: a kind whose value is not smooth where
it is bounded (the TRA residual, the TRA misalignment angle) names its own constraint kind,
which poses the same bound smoothly.

The NLP poses ``term / s ≤ max / s`` (``s`` the term's scale, its baseline value when
normalised). The SDP refuses it: the bounded terms the SDP could take are better written as
the constraint kinds it already has.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .base import OBJECTIVE_KINDS, ConstraintKind, NamedConstraint, Posed, Row, register, \
    row_label

__all__ = ["ObjectiveLimit", "limit_constraint"]


@dataclass(frozen=True)
class ObjectiveLimit(NamedConstraint):
    """``term ≤ max_value`` for one objective term.

    Attributes
    ----------
    objective : Objective
        The term (:class:`~mountopt.design.spec.Objective`; its weight is ignored).
    max_value : float [SI, the term's unit]
    scale : float [SI]
        What the NLP divides the row by (> 0); the verifier's tolerance is relative to
        ``|max_value|``, or to ``scale`` when ``max_value`` is 0.
    """

    objective: object
    max_value: float
    scale: float = 1.0


def limit_constraint(objective, limit: float, scale: float = 1.0):
    """The constraint ``term ≤ limit`` [SI]: the objective kind's own smooth form when it has
    one (:meth:`~.base.ObjectiveKind.limit`), else an :class:`ObjectiveLimit`."""
    kind = OBJECTIVE_KINDS[objective.kind]
    return kind.limit(objective, limit) or ObjectiveLimit(objective, float(limit),
                                                          float(scale) if scale > 0 else 1.0)


@register
class ObjectiveLimitKind(ConstraintKind):
    kind = "objective_limit"
    doc_order = 200  # after the physical kinds
    spec = ObjectiveLimit
    keys = ("objective", "max", "order", "case", "mounts", "axes")
    doc_keys = ("`objective` (an objective kind, required), `max` (required, in the term's SI "
                "unit), the objective's own keys (`order`, `case`, `mounts`, `axes`)")
    doc_meaning = ("the objective term (table below, SI) ≤ `max`: e.g. `objective = "
                   "\"chassis_response\"`, `max = 0.5` [m/s²]; the ε-constraints of a Pareto "
                   "front ([pareto.md](pareto.md))")

    def parse(self, reader, problem, entry, key):
        from ..spec import Objective  # spec imports the kinds: import it when parsing

        name = reader.choice(entry.get("objective"), f"{key}.objective", tuple(OBJECTIVE_KINDS))
        kind = OBJECTIVE_KINDS[name]
        for extra in ("order", "case", "mounts", "axes"):
            if extra in entry and extra not in kind.keys:
                raise reader.error(f"{key}.{extra}", entry[extra],
                                   f"objective '{name}' takes only {list(kind.keys) or 'no keys'}")
        if kind.needs_idle and "idle" not in problem.sections.get("optimize", {}):
            raise reader.error(f"{key}.objective", name, "this term needs [optimize] idle "
                                                         "(cylinders and rpm, or frequency_hz)")
        if kind.needs_chassis and not problem.vehicle.has_chassis:
            raise reader.error(f"{key}.objective", name,
                               "this term needs a [chassis] in the problem file")
        objective = Objective(kind=name, **kind.parse_in_problem(reader, problem, entry, key))
        limit = reader.number(entry.get("max"), f"{key}.max")
        return ObjectiveLimit(objective, limit, abs(limit) if limit != 0.0 else 1.0,
                              name=entry.get("name"))

    def rows(self, c, ctx):
        kind = OBJECTIVE_KINDS[c.objective.kind]
        value = kind.value(c.objective, ctx)
        return [Row(row_label(c, f"{kind.key(c.objective)} ≤ {c.max_value:.6g} {kind.unit}"),
                    value, -math.inf, c.max_value, kind.unit,
                    lambda: Posed(value / c.scale, -math.inf, c.max_value / c.scale),
                    zero_scale=c.scale)]

    def convex_refusal(self, c, problem):
        return ("objective_limit: a bounded objective term is posed by the layout stage only; "
                "for the stiffness SDP use the constraint kinds it takes")

    def convex_form(self, c, ctx):  # pragma: no cover - always refused
        return None
