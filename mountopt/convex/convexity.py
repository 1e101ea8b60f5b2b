"""What the stiffness SDP can take: convexity checks, with a clear refusal for the rest.

In the stiffnesses (geometry fixed), K is affine, so: the lowest eigenvalue of (K, M) is concave
and the highest convex (only "lowest ≥ f" and "highest ≤ f" are LMIs); a static deflection is
convex only along the load (``Fᵀ K⁻¹ F``); mode separation, energy shares, mount deflections
(``e_aᵀ Π T K⁻¹ F``) and the idle responses are not convex. A refusal names every offending
``[optimize]`` entry by its key and points to the layout stage (IPOPT).
"""

from __future__ import annotations

import math

import numpy as np

from ..conventions import DOF_KEYS
from ..design.spec import (
    ChassisCouplingLimit,
    DesignProblem,
    EnergyDecoupling,
    FrequencyBand,
    ModeSeparation,
    MountDeflectionLimit,
    StaticDeflectionLimit,
    TRAResidualLimit,
)
from ..errors import MountoptError
from ..verify.quantities import static_load

__all__ = ["ConvexityError", "SYSTEM_SIZES", "band_sides", "loaded_dof", "convexity_problems",
           "check_convex"]

SYSTEM_SIZES = {"grounded": 6, "blocked_chassis": 6, "coupled": 12}
"""Number of modes of each system."""


class ConvexityError(MountoptError, ValueError):
    """A constraint or objective that the convex stiffness stage cannot take."""


def band_sides(c: FrequencyBand, size: int):
    """(lower_all, upper_all, problem): which LMIs a band gives, or why it is not convex."""
    lo, hi = c.min_hz > 0.0, math.isfinite(c.max_hz)
    if c.mode is None:
        return lo, hi, None
    if c.mode.label is not None:
        return False, False, (f"a band on the mode labelled '{c.mode.label}' (which mode carries a "
                              "label depends on the stiffnesses)")
    index = c.mode.index
    if index == 0 and not hi:
        return lo, False, None
    if index == size - 1 and not lo:
        return False, hi, None
    if index == 0:
        return False, False, ("an upper bound on the lowest mode (λ_min ≤ ω² is not a convex set "
                              "of stiffnesses; only its lower bound is an LMI)")
    if index == size - 1:
        return False, False, ("a lower bound on the highest mode (λ_max ≥ ω² is not convex; only "
                              "its upper bound is an LMI)")
    return False, False, (f"a band on the middle mode #{index + 1} (only the lowest mode's lower "
                          "bound and the highest mode's upper bound are LMIs)")


def loaded_dof(load: np.ndarray) -> int | None:
    nonzero = np.flatnonzero(np.abs(load) > 1e-12 * np.abs(load).max())
    return int(nonzero[0]) if nonzero.size == 1 else None


def _static_problem(problem: DesignProblem, c: StaticDeflectionLimit) -> str | None:
    load = static_load(problem.space.base, c.load, c.torque_N_m)
    limited = [i for i, v in enumerate(c.limits) if math.isfinite(v)]
    dof = loaded_dof(load)
    if dof is None:
        return (f"a deflection limit under a load along several dofs ({c.load}); only the "
                "compliance along the load is an LMI")
    others = [DOF_KEYS[i] for i in limited if i != dof]
    if others:
        return (f"a deflection limit on {others} under {c.load}, which loads dof "
                f"'{DOF_KEYS[dof]}' only (only the deflection along the load, Fᵀ K⁻¹ F, is convex)")
    return None


def _objective_problems(problem: DesignProblem) -> list:
    found = []
    exact_tra = any(isinstance(c, TRAResidualLimit) and c.max_residual == 0.0
                    for c in problem.constraints)
    active = [o for o in problem.objectives if o.weight > 0.0]
    for i, o in enumerate(problem.objectives):
        key = f"optimize.objectives[{i}] ({o.kind})"
        if o.weight == 0.0:
            continue
        if o.kind in ("chassis_response", "transmitted_force", "energy_decoupling"):
            found.append(f"{key}: not convex in the stiffnesses")
        elif o.kind == "tra_residual" and not exact_tra and len(active) > 1:
            found.append(f"{key}: the TRA residual ratio of eq. (27) is quasi-convex, so the "
                         "SDP minimises it only as the sole objective term (or bound it with a "
                         "tra_residual constraint)")
        elif o.kind == "chassis_coupling" and not problem.space.base.has_chassis:
            found.append(f"{key}: needs a [chassis]")
    return found


def convexity_problems(problem: DesignProblem) -> list[str]:
    """Why each constraint or objective the stiffness SDP cannot take is refused (empty: none)."""
    found = []
    for i, c in enumerate(problem.constraints):
        key = f"optimize.constraints[{i}]"
        why = None
        if isinstance(c, ModeSeparation):
            why = "mode_separation: the gap between adjacent eigenvalues is not convex"
        elif isinstance(c, EnergyDecoupling):
            why = "energy_decoupling: energy shares of a mode are not convex in the stiffnesses"
        elif isinstance(c, MountDeflectionLimit):
            why = ("mount_deflection: a mount's deflection e_aᵀ Π T K⁻¹ F is not convex in the "
                   "stiffnesses")
        elif isinstance(c, FrequencyBand):
            why = band_sides(c, SYSTEM_SIZES[c.system])[2]
            why = None if why is None else f"frequency_band: {why}"
        elif isinstance(c, StaticDeflectionLimit):
            why = _static_problem(problem, c)
            why = None if why is None else f"static_deflection: {why}"
        elif isinstance(c, ChassisCouplingLimit) and not problem.space.base.has_chassis:
            why = "chassis_coupling: needs a [chassis]"  # linear in k (eq. 36) otherwise
        if why is not None:
            found.append(f"{key} ({why})")
    return found + _objective_problems(problem)


def check_convex(problem: DesignProblem) -> None:
    """Raise :class:`ConvexityError` naming everything the SDP cannot take."""
    found = convexity_problems(problem)
    if found:
        them = "them" if len(found) > 1 else "it"
        raise ConvexityError("the stiffness stage (SDP) cannot take " + "; ".join(found)
                             + f"; use stage = \"layout\" (IPOPT) for {them}")
