"""Pareto fronts of 2 or 3 objective terms by ε-constraint sweeps of the layout NLP.

1. **Payoff table**: each traded-off term is minimised alone (IPOPT multi-start, verified);
   row ``i`` holds every term at term ``i``'s optimum. The ideal of term ``j`` is its own
   optimum, its nadir the worst value in its column (the usual payoff estimate).
2. **ε grid**: the first term is minimised with each other term bounded, ``f_j ≤ ε_j``
   (:func:`~mountopt.design.kinds.objective_limit.limit_constraint`: the objective kind's own
   definition, posed as a constraint), ``ε_j`` from the nadir (loose) to the ideal (tight) in
   ``points`` equal steps (``ε = nadir − (nadir − ideal) i / points``, i = 0 … points − 1: the
   ideal itself is the payoff row's point); for three terms a ``points × points`` grid.
3. **Chains**: the grid is swept in chains, loose to tight, each point warm-started from its
   neighbour (its design and IPOPT's multipliers, :func:`mountopt.nlp.solve_layout`); a point
   whose warm start does not end at a verified optimum is solved again by the full multi-start
   (``[optimize] starts``), until one such point stays unverified: the tighter points after it
   in the chain get their warm start only.
   Two terms: one chain; three: one chain per ε of the third term. The chains (and the payoff
   rows) are the independent tasks handed to the executor (:func:`mountopt.executor.run_tasks`:
   serial, local processes, Dask); the solves inside a task run serially in its process. A task
   depends on nothing but its data, so the front is the same bit for bit, apart from timings,
   whatever runs the tasks and however many workers there are.
   ``method = "adaptive"`` (:mod:`.adaptive`) instead places up to ``points`` ε-problems one
   at a time, each where the current front is predicted to gain the most hypervolume, skipping
   limits a solve has shown to be inactive (AUGMECON2's jumps), each warm-started from the
   verified point nearest to its limits; it runs serially in this process after the payoff
   rows (each placement depends on every solve before it).
4. Every point counts only once the NumPy verifier accepts it (``status == "optimal"``);
   points that no start makes feasible are reported as ``infeasible``. Dominated points are
   dropped; the hypervolume is exact (:mod:`.hypervolume`) against the reference point
   ``nadir + 0.1 (nadir − ideal)``, in SI and normalised (``(f − ideal)/(nadir − ideal)``,
   reference 1.1 in each term).

Model evaluations are counted honestly: for each IPOPT run, CasADi's counts of objective,
constraint, gradient, Jacobian and Hessian evaluations
(:data:`~mountopt.nlp.solve.EVALUATIONS`), plus one per verifier call and one per start's
analysis (its starting values); the sweep's solves skip the infeasibility diagnosis
(``solve_layout(diagnose=False)``), whose elastic runs would be evaluations too.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from ..design.kinds import objective_kind
from ..design.kinds.objective_limit import limit_constraint
from ..design.pareto import ROBUST_REFUSED, ParetoSettings
from ..design.spec import DesignProblem
from ..errors import MountoptError
from ..executor import ExecutorSettings, run_tasks
from ..nlp.formulation import build_layout_nlp
from ..nlp.solve import LayoutResult, solve_layout
from ..verify import objective_scales, objective_terms, verify
from .adaptive import place
from .interpolate import Interpolated, fractions, neighbour_edges
from .tangent import (KKT_TOLERANCE, RADIUS_FRACTION, STATIONARITY_TOLERANCE,
                      TANGENT_EVALUATIONS, predicted_designs, tangent)
from .hypervolume import hypervolume, non_dominated

__all__ = ["ParetoPoint", "ParetoFront", "PayoffFailed", "pareto_front", "REFERENCE_MARGIN"]

REFERENCE_MARGIN = 0.1
"""The hypervolume's reference point is ``nadir + REFERENCE_MARGIN × (nadir − ideal)``."""

_SAME = 1e-5
"""Points whose terms all differ by less than this fraction of their range (ideal to nadir) are
one point (the first is kept): an ε-point whose limit is inactive reproduces its neighbour to
IPOPT's tolerance (on pareto-4cyl, 1.2e-6 of the misalignment's range), and must not count as
a second point of the front."""


class PayoffFailed(MountoptError, RuntimeError):
    """A term minimised alone has no verified optimum: its ideal (and so the ε grid) is
    unknown. The message names the term and carries IPOPT's."""


