"""Robust optimisation over the rate tolerance box (``[optimize] robust``, docs/robust-design.md).

nominal optimum → robust optimum (vertex rows, exact for the monotone kinds) → exchange loop
(worst box point of the other kinds added as a scenario, re-solved, until the worst point holds
or the cap) → the NumPy verifier over the box (both vertices, every corner when there are few,
the exchange points and random samples) → Monte Carlo reliability of both optima.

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
from ..design.robust import RateBox, with_rates
from ..errors import MountoptError
from ..verify.context import NumericContext
from ..verify.verifier import constraint_checks
from .montecarlo import reliability

__all__ = ["rate_box", "with_box", "BoxPoint", "BoxCheck", "check_box", "worst_point",
           "RobustOutcome", "solve_robust"]


def rate_box(tolerances) -> RateBox:
    """The :class:`~mountopt.design.robust.RateBox` of a :class:`Tolerances` (rates only)."""
    return RateBox(tolerances.rate_lo, tolerances.rate_hi)


def with_box(design, tolerances, points=()):
    """``design`` with its robust box filled from ``tolerances`` (and exchange ``points``).

    Raises
    ------
    MountoptError
        When the design is not robust, or the tolerances scatter no rate.
    """
    if design.robust is None:
        raise MountoptError("the design problem has no [optimize] robust")
    box = rate_box(tolerances)
    if box.empty:
        raise MountoptError("[optimize] robust = \"rates\" needs rate tolerances in "
                            "[tolerances] (rate_percent or rate_range_percent); every one is 0")
    robust = dataclasses.replace(design.robust, box=box, points=tuple(points))
    return dataclasses.replace(design, robust=robust)


@dataclass(frozen=True)
class BoxPoint:
    """A point of the rate box: its name (``"k_lo"``, ``"corner 17"``, ``"sample 3"``) and factor."""

    name: str
    factor: np.ndarray


def _points(design, box: RateBox, samples: int, seed: int, extra=()) -> list:
    """Vertices, every corner when there are at most ``corner_limit``, ``extra`` and samples."""
    settings = design.robust.settings
    points = [BoxPoint("k_lo", box.lower), BoxPoint("k_hi", box.upper)]
    corners = box.corners(design.space.base, settings.corner_limit)
    if corners is not None:
        points += [BoxPoint(f"corner {j + 1}", c) for j, c in enumerate(corners)]
    points += [BoxPoint(f"worst #{j + 1}", np.asarray(p)) for j, p in enumerate(extra)]
    points += [BoxPoint(f"sample {j + 1}", s) for j, s in enumerate(box.samples(samples, seed))]
    return points


def _checks_at(design, x, factor) -> list:
    """The verifier's constraint rows of design ``x`` at rate factors ``factor``."""
    vehicle = with_rates(design.space.vehicle(x), factor)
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
    worst_factor : (n, 3) array or None
        The rate factors of the most violated point (None when feasible).
    """

    points: int
    corners: bool
    worst: dict
    feasible: bool
    worst_factor: np.ndarray | None

    def to_dict(self) -> dict:
        return {"points": self.points, "every_corner": self.corners, "feasible": self.feasible,
                "worst_by_constraint": self.worst}


def check_box(design, x, points) -> BoxCheck:
    """Every constraint of ``design`` at every :class:`BoxPoint` (the verifier's rows)."""
    worst, feasible, worst_violation, worst_factor = {}, True, 0.0, None
    for p in points:
        for c in _checks_at(design, x, p.factor):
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
                    worst_violation, worst_factor = v, p.factor
    corners = any(p.name.startswith("corner") for p in points)
    return BoxCheck(len(points), corners, worst, feasible, worst_factor)


def _holds(worst: dict, design) -> bool:
    """A constraint's worst relative margin over the box within the verifier's tolerance."""
    return worst["relative_margin"] >= -design.settings.feasibility_tolerance


def _lowest_margin(design, x, factor, titles) -> tuple:
    """``(relative margin, row name)`` of the lowest row of the constraints ``titles`` at the
    rate factors ``factor`` (−inf when a row cannot be evaluated)."""
    lowest = (np.inf, "")
    for c in _checks_at(design, x, factor):
        if c.constraint in titles:
            rel = -np.inf if np.isnan(c.margin) else \
                c.margin / (c.scale if c.scale > 0.0 else 1.0)
            if rel < lowest[0]:
                lowest = (float(rel), c.name)
    return lowest


def worst_point(design, x, points, box: RateBox | None = None, steps: int = 30) -> tuple:
    """The exchange method's candidate: the worst point of the box for the constraints that are
    not rate-monotone.

    The lowest relative margin over ``points`` (vertices, corners, samples), then, when ``box``
    is given, a local minimisation of that margin over the scattered rates from the worst
    point: Powell's derivative-free method within the box, with the evaluation budget of
    ``steps`` gradient iterations (``steps × (scattered rates + 1)`` margins). The lowest margin
    over many rows is not smooth, and no finite-difference derivative is taken.

    Returns
    -------
    (factor, relative violation, row name)
        ``factor`` (n_mounts, 3) is None and the violation 0 when the lowest margin found is
        within the verifier's tolerance.
    """
    titles = {c.name if c.name else f"constraint #{i + 1}"
              for i, c in enumerate(design.constraints) if kind_of(c).rate_sides(c) is None}
    if not titles or not points:
        return None, 0.0, ""
    margins = [_lowest_margin(design, x, p.factor, titles) for p in points]
    j = int(np.argmin([m for m, _ in margins]))
    factor, (margin, row) = np.array(points[j].factor, dtype=float), margins[j]
    free = box.scattered(design.space.base) if box is not None else np.zeros(0, dtype=int)
    if free.size and np.isfinite(margin):
        from scipy.optimize import minimize

        def at(u):
            f = factor.ravel().copy()
            f[free] = u
            return f.reshape(factor.shape)

        res = minimize(lambda u: _lowest_margin(design, x, at(u), titles)[0],
                       factor.ravel()[free], method="Powell",
                       bounds=list(zip(box.lower.ravel()[free], box.upper.ravel()[free])),
                       options={"maxfev": steps * (free.size + 1)})
        refined = at(np.clip(res.x, box.lower.ravel()[free], box.upper.ravel()[free]))
        better = _lowest_margin(design, x, refined, titles)
        if better[0] < margin:
            factor, (margin, row) = refined, better
    if margin >= -design.settings.feasibility_tolerance:
        return None, 0.0, ""
    return factor, float(-margin), row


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
        One per exchange round: the point added, its violation and the row.
    seconds : float
    box : RateBox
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
                    "reliability": None if rel is None else rel.to_dict(),
                    "x": result.x.tolist()}

        return {"nominal_optimum": side(self.nominal, self.nominal_box,
                                        self.nominal_reliability),
                "robust_optimum": side(self.robust, self.robust_box, self.robust_reliability),
                "rate_box": {"lower_factor": self.box.lower.tolist(),
                             "upper_factor": self.box.upper.tolist()},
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
        ``[tolerances]`` (:func:`mountopt.robust.read_tolerances`); the rates give the box, the
        whole of it (positions and angles too) the Monte Carlo reliability.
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
    box = rate_box(tolerances)
    points = []
    robust_design = with_box(design, tolerances)
    result = solve_design(robust_design, x0=nominal.x, **kw)
    exchanges = []
    for j in range(settings.max_exchanges):
        if result.status != "optimal":
            break  # the scenarios posed so far already have no verified optimum
        candidates = _points(design, box, settings.search_samples, seed=1000 + j)
        factor, v, row = worst_point(nominal_design, result.x, candidates, box)
        if factor is None or any(np.allclose(factor, p, rtol=0.0, atol=1e-9) for p in points):
            break  # holds at every candidate, or the same point again (IPOPT's tolerance)
        exchanges.append({"round": j + 1, "relative_violation": v, "row": row,
                          "rate_factor": factor.tolist()})
        points.append(factor)
        robust_design = with_box(design, tolerances, points)
        result = solve_design(robust_design, x0=result.x, **kw)
    # The final check uses fresh samples (another seed) besides the corners and the points.
    final = _points(design, box, settings.search_samples, seed=1, extra=points)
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
        message = (f"infeasible over the rate box: the robust optimum violates {', '.join(bad)} "
                   f"at some of the {robust_box.points} box points checked ({result.message})")
    elif status != "optimal":
        message = (f"{message}; robust: after {len(exchanges)} exchange round(s), the best point "
                   f"violates {', '.join(bad) or 'nothing'} over the {robust_box.points} box "
                   "points checked")
    elif status == "optimal":
        message = (f"{message}; robust: every constraint holds at all {robust_box.points} box "
                   "points checked (both vertices" + (", every corner" if robust_box.corners
                                                      else "") + ")")
    outcome = dataclasses.replace(outcome, seconds=time.perf_counter() - began)
    stats = dict(result.stats, robust=outcome.to_dict())
    robust_result = dataclasses.replace(result, status=status, message=message, stats=stats)
    return dataclasses.replace(outcome, robust=robust_result)
