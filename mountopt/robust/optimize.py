"""Robust optimisation over the tolerance box (``[optimize] robust``, docs/robust-design.md).

nominal optimum → robust optimum (rate-vertex rows, exact for the monotone kinds when only
rates scatter) → exchange loop (the worst box point found is added as a scenario, re-solved,
until the worst point holds or the cap) → the NumPy verifier over the box (both rate vertices,
every rate corner when there are few, the exchange points and random samples of the whole box)
→ Monte Carlo reliability of both optima.

The box is the part of ``[tolerances]`` that ``[optimize.robust] tolerances`` names: rates,
positions, angles. With positions or angles no kind is monotone, and the worst-point search
adds to its sampled candidates the attained worst cases of the grounded quantities (every
sorted frequency, both sides; the TRA residual and misalignment; every labelled mode's KED
purity) by the tolerance analysis' inner maximisation with exact gradients
(:mod:`mountopt.robust.search`, :mod:`mountopt.robust.worstcase`).

Nothing here formulates a row: the solvers pose the scenarios of
:func:`mountopt.design.robust.scenarios`; the checks are the verifier's own rows
(``verify/``) evaluated on the vehicle at each box point.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from ..analysis.run import analyze
from ..design.kinds import kind_of
from ..design.kinds.base import constraint_title
from ..design.robust import Perturbation, RateBox, as_perturbation, perturbed
from ..errors import MountoptError
from ..verify.context import NumericContext
from ..verify.verifier import constraint_checks
from .montecarlo import reliability

__all__ = ["tolerance_box", "with_box", "BoxPoint", "BoxCheck", "check_box", "worst_point",
           "exchange_points", "inner_search_points", "RobustOutcome", "solve_robust"]


def tolerance_box(tolerances, names=("rates",)) -> RateBox:
    """The :class:`~mountopt.design.robust.RateBox` of the tolerances ``names`` (of
    :data:`~mountopt.design.robust.ROBUST_TOLERANCES`) of a :class:`Tolerances`; the others
    are left out (0)."""
    zero = np.zeros_like(tolerances.rate_lo)
    return RateBox(tolerances.rate_lo if "rates" in names else zero,
                   tolerances.rate_hi if "rates" in names else zero,
                   tolerances.position if "positions" in names else zero,
                   tolerances.angle if "angles" in names else zero)


def with_box(design, tolerances, points=()):
    """``design`` with its robust box filled from ``tolerances`` (and exchange ``points``:
    :class:`~mountopt.design.robust.Perturbation` s, or rate factors ``(n, 3)``).

    Raises
    ------
    MountoptError
        When the design is not robust, or the tolerances do not scatter one of those it names.
    """
    if design.robust is None:
        raise MountoptError("the design problem has no [optimize] robust")
    names = design.robust.settings.tolerances
    box = tolerance_box(tolerances, names)
    missing = [name for name in names if name not in box.scattered_names]
    if missing:
        raise MountoptError(f"[optimize] robust over {list(names)} needs those tolerances in "
                            "[tolerances] (rate_percent or rate_range_percent, position_mm, "
                            f"angle_deg); {', '.join(missing)} do not scatter (every one is 0)")
    robust = dataclasses.replace(design.robust, box=box,
                                 points=tuple(as_perturbation(p) for p in points))
    return dataclasses.replace(design, robust=robust)


@dataclass(frozen=True)
class BoxPoint:
    """A point of the box: its name (``"k_lo"``, ``"corner 17"``, ``"sample 3"``) and where."""

    name: str
    point: Perturbation

    @property
    def factor(self) -> np.ndarray:
        """Its rate factors ``(n_mounts, 3)``."""
        return self.point.rate


def _points(design, box: RateBox, samples: int, seed: int, extra=()) -> list:
    """Rate vertices, every rate corner when there are at most ``corner_limit`` (nominal
    geometry), ``extra`` and samples of the whole box."""
    settings = design.robust.settings
    points = [BoxPoint("k_lo", Perturbation(box.lower)), BoxPoint("k_hi", Perturbation(box.upper))]
    corners = box.corners(design.space.base, settings.corner_limit)
    if corners is not None:
        points += [BoxPoint(f"corner {j + 1}", Perturbation(c)) for j, c in enumerate(corners)]
    points += [BoxPoint(f"worst #{j + 1}", as_perturbation(p)) for j, p in enumerate(extra)]
    points += [BoxPoint(f"sample {j + 1}", p)
               for j, p in enumerate(box.point_samples(samples, seed))]
    return points


def _checks_at(design, x, point) -> list:
    """The verifier's constraint rows of design ``x`` at a box point."""
    vehicle = perturbed(design.space.vehicle(x), point)
    return constraint_checks(design, NumericContext(design, x, vehicle, analyze(vehicle)))