_SAMPLED = ("interpolated", "predicted")
"""Roles of verified designs that are no solve's optimum (status ``feasible``)."""

EPSILON_IPOPT = MappingProxyType({
    # From a neighbouring ε-point with its multipliers: the start is near the new optimum
    # already, so the barrier starts small (not at 1e-9 = tol/10, IPOPT's last barrier value:
    # there the line search stalls, 910 trials in one solve of the shipped front), and a limit
    # tighter than the front reaches (an infeasible corner) is detected early.
    # docs/pareto.md, "Cost of a solve".
    "dual": MappingProxyType({"mu_init": 1e-8, "expect_infeasible_problem": "yes"}),
    # From a payoff row's optimum (another objective, no ε rows: its multipliers do not
    # fit): the design alone, the barrier started small (IPOPT's default 0.1 undoes it).
    "primal": MappingProxyType({"mu_init": 1e-6}),
})
"""IPOPT options of the warm-started ε-solves (``solve_layout(warm_options=…)``), on top of
:meth:`~mountopt.nlp.formulation.LayoutNLP.solver`'s; the payoff rows and every other solve
keep the defaults."""

_INSIDE = ExecutorSettings("serial")
"""The solves inside one task run in the task's own process: the tasks are what is spread."""


@dataclass(frozen=True)
class ParetoPoint:
    """One solved point of the sweep (or of the payoff table).

    Attributes
    ----------
    index : int
        1-based, in the order of the table (payoff rows first, then the chains).
    role : {"payoff", "epsilon", "interpolated", "predicted"}
    limits : tuple of float [SI]
        ``ε_j`` of the constrained terms (empty for a payoff row).
    status : {"optimal", "feasible", "infeasible", "failed"}
        ``optimal`` only when the verifier accepts the point (every ε row included);
        ``feasible`` for an interpolated or predicted design the verifier accepts (not an
        optimum).
    terms : tuple of float [SI]
        The verified value of each traded-off term at ``x``.
    x : (n,) array [SI]
    result : LayoutResult or Interpolated
        The verified solve (its vehicle is the optimised problem of the point), or for an
        interpolated or predicted design its verification.
    evaluations : int
        Model evaluations spent on this point (IPOPT's and the verifier's).
    attempts : int
        1: the warm start (or the payoff multi-start); 2: the warm start failed and the full
        multi-start ran; 0: an interpolated or predicted design (no solve).
    on_front : bool
        Verified and not dominated by another verified point.
    """

    index: int
    role: str
    limits: tuple
    status: str
    terms: tuple
    x: np.ndarray
    result: LayoutResult = field(repr=False)
    evaluations: int
    attempts: int
    on_front: bool = False

    @property
    def sampled(self) -> bool:
        """An interpolated or predicted design: verified, but no solve's optimum."""
        return self.role in _SAMPLED


