"""Why an NLP is infeasible: the elastic phase and the single-constraint relaxations.

When every IPOPT start ends infeasible, :func:`diagnose_infeasibility` solves the *elastic*
problem: each constraint row's quantity v (the verifier's value, in its unit: ρ, Hz, mm …)
gets a slack ``t ≥ 0``, ``lower ≤ v ± t``, ``v − t ≤ upper``, and IPOPT minimises
``Σ t / scale``, the violation weighted by each row's scale (the verifier's: its largest finite
non-zero bound), with exact derivatives (the same CasADi expressions; the auxiliary equations
that define eigenpairs and responses stay hard). Its end point is the **closest point**; the
NumPy verifier says which constraints it still violates and by how much. Then, for each
constraint alone, the elastic problem with only *that* constraint's rows relaxed: if the
verifier finds every *other* constraint satisfied at its end point, relaxing that constraint to
the value reached there makes the problem feasible — the least relaxation IPOPT found, the same
kind of answer the convex stage's diagnosis gives (``docs/optimize.md``, infeasibility).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..design.kinds import constraint_title
from ..verify import verify
from .formulation import LayoutNLP, _Formulation
from .status import SUCCESS, map_status

__all__ = ["Relaxation", "InfeasibilityReport", "diagnose_infeasibility", "tracked_nlp"]


class _Tracking(_Formulation):
    """The layout formulation, recording which rows of ``g`` each constraint poses."""

    def __init__(self, problem, scales):
        super().__init__(problem, scales)
        self.owned = {}

    def add_constraint(self, c):
        before = len(self.b.rows)
        super().add_constraint(c)
        index = next(i for i, k in enumerate(self.problem.constraints) if k is c)
        self.owned[index] = [r for r in self.b.rows[before:]
                             if r.kind != "equation" and r.value is not None]


def tracked_nlp(problem, scales=None) -> tuple:
    """``(LayoutNLP, {constraint index: [builder Row] of its rows})``."""
    from ..verify import objective_scales

    f = _Tracking(problem, scales or objective_scales(problem))
    return f.build(), f.owned


def _row_scale(lower: float, upper: float) -> float:
    """The verifier's scale of a row: its largest finite non-zero bound, else 1."""
    finite = [abs(v) for v in (lower, upper) if math.isfinite(v) and v != 0.0]
    return max(finite) if finite else 1.0


def _elastic_solve(nlp: LayoutNLP, relaxed: list, x0, max_iter: int, tol: float):
    """Minimise the relative violation of the rows ``relaxed``, every other row hard.

    Each relaxed row's physical value v (the verifier's quantity, in its unit) gets a slack
    ``t ≥ 0`` with ``v − t ≤ upper`` and ``v + t ≥ lower``, divided by the row's scale; IPOPT
    minimises ``Σ t`` (exact derivatives). The relaxed rows' own posed forms are freed.

    Returns ``(return_status, x [SI], weighted violation)``.
    """
    b = nlp.builder
    w, p, g = b.w, b.p, b.g_expr()
    lbg, ubg = (np.array(v, dtype=float) for v in b.bounds_g())
    values, lower, upper = [], [], []
    for r in relaxed:
        lbg[r.start:r.start + r.size] = -np.inf
        ubg[r.start:r.start + r.size] = np.inf
        v = ca.vec(ca.SX(r.value))
        scale = _row_scale(r.lower, r.upper)
        values.append(v / scale)
        lower += [r.lower / scale] * v.numel()
        upper += [r.upper / scale] * v.numel()
    V = ca.vertcat(*values)
    lower, upper = np.array(lower), np.array(upper)
    m = V.numel()
    t = ca.SX.sym("t", m)
    solver = ca.nlpsol("elastic", "ipopt",
                       {"x": ca.vertcat(w, t), "p": p, "f": ca.sum1(t),
                        "g": ca.vertcat(g, V - t, V + t)},
                       {"print_time": False,
                        "ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(max_iter),
                                  "tol": float(tol), "hessian_approximation": "exact",
                                  "bound_relax_factor": 0.0}})
    w0, p0 = nlp.start(x0)
    v0 = np.asarray(ca.Function("v", [w, p], [V])(w0, p0), dtype=float).ravel()
    with np.errstate(invalid="ignore"):
        t0 = np.nan_to_num(np.maximum(np.maximum(v0 - upper, lower - v0), 0.0), nan=1.0,
                           posinf=1.0)
    inf = np.full(m, np.inf)
    try:
        sol = solver(x0=np.concatenate([w0, t0]), p=p0,
                     lbx=np.concatenate([b.lbw, np.zeros(m)]),
                     ubx=np.concatenate([b.ubw, inf]),
                     lbg=np.concatenate([lbg, -inf, lower]),
                     ubg=np.concatenate([ubg, upper, inf]))
        status = solver.stats()["return_status"]
        z = np.asarray(sol["x"], dtype=float).ravel()
        return status, nlp.x_of(z[: w.numel()]), float(sol["f"])
    except RuntimeError as exc:  # an evaluation error inside IPOPT
        return f"exception: {exc}", np.asarray(x0, dtype=float), math.nan


