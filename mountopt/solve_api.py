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

__all__ = ["solve", "design_problem", "pareto_front", "robust_tolerances"]


def solve(problem: Problem | DesignProblem, *, stage: str | None = None, starts: int | None = None,
          seed: int | None = None, x0=None, progress: bool = False, tolerances=None,
          reliability_samples: int | None = None, executor=None, **settings):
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
    tolerances : Tolerances, optional
        The box of a robust design (``[optimize] robust``); default: the file's
        ``[tolerances]`` (a :class:`Problem` is needed then).
    reliability_samples : int, optional
        Robust design: overrides ``[optimize.robust] reliability_samples`` (0: no Monte Carlo).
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
        A robust design (docs/robust-design.md) returns the robust optimum, with the nominal
        optimum, both box checks and reliabilities in ``stats["robust"]``
        (:func:`mountopt.robust.optimize.solve_robust` returns them as objects). A
        :class:`DesignProblem` whose robust box is already filled
        (:func:`mountopt.robust.optimize.with_box`) and no ``tolerances`` is solved as posed:
        its vertex rows and exchange points, no exchange loop, no box check.
    """
    from .nlp import solve_design

    design = design_problem(problem) if isinstance(problem, Problem) else problem
    if settings:
        design = dataclasses.replace(design,
                                     settings=dataclasses.replace(design.settings, **settings))
    if design.robust is not None and (design.robust.box is None or tolerances is not None):
        from .robust.optimize import solve_robust

        tolerances = tolerances if tolerances is not None else robust_tolerances(
            problem, design.robust.settings.tolerances)
        return solve_robust(design, tolerances, stage=stage, x0=x0, starts=starts, seed=seed,
                            progress=progress, reliability_samples=reliability_samples,
                            executor=executor).robust
    return solve_design(design, stage=stage, x0=x0, starts=starts, seed=seed, progress=progress,
                        executor=executor)


def pareto_front(problem: Problem | DesignProblem, settings=None, *, points: int | None = None,
                 method: str | None = None, interpolate: int | None = None,
                 predict: int | None = None, executor=None, progress=None):
    """The verified Pareto front of 2 or 3 objective terms by ε-constraint sweeps
    (``docs/pareto.md``).

    Parameters
    ----------
    problem : Problem or DesignProblem
        A loaded problem file with ``[optimize.pareto]``, or a design problem (then give
        ``settings``).
    settings : ParetoSettings, optional
        Which terms and how many ε values (default: the file's ``[optimize.pareto]``).
    points : int, optional
        Overrides ``settings.points`` (2 … 50): ``method = "grid"``, ε values per constrained
        term; ``method = "adaptive"``, the most ε-problems solved.
    method, interpolate, predict : optional
        Override ``settings.method`` (``"grid"`` or ``"adaptive"``), ``interpolate`` (0 … 20
        designs on each edge between front neighbours) and ``predict`` (0 … 100 designs along
        the tangent of each ε-optimum), as ``--method``, ``--interpolate`` and ``--predict``
        do on the command line.
    executor : ExecutorSettings, optional
        Where the payoff rows and the chains run (:mod:`mountopt.executor`: serial, local
        processes, Dask; default ``auto``); the front is the same on every executor.
    progress : callable, optional
        ``progress(done, total, text)`` as tasks complete.

    Returns
    -------
    ParetoFront
        ``front`` (the verified non-dominated points), ``points`` (every solve), ``payoff``,
        ``ideal``, ``nadir``, ``reference``, ``hypervolume``, ``evaluations``.
    """
    from .design.pareto import checked_overrides, pareto_settings
    from .pareto import pareto_front as sweep

    if isinstance(problem, Problem):
        design = design_problem(problem)
        settings = settings or pareto_settings(problem, design)
    else:
        design = problem
        if settings is None:
            raise ValueError("a DesignProblem needs settings=ParetoSettings(objectives, points)")
    settings = settings.overridden(**checked_overrides(
        "pareto_front", points=points, method=method, interpolate=interpolate, predict=predict))
    return sweep(design, settings, executor=executor, progress=progress)


_TOLERANCE_KEYS = {  # a name of [optimize.robust] tolerances → its key and need
    "rates": ("tolerances.rate_percent",
              "a rate tolerance > 0 in [tolerances] (rate_percent or rate_range_percent)"),
    "positions": ("tolerances.position_mm",
                  "a position tolerance > 0 in [tolerances] (position_mm)"),
    "angles": ("tolerances.angle_deg", "an angle tolerance > 0 in [tolerances] (angle_deg)")}


def robust_tolerances(problem: Problem, names=("rates",)):
    """The ``[tolerances]`` of a robust design's problem file, refused in one line when they do
    not scatter every tolerance ``names`` (``[optimize.robust] tolerances``) lists.

    Raises
    ------
    ProblemFileError
        Naming the file, the key, the value and what is allowed.
    """
    from .robust.optimize import tolerance_box
    from .robust.tolerances import read_tolerances

    if not isinstance(problem, Problem):
        raise TypeError("a robust DesignProblem built in Python needs tolerances=Tolerances(...)")
    tolerances = read_tolerances(problem)
    scattered = () if tolerances is None else tolerance_box(tolerances, names).scattered_names
    for name in names:
        key, needed = _TOLERANCE_KEYS[name]
        if name not in scattered:
            raise problem.reader().error(
                key, 0 if tolerances is not None else "missing",
                f"[optimize.robust] tolerances names {name!r}: it needs {needed} "
                "(docs/robust-design.md)")
    return tolerances