def _relative_violation(check) -> float:
    """How far a row is violated, relative to its scale (0 when satisfied; inf for NaN)."""
    if check.satisfied:
        return 0.0
    if np.isnan(check.margin):
        return np.inf
    return float(-check.margin / (check.scale if check.scale > 0.0 else 1.0))


@dataclass(frozen=True)
class BoxCheck:
    """The verifier over a set of box points at one design.

    Attributes
    ----------
    points : int
        Box points evaluated.
    corners : bool
        True when every corner of the box was among them.
    worst : dict
        Constraint title → ``{"relative_margin", "point", "row"}``: the smallest margin of the
        constraint's rows over the points, relative to the row's scale (negative: violated).
    feasible : bool
        Every row holds (verifier's tolerance) at every point.
    worst_point : Perturbation or None
        The most violated point (None when feasible).
    """

    points: int
    corners: bool
    worst: dict
    feasible: bool
    worst_point: Perturbation | None

    def to_dict(self) -> dict:
        return {"points": self.points, "every_corner": self.corners, "feasible": self.feasible,
                "worst_by_constraint": self.worst}


def check_box(design, x, points) -> BoxCheck:
    """Every constraint of ``design`` at every :class:`BoxPoint` (the verifier's rows)."""
    worst, feasible, worst_violation, worst_at = {}, True, 0.0, None
    for p in points:
        for c in _checks_at(design, x, p.point):
            rel = c.margin / (c.scale if c.scale > 0.0 else 1.0) if not np.isnan(c.margin) \
                else -np.inf
            entry = worst.get(c.constraint)
            if entry is None or rel < entry["relative_margin"]:
                worst[c.constraint] = {"relative_margin": float(rel), "point": p.name,
                                       "row": c.name, "value": float(c.value), "unit": c.unit}
            v = _relative_violation(c)
            if not c.satisfied:
                feasible = False
                if v > worst_violation:
                    worst_violation, worst_at = v, p.point
    corners = any(p.name.startswith("corner") for p in points)
    return BoxCheck(len(points), corners, worst, feasible, worst_at)


def _holds(worst: dict, design) -> bool:
    """A constraint's worst relative margin over the box within the verifier's tolerance."""
    return worst["relative_margin"] >= -design.settings.feasibility_tolerance


def _margins(design, x, point, titles) -> dict:
    """Constraint title → ``(relative margin, row name)`` of its lowest row at a box point, for
    the constraints ``titles`` (−inf when a row cannot be evaluated)."""
    out = {}
    for c in _checks_at(design, x, point):
        if c.constraint in titles:
            rel = -np.inf if np.isnan(c.margin) else \
                c.margin / (c.scale if c.scale > 0.0 else 1.0)
            if c.constraint not in out or rel < out[c.constraint][0]:
                out[c.constraint] = (float(rel), c.name)
    return out


def _lowest_margin(design, x, point, titles) -> tuple:
    """``(relative margin, row name)`` of the lowest row of the constraints ``titles`` at a box
    point (−inf when a row cannot be evaluated)."""
    return min(_margins(design, x, point, titles).values(), default=(np.inf, ""))


def _box_tolerances(box: RateBox):
    """The box as a :class:`~mountopt.robust.tolerances.Tolerances` (for the inner searches)."""
    from .tolerances import Tolerances

    return Tolerances(box.lower, box.upper, box.position, box.angle)


