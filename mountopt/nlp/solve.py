"""Multi-start IPOPT on the layout NLP, every result re-checked by the NumPy verifier.

Starts: the warm start ``x0`` (when given) or the baseline design first, then points drawn
uniformly in the bounds by ``numpy.random.default_rng(seed)``. Each start's IPOPT status is
mapped by :data:`~mountopt.nlp.status.IPOPT_STATUS`; its point is then verified. The result is
the verifier-feasible point of lowest verified objective among the starts IPOPT solved; failing
that, the least-violating point found, reported with status ``"infeasible"`` or ``"failed"``.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import pickle
import time
from dataclasses import dataclass, field

import numpy as np

from ..design.spec import DesignProblem
from ..verify import Verification, objective_scales, verify
from .formulation import LayoutNLP, build_layout_nlp
from .status import SUCCESS, map_status

__all__ = ["StartRecord", "LayoutResult", "solve_layout", "start_points", "violation",
           "EVALUATIONS"]

EVALUATIONS = ("nlp_f", "nlp_g", "nlp_grad_f", "nlp_jac_g", "nlp_hess_l")
"""The model evaluations IPOPT asks CasADi for (its ``n_call_<name>`` statistics)."""


@dataclass(frozen=True)
class StartRecord:
    """One start of the multi-start.

    Attributes
    ----------
    index : int
        1-based.
    origin : {"baseline", "warm", "random"}
    x0, x : (n,) arrays [SI]
        Start and end point.
    return_status : str
        IPOPT's own string.
    status : str
        Mapped status (``converged``, ``acceptable``, ``infeasible``, ``failed``).
    iterations : int
    seconds : float [s]
        Wall time of this IPOPT run.
    nlp_objective : float
        IPOPT's objective value (with the smoothed TRA term, if any).
    objective : float
        The verifier's weighted objective at ``x``.
    feasible : bool
        The verifier's verdict at ``x``.
    violation : float [-]
        Largest constraint violation at ``x``, relative to the constraint's bound (0 if feasible).
    evaluations : dict
        CasADi's count of IPOPT's model evaluations in this run (:data:`EVALUATIONS`: objective,
        constraints, their gradient and Jacobian, the Lagrangian's Hessian); empty when IPOPT
        raised. Not in :meth:`to_dict` (the solve report's schema is unchanged).
    """

    index: int
    origin: str
    x0: np.ndarray
    x: np.ndarray
    return_status: str
    status: str
    iterations: int
    seconds: float
    nlp_objective: float
    objective: float
    feasible: bool
    violation: float
    evaluations: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready record."""
        return {"index": self.index, "origin": self.origin, "x0": self.x0.tolist(),
                "x": self.x.tolist(), "ipopt_return_status": self.return_status,
                "status": self.status, "iterations": self.iterations,
                "seconds": self.seconds, "nlp_objective": self.nlp_objective,
                "verified_objective": self.objective, "verified_feasible": self.feasible,
                "max_relative_violation": self.violation}


@dataclass(frozen=True)
class LayoutResult:
    """The outcome of :func:`solve_layout`.

    Attributes
    ----------
    status : {"optimal", "infeasible", "failed"}
        ``optimal``: IPOPT converged (or reached its acceptable level) at a point the verifier
        finds feasible; ``infeasible``: no start reached a verifier-feasible converged point;
        ``failed``: no start returned a point at all.
    x : (n,) array [SI]
        The best point found (the optimum when ``optimal``).
    vehicle : Vehicle
        The numeric vehicle of ``x``.
    verification : Verification
        The verifier's table at ``x``.
    baseline : Verification
        The verifier's table at the baseline design.
    starts : tuple of StartRecord
    stats : dict
        Sizes of the NLP, total wall time [s], iterations, starts solved.
    message : str
        One line for humans.
    multipliers : dict
        ``lam_x``, ``lam_g`` of the IPOPT run that produced ``x`` (warm starts).
    stage : str
        ``"layout"`` (the stage dispatcher sets ``"stiffness"`` / ``"alternate"``).
    diagnosis : InfeasibilityReport or None
        When every start ends infeasible: the elastic phase's closest point, what it still
        violates and which single constraint, relaxed, makes the problem feasible
        (:mod:`mountopt.nlp.elastic`); also ``stats["infeasibility"]``.
    """

    status: str
    x: np.ndarray
    vehicle: object
    verification: Verification
    baseline: Verification
    starts: tuple
    stats: dict
    message: str
    multipliers: dict = field(default_factory=dict)
    stage: str = "layout"
    diagnosis: object = None

    @property
    def feasible(self) -> bool:
        """True when the verifier accepts ``x``."""
        return self.verification.feasible

    @property
    def objective(self) -> float:
        """The verifier's weighted objective at ``x``."""
        return self.verification.objective


def violation(verification: Verification) -> float:
    """Largest violation over the verifier's checks, relative to each check's ``scale``."""
    worst = 0.0
    for c in verification.checks:
        if c.satisfied:
            continue
        if np.isnan(c.margin):
            return np.inf
        worst = max(worst, -c.margin / (c.scale if c.scale > 0.0 else 1.0))
    return float(worst)


def start_points(problem: DesignProblem, count: int, seed: int, x0=None) -> list:
    """``[(origin, x)]``: ``x0`` or the baseline, then uniform draws in the bounds."""
    space = problem.space
    first = ("warm", np.clip(np.asarray(x0, dtype=float), space.lower, space.upper)) \
        if x0 is not None else ("baseline", space.baseline.copy())
    rng = np.random.default_rng(seed)
    points = [first]
    for _ in range(count - 1):
        points.append(("random", space.lower + rng.random(space.size) * (space.upper - space.lower)))
    return points


def _layout(nlp: LayoutNLP) -> tuple:
    """What the multipliers of ``nlp`` belong to: ``(variable blocks, constraint rows)``.

    An auxiliary equation is keyed by its name; an inequality by its kind and its rank among
    that kind's rows (its name may carry its bound: the ε limit of a Pareto point), so that
    two ε-problems of one sweep have the same layout and a payoff row's NLP (another
    objective, no ε rows) has another."""
    b = nlp.builder
    blocks = tuple((block.name, int(block.symbol.numel())) for block in b.blocks)
    seen: dict = {}
    rows = []
    for row in b.rows:
        if row.kind == "equation":
            rows.append((row.name, row.size))
        else:
            rank = seen.get(row.kind, 0)
            seen[row.kind] = rank + 1
            rows.append((row.kind, rank, row.size))
    return blocks, tuple(rows)


def _fits(multipliers: dict, nlp: LayoutNLP) -> bool:
    """Whether another solve's multipliers can warm-start ``nlp``: the same sizes and, when
    they say what they belong to (:func:`_layout`), the same layout."""
    if not multipliers:
        return False
    n_w, n_g = nlp.size
    layout = multipliers.get("layout")
    return len(multipliers["lam_x"]) == n_w and len(multipliers["lam_g"]) == n_g \
        and (layout is None or layout == _layout(nlp))


def _run_start(nlp: LayoutNLP, index, origin, x0, settings, scales, multipliers,
               options=None):
    w0, p = nlp.start(x0)
    warm = _fits(multipliers, nlp)
    extra = (options or {}).get("dual" if warm else "primal", ())
    solver = nlp.solver(settings.max_iter, settings.tolerance, warm=warm, options=extra)
    lbg, ubg = nlp.builder.bounds_g()
    args = dict(x0=w0, p=p, lbx=nlp.builder.lbw, ubx=nlp.builder.ubw, lbg=lbg, ubg=ubg)
    if warm:
        args.update(lam_x0=multipliers["lam_x"], lam_g0=multipliers["lam_g"])
    started = time.perf_counter()
    try:
        out = solver(**args)
        stats = solver.stats()
        return_status = str(stats.get("return_status", "unknown"))
        w = np.array(out["x"]).ravel()
        nlp_f = float(out["f"])
        lam = {"lam_x": np.array(out["lam_x"]).ravel(), "lam_g": np.array(out["lam_g"]).ravel(),
               "layout": _layout(nlp)}
        iterations = int(stats.get("iter_count", 0))
        evaluations = {name: int(stats.get(f"n_call_{name}", 0)) for name in EVALUATIONS}
    except RuntimeError as exc:  # CasADi raises on an evaluation error inside IPOPT
        return_status, w, nlp_f, lam, iterations = f"exception: {exc}", None, np.nan, {}, 0
        evaluations = {}
    seconds = time.perf_counter() - started
    x = nlp.x_of(w) if w is not None and np.all(np.isfinite(w)) else np.asarray(x0, float)
    try:
        check = verify(nlp.problem, x, scales)
    except (np.linalg.LinAlgError, ValueError):  # singular stiffness at a failed point
        check = verify(nlp.problem, x0, scales)
        x = np.asarray(x0, float)
    record = StartRecord(index, origin, np.asarray(x0, float), x, return_status,
                         map_status(return_status), iterations, seconds, nlp_f,
                         check.objective, check.feasible, violation(check), evaluations)
    return record, check, lam


_NLPS: dict = {}
"""Per process: the layout NLP of each problem digest, so that a worker builds the NLP of a
problem once however many of its starts it runs (CasADi objects do not pickle)."""
_NLPS_KEPT = 4

BASELINE_TASK = 0
"""The index of the task that verifies the baseline design (the starts are 1, 2, …)."""


def _problem_blob(problem: DesignProblem) -> tuple:
    """``(digest, pickled problem)``: pickled once in the parent, sent as bytes in every task
    (a ``bytes`` object pickles as a plain copy of itself) and unpickled by a worker only when its cache of
    NLPs does not hold the digest yet."""
    blob = pickle.dumps(problem, protocol=pickle.HIGHEST_PROTOCOL)
    return hashlib.sha256(blob).hexdigest(), blob


def _cached_nlp(digest: str, blob: bytes) -> LayoutNLP:
    nlp = _NLPS.get(digest)
    if nlp is None:
        nlp = build_layout_nlp(pickle.loads(blob))  # the verifier's objective scales
        _keep(digest, nlp)
    return nlp


def _keep(digest: str, nlp: LayoutNLP) -> None:
    _NLPS.pop(digest, None)
    while len(_NLPS) >= _NLPS_KEPT:
        _NLPS.pop(next(iter(_NLPS)))
    _NLPS[digest] = nlp


def _start_task(task) -> tuple:
    """One task, in whichever process runs it.

    A start (index ≥ 1): ``(record, verification, multipliers)``, the verification pickled
    when a worker process runs it (:func:`_verification`). The baseline task
    (:data:`BASELINE_TASK`): ``(verification at the baseline, (IPOPT variables, rows))``; it is
    the last task of the batch, a short one that fills a worker's idle time at the end instead
    of running in the parent before the starts.
    """
    digest, blob, index, origin, x0, multipliers, options = task
    nlp = _cached_nlp(digest, blob)
    if index == BASELINE_TASK:
        return verify(nlp.problem, x0, nlp.scales), nlp.size
    record, check, lam = _run_start(nlp, index, origin, x0, nlp.problem.settings, nlp.scales,
                                    multipliers, options)
    if multiprocessing.parent_process() is not None:  # a worker process: bytes (see below)
        check = pickle.dumps(check, protocol=pickle.HIGHEST_PROTOCOL)
    return record, check, lam


def _verification(check) -> Verification:
    """A start's verification, unpickled if it came as bytes.

    A start's verification (17 KB, most of it the start's analysis) is needed only for the
    start chosen. A start run in a process that multiprocessing started (a pool's or a Dask
    nanny's worker; also a serial solve inside such a worker, as a Pareto chain's) returns it
    pickled: the pool's result thread then copies bytes instead of unpickling (8 starts: 1.7
    of that thread's 2.9 ms per batch, on the cores the workers need), and only the chosen one
    is unpickled. A start run in the main process keeps it as it is. Either way it is the same
    verification, bit for bit."""
    return pickle.loads(check) if isinstance(check, bytes) else check


def solve_layout(problem: DesignProblem, *, x0=None, starts: int | None = None,
                 seed: int | None = None, progress: bool = True,
                 nlp: LayoutNLP | None = None, executor=None,
                 warm_options=None, diagnose: bool = True) -> LayoutResult:
    """Solve a layout problem with IPOPT from several starts; verify every result.

    Parameters
    ----------
    problem : DesignProblem
    x0 : (n,) array [SI] or LayoutResult, optional
        Warm start: the first start (instead of the baseline). A previous
        :class:`LayoutResult` of the same problem also passes its IPOPT multipliers.
    starts, seed : int, optional
        Override ``problem.settings.starts`` / ``seed``.
    progress : bool
        One line per start on stderr.
    nlp : LayoutNLP, optional
        A formulation of this problem built earlier, with the verifier's objective scales
        (:func:`~mountopt.nlp.formulation.build_layout_nlp` of the problem alone); used by the
        starts that run in this process.
    executor : ExecutorSettings, optional
        Where the starts run (:func:`mountopt.executor.run_tasks`; default ``auto``). The
        result is the same bit for bit on every executor, apart from the timings.
    warm_options : mapping, optional
        Further IPOPT options for the warm start's run only (the first start when ``x0`` is
        given; the random starts keep the defaults): under ``"dual"`` those of a start with
        the multipliers of ``x0`` (a :class:`LayoutResult` of an NLP of the same layout), under
        ``"primal"`` those of a start from the design alone (an array, or a result of another
        NLP: a payoff row's optimum starting an ε-problem); each a mapping of IPOPT option
        names to values. The Pareto sweep's ε-solves pass
        :data:`mountopt.pareto.front.EPSILON_IPOPT`.
    diagnose : bool
        When no start is feasible, explain why (:func:`~mountopt.nlp.elastic.
        diagnose_infeasibility`: further IPOPT runs of the elastic problem, ``diagnosis``).
        The Pareto sweep passes False: an ε-limit tighter than the front reaches is expected
        to be infeasible, and the sweep counts every model evaluation it makes.

    Returns
    -------
    LayoutResult
    """
    settings = problem.settings
    starts = settings.starts if starts is None else int(starts)
    seed = settings.seed if seed is None else int(seed)
    multipliers = {}
    if isinstance(x0, LayoutResult):
        multipliers, x0 = x0.multipliers, x0.x
    began = time.perf_counter()
    # The parent only draws the start points and hands out the tasks: the objective scales,
    # the NLP and the baseline's verification are the workers' (a worker that runs starts has
    # built the NLP anyway), so nothing but pickling one problem runs before the first start.
    digest, blob = _problem_blob(problem)
    if nlp is not None:
        _keep(digest, nlp)
    points = start_points(problem, starts, seed, x0)
    from ..executor import run_tasks
    from ..report.progress import Progress

    report = Progress("multi-start", unit="starts") if progress else None
    finished = [0]

    def shown(done, total, index, outcome):
        if index == len(points):  # the last task, the baseline's verification, is not a start
            return
        r = outcome[0]
        finished[0] += 1
        report(finished[0], len(points), f"start {r.index}/{len(points)} ({r.origin}): IPOPT "
               f"{r.return_status} in {r.iterations} it, {r.seconds:.2f} s; "
               f"verified objective {r.objective:.6g}; feasible {'yes' if r.feasible else 'no'}")

    warm_options = dict(warm_options or {})
    unknown = sorted(set(warm_options) - {"dual", "primal"})
    if unknown:
        raise ValueError(f"solve_layout: warm_options keys {unknown}; allowed: 'dual', "
                         "'primal'")
    warm_options = {case: tuple(sorted(dict(values).items()))
                    for case, values in warm_options.items()}
    tasks = [(digest, blob, i, origin, point,
              *((multipliers, warm_options) if origin == "warm" else ({}, None)))
             for i, (origin, point) in enumerate(points, start=1)]
    tasks.append((digest, blob, BASELINE_TASK, "baseline", problem.space.baseline, {}, None))
    outcomes = run_tasks(_start_task, tasks, settings=executor,
                         names=[f"start {i}/{len(points)} of {problem.name}"
                                for i in range(1, len(points) + 1)]
                         + [f"verification of the baseline of {problem.name}"],
                         progress=shown if report is not None else None)
    baseline, (n_w, n_g) = outcomes.pop()
    records, sent, lams = (list(column) for column in zip(*outcomes))
    good = [i for i, r in enumerate(records) if r.feasible and r.status in SUCCESS]
    if good:
        lowest = min(records[i].objective for i in good)
        # Ties (the same optimum from several starts, up to IPOPT's tolerance) go to the
        # earliest start, so that reports do not depend on round-off.
        tie = 1e-9 * max(1.0, abs(lowest))
        best = min(i for i in good if records[i].objective <= lowest + tie)
        check = _verification(sent[best])
        status = "optimal"
        message = (f"optimal: start {best + 1} of {len(records)}, verified objective "
                   f"{records[best].objective:.6g} (baseline {baseline.objective:.6g}); every "
                   "constraint satisfied")
    else:
        best = min(range(len(records)), key=lambda i: (records[i].violation,
                                                       not records[i].feasible,
                                                       records[i].objective))
        check = _verification(sent[best])
        solved = [r for r in records if r.status != "failed" or r.iterations > 0]
        status = "infeasible" if solved else "failed"
        violated = ", ".join(c.title for c in check.violated[:4]) or "none"
        reason = ("no start reached a verifier-feasible point where IPOPT converged"
                  if status == "infeasible" else "IPOPT failed on every start")
        message = (f"{status}: {reason} (IPOPT: "
                   f"{', '.join(sorted({r.return_status for r in records}))}); best point: start "
                   f"{best + 1}, largest relative violation {records[best].violation:.3g}, "
                   f"violated: {violated}")
    diagnosis = None
    if status == "infeasible" and diagnose:
        from .elastic import diagnose_infeasibility

        diagnosis = diagnose_infeasibility(problem, records[best].x, objective_scales(problem))
        message += f"; {diagnosis.summary()}"
    stats = {"variables": problem.space.size, "nlp_variables": n_w, "nlp_constraints": n_g,
             "starts": len(records), "seconds": time.perf_counter() - began,
             "iterations": sum(r.iterations for r in records),
             "converged_starts": sum(r.status in SUCCESS for r in records),
             "feasible_starts": sum(r.feasible for r in records)}
    if diagnosis is not None:
        stats["infeasibility"] = diagnosis.to_dict()
    # Not check.analysis.vehicle: with rate curves, that is the operating vehicle of the curb
    # load case (its dynamic rates, no characteristic), not the design.
    return LayoutResult(status=status, x=records[best].x, vehicle=problem.space.vehicle(records[best].x),
                        verification=check, baseline=baseline, starts=tuple(records),
                        stats=stats, message=message, multipliers=lams[best],
                        diagnosis=diagnosis)
