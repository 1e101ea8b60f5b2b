"""``static_deflection``: the grounded powerplant's static deflection at G, per dof, under its
weight or a torque about the torque axis: ``|K(e)⁻¹ F| ≤ limit``.

Convex in the stiffnesses only along the load: ``Fᵀ K⁻¹ F ≤ c`` is the LMI
``[[K, F], [Fᵀ, c]] ⪰ 0`` (Schur complement). When F acts along one dof i only (weight along Z,
a torque about a coordinate axis), ``Fᵀ K⁻¹ F = F_i d_i ≥ 0``, so ``|d_i| ≤ δ`` is exactly that
LMI with ``c = |F_i| δ``; a limit on another dof, or a load along several dofs, is refused.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...conventions import DOF_KEYS
from ...io.validate import MISSING
from ...units import DEG, MM
from . import fields
from .base import ConstraintKind, ConvexForm, NamedConstraint, Posed, Row, register, row_label

__all__ = ["StaticDeflectionLimit", "loaded_dof"]


@dataclass(frozen=True)
class StaticDeflectionLimit(NamedConstraint):
    """Static deflection of the grounded powerplant at its centre of gravity, per dof.

    Attributes
    ----------
    load : {"weight", "torque"}
        ``"weight"``: m g along −Z at G. ``"torque"``: ``torque_N_m`` about the torque axis.
    limits : tuple of 6 floats
        Largest allowed |deflection| per dof (x, y, z [m]; rx, ry, rz [rad]); inf = free.
    torque_N_m : float [N·m]
        Maximum engine torque (used when ``load == "torque"``).
    """

    load: str
    limits: tuple
    torque_N_m: float = 0.0


def loaded_dof(load: np.ndarray) -> int | None:
    """The one dof a load acts along, or None when it acts along several."""
    nonzero = np.flatnonzero(np.abs(load) > 1e-12 * np.abs(load).max())
    return int(nonzero[0]) if nonzero.size == 1 else None


@register
class StaticDeflectionKind(ConstraintKind):
    kind = "static_deflection"
    doc_order = 60
    spec = StaticDeflectionLimit
    keys = ("load", "torque_N_m", "max_mm", "max_deg")
    doc_keys = ("`load` (`\"weight\"` or `\"torque\"`), `torque_N_m` (for torque), "
                "`max_mm = [x, y, z]`, `max_deg = [rx, ry, rz]` (inf = free)")
    doc_meaning = ("grounded powerplant at G: `|K(e)⁻¹ F| ≤ limit` per dof; weight is `m g` along "
                   "−Z (g = 9.80665 m/s²), torque is `torque_N_m` about the torque axis")

    def parse(self, reader, problem, entry, key):
        load, torque = fields.load(reader, entry, key)
        limits = fields.limits(reader, entry, key, (("max_mm", MM), ("max_deg", DEG)),
                               zero_allowed=False)
        if all(math.isinf(v) for v in limits):
            raise reader.error(f"{key}.max_mm", MISSING, "give max_mm and/or max_deg")
        return StaticDeflectionLimit(load=load, limits=limits, torque_N_m=torque,
                                     name=entry.get("name"))

    def rows(self, c, ctx):
        d = ctx.static_deflection(c.load, c.torque_N_m)
        rows = []
        for i, (dof, limit) in enumerate(zip(DOF_KEYS, c.limits)):
            if math.isfinite(limit):
                unit, scale = fields.dof_unit(i)
                rows.append(Row(row_label(c, f"static {dof} under {c.load}"), d[i] / scale,
                                -limit / scale, limit / scale, unit,
                                lambda i=i, limit=limit: Posed(d[i] / limit, -1.0, 1.0)))
        return rows

    def convex_refusal(self, c, problem):
        load = fields.static_load(problem.space.base, c.load, c.torque_N_m)
        limited = [i for i, v in enumerate(c.limits) if math.isfinite(v)]
        dof = loaded_dof(load)
        if dof is None:
            return (f"static_deflection: a deflection limit under a load along several dofs "
                    f"({c.load}); only the compliance along the load is an LMI")
        others = [DOF_KEYS[i] for i in limited if i != dof]
        if others:
            return (f"static_deflection: a deflection limit on {others} under {c.load}, which "
                    f"loads dof '{DOF_KEYS[dof]}' only (only the deflection along the load, "
                    "Fᵀ K⁻¹ F, is convex)")
        return None

    def convex_form(self, c, ctx):
        sc = ctx.scalings["grounded"]
        load = fields.static_load(ctx.problem.space.base, c.load, c.torque_N_m)
        dof = loaded_dof(load)
        if not any(math.isfinite(v) for v in c.limits):
            return None
        white = sc.whiten(load)
        norm2 = float(white @ white)
        compliance = abs(load[dof]) * c.limits[dof]  # bound on Fᵀ K⁻¹ F [J]
        limit = c.limits[dof]
        shown = f"{limit / MM:g} mm" if dof < 3 else f"{limit / DEG:g} deg"
        label = f"static_deflection: |{DOF_KEYS[dof]}| ≤ {shown} under {c.load}"
        return ConvexForm(label, (ctx.matrix_cone(sc.K, 0.0, 1.0,
                                                  extra=(white / math.sqrt(norm2),
                                                         compliance * sc.lam_ref / norm2)),))