def inner_search_points(vehicle, box: RateBox, samples: int, seed: int = 1, known=()) -> list:
    """Attained worst points of the grounded quantities over the whole box, by the tolerance
    analysis' inner maximisation (batched samples, then L-BFGS-B with exact gradients from the
    worst samples, :func:`mountopt.robust.search.refine`).

    Returns ``(name, Perturbation)`` pairs: the lowest and the highest of every sorted grounded
    frequency, the largest TRA residual and misalignment
    (:func:`~mountopt.robust.worstcase.tra_worst_case`) and the lowest KED purity of every
    labelled mode (:func:`~mountopt.robust.worstcase.label_worst_case`). Grounded system only.
    The ``known`` points (the exchange points so far) join the frequencies' samples, so that
    their refinement starts from the worst point found so far when it is still the worst.
    """
    from .batch import batched_modes, grounded_stiffness, nominal, whitening
    from .certificate import box_samples, unpack
    from .derivatives import modal_derivatives, stiffness_derivatives
    from .search import refine
    from .worstcase import label_worst_case, tra_worst_case

    tolerances = _box_tolerances(box)
    lo, hi = tolerances.lower(), tolerances.upper()
    count = max(samples, 8)
    nom = nominal(vehicle)
    W = whitening(nom.M)
    u = box_samples(tolerances, count, seed)
    if known:
        u = np.concatenate([u, np.array([p.flat for p in known])])
    rates, offsets, angles = unpack(u, len(vehicle.mounts))
    lam = batched_modes(grounded_stiffness(nom, rates, offsets, angles), nom.M, W).eigenvalues

    def evaluate(p):
        md = modal_derivatives(*stiffness_derivatives(nom, p), nom.M, W)
        return md.eigenvalues, md.d_eigenvalues.T

    out = []
    for side, sign in (("lowest", 1.0), ("highest", -1.0)):
        where = refine(evaluate, u, lam, lo, hi, 1, sign)[1]
        out += [(f"{side} grounded mode #{i + 1}", where[i]) for i in range(lam.shape[1])]
    tra = tra_worst_case(vehicle, tolerances, samples=count, starts=1, seed=seed)
    out += [("largest TRA residual", tra.residual_point),
            ("largest TRA misalignment", tra.misalignment_point)]
    out += [(f"lowest purity of {w.label}", w.point)
            for w in label_worst_case(vehicle, tolerances, samples=count, starts=1, seed=seed)]
    return [(name, Perturbation.from_flat(p)) for name, p in out]


def _titles(design, geometry: bool) -> set:
    """The constraints the exchange method watches: those not rate-monotone, or every one when
    positions or angles scatter."""
    return {constraint_title(c, i) for i, c in enumerate(design.constraints)
            if geometry or kind_of(c).rate_sides(c) is None}


def worst_point(design, x, points, box: RateBox | None = None, steps: int = 30) -> tuple:
    """The exchange method's candidate: the worst point of the box for the constraints that are
    not rate-monotone (every constraint when ``box`` scatters positions or angles).

    The lowest relative margin over ``points`` (:class:`BoxPoint` s: vertices, corners,
    samples, inner-search points), then, when ``box`` is given, a local minimisation of that
    margin over every scattered parameter from the worst point: Powell's derivative-free method
    within the box, with the evaluation budget of ``steps`` gradient iterations
    (``steps × (scattered parameters + 1)`` margins). The lowest margin over many rows is not
    smooth, and no finite-difference derivative is taken.

    Returns
    -------
    (point, relative violation, row name)
        ``point`` (a :class:`~mountopt.design.robust.Perturbation`) is None and the violation 0
        when the lowest margin found is within the verifier's tolerance.
    """
    found = exchange_points(design, x, points, box, steps, every_constraint=False)
    return found[0] if found else (None, 0.0, "")


def _refine(design, x, point: Perturbation, titles, box: RateBox | None, steps: int,
            polish: bool = False):
    """Powell's local minimisation of the lowest relative margin of ``titles`` over every
    scattered parameter of ``box``, from ``point`` (``steps × (parameters + 1)`` margins), then
    (``polish``) coordinate moves to the bounds; ``(point, (margin, row))`` of the better of the
    start and the result."""
    start_margin = _lowest_margin(design, x, point, titles)
    free = box.free(design.space.base) if box is not None else np.zeros(0, dtype=int)
    if not free.size or not np.isfinite(start_margin[0]):
        return point, start_margin
    from scipy.optimize import minimize

    lo, hi = box.bounds()
    start = point.flat

    def at(v):
        u = start.copy()
        u[free] = v
        return Perturbation.from_flat(u)

    res = minimize(lambda v: _lowest_margin(design, x, at(v), titles)[0], start[free],
                   method="Powell", bounds=list(zip(lo[free], hi[free])),
                   options={"maxfev": steps * (free.size + 1)})
    v = np.clip(res.x, lo[free], hi[free])
    best = _lowest_margin(design, x, at(v), titles)
    # Then coordinate moves to the bounds (sweeps until none helps, at most 3): worst cases of
    # quantities nearly monotone in each parameter sit at a corner, which the line searches
    # approach only to their tolerance; a neighbouring corner can be worse by that much.
    for _ in range(3 if polish else 0):
        improved = False
        for i in range(free.size):
            for bound in (lo[free][i], hi[free][i]):
                if v[i] == bound:
                    continue
                trial = v.copy()
                trial[i] = bound
                m = _lowest_margin(design, x, at(trial), titles)
                if m[0] < best[0]:
                    v, best, improved = trial, m, True
        if not improved:
            break
    return (at(v), best) if best[0] < start_margin[0] else (point, start_margin)


