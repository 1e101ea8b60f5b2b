"""The public solve API: design problems in, verified results out.

A design loop in Python is load → modify → solve → inspect::

    problem = mountopt.load_problem("problems/paper-4cyl-tra.toml")
    result = mountopt.solve(problem, starts=2, progress=False)
    result.status, result.verification.table(), result.vehicle

CasADi (and, for the ``stiffness`` / ``alternate`` stages, cvxpy) are imported only when
:func:`solve` runs, so ``import mountopt`` stays light.
"""

from __future__ import annotations

import dataclasses

from .design import DesignProblem, design_problem
from .io.problem_file import Problem

__all__ = ["solve", "design_problem"]


def solve(problem: Problem | DesignProblem, *, stage: str | None = None, starts: int | None = None,
          seed: int | None = None, x0=None, progress: bool = False, executor=None, **settings):
    """Optimise a layout and verify it (``docs/optimize.md``).

    Parameters
    ----------
    problem : Problem or DesignProblem
        A loaded problem file with an ``[optimize]`` section, or a design problem built or
        modified in Python (:func:`mountopt.design.design_problem`).
    stage : {"layout", "stiffness", "alternate"}, optional
        Overrides ``[optimize] stage``.
    starts, seed : int, optional
        Override the multi-start settings.
    x0 : (n,) array [SI] or LayoutResult, optional
        Warm start (a previous result also passes its IPOPT multipliers).
    progress : bool
        One line per start on stderr.
    executor : ExecutorSettings, optional
        Where the starts run (:mod:`mountopt.executor`: serial, local processes, Dask; default
        ``auto``); the result is the same on every executor.
    **settings
        Any other :class:`~mountopt.design.SolverSettings` field (``max_iter``, ``tolerance``,
        ``normalize``, ``feasibility_tolerance``).

    Returns
    -------
    LayoutResult
        ``status`` (``"optimal"`` only when the NumPy verifier accepts the point), ``x`` [SI],
        ``vehicle``, ``verification`` (the constraint table), ``baseline``, ``starts``, ``stats``.
    """
    from .nlp import solve_design

    design = design_problem(problem) if isinstance(problem, Problem) else problem
    if settings:
        design = dataclasses.replace(design,
                                     settings=dataclasses.replace(design.settings, **settings))
    return solve_design(design, stage=stage, x0=x0, starts=starts, seed=seed, progress=progress,
                        executor=executor)
