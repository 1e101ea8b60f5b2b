"""The stiffness stage: the SDP at a fixed geometry, its status, verification and diagnosis.

:func:`solve_stiffness` is the contract the layout pipeline (``mountopt solve``, stages
``"stiffness"`` and ``"alternate"``) calls. :class:`StiffnessStage` keeps the compiled cvxpy model,
so that a re-solve at another geometry (:meth:`StiffnessStage.solve`) or with other bounds and
targets (:meth:`StiffnessStage.retarget`) only refills parameters.
"""

from __future__ import annotations

import time
from collections import OrderedDict
from dataclasses import dataclass, field

import numpy as np

from ..design.spec import DesignProblem
from ..errors import ModelError
from ..verify import Verification, objective_scales, verify
from .basis import stiffness_basis, stiffness_variables
from .convexity import ConvexityError, check_convex
from .formulation import Formulation, formulate
from .status import INACCURATE_GAP, map_status

__all__ = ["StiffnessResult", "StiffnessStage", "solve_stiffness"]

_BOX_ROUNDING = 1e-6
"""Largest bound violation [k_ref units] clipped back into the box (Clarabel's feasibility
tolerance is 1e-8 of the scaled data; anything larger is left for the verifier to reject)."""


@dataclass(frozen=True)
class StiffnessResult:
    """The outcome of one stiffness SDP.

    Attributes
    ----------
    status : {"optimal", "infeasible", "failed"}
        "optimal" only when Clarabel converged **and** the NumPy verifier accepts the design.
    x : (n,) array
        Full design vector, SI: the input geometry with the SDP's stiffnesses ("optimal", or a
        rejected candidate when "failed"); the input ``x`` unchanged when there is no candidate.
    objective : float or None
        The verifier's weighted objective at ``x`` when "optimal", else None.
    sdp_objective : float or None
        The same objective as the SDP modelled it at its solution (None without one); equal
        to ``objective`` to solver precision.
    solver_status : str
        Clarabel's own status (``"Solved"``, ``"PrimalInfeasible"``, …, or ``"Exception"``).
    cvxpy_status : str
        cvxpy's status of the same run.
    conflicts : tuple of str
        When "infeasible": the irreducible set of conflicting constraint groups.
    message : str
        One line saying what happened.
    verification : Verification or None
        ``verify(problem, x)``; None only if ``x`` cannot be built into a vehicle.
    timings : dict
        Seconds: ``basis``, ``formulate``, ``build`` (cvxpy model, 0 when reused), ``compile``
        (``get_problem_data``), ``solve`` (Clarabel), ``verify``, ``diagnose``, ``total``.
    iterations : int
        Clarabel iterations.
    duality_gap : float
        Clarabel's relative duality gap of the scaled problem (NaN without a solution).
    reused_model : bool
        True when the compiled cvxpy model of an earlier solve was reused.
    """

    status: str
    x: np.ndarray
    objective: float | None
    sdp_objective: float | None
    solver_status: str
    cvxpy_status: str
    conflicts: tuple = ()
    message: str = ""
    verification: Verification | None = None
    timings: dict = field(default_factory=dict)
    iterations: int = 0
    duality_gap: float = float("nan")
    reused_model: bool = False


