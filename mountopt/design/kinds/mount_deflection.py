"""``mount_deflection``: each listed mount's local static deflection ``Π_i T_i(e) K(e)⁻¹ F``
(eq. 7 with the chassis held fixed) within ±limit along u, v, w.

Not convex in the stiffnesses (``e_aᵀ Π T K⁻¹ F`` is neither concave nor convex).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...io.plausibility import raw_entries
from ...io.validate import MISSING
from ...model import backend as bk
from ...model.kinematics import transfer_matrix
from ...units import MM
from . import fields
from .base import ConstraintKind, NamedConstraint, register, symmetric_axis_rows

__all__ = ["MountDeflectionLimit", "mount_local_deflection"]


@dataclass(frozen=True)
class MountDeflectionLimit(NamedConstraint):
    """Static deflection of each listed mount along its local u, v, w axes [m].

    Attributes
    ----------
    load : {"weight", "torque"}
    mounts : tuple of str
        Mount names (all mounts when empty).
    limits : tuple of 3 floats [m]
        Largest allowed |deflection| along u, v, w.
    torque_N_m : float [N·m]
    """

    load: str
    mounts: tuple
    limits: tuple
    torque_N_m: float = 0.0


def mount_local_deflection(rotation, position, cg, deflection):
    """``δ_i = Π_i T_i(e) q(e)`` [m]: NumPy or CasADi (the position and rotation may be symbols)."""
    return bk.matmul(rotation, bk.matmul(transfer_matrix(position - cg), deflection))


@register
class MountDeflectionKind(ConstraintKind):
    kind = "mount_deflection"
    doc_order = 70
    spec = MountDeflectionLimit
    keys = ("load", "torque_N_m", "mounts", "max_mm")
    doc_keys = "`load`, `torque_N_m`, `mounts` (default all), `max_mm = [u, v, w]` (required)"
    doc_meaning = "each mount's local deflection `Π T(e) K(e)⁻¹ F` within ±limit"

    def parse(self, reader, problem, entry, key):
        load, torque = fields.load(reader, entry, key)
        mounts = tuple(fields.mount_name(reader, problem, n, f"{key}.mounts[{j}]")
                       for j, n in enumerate(reader.string_list(entry.get("mounts", []),
                                                                f"{key}.mounts")))
        if "max_mm" not in entry:
            raise reader.error(f"{key}.max_mm", MISSING, "give max_mm = [u, v, w]")
        limits = fields.limits(reader, entry, key, (("max_mm", MM),), zero_allowed=False)
        return MountDeflectionLimit(load=load, mounts=mounts, limits=limits, torque_N_m=torque,
                                    name=entry.get("name"))

    def rows(self, c, ctx):
        d = ctx.static_deflection(c.load, c.torque_N_m)
        rows = []
        for name in c.mounts or ctx.mount_names():
            local = mount_local_deflection(ctx.mount_rotation(name), ctx.mount_position(name),
                                           ctx.powerplant_cg(), d)
            rows += symmetric_axis_rows(
                c, lambda a, name=name: f"mount {name} {'uvw'[a]} under {c.load}", local,
                c.limits, "mm", MM)
        return rows

    def convex_refusal(self, c, problem):
        return ("mount_deflection: a mount's deflection e_aᵀ Π T K⁻¹ F is not convex in the "
                "stiffnesses")

    def plausibility(self, problem, entry, key):
        # A limit on an axis that nothing stiffens limits a deflection no spring resists.
        limits = entry.get("max_mm")
        if not isinstance(limits, list) or len(limits) != 3:
            return []
        names = [m.name for m in problem.vehicle.mounts]
        listed = entry.get("mounts") if isinstance(entry.get("mounts"), list) else None
        slips = []
        for name in listed or names:
            if not isinstance(name, str) or name not in names:
                continue
            stiffness = problem.vehicle.mount(name).stiffness
            if listed is None and np.count_nonzero(stiffness) == 1:
                continue  # a rod (one axis) under a limit on every mount: its free axes move
            for axis, (limit, k) in enumerate(zip(limits, stiffness, strict=True)):
                if (isinstance(limit, (int, float)) and math.isfinite(limit) and k == 0.0
                        and axis not in _stiffenable_axes(problem, name)):
                    slips.append((f"{key}.max_mm", limits,
                                  f"a limit on the {'uvw'[axis]} axis of mount '{name}', whose "
                                  "stiffness there is 0: nothing in that mount resists the "
                                  "deflection it limits (use inf to leave the axis free)"))
        return slips


def _stiffenable_axes(problem, name) -> set:
    """Local axes of mount ``name`` whose stiffness the optimiser may make > 0 (raw file)."""
    axes = set()
    for entry in raw_entries(problem, "optimize", "variables"):
        bounds = entry.get("stiffness_N_per_mm")
        if entry.get("mount") != name or not isinstance(bounds, dict):
            continue
        upper = bounds.get("upper", bounds.get("delta"))
        if isinstance(upper, list) and len(upper) == 3:
            axes |= {a for a, v in enumerate(upper) if isinstance(v, (int, float)) and v > 0}
    return axes
