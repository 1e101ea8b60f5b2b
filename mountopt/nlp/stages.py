"""Stage dispatch: ``layout`` (IPOPT), ``stiffness`` (the convex SDP), ``alternate`` (both).

The convex stage lives in :mod:`mountopt.convex` (``solve_stiffness(problem, x)``: stiffnesses
optimal for the geometry of ``x``, which it holds fixed). It is imported only when a stage needs
it. Whatever the stage, the reported point is the one the NumPy verifier checked.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from ..design.spec import DesignProblem
from ..errors import MountoptError
from ..verify import objective_scales, verify
from .solve import LayoutResult, solve_layout, violation

__all__ = ["solve_design", "STAGES"]

STAGES = ("layout", "stiffness", "alternate")


def _convex_stage(stage: str):
    try:
        from ..convex import solve_stiffness
    except ImportError as exc:
        raise MountoptError(
            f"stage '{stage}' needs the convex stiffness stage (mountopt.convex.solve_stiffness), "
            f"which cannot be imported here ({exc}); use stage = 'layout'") from None
    return solve_stiffness


def _sdp_result(problem: DesignProblem, x, scales, baseline, stage: str, progress: bool):
    solve_stiffness = _convex_stage(stage)
    began = time.perf_counter()
    sdp = solve_stiffness(problem, np.asarray(x, dtype=float))
    seconds = time.perf_counter() - began
    point = np.asarray(sdp.x, dtype=float) if sdp.x is not None else np.asarray(x, dtype=float)
    check = verify(problem, point, scales)
    record = {"status": sdp.status, "solver_status": sdp.solver_status,
              "objective": None if sdp.objective is None else float(sdp.objective),
              "conflicts": list(sdp.conflicts or ()), "message": sdp.message,
              "seconds": seconds, "verified_objective": check.objective,
              "verified_feasible": check.feasible}
    if progress:
        import sys

        print(f"stiffness SDP: {sdp.status} ({sdp.solver_status}) in {seconds:.2f} s; verified "
              f"objective {check.objective:.6g}; feasible {'yes' if check.feasible else 'no'}",
              file=sys.stderr, flush=True)
    if sdp.status == "optimal" and check.feasible:
        status = "optimal"
        message = (f"optimal (stiffness SDP): verified objective {check.objective:.6g} "
                   f"(baseline {baseline.objective:.6g}); every constraint satisfied")
    else:
        status = "infeasible" if sdp.status in ("optimal", "infeasible") else "failed"
        conflicts = f"; conflicting groups: {', '.join(sdp.conflicts)}" if sdp.conflicts else ""
        violated = ", ".join(c.name for c in check.violated[:4]) or "none"
        message = (f"{status} (stiffness SDP: {sdp.message}{conflicts}); verified "
                   f"largest relative violation {violation(check):.3g}, violated: {violated}")
    return status, point, check, record, message


def solve_design(problem: DesignProblem, *, stage: str | None = None, x0=None,
                 starts: int | None = None, seed: int | None = None,
                 progress: bool = True, executor=None) -> LayoutResult:
    """Run the stage(s) of ``problem.settings.stage`` (or ``stage``) and verify the result.

    ``layout``: :func:`~mountopt.nlp.solve_layout`. ``stiffness``: the SDP at the baseline (or
    ``x0``) geometry. ``alternate``: IPOPT, then the SDP at IPOPT's geometry; the verified-better
    point is kept (feasible first, then the lower verified objective). ``executor``
    (:class:`~mountopt.executor.ExecutorSettings`) says where IPOPT's starts run.

    Raises
    ------
    MountoptError
        When a stage needs :mod:`mountopt.convex` and it cannot be imported.
    """
    stage = stage or problem.settings.stage
    if stage not in STAGES:
        raise MountoptError(f"Bad stage {stage!r}. Valid options are {list(STAGES)}.")
    if stage == "layout":
        return solve_layout(problem, x0=x0, starts=starts, seed=seed, progress=progress,
                            executor=executor)
    if stage == "stiffness":
        _convex_stage(stage)
        scales = objective_scales(problem)
        baseline = verify(problem, problem.space.baseline, scales)
        start = problem.space.baseline if x0 is None else np.asarray(
            getattr(x0, "x", x0), dtype=float)
        status, x, check, record, message = _sdp_result(problem, start, scales, baseline, stage,
                                                        progress)
        return LayoutResult(status=status, x=x, vehicle=problem.space.vehicle(x),
                            verification=check, baseline=baseline, starts=(),
                            stats={"stiffness_stage": record, "variables": problem.space.size},
                            message=message, stage="stiffness")
    _convex_stage(stage)
    layout = solve_layout(problem, x0=x0, starts=starts, seed=seed, progress=progress,
                            executor=executor)
    scales = objective_scales(problem)
    status, x, check, record, message = _sdp_result(problem, layout.x, scales, layout.baseline,
                                                    stage, progress)
    stats = dict(layout.stats, stiffness_stage=record)
    sdp_better = check.feasible and (not layout.feasible or check.objective < layout.objective)
    if sdp_better:
        record["kept"] = "stiffness"
        return dataclasses.replace(layout, status=status, x=x, vehicle=problem.space.vehicle(x),
                                   verification=check, stats=stats, stage="alternate",
                                   message=f"{message} (after IPOPT: {layout.message})")
    record["kept"] = "layout"
    return dataclasses.replace(layout, stats=stats, stage="alternate")