@dataclass(frozen=True)
class ParetoFront:
    """The outcome of :func:`pareto_front`.

    Attributes
    ----------
    keys, units : tuple of str
        Term keys (the verifier's) and their SI units, in the order of ``[optimize.pareto]``.
    payoff : (k, k) array [SI]
        Row ``i``: every term at term ``i``'s verified optimum (NaN if that solve failed).
    ideal, nadir, reference : (k,) arrays [SI]
    points : tuple of ParetoPoint
    hypervolume : float
        In the product of the terms' units, against ``reference``.
    hypervolume_normalised : float [-]
        Of ``(f − ideal)/(nadir − ideal)`` against ``1 + REFERENCE_MARGIN`` in each term.
    evaluations : int
        Every model evaluation of the run.
    seconds : float [s]
        Wall time.
    settings : ParetoSettings
    reference_margin : float [-]
        :data:`REFERENCE_MARGIN`, recorded with the front.
    hypervolume_normalised_optima : float [-]
        ``hypervolume_normalised`` of the verified optima alone (payoff and ε points), before
        any interpolated or predicted design; equal to it when ``settings.interpolate`` and
        ``settings.predict`` are 0.
    interpolation_calls : int
        Verifier calls spent on interpolated designs (feasible or not), in ``evaluations``.
    prediction_calls : int
        Model evaluations spent on predicted designs (:mod:`.tangent`: each tangent's
        analysis and KKT pieces, one verifier call per design, feasible or not), in
        ``evaluations``.
    """

    keys: tuple
    units: tuple
    payoff: np.ndarray
    ideal: np.ndarray
    nadir: np.ndarray
    reference: np.ndarray
    points: tuple
    hypervolume: float
    hypervolume_normalised: float
    evaluations: int
    seconds: float
    settings: ParetoSettings
    reference_margin: float = REFERENCE_MARGIN
    hypervolume_normalised_optima: float = float("nan")
    interpolation_calls: int = 0
    prediction_calls: int = 0

    @property
    def front(self) -> tuple:
        """The points on the front (verified, non-dominated), in table order."""
        return tuple(p for p in self.points if p.on_front)

    @property
    def counts(self) -> dict:
        """How many points of each kind: ``solved`` (payoff rows and ε-problems), ``verified``
        (their verified optima), ``infeasible`` (solved without a verified point),
        ``interpolated`` and ``predicted`` (verified designs of those roles), ``front`` (on the
        front) and of them ``front_interpolated`` and ``front_predicted``, and
        ``interpolation_calls`` and ``prediction_calls``."""
        solved = [p for p in self.points if not p.sampled]
        return {"points": len(self.points), "solved": len(solved),
                "verified": sum(p.status == "optimal" for p in solved),
                "infeasible": sum(p.status != "optimal" for p in solved),
                "interpolated": sum(p.role == "interpolated" for p in self.points),
                "front": len(self.front),
                "front_interpolated": sum(p.role == "interpolated" for p in self.front),
                "interpolation_calls": self.interpolation_calls,
                "predicted": sum(p.role == "predicted" for p in self.points),
                "front_predicted": sum(p.role == "predicted" for p in self.front),
                "prediction_calls": self.prediction_calls}

    def describe(self) -> str:
        """One line: the front's points, what they are, the hypervolume and the evaluations."""
        c = self.counts
        optima = c["front"] - c["front_interpolated"] - c["front_predicted"]
        sampled = [f"{c[f'front_{role}']} {role} designs" for role in ("interpolated",
                                                                          "predicted") if c[role]]
        kinds = f"{optima} optima and " + " and ".join(sampled) if sampled else \
            "all verified optima"
        return (f"{c['front']} non-dominated points ({kinds}) of {c['solved']} problems solved "
                f"({c['verified']} verified, {c['infeasible']} without a verified point), "
                f"normalised hypervolume {self.hypervolume_normalised:.6f}, {self.evaluations} "
                "model evaluations")

    @property
    def values(self) -> np.ndarray:
        """``(len(front), k)`` terms of the front [SI]."""
        return np.array([p.terms for p in self.front], dtype=float).reshape(-1, len(self.keys))


def _evaluations(result: LayoutResult) -> int:
    """IPOPT's model evaluations over the starts, plus the verifier's calls (one per start
    and the baseline) and each start's analysis (the starting values of the NLP's auxiliary
    unknowns: eigenpairs, deflections, responses; one per start, as a tangent's)."""
    ipopt = sum(sum(r.evaluations.values()) for r in result.starts)
    return int(ipopt + 2 * len(result.starts) + 1)


def _single(design: DesignProblem, index: int) -> DesignProblem:
    """The design with term ``index`` as its only objective (weight 1)."""
    term = dataclasses.replace(design.objectives[index], weight=1.0)
    return dataclasses.replace(design, objectives=(term,))


def _payoff_task(task) -> tuple:
    """One row of the payoff table: term ``index`` alone, multi-start (an executor task)."""
    design, index = task
    result = solve_layout(_single(design, index), progress=False, executor=_INSIDE,
                          diagnose=False)
    return result, _evaluations(result), 1


def _bounded(design, primary, constrained, limits, scales) -> DesignProblem:
    """The ε-problem: minimise the primary term with ``f_j ≤ ε_j`` for the others."""
    extra = tuple(limit_constraint(design.objectives[j], eps,
                                   scales[objective_kind(design.objectives[j]).key(
                                       design.objectives[j])])
                  for j, eps in zip(constrained, limits))
    single = _single(design, primary)
    return dataclasses.replace(single, constraints=design.constraints + extra)


