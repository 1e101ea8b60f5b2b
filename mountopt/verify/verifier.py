"""The NumPy verifier: every solution is re-evaluated here before it is called feasible.

It takes a design vector, builds the numeric vehicle, runs the ordinary analysis
(:func:`mountopt.analyze`: ``scipy.linalg.eigh``) and direct solves, and checks every constraint
of the :class:`~mountopt.design.spec.DesignProblem` with its margin. It imports neither CasADi
nor cvxpy. What each row is (its quantity, bounds, label and unit) is the kind's one definition
(:mod:`mountopt.design.kinds`), shared with the NLP so that their rows match by name; its number
comes from this package's own arithmetic (:mod:`.context`, :mod:`.quantities`: eigh and direct
solves), never from a solver's formulation (eigenpair and response variables, SDP pieces).

Margins are in the constraint's own (engineer's) unit, positive when satisfied:
``margin = min(value − lower, upper − value)``. A constraint counts as satisfied when
``margin ≥ −feasibility_tolerance × scale``, the only slack granted to a solver's round-off, where
``scale`` is the largest finite non-zero bound; when every finite bound is 0 it is the
quantity's own magnitude: 1 for the dimensionless TRA residual (eq. 27 exactly), and for a
chassis coupling equality ``f_r = 0`` the sum of the magnitudes of its terms, with a round-off
floor (:func:`~mountopt.verify.quantities.chassis_excitation_scale`), so that the equality is
checked to a relative ``feasibility_tolerance`` in any unit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..analysis.run import Analysis, analyze
from ..design.kinds import constraint_title, kind_of, objective_kind
from ..design.kinds.chassis_coupling import CHASSIS_COUPLING_UNITS, chassis_coupling_name
from ..design.spec import DesignProblem
from . import quantities as qty
from .context import NumericContext

__all__ = ["ConstraintCheck", "Verification", "verify", "constraint_checks", "objective_terms",
           "objective_scales", "weighted_objective", "chassis_coupling_name", "CHASSIS_COUPLING_UNITS"]


@dataclass(frozen=True)
class ConstraintCheck:
    """One row of the constraint table.

    Attributes
    ----------
    name : str
    kind : str
    value, lower, upper : float
        In ``unit`` (engineer's units: Hz, %, mm, deg, or "-").
    unit : str
    margin : float
        ``min(value − lower, upper − value)`` in ``unit``; negative when violated; NaN when the
        quantity could not be evaluated (e.g. no mode carries the label).
    satisfied : bool
        ``margin ≥ −feasibility_tolerance × scale``.
    scale : float
        In ``unit``: what the tolerance and a violation are relative to (the largest finite
        non-zero bound, else the quantity's own magnitude, see the module docstring).
    constraint : str
        Title of the ``[[optimize.constraints]]`` entry the row belongs to: its ``name``, else
        ``"constraint #i"`` (1-based); empty for the variable bounds.
    """

    name: str
    kind: str
    value: float
    lower: float
    upper: float
    unit: str
    margin: float
    satisfied: bool
    scale: float = 1.0
    constraint: str = ""

    @property
    def title(self) -> str:
        """The row as messages name it: ``"constraint #3: static z under weight"``; a named
        constraint's rows already start with its name (``"sag: static z under weight"``)."""
        if not self.constraint or self.name.startswith(f"{self.constraint}: "):
            return self.name
        return f"{self.constraint}: {self.name}"


@dataclass(frozen=True)
class Verification:
    """The verifier's verdict on one design.

    Attributes
    ----------
    feasible : bool
        Every constraint satisfied (within the stated tolerance).
    checks : tuple of ConstraintCheck
    objective : float
        Weighted objective (normalised by the baseline terms when the settings say so).
    terms : dict
        Raw value of each objective kind, SI (see :data:`~mountopt.design.spec.OBJECTIVE_KINDS`).
    analysis : Analysis
        Modal and TRA analysis of the design.
    idle : dict
        Chassis response, transmitted force and coupling order at idle (when available).
    x : ndarray
        The design vector, SI.
    """

    feasible: bool
    checks: tuple
    objective: float
    terms: dict
    analysis: Analysis
    idle: dict = field(default_factory=dict)
    x: np.ndarray | None = None

    @property
    def violated(self) -> tuple:
        """The checks that failed."""
        return tuple(c for c in self.checks if not c.satisfied)

    def table(self) -> str:
        """The constraint table in markdown."""
        lines = ["| constraint | value | lower | upper | unit | margin | ok |",
                 "|---|---:|---:|---:|---|---:|:---:|"]
        for c in self.checks:
            lines.append(f"| {c.name} | {_fmt(c.value)} | {_fmt(c.lower)} | {_fmt(c.upper)} | "
                         f"{c.unit} | {_fmt(c.margin)} | {'yes' if c.satisfied else '**NO**'} |")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "feasible": self.feasible,
            "objective": self.objective,
            "terms": {k: float(v) for k, v in self.terms.items()},
            "constraints": [
                {"name": c.name, "kind": c.kind, "value": c.value, "lower": c.lower,
                 "upper": c.upper, "unit": c.unit, "margin": c.margin, "satisfied": c.satisfied}
                for c in self.checks
            ],
            "idle": {k: (v if not isinstance(v, float) or math.isfinite(v) else None)
                     for k, v in self.idle.items()},
        }


def _fmt(value: float) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    if math.isinf(value):
        return "∞" if value > 0 else "−∞"
    return f"{value:.6g}"


def _check(name, kind, value, lower, upper, unit, tolerance, zero_scale=1.0,
           constraint: str = "") -> ConstraintCheck:
    """One check; ``zero_scale`` [unit] is the scale when every finite bound is 0."""
    value = float(value)
    bounds = [abs(b) for b in (lower, upper) if math.isfinite(b) and b != 0.0]
    scale = max(bounds) if bounds else float(zero_scale)
    if math.isnan(value):
        return ConstraintCheck(name, kind, value, lower, upper, unit, math.nan, False, scale,
                               constraint)
    margin = min(value - lower, upper - value)
    return ConstraintCheck(name, kind, value, lower, upper, unit, margin,
                           margin >= -tolerance * scale, scale, constraint)


def _bound_check(variable, value, tolerance) -> ConstraintCheck:
    unit, scale = variable.unit
    return _check(f"{variable.name} within bounds", "bounds", value / scale,
                  variable.lower / scale, variable.upper / scale, unit, tolerance)


def constraint_checks(problem: DesignProblem, context: NumericContext) -> list:
    """Every row of every constraint, by its registered kind, at ``context`` (a
    :class:`~mountopt.verify.context.NumericContext`); a list of :class:`ConstraintCheck`."""
    tol = problem.settings.feasibility_tolerance
    return [_check(row.label, kind.kind, row.value, row.lower, row.upper, row.unit, tol,
                   zero_scale=row.zero_scale, constraint=constraint_title(c, i))
            for i, c in enumerate(problem.constraints) for kind in (kind_of(c),)
            for row in kind.rows(c, context)]


def objective_terms(problem: DesignProblem, x, analysis: Analysis | None = None) -> dict:
    """Raw value (SI) of each objective term of ``problem``, at design ``x``."""
    vehicle = problem.space.vehicle(x)
    analysis = analysis or analyze(vehicle)
    context = NumericContext(problem, np.asarray(x), vehicle, analysis)
    return {objective_kind(o).key(o): objective_kind(o).value(o, context)
            for o in problem.objectives}


def _term_key(objective) -> str:
    return objective_kind(objective).key(objective)


def objective_scales(problem: DesignProblem) -> dict:
    """Divisor of each objective term: its baseline value when normalising (1 if that is 0)."""
    keys = [_term_key(o) for o in problem.objectives]
    if not problem.settings.normalize:
        return {k: 1.0 for k in keys}
    baseline = objective_terms(problem, problem.space.baseline)
    return {k: (abs(baseline[k]) if baseline[k] != 0.0 else 1.0) for k in keys}


def weighted_objective(problem: DesignProblem, terms: dict, scales: dict) -> float:
    """``Σ w_k f_k / s_k`` over the objective terms."""
    return float(sum(o.weight * terms[_term_key(o)] / scales[_term_key(o)]
                     for o in problem.objectives))


def verify(problem: DesignProblem, x, scales: dict | None = None,
           order_tolerance: float = 0.01) -> Verification:
    """Re-evaluate design ``x`` of ``problem`` numerically.

    Parameters
    ----------
    problem : DesignProblem
    x : (n,) array
        Design vector, SI (``problem.space``).
    scales : dict, optional
        Objective divisors (:func:`objective_scales`); computed when omitted.
    order_tolerance : float [-]
        Relative tolerance of the coupling order reported at idle (the paper's 1 %).

    Returns
    -------
    Verification
    """
    x = np.asarray(x, dtype=float)
    vehicle = problem.space.vehicle(x)
    analysis = analyze(vehicle)
    checks = [_bound_check(v, value, problem.settings.feasibility_tolerance)
              for v, value in zip(problem.space.variables, x)]
    checks += constraint_checks(problem, NumericContext(problem, x, vehicle, analysis))
    terms = objective_terms(problem, x, analysis)
    scales = scales or objective_scales(problem)
    idle = {}
    if problem.idle is not None and vehicle.has_chassis:
        f, torque = problem.idle.frequency_hz, problem.idle.torque_N_m
        order = qty.coupling_order(vehicle, analysis.matrices, f, torque, order_tolerance)
        idle = {
            "frequency_hz": f,
            "torque_N_m": torque,
            "chassis_response_m_s2": qty.chassis_response(vehicle, analysis.matrices, f, torque),
            "transmitted_force_N": qty.transmitted_force(vehicle, analysis.matrices, f, torque),
            "coupling_order_powerplant": order["powerplant"],
            "coupling_order_chassis": order["chassis"],
            "coupling_order_tolerance": order_tolerance,
        }
    return Verification(
        feasible=all(c.satisfied for c in checks),
        checks=tuple(checks),
        objective=weighted_objective(problem, terms, scales),
        terms=terms,
        analysis=analysis,
        idle=idle,
        x=x,
    )