def exchange_points(design, x, points, box: RateBox | None = None, steps: int = 30,
                    every_constraint: bool = True) -> list:
    """The points one exchange round adds.

    Without ``every_constraint``: the worst candidate of all watched constraints together,
    refined (:func:`worst_point`). With it: for every watched constraint, its own worst
    candidate refined on its own margin — so that one round answers every violated
    constraint, and a constraint that holds at every candidate is still searched locally.

    Returns
    -------
    list of (Perturbation, relative violation, row name)
        Empty when every point found holds within the verifier's tolerance.
    """
    titles = _titles(design, box is not None and box.has_geometry)
    if not titles or not points:
        return []
    tol = design.settings.feasibility_tolerance
    table = [_margins(design, x, p.point, titles) for p in points]
    groups = [{t} for t in sorted(titles)] if every_constraint else [titles]
    out = []
    for group in groups:
        j = int(np.argmin([min((m.get(t, (np.inf, ""))[0] for t in group)) for m in table]))
        point, (margin, row) = _refine(design, x, points[j].point, group, box, steps,
                                       polish=every_constraint)
        if margin < -tol:
            out.append((point, float(-margin), row))
    return sorted(out, key=lambda found: -found[1])


@dataclass(frozen=True)
class RobustOutcome:
    """Nominal and robust optima side by side.

    Attributes
    ----------
    nominal, robust : LayoutResult
        The robust one carries ``stats["robust"]`` (:meth:`to_dict`) and, when the box check
        fails, status ``"infeasible"``.
    nominal_box, robust_box : BoxCheck
    nominal_reliability, robust_reliability : Reliability or None
    exchanges : list of dict
        One per exchange round: the point added, its violation and the row (and, with
        positions or angles, the inner-search candidate it started from).
    seconds : float
    box : RateBox
        The tolerance box the design was asked to hold over.
    settings : RobustSettings
    """

    nominal: object
    robust: object
    nominal_box: BoxCheck
    robust_box: BoxCheck
    nominal_reliability: object
    robust_reliability: object
    exchanges: list
    seconds: float
    box: RateBox = None
    settings: object = None

    def to_dict(self) -> dict:
        def side(result, box, rel):
            return {"status": result.status, "objective": result.objective,
                    "nominal_feasible": bool(result.feasible), "box": box.to_dict(),
                    "checked_points": self.box.checked_points(box.corners),
                    "reliability": None if rel is None else rel.to_dict(),
                    "x": result.x.tolist()}

        return {"nominal_optimum": side(self.nominal, self.nominal_box,
                                        self.nominal_reliability),
                "robust_optimum": side(self.robust, self.robust_box, self.robust_reliability),
                "rate_box": {"lower_factor": self.box.lower.tolist(),
                             "upper_factor": self.box.upper.tolist()},
                "geometry_box": {"position_m": self.box.position.tolist(),
                                 "angle_rad": self.box.angle.tolist()},
                "scattered": list(self.box.scattered_names),
                "settings": dataclasses.asdict(self.settings),
                "exchanges": self.exchanges, "seconds": self.seconds}