def _chain_task(task) -> list:
    """A chain of ε points, loose to tight, each warm-started from the last verified one."""
    design, primary, constrained, chain, x_start, scales = task
    warm, out, retry_allowed = x_start, [], True
    for limits in chain:
        bounded = _bounded(design, primary, constrained, limits, scales)
        result = solve_layout(bounded, x0=warm, starts=1, progress=False, executor=_INSIDE,
                              warm_options=EPSILON_IPOPT, diagnose=False)
        evaluations, attempts = _evaluations(result), 1
        if result.status != "optimal" and retry_allowed:
            retry = solve_layout(bounded, progress=False,  # the full seeded multi-start
                                 executor=_INSIDE, diagnose=False)
            evaluations += _evaluations(retry)
            attempts = 2
            if retry.status == "optimal" or retry.stats.get("feasible_starts", 0) > \
                    result.stats.get("feasible_starts", 0):
                result = retry
            # The chain tightens: once the multi-start too finds no verified point, the
            # tighter points after it get their warm start only.
            retry_allowed = result.status == "optimal"
        if result.status == "optimal":
            warm = result
        out.append((tuple(limits), result, evaluations, attempts))
    return out


def _adaptive_sweep(design, chosen, keys, points, ideal, span, budget, scales, progress):
    """Up to ``budget`` ε-problems, each placed where the front is predicted to gain the most
    hypervolume (:func:`.adaptive.place`) and warm-started from the verified point nearest to
    its limits; ``[(limits, result, evaluations)]`` in the order solved.

    Serial, in this process: each placement depends on every solve before it."""
    verified = [p for p in points if p.status == "optimal"]
    warm_from = [p.result for p in verified]
    out = []

    def solve(step, normalised, nearest):
        limits = tuple(float(e) for e in ideal[1:] + span[1:] * normalised)
        bounded = _bounded(design, chosen[0], tuple(chosen[1:]), limits, scales)
        result = solve_layout(bounded, x0=warm_from[nearest], starts=1, progress=False,
                              executor=_INSIDE, warm_options=EPSILON_IPOPT, diagnose=False)
        out.append((limits, result, _evaluations(result)))
        if progress is not None:
            bound = ", ".join(f"{key} ≤ {e:.4g}" for key, e in zip(keys[1:], limits))
            progress(step + 1, budget, f"adaptive {step + 1}/{budget}: {bound} "
                                       f"({result.status})")
        if result.status != "optimal":
            return None
        warm_from.append(result)
        return (np.array(_terms(design, keys, result)) - ideal) / span

    place([(np.array(p.terms) - ideal) / span for p in verified], budget, solve,
          1.0 + REFERENCE_MARGIN)
    return out


_KEPT = ("optimal", "feasible")
"""Point statuses that may be on a front: a verified optimum, or a verified interpolated or
predicted design."""


def _values(points, k) -> np.ndarray:
    return np.array([p.terms if p.status in _KEPT else (np.nan,) * k for p in points],
                    dtype=float).reshape(-1, k)


def _dominance(points, span) -> list:
    """The points with ``on_front`` set: verified and not dominated (1e-5 of the range)."""
    mask = non_dominated(_values(points, len(span)), tolerance=_SAME * span)
    return [dataclasses.replace(p, on_front=bool(m)) for p, m in zip(points, mask)]


def _interpolated(design, keys, points, ideal, span, count, scales) -> tuple:
    """``count`` designs on each edge between neighbouring front points, each verified
    (``scales``: the design's objective scales); ``([ParetoPoint of the feasible ones],
    verifier calls)``."""
    front = [p for p in points if p.on_front]
    values = (_values(front, len(keys)) - ideal) / span
    out, calls = [], 0
    for a, b in neighbour_edges(values):
        for t in fractions(count):
            x = (1.0 - t) * front[a].x + t * front[b].x
            calls += 1
            out += _sampled(design, keys, x, scales, "interpolated",
                            f"between points {front[a].index} and {front[b].index} "
                            f"(t = {t:.4g})")
    return out, calls


def _sampled(design, keys, x, scales, role, where) -> list:
    """``[ParetoPoint]`` of the design ``x`` (role ``interpolated`` or ``predicted``, status
    ``feasible``) when the verifier finds it feasible, else ``[]``: one verifier call."""
    try:
        check = verify(design, x, scales)
    except (np.linalg.LinAlgError, ValueError):  # a singular layout: not a design
        return []
    if not check.feasible:
        return []
    result = Interpolated(x, design.space.vehicle(x), check,
                          f"feasible: verified design {where}; not an ε-optimum")
    return [ParetoPoint(0, role, (), "feasible", _terms(design, keys, result), x, result, 1, 0)]


