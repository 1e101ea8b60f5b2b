"""What the stiffness SDP can take: convexity checks, with a clear refusal for the rest.

In the stiffnesses (geometry fixed), K is affine, so: the lowest eigenvalue of (K, M) is concave
and the highest convex (only "lowest ≥ f" and "highest ≤ f" are LMIs); a static deflection is
convex only along the load (``Fᵀ K⁻¹ F``); mode separation, energy shares, mount deflections
(``e_aᵀ Π T K⁻¹ F``) and the idle responses are not convex. A refusal names every offending
``[optimize]`` entry by its key and points to the layout stage (IPOPT). Each kind's reason is in
its module of :mod:`mountopt.design.kinds`.
"""

from __future__ import annotations

from ..design.kinds import kind_of, objective_kind
from ..design.kinds.fields import SYSTEM_SIZES
from ..design.kinds.frequency_band import band_sides
from ..design.kinds.static_deflection import loaded_dof
from ..design.spec import DesignProblem
from ..errors import MountoptError

__all__ = ["ConvexityError", "SYSTEM_SIZES", "band_sides", "loaded_dof", "convexity_problems",
           "check_convex"]


class ConvexityError(MountoptError, ValueError):
    """A constraint or objective that the convex stiffness stage cannot take."""


def convexity_problems(problem: DesignProblem) -> list[str]:
    """Why each constraint or objective the stiffness SDP cannot take is refused (empty: none).

    Each registered kind says why (:meth:`~mountopt.design.kinds.ConstraintKind.convex_refusal`);
    an entry is named by its file key (0-based, as in the TOML array) and its title.
    """
    found = []
    curved = [m.name for m in problem.space.base.mounts
              if m.characteristic is not None and not m.characteristic.is_linear]
    if curved:
        # docs/loads.md: with rate curves the modes are those at the curb equilibrium, whose
        # tangent rates move with the rates; nothing is linear in the stiffnesses any more.
        found.append(f"the rate curves of mounts {curved} (the modes at the curb equilibrium "
                     "are not linear in the stiffnesses)")
    for i, c in enumerate(problem.constraints):
        why = kind_of(c).convex_refusal(c, problem)
        if why is not None:
            title = f"'{c.name}': " if c.name else ""
            found.append(f"optimize.constraints[{i}] ({title}{why})")
    active = sum(o.weight > 0.0 for o in problem.objectives)
    for i, o in enumerate(problem.objectives):
        if o.weight == 0.0:
            continue
        why = objective_kind(o).convex_refusal(o, problem, active)
        if why is not None:
            found.append(f"optimize.objectives[{i}] ({o.kind}): {why}")
    return found


def check_convex(problem: DesignProblem) -> None:
    """Raise :class:`ConvexityError` naming everything the SDP cannot take."""
    found = convexity_problems(problem)
    if found:
        them = "them" if len(found) > 1 else "it"
        raise ConvexityError("the stiffness stage (SDP) cannot take " + "; ".join(found)
                             + f"; use stage = \"layout\" (IPOPT) for {them}")