class StiffnessStage:
    """The convex stiffness stage of one design problem, reusable across geometries.

    Parameters
    ----------
    problem : DesignProblem
        Its constraints and objectives must be convex in the stiffnesses.
    clarabel_settings : dict, optional
        Clarabel settings (default: Clarabel's defaults, which the scaling is made for).

    Raises
    ------
    ConvexityError
        Naming every constraint or objective that is not convex in the stiffnesses, or when the
        design space has no stiffness variable.
    """

    def __init__(self, problem: DesignProblem, clarabel_settings: dict | None = None):
        self.settings = dict(clarabel_settings or {})
        self._model = None
        self.retarget(problem)

    def retarget(self, problem: DesignProblem) -> None:
        """Switch to another problem (other bounds, targets, weights), keeping the model.

        The next :meth:`solve` reuses the compiled cvxpy model when the new problem has the
        same structure (the same kinds of constraints and objectives over the same variables):
        only the parameter values change.
        """
        if not stiffness_variables(problem.space):
            raise ConvexityError("the design space has no stiffness variable, so the stiffness "
                                 "stage has nothing to choose; use stage = \"layout\"")
        check_convex(problem)
        self.problem = problem
        self.scales = objective_scales(problem)

    def formulate(self, x) -> Formulation:
        """The scaled SDP at the geometry of ``x`` (pure NumPy)."""
        basis = stiffness_basis(self.problem.space, x)
        return formulate(self.problem, basis, x, self.scales)

    def _model_for(self, formulation):
        from .model import ConicModel  # cvxpy is imported only when a solve is asked for

        if self._model is not None and self._model.fits(formulation):
            self._model.update(formulation)
            return self._model, True
        self._model = ConicModel(formulation)
        return self._model, False

    def solve(self, x) -> StiffnessResult:
        """Choose the stiffnesses at the geometry of design ``x`` (full design vector, SI)."""
        x = np.asarray(x, dtype=float)
        times = {}
        start = time.perf_counter()
        basis = stiffness_basis(self.problem.space, x)
        times["basis"] = time.perf_counter() - start
        tick = time.perf_counter()
        formulation = formulate(self.problem, basis, x, self.scales)
        times["formulate"] = time.perf_counter() - tick
        tick = time.perf_counter()
        model, reused = self._model_for(formulation)
        times["build"] = 0.0 if reused else time.perf_counter() - tick
        solution = model.solve(self.settings)
        times["compile"], times["solve"] = solution.compile_s, solution.solve_s
        mapped = map_status(solution.clarabel_status, solution.cvxpy_status)
        common = dict(solver_status=solution.clarabel_status, cvxpy_status=solution.cvxpy_status,
                      iterations=solution.iterations, duality_gap=solution.relative_gap,
                      reused_model=reused)
        if mapped in ("optimal", "inaccurate") and solution.s is not None:
            result = self._candidate(formulation, x, solution, mapped, times, common)
        elif mapped == "infeasible":
            result = self._infeasible(formulation, x, times, common)
        else:
            detail = f" ({solution.error})" if solution.error else ""
            result = self._failed(x, times, common, f"failed: Clarabel ended with status "
                                  f"'{solution.clarabel_status}'{detail}, not a solution")
        times["total"] = time.perf_counter() - start
        return result

    def _verify(self, x, times):
        tick = time.perf_counter()
        try:
            return verify(self.problem, x, scales=self.scales)
        except (ModelError, ArithmeticError, np.linalg.LinAlgError):
            return None  # the design cannot be evaluated: never accepted
        finally:
            times["verify"] = time.perf_counter() - tick

    def _failed(self, x, times, common, message, sdp_objective=None):
        return StiffnessResult(status="failed", x=x, objective=None,
                               sdp_objective=sdp_objective, message=message,
                               verification=self._verify(x, times), timings=times, **common)

    def _candidate(self, formulation, x, solution, mapped, times, common):
        s = solution.s
        box = np.clip(s, formulation.lower, formulation.upper)
        if np.max(np.abs(box - s)) <= _BOX_ROUNDING:
            s = box
        candidate = formulation.basis.design_vector(x, formulation.x_s(s))
        sdp_objective = formulation.objective_value(s)
        verification = self._verify(candidate, times)
        accepted = verification is not None and verification.feasible
        if accepted and mapped == "inaccurate" and not solution.relative_gap <= INACCURATE_GAP:
            accepted = False
            why = (f"Clarabel reached only its reduced tolerances (AlmostSolved) with a relative "
                   f"duality gap {solution.relative_gap:.2g} > {INACCURATE_GAP:g}: the design is "
                   "feasible but not certified optimal")
        elif verification is None:
            why = "the verifier cannot evaluate the SDP's design (an invalid or singular vehicle)"
        elif not verification.feasible:
            names = ", ".join(c.title for c in verification.violated)
            why = f"the NumPy verifier rejects the SDP's design: {names}"
        if not accepted:
            return StiffnessResult(status="failed", x=candidate, objective=None,
                                   sdp_objective=sdp_objective, verification=verification,
                                   message=f"failed: Clarabel '{solution.clarabel_status}', but "
                                           f"{why}", timings=times, **common)
        note = "" if mapped == "optimal" else (
            f" (AlmostSolved accepted: verified feasible, duality gap "
            f"{solution.relative_gap:.2g} ≤ {INACCURATE_GAP:g})")
        return StiffnessResult(
            status="optimal", x=candidate, objective=verification.objective,
            sdp_objective=sdp_objective, verification=verification, timings=times,
            message=(f"optimal: Clarabel '{solution.clarabel_status}' in {solution.iterations} "
                     f"iterations, verified feasible ({len(verification.checks)} checks), "
                     f"objective {verification.objective:.9g}{note}"),
            **common)

    def _infeasible(self, formulation, x, times, common):
        from .diagnose import diagnose

        diagnosis = diagnose(formulation)
        times["diagnose"] = diagnosis.seconds
        return StiffnessResult(status="infeasible", x=x, objective=None,
                               sdp_objective=None, conflicts=diagnosis.conflicts,
                               message=diagnosis.message, verification=self._verify(x, times),
                               timings=times, **common)


_STAGES: OrderedDict = OrderedDict()
"""id(problem) → (the problem, its StiffnessStage), most recent last: reuse across calls."""

_KEEP = 4
"""Stages kept (each holds its compiled cvxpy model and its problem)."""


def _stage(problem: DesignProblem) -> StiffnessStage:
    entry = _STAGES.get(id(problem))
    if entry is not None and entry[0] is problem:
        _STAGES.move_to_end(id(problem))
        return entry[1]
    stage = StiffnessStage(problem)
    _STAGES[id(problem)] = (problem, stage)
    while len(_STAGES) > _KEEP:
        _STAGES.popitem(last=False)
    return stage


def solve_stiffness(problem: DesignProblem, x) -> StiffnessResult:
    """Choose the mount stiffnesses by the convex SDP, geometry held at ``x``.

    Parameters
    ----------
    problem : DesignProblem
        Constraints and objectives convex in the stiffnesses (see ``docs/convex.md``).
    x : (n,) array
        Full design vector, SI; its geometry components are held fixed, its stiffness
        components are what the SDP chooses.

    Returns
    -------
    StiffnessResult
        Verified by :func:`mountopt.verify.verify` before it is called optimal. Repeated calls
        with the same ``problem`` object reuse the compiled model (only parameters change);
        the stages of the last four problems are kept.

    Raises
    ------
    ConvexityError
        For a constraint or objective that is not convex in the stiffnesses.
    """
    return _stage(problem).solve(x)