def _farthest_neighbours(values) -> np.ndarray:
    """Per point of a normalised front, the distance in the constrained terms to its farthest
    neighbour (:func:`.interpolate.neighbour_edges`); 0 for a lone point."""
    reach = np.zeros(len(values))
    for a, b in neighbour_edges(values):
        d = float(np.linalg.norm(values[a, 1:] - values[b, 1:]))
        reach[a], reach[b] = max(reach[a], d), max(reach[b], d)
    return reach


def _tangent(design, chosen, point, scales) -> tuple:
    """``(nlp, tangent, evaluations)`` of the ε-problem of ``point`` at its optimum
    (:func:`.tangent.tangent`); the tangent None where it cannot be had (no KKT point to
    :data:`.tangent.STATIONARITY_TOLERANCE`, a direction's KKT system inconsistent beyond
    :data:`.tangent.KKT_TOLERANCE`, or no row at the limit)."""
    nlp = build_layout_nlp(_bounded(design, chosen[0], tuple(chosen[1:]), point.limits,
                                    scales), scales)
    try:
        t = tangent(nlp, point.x, point.result.multipliers, point.limits)
    except (np.linalg.LinAlgError, ValueError):
        # a tangent's calls before its curvature: at least what the failed one spent
        return nlp, None, TANGENT_EVALUATIONS
    usable = t.residual <= STATIONARITY_TOLERANCE and t.kkt_residual <= KKT_TOLERANCE
    return nlp, (t if usable else None), t.evaluations


def _predicted(design, chosen, keys, points, ideal, span, count, scales) -> tuple:
    """``count`` designs predicted along the tangent of each ε-optimum on the front
    (:mod:`.tangent`), each verified; ``([ParetoPoint of the feasible ones], evaluations)``.

    The offsets reach :data:`.tangent.RADIUS_FRACTION` of the distance to the point's farthest
    neighbour on the front (normalised constrained terms)."""
    front = [p for p in points if p.on_front]
    reach = _farthest_neighbours((_values(front, len(keys)) - ideal) / span)
    out, spent = [], 0
    for point, distance in zip(front, reach):
        if point.role != "epsilon" or distance == 0.0:
            continue
        nlp, t, cost = _tangent(design, chosen, point, scales)
        spent += cost
        if t is None:
            continue
        designs, steps = predicted_designs(nlp, t, span[1:], RADIUS_FRACTION * distance,
                                           count)
        for x, step in zip(designs, steps):
            spent += 1
            moved = ", ".join(f"{key} {d:+.4g}" for key, d in zip(keys[1:], step))
            out += _sampled(design, keys, x, scales, "predicted",
                            f"predicted along the tangent of point {point.index} "
                            f"(Δε: {moved})")
    return out, spent


def _terms(design, keys, result) -> tuple:
    """Every traded-off term at the result's design, from its own verified analysis."""
    values = objective_terms(design, result.x, result.verification.analysis)
    return tuple(float(values[k]) for k in keys)


