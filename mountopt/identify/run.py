"""Model updating: run the starts, re-check every end point with NumPy, keep the best.

Never trust the solver: the residuals reported for a start come from
:func:`mountopt.analyze` of the identified vehicle (``scipy.linalg.eigh`` on the numeric
matrices), not from CasADi. A start is *accepted* when IPOPT's status maps to ``"converged"``
(:data:`mountopt.nlp.status.IPOPT_STATUS`), the vehicle is physical, and every target's
relative error is within ``tolerance_percent``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.run import analyze
from ..errors import ModelError, ProblemFileError, SolverError
from ..io.problem_file import Problem
from ..io.validate import MISSING
from ..model.bodies import Vehicle
from ..model.fields import with_field_values
from .identifiability import Identifiability, identifiability
from .settings import IdentifySettings, read_settings

__all__ = ["StartCheck", "IdentificationResult", "IdentificationFailed", "identify",
           "settings_of", "CLOSE_MODES"]

CLOSE_MODES = 0.02
"""Relative gap between adjacent modes below which a matched pair is flagged as (near-)crossing."""


@dataclass(frozen=True)
class StartCheck:
    """One start, solved by IPOPT and re-checked by the NumPy analysis.

    Attributes
    ----------
    start : StartResult
        IPOPT's view (:class:`mountopt.identify.nlp.StartResult`).
    values : (n,) array [SI]
        Parameters at the end point.
    frequencies_hz : (m,) array [Hz]
        Matched model frequencies from :func:`mountopt.analyze`, in target order (NaN when
        the vehicle is not physical).
    errors_percent : (m,) array [%]
        ``100 (f − f*) / f*``.
    objective : float
        ``½ ‖r‖²`` recomputed from the NumPy frequencies (residuals in units of the
        :data:`~mountopt.identify.nlp.RESIDUAL_UNIT`, as the NLP's).
    problem : str
        Why the end point is not a physical vehicle ("" if it is).
    accepted : bool
    """

    start: object
    values: np.ndarray
    frequencies_hz: np.ndarray
    errors_percent: np.ndarray
    objective: float
    problem: str
    accepted: bool

    @property
    def max_error_percent(self) -> float:
        """Largest |relative error| over the targets [%] (inf when not physical)."""
        if not np.all(np.isfinite(self.errors_percent)):
            return float("inf")
        return float(np.max(np.abs(self.errors_percent)))


@dataclass(frozen=True)
class IdentificationResult:
    """Outcome of :func:`identify`.

    Attributes
    ----------
    problem : Problem
        The input.
    settings : IdentifySettings
    checks : tuple of StartCheck
        Every start, in order.
    best : StartCheck
        The accepted start of smallest objective, else the physical start of smallest objective
        (the best point found).
    vehicle : Vehicle or None
        The identified vehicle (None when the best end point is not physical).
    analysis : Analysis or None
        Its NumPy analysis.
    identifiability : Identifiability
        At the best point.
    labels : tuple of str
        Mode label of each matched frequency (dominant kinetic energy).
    close_modes : tuple of bool
        Whether each matched mode lies within :data:`CLOSE_MODES` of a neighbour.
    """

    problem: Problem
    settings: IdentifySettings
    checks: tuple
    best: StartCheck
    vehicle: Vehicle | None
    analysis: object
    identifiability: Identifiability
    labels: tuple
    close_modes: tuple

    @property
    def success(self) -> bool:
        """True when the best start is accepted."""
        return self.best.accepted

    def failure_message(self) -> str:
        """One line saying why the identification failed ("" on success)."""
        if self.success:
            return ""
        b = self.best
        tol = self.settings.tolerance_percent
        where = (f"best of {self.settings.starts} starts: start {b.start.index} "
                 f"({b.start.strategy})")
        if b.problem:
            return f"no physical solution ({where} gives {b.problem})"
        ipopt = f"IPOPT {b.start.return_status}"
        if b.start.status != "converged":
            if b.start.return_status == "Maximum_Iterations_Exceeded":
                return (f"IPOPT reached the iteration limit (identify.max_iter = "
                        f"{self.settings.max_iter} per run): {where} stopped after "
                        f"{b.start.iterations} iterations with a largest frequency error of "
                        f"{b.max_error_percent:.3g} %; raise identify.max_iter or add starts")
            return (f"IPOPT did not converge: {where} ended with {ipopt} "
                    f"({b.start.status}), largest frequency error {b.max_error_percent:.3g} %")
        return (f"targets not reached within the bounds: {where} ({ipopt}) leaves a largest "
                f"frequency error of {b.max_error_percent:.3g} % > tolerance {tol:g} %")


class IdentificationFailed(SolverError):
    """No start was accepted; ``result`` holds the best point found."""

    def __init__(self, result: IdentificationResult):
        self.result = result
        super().__init__(result.failure_message())


def settings_of(problem: Problem) -> IdentifySettings:
    """The validated ``[identify]`` section of a problem (raises if absent or invalid)."""
    if "identify" not in problem.sections:
        raise ProblemFileError(problem.source, "identify", MISSING,
                               "an [identify] section is required by mountopt identify (the "
                               "unknowns and the target frequencies, see docs/identify.md)")
    reader = problem.reader()
    return read_settings(problem.sections["identify"], problem.vehicle, reader)


def _check(vehicle: Vehicle, settings: IdentifySettings, start, values) -> tuple:
    from .nlp import RESIDUAL_UNIT, parameter_values

    n = settings.n_targets
    try:
        candidate = with_field_values(vehicle, parameter_values(vehicle, settings, values))
        analysis = analyze(candidate)
    except (ModelError, ValueError) as exc:
        nan = np.full(n, np.nan)
        return StartCheck(start, values, nan, nan, float("inf"), str(exc).rstrip("."),
                          False), None, None
    systems = analysis.systems
    freqs, errors, residuals = [], [], []
    for target in settings.targets:
        f = systems[target.system].frequencies_hz[target.modes]
        e = (f - target.frequencies_hz) / target.frequencies_hz
        freqs.append(f)
        errors.append(100.0 * e)
        residuals.append(target.weights * e / RESIDUAL_UNIT)
    errors = np.concatenate(errors)
    r = np.concatenate(residuals)
    accepted = (start.status == "converged"
                and float(np.max(np.abs(errors))) <= settings.tolerance_percent)
    check = StartCheck(start, np.asarray(values, dtype=float), np.concatenate(freqs), errors,
                       0.5 * float(r @ r), "", accepted)
    return check, candidate, analysis


def _matched_labels(analysis, settings: IdentifySettings) -> tuple:
    labels, close = [], []
    for target in settings.targets:
        result = analysis.systems[target.system]
        f = result.frequencies_hz
        for i in target.modes:
            labels.append(result.labels[i])
            gaps = [abs(f[j] - f[i]) / f[i] for j in (i - 1, i + 1) if 0 <= j < f.size]
            close.append(bool(gaps) and min(gaps) < CLOSE_MODES)
    return tuple(labels), tuple(close)


_MODELS: dict = {}
"""Per process: the residual model and its IPOPT solvers of each (vehicle, settings) digest
(CasADi objects do not pickle: a worker builds them once from the task's plain data)."""
_MODELS_KEPT = 4


def _digest(vehicle: Vehicle, settings: IdentifySettings) -> str:
    import hashlib
    import pickle

    return hashlib.sha256(pickle.dumps((vehicle, settings), protocol=4)).hexdigest()


def _cached_model(digest: str, vehicle: Vehicle, settings: IdentifySettings) -> tuple:
    """``(model, {"keep": solver, "explore": solver}, resume solver)``."""
    from .nlp import build_model

    cached = _MODELS.get(digest)
    if cached is None:
        model = build_model(vehicle, settings)
        cached = (model, {"keep": model.solver("keep"), "explore": model.solver("explore")},
                  model.solver("resume"))
        while len(_MODELS) >= _MODELS_KEPT:
            _MODELS.pop(next(iter(_MODELS)))
        _MODELS[digest] = cached
    return cached


def _start_task(task) -> tuple:
    """One start point, both strategies, in whichever process runs it: its two checks."""
    from .nlp import StartResult, solve_start

    digest, vehicle, settings, index, point = task
    _, solvers, resume = _cached_model(digest, vehicle, settings)
    params = settings.parameters
    checks = []
    for strategy, solver in solvers.items():
        try:
            start = solve_start(solver, index, point, resume, strategy=strategy)
        except RuntimeError as exc:  # an evaluation error inside IPOPT's callbacks
            start = StartResult(index, point, point,
                                f"error: {' '.join(str(exc).split())[:120]}", "failed", -1,
                                float("inf"), strategy)
        values = np.array([p.from_scaled(s) for p, s in zip(params, start.scaled)])
        checks.append(_check(vehicle, settings, start, values)[0])
    return tuple(checks)


def identify(problem: Problem, starts: int | None = None, seed: int | None = None,
             progress=None, executor=None) -> IdentificationResult:
    """Identify the free parameters of a problem's ``[identify]`` section.

    Parameters
    ----------
    problem : Problem
        A problem file with an ``[identify]`` section (``docs/identify.md``); its vehicle gives
        the fixed values and the first start.
    starts, seed : int, optional
        Override ``identify.starts`` / ``identify.seed``.
    progress : callable, optional
        Called as ``progress(check, total)`` after each start, as the starts complete.
    executor : ExecutorSettings, optional
        Where the starts run (:func:`mountopt.executor.run_tasks`; default ``auto``). The
        result is the same bit for bit on every executor, apart from the timings.

    Returns
    -------
    IdentificationResult
        Also when no start is accepted (``result.success`` is False): the best point found is
        in it. Raise :class:`IdentificationFailed` with ``result`` if you need an exception.

    Raises
    ------
    ProblemFileError
        For a missing or invalid ``[identify]`` section.
    """
    import dataclasses

    from .nlp import RESIDUAL_UNIT

    settings = settings_of(problem)
    if starts is not None:
        settings = dataclasses.replace(settings, starts=int(starts))
    if seed is not None:
        settings = dataclasses.replace(settings, seed=int(seed))
    if settings.starts < 1:
        raise problem.reader().error("identify.starts", settings.starts, "expected at least 1")
    vehicle = problem.vehicle
    digest = _digest(vehicle, settings)
    model = _cached_model(digest, vehicle, settings)[0]
    params = settings.parameters
    first = np.array([p.to_scaled(p.start) for p in params])
    rng = np.random.default_rng(settings.seed)
    points = [first] + [rng.uniform(0.0, 1.0, len(params)) for _ in range(settings.starts - 1)]
    from ..executor import run_tasks

    def shown(done, total, _, pair):
        for check in pair:
            progress(check, total)

    tasks = [(digest, vehicle, settings, index, point) for index, point in enumerate(points)]
    pairs = run_tasks(_start_task, tasks, settings=executor,
                      names=[f"identification start {i} of {problem.source}"
                             for i in range(len(points))],
                      progress=shown if progress is not None else None)
    checks = [check for pair in pairs for check in pair]
    order = min(range(len(checks)), key=lambda k: (not checks[k].accepted,
                                                    checks[k].objective, k))
    best = checks[order]
    # The vehicle and its analysis are rebuilt here from the best end point: the same numbers
    # as the worker's check (the same calls on the same values), without shipping them back.
    _, candidate, analysis = _check(vehicle, settings, best.start, best.values)
    # The Jacobian in units of the stated accuracy a: r_a = r · u / a.
    jacobian = np.array(model.jacobian(best.start.scaled)) * (
        RESIDUAL_UNIT / (settings.frequency_accuracy_percent / 100.0))
    ident = identifiability(jacobian, best.start.scaled, params, settings.frequency_accuracy_percent,
                            settings.determined_percent)
    labels, close = ((), ())
    if analysis is not None:
        labels, close = _matched_labels(analysis, settings)
    return IdentificationResult(problem, settings, tuple(checks), best, candidate, analysis,
                                ident, labels, close)