@dataclass(frozen=True)
class Relaxation:
    """Relaxing one constraint alone.

    Attributes
    ----------
    constraint : str
        Its title (``name``, else ``constraint #i``).
    makes_feasible : bool
        The verifier finds every other constraint (and every bound) satisfied at the end point
        of the elastic problem in which only this constraint is relaxed.
    ipopt_status : str
    checks : tuple of ConstraintCheck
        This constraint's rows at that point: the values it must be relaxed to.
    """

    constraint: str
    makes_feasible: bool
    ipopt_status: str
    checks: tuple

    def describe(self) -> str:
        reached = "; ".join(f"{c.name} = {c.value:.4g} {c.unit} (bound {_bounds(c)})"
                            for c in self.checks if not c.satisfied) or "within its bounds"
        if self.makes_feasible:
            return f"relaxing {self.constraint} alone makes the problem feasible: {reached}"
        return f"relaxing {self.constraint} alone does not suffice"


def _bounds(c) -> str:
    if math.isinf(c.lower):
        return f"≤ {c.upper:.4g}"
    if math.isinf(c.upper):
        return f"≥ {c.lower:.4g}"
    return f"{c.lower:.4g} .. {c.upper:.4g}"


@dataclass(frozen=True)
class InfeasibilityReport:
    """The elastic phase's answer (see the module docstring).

    Attributes
    ----------
    x : (n,) array [SI]
        The closest point found.
    ipopt_status : str
    weighted_violation : float [-]
        ``Σ t / scale`` at ``x``: the relative violations summed.
    verification : Verification
        The verifier's table at ``x``.
    relaxations : tuple of Relaxation
        One per constraint, in file order.
    """

    x: np.ndarray
    ipopt_status: str
    weighted_violation: float
    verification: object
    relaxations: tuple

    @property
    def violated(self) -> tuple:
        """The verifier's violated rows at the closest point."""
        return self.verification.violated

    def summary(self) -> str:
        """One line: which single relaxations make the problem feasible."""
        fixes = [r.constraint for r in self.relaxations if r.makes_feasible]
        if not fixes:
            return "no single constraint, relaxed alone, makes it feasible (elastic phase)"
        return ("relaxing any one of " if len(fixes) > 1 else "relaxing ") + \
            ", ".join(fixes) + " alone makes it feasible (elastic phase)"

    def lines(self) -> list:
        """The report for humans, one item per line."""
        out = [f"closest point (elastic phase, IPOPT {self.ipopt_status}): weighted violation "
               f"{self.weighted_violation:.3g}; still violated:"]
        out += [f"  {c.title}: {c.value:.4g} {c.unit} (bound {_bounds(c)}, by "
                f"{-c.margin:.3g} {c.unit})" for c in self.violated] or ["  none"]
        out += [r.describe() for r in self.relaxations]
        return out

    def to_dict(self) -> dict:
        """JSON-ready report."""
        return {"x": self.x.tolist(), "ipopt_status": self.ipopt_status,
                "weighted_violation": self.weighted_violation,
                "violated": [{"name": c.title, "value": c.value, "lower": c.lower,
                              "upper": c.upper, "unit": c.unit, "by": -c.margin}
                             for c in self.violated],
                "relaxations": [{"constraint": r.constraint, "makes_feasible": r.makes_feasible,
                                 "ipopt_status": r.ipopt_status,
                                 "values": [{"name": c.name, "value": c.value, "unit": c.unit}
                                            for c in r.checks]}
                                for r in self.relaxations]}


def diagnose_infeasibility(problem, x0, scales=None) -> InfeasibilityReport:
    """The elastic phase from ``x0`` (the least-violating start's end point).

    Parameters
    ----------
    problem : DesignProblem
    x0 : (n,) array [SI]
    scales : dict, optional
        Objective divisors (unused by the elastic objective; passed to the formulation).

    Returns
    -------
    InfeasibilityReport
    """
    settings = problem.settings
    nlp, owned = tracked_nlp(problem, scales)
    every = [r for rows in owned.values() for r in rows]
    status, x, total = _elastic_solve(nlp, every, x0, settings.max_iter, settings.tolerance)
    closest = verify(problem, x, scales)
    relaxations = []
    for index, c in enumerate(problem.constraints):
        title = constraint_title(c, index)
        rows = owned.get(index, [])
        if not rows:  # a constraint with no row left to pose (e.g. implied equations)
            continue
        r_status, r_x, _ = _elastic_solve(nlp, rows, x, settings.max_iter, settings.tolerance)
        check = verify(problem, r_x, scales)
        others_ok = all(k.satisfied for k in check.checks if k.constraint != title)
        mine = tuple(k for k in check.checks if k.constraint == title)
        relaxations.append(Relaxation(title, bool(others_ok and map_status(r_status) in SUCCESS),
                                      r_status, mine))
    return InfeasibilityReport(x, status, total, closest, tuple(relaxations))