def pareto_front(design: DesignProblem, settings: ParetoSettings, *,
                 executor: ExecutorSettings | None = None, progress=None) -> ParetoFront:
    """The Pareto front of ``settings.objectives`` by an ε-constraint sweep.

    Parameters
    ----------
    design : DesignProblem
        Its constraints hold at every point; its objectives list the terms
        (``settings.objectives`` indexes them; weights are ignored).
    settings : ParetoSettings
    executor : ExecutorSettings, optional
        Where the tasks (payoff rows, chains) run (:func:`mountopt.executor.run_tasks`; default
        ``auto``). The front does not depend on it.
    progress : callable, optional
        ``progress(done, total, text)`` in this process as tasks complete.

    Returns
    -------
    ParetoFront

    Raises
    ------
    ValueError
        A robust design (:data:`mountopt.design.pareto.ROBUST_REFUSED`).
    """
    if design.robust is not None:
        raise ValueError(f"pareto_front: {ROBUST_REFUSED}")
    began = time.perf_counter()
    chosen = settings.objectives
    k = len(chosen)
    keys = tuple(objective_kind(design.objectives[i]).key(design.objectives[i]) for i in chosen)
    units = tuple(objective_kind(design.objectives[i]).unit for i in chosen)
    scales = objective_scales(design)
    evaluations = 1  # the baseline terms behind the scales

    def run(what, function, tasks, names):
        def shown(done, total, index, _result):
            progress(done, total, f"{what} {done}/{total}: {names[index]}")

        return run_tasks(function, tasks, settings=executor, names=names,
                         progress=None if progress is None else shown)

    names = [f"minimise {keys[i]} alone" for i in range(k)]
    payoff_results = run("payoff", _payoff_task, [(design, i) for i in chosen], names)
    payoff = np.full((k, k), np.nan)
    points = []
    for i, (result, spent, attempts) in enumerate(payoff_results):
        evaluations += spent
        terms = _terms(design, keys, result)
        if result.status == "optimal":
            payoff[i] = terms
        points.append(ParetoPoint(len(points) + 1, "payoff", (), result.status, terms, result.x,
                                  result, spent, attempts))
    for i in range(k):
        if np.isnan(payoff[i]).any():
            raise PayoffFailed(f"{keys[i]} minimised alone has no verified optimum "
                               f"({payoff_results[i][0].message}); its ideal is unknown, so no "
                               "front can be swept")
    ideal = np.array([payoff[i, i] for i in range(k)])
    nadir = np.nanmax(payoff, axis=0)
    span = np.where(nadir > ideal, nadir - ideal, np.maximum(np.abs(ideal), 1.0))
    if settings.method == "adaptive":
        for limits, result, spent in _adaptive_sweep(design, chosen, keys, points, ideal, span,
                                                     settings.points, scales, progress):
            evaluations += spent
            points.append(ParetoPoint(len(points) + 1, "epsilon", limits, result.status,
                                      _terms(design, keys, result), result.x, result, spent, 1))
    else:
        # t = 0 is the nadir (loose); the ideal itself (t = 1) is left out: only the payoff
        # row's own optimum meets it, and that point is on the table already.
        t = np.arange(settings.points) / settings.points
        levels = [nadir[j] - (nadir[j] - ideal[j]) * t for j in range(1, k)]
        constrained = tuple(chosen[1:])
        if k == 2:
            chains = [[(e,) for e in levels[0]]]
        else:
            chains = [[(e2, e3) for e2 in levels[0]] for e3 in levels[1]]
        start = payoff_results[0][0].x
        tasks = [(design, chosen[0], constrained, chain, start, scales) for chain in chains]
        names = [f"chain {c + 1}" + (f" ({keys[2]} ≤ {chain[0][1]:.4g} {units[2]})"
                                     if k == 3 else "") for c, chain in enumerate(chains)]
        for chain_out in run("chain", _chain_task, tasks, names):
            for limits, result, spent, attempts in chain_out:
                evaluations += spent
                points.append(ParetoPoint(len(points) + 1, "epsilon", limits, result.status,
                                          _terms(design, keys, result), result.x, result,
                                          spent, attempts))
    optima = _dominance(points, span)
    reference = nadir + REFERENCE_MARGIN * span
    normalised_reference = np.full(k, 1.0 + REFERENCE_MARGIN)
    hv_optima = hypervolume((_values(optima, k)[[p.on_front for p in optima]] - ideal) / span,
                            normalised_reference)
    interpolation_calls = prediction_calls = 0
    sampled = []
    if settings.predict:
        sampled, prediction_calls = _predicted(design, chosen, keys, optima, ideal, span,
                                               settings.predict, scales)
    if settings.interpolate:
        between, interpolation_calls = _interpolated(design, keys, optima, ideal, span,
                                                     settings.interpolate, scales)
        sampled += between
    evaluations += interpolation_calls + prediction_calls
    points = _dominance(optima + [dataclasses.replace(p, index=len(optima) + i + 1)
                                  for i, p in enumerate(sampled)], span) if sampled else optima
    front = _values(points, k)[[p.on_front for p in points]]
    return ParetoFront(keys=keys, units=units, payoff=payoff, ideal=ideal, nadir=nadir,
                       reference=reference, points=tuple(points),
                       hypervolume=hypervolume(front, reference),
                       hypervolume_normalised=hypervolume((front - ideal) / span,
                                                          normalised_reference),
                       evaluations=int(evaluations), seconds=time.perf_counter() - began,
                       settings=settings, hypervolume_normalised_optima=hv_optima,
                       interpolation_calls=interpolation_calls,
                       prediction_calls=prediction_calls)
