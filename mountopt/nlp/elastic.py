"""Why an NLP is infeasible: the elastic phase and the single-constraint relaxations.

When every IPOPT start ends infeasible, :func:`diagnose_infeasibility` solves the *elastic*
problem: each constraint row ``l ≤ g(w) ≤ u`` (scaled to O(1) as the NLP poses it) gets two
slacks ``s⁺, s⁻ ≥ 0``, ``l ≤ g(w) + s⁺ − s⁻ ≤ u``, and IPOPT minimises ``Σ (s⁺ + s⁻)``, the
weighted violation, with exact derivatives (the same CasADi expressions; the auxiliary equations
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
    """The layout formulation, recording which stacked rows of ``g`` each constraint poses."""

    def __init__(self, problem, scales):
        super().__init__(problem, scales)
        self.owned = {}

    def add_constraint(self, c):
        before = len(self.b.rows)
        super().add_constraint(c)
        index = next(i for i, k in enumerate(self.problem.constraints) if k is c)
        self.owned[index] = [(r.start, r.size) for r in self.b.rows[before:]
                             if r.kind != "equation"]


def tracked_nlp(problem, scales=None) -> tuple:
    """``(LayoutNLP, {constraint index: [(start, size)] of its rows in g})``."""
    from ..verify import objective_scales

    f = _Tracking(problem, scales or objective_scales(problem))
    return f.build(), f.owned


def _elastic_solve(nlp: LayoutNLP, rows: np.ndarray, x0, max_iter: int, tol: float):
    """Minimise the summed slack of the rows ``rows`` (indices into g) from design ``x0``.

    Returns ``(return_status, x [SI], weighted violation)``.
    """
    b = nlp.builder
    w, p, g = b.w, b.p, b.g_expr()
    m = rows.size
    sp, sn = ca.SX.sym("s_plus", m), ca.SX.sym("s_minus", m)
    E = np.zeros((g.numel(), m))
    E[rows, np.arange(m)] = 1.0
    g_e = g + ca.mtimes(ca.DM(E), sp - sn)
    solver = ca.nlpsol("elastic", "ipopt",
                       {"x": ca.vertcat(w, sp, sn), "p": p, "f": ca.sum1(sp) + ca.sum1(sn),
                        "g": g_e},
                       {"print_time": False,
                        "ipopt": {"print_level": 0, "sb": "yes", "max_iter": int(max_iter),
                                  "tol": float(tol), "hessian_approximation": "exact",
                                  "bound_relax_factor": 0.0}})
    w0, p0 = nlp.start(x0)
    lbg, ubg = b.bounds_g()
    g0 = np.asarray(nlp.constraints(w0, p0), dtype=float).ravel()
    sp0 = np.maximum(lbg - g0, 0.0)[rows]
    sn0 = np.maximum(g0 - ubg, 0.0)[rows]
    zeros = np.zeros(m)
    try:
        sol = solver(x0=np.concatenate([w0, sp0, sn0]), p=p0,
                     lbx=np.concatenate([b.lbw, zeros, zeros]),
                     ubx=np.concatenate([b.ubw, np.full(m, np.inf), np.full(m, np.inf)]),
                     lbg=lbg, ubg=ubg)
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
        ``Σ (s⁺ + s⁻)`` at ``x`` (the NLP's scaled rows).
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
    every = np.array(sorted({i for rows in owned.values() for s, n in rows
                             for i in range(s, s + n)}), dtype=int)
    status, x, total = _elastic_solve(nlp, every, x0, settings.max_iter, settings.tolerance)
    closest = verify(problem, x, scales)
    relaxations = []
    for index, c in enumerate(problem.constraints):
        title = constraint_title(c, index)
        rows = np.array([i for s, n in owned.get(index, []) for i in range(s, s + n)], dtype=int)
        if rows.size == 0:  # a constraint with no row left to pose (e.g. implied equations)
            continue
        r_status, r_x, _ = _elastic_solve(nlp, rows, x, settings.max_iter, settings.tolerance)
        check = verify(problem, r_x, scales)
        others_ok = all(k.satisfied for k in check.checks if k.constraint != title)
        mine = tuple(k for k in check.checks if k.constraint == title)
        relaxations.append(Relaxation(title, bool(others_ok and map_status(r_status) in SUCCESS),
                                      r_status, mine))
    return InfeasibilityReport(x, status, total, closest, tuple(relaxations))