def solve_robust(design, tolerances, *, stage=None, x0=None, starts=None, seed=None,
                 progress=False, reliability_samples=None, executor=None) -> RobustOutcome:
    """Solve a robust design: nominal optimum, robust optimum with exchanges, box verification,
    reliability of both (the steps of the module docstring).

    Parameters
    ----------
    design : DesignProblem
        With ``robust`` set (``[optimize] robust``); its box is filled from ``tolerances``.
    tolerances : Tolerances
        ``[tolerances]`` (:func:`mountopt.robust.read_tolerances`); the part that
        ``[optimize.robust] tolerances`` names gives the box, the whole of it the Monte Carlo
        reliability.
    stage, x0, starts, seed, progress
        As :func:`mountopt.solve`.
    reliability_samples : int, optional
        Overrides ``robust.settings.reliability_samples`` (0: no Monte Carlo).
    executor : ExecutorSettings, optional
        Where each solve's starts and the reliability's sample tasks run
        (:mod:`mountopt.executor`); the result is the same on every executor.
    """
    from ..nlp import solve_design

    began = time.perf_counter()
    settings = design.robust.settings
    nominal_design = dataclasses.replace(design, robust=None)
    kw = dict(stage=stage, starts=starts, seed=seed, progress=progress, executor=executor)
    nominal = solve_design(nominal_design, x0=x0, **kw)
    robust_design = with_box(design, tolerances)
    box = robust_design.robust.box
    points = []
    result = solve_design(robust_design, x0=nominal.x, **kw)
    exchanges = []
    for j in range(settings.max_exchanges):
        if result.status != "optimal":
            break  # the scenarios posed so far already have no verified optimum
        # With positions or angles: every constraint watched, the points so far among the
        # candidates (warm starts of the local searches) and the inner searches' worst cases.
        # Rates only: the search of the rates-only method, unchanged.
        geometry = box.has_geometry
        candidates = _points(design, box, settings.search_samples, seed=1000 + j,
                             extra=points if geometry else ())
        if geometry:
            candidates += [BoxPoint(name, p) for name, p in inner_search_points(
                design.space.vehicle(result.x), box, settings.search_samples, seed=1000 + j,
                known=points)]
        found = exchange_points(nominal_design, result.x, candidates, box,
                                every_constraint=geometry)
        new = [(p, v, row) for p, v, row in found
               if not any(np.allclose(p.flat, q.flat, rtol=0.0, atol=1e-9) for q in points)]
        if not new:
            break  # holds at every candidate, or the same points again (IPOPT's tolerance)
        for p, v, row in new:
            exchanges.append({"round": j + 1, "relative_violation": v, "row": row,
                              **p.to_dict()})
            points.append(p)
        robust_design = with_box(design, tolerances, points)
        result = solve_design(robust_design, x0=result.x, **kw)
    # The final check uses fresh samples (another seed) besides the corners and the points.
    final = _points(design, box, settings.search_samples, seed=1, extra=points)
    if box.has_geometry:  # and the inner searches' worst cases at the final design
        final += [BoxPoint(name, p) for name, p in inner_search_points(
            design.space.vehicle(result.x), box, settings.search_samples, seed=1, known=points)]
    robust_box = check_box(nominal_design, result.x, final)
    nominal_box = check_box(nominal_design, nominal.x, final)
    n = settings.reliability_samples if reliability_samples is None else reliability_samples
    rel_nominal = (reliability(nominal_design, nominal.x, tolerances, samples=n,
                               executor=executor) if n else None)
    rel_robust = (reliability(nominal_design, result.x, tolerances, samples=n,
                              executor=executor) if n else None)
    outcome = RobustOutcome(nominal, result, nominal_box, robust_box, rel_nominal, rel_robust,
                            exchanges, 0.0, box, settings)
    status, message = result.status, result.message
    bad = [t for t, w in robust_box.worst.items() if not _holds(w, design)]
    if status == "optimal" and not robust_box.feasible:
        status = "infeasible"
        message = (f"infeasible over the {'tolerance' if box.has_geometry else 'rate'} box: the "
                   f"robust optimum violates {', '.join(bad)} at some of the "
                   f"{robust_box.points} box points checked ({result.message})")
    elif status != "optimal":
        message = (f"{message}; robust: after {len(exchanges)} exchange round(s), the best point "
                   f"violates {', '.join(bad) or 'nothing'} over the {robust_box.points} box "
                   "points checked")
    elif status == "optimal":
        message = (f"{message}; robust: every constraint holds at all {robust_box.points} box "
                   f"points checked ({box.checked_points(robust_box.corners)})")
    outcome = dataclasses.replace(outcome, seconds=time.perf_counter() - began)
    stats = dict(result.stats, robust=outcome.to_dict())
    robust_result = dataclasses.replace(result, status=status, message=message, stats=stats)
    return dataclasses.replace(outcome, robust=robust_result)
