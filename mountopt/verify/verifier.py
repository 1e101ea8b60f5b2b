"""The NumPy verifier: every solution is re-evaluated here before it is called feasible.

It takes a design vector, builds the numeric vehicle, runs the ordinary analysis
(:func:`mountopt.analyze`: ``scipy.linalg.eigh``) and direct solves, and checks every constraint
of the :class:`~mountopt.design.spec.DesignProblem` with its margin. It imports neither CasADi
nor cvxpy, so it shares no formulation with the NLP or the SDP.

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
from ..conventions import DOF_KEYS
from ..design.spec import (
    ChassisCouplingLimit,
    DesignProblem,
    EnergyDecoupling,
    FrequencyBand,
    ModeSelector,
    ModeSeparation,
    MountDeflectionLimit,
    StaticDeflectionLimit,
    TRAFrequencyBand,
    TRAResidualLimit,
)
from ..units import DEG, MM, N_PER_MM
from . import quantities as qty

__all__ = ["ConstraintCheck", "Verification", "verify", "objective_terms", "objective_scales",
           "weighted_objective", "chassis_coupling_name", "CHASSIS_COUPLING_UNITS"]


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


def _check(name, kind, value, lower, upper, unit, tolerance, zero_scale=1.0) -> ConstraintCheck:
    """One check; ``zero_scale`` [unit] is the scale when every finite bound is 0."""
    value = float(value)
    bounds = [abs(b) for b in (lower, upper) if math.isfinite(b) and b != 0.0]
    scale = max(bounds) if bounds else float(zero_scale)
    if math.isnan(value):
        return ConstraintCheck(name, kind, value, lower, upper, unit, math.nan, False, scale)
    margin = min(value - lower, upper - value)
    return ConstraintCheck(name, kind, value, lower, upper, unit, margin,
                           margin >= -tolerance * scale, scale)


_DISPLAY_UNITS = {"position": ("mm", MM), "euler": ("deg", DEG), "stiffness": ("N/mm", N_PER_MM)}


def _bound_check(variable, value, tolerance) -> ConstraintCheck:
    unit, scale = _DISPLAY_UNITS[variable.field.rsplit(".", 1)[1]]
    return _check(f"{variable.name} within bounds", "bounds", value / scale,
                  variable.lower / scale, variable.upper / scale, unit, tolerance)


def _select(analysis: Analysis, selector: ModeSelector):
    modal = analysis.systems.get(selector.system)
    if modal is None:
        return None, None
    if selector.index is not None:
        return modal, selector.index
    if selector.label in modal.labels:
        return modal, modal.labels.index(selector.label)
    return modal, None


def _constraint_checks(problem: DesignProblem, vehicle, analysis: Analysis) -> list:
    tol = problem.settings.feasibility_tolerance
    checks = []
    for c in problem.constraints:
        if isinstance(c, FrequencyBand):
            if c.mode is None:
                modal = analysis.systems[c.system]
                for i, f in enumerate(modal.frequencies_hz):
                    checks.append(_check(f"{c.system} mode #{i + 1} in band", "frequency_band",
                                         f, c.min_hz, c.max_hz, "Hz", tol))
            else:
                modal, i = _select(analysis, c.mode)
                value = modal.frequencies_hz[i] if i is not None else math.nan
                checks.append(_check(f"{c.mode} in band", "frequency_band", value,
                                     c.min_hz, c.max_hz, "Hz", tol))
        elif isinstance(c, ModeSeparation):
            f = analysis.systems[c.system].frequencies_hz
            for i in range(len(f) - 1):
                checks.append(_check(f"{c.system} modes #{i + 1}-#{i + 2} separation",
                                     "mode_separation", f[i + 1] - f[i], c.min_hz, math.inf,
                                     "Hz", tol))
        elif isinstance(c, EnergyDecoupling):
            modal, i = _select(analysis, c.mode)
            value = modal.dominant_energy_percent[i] if i is not None else math.nan
            # No upper bound: with products of inertia a dof's share can exceed 100 % (the
            # cross terms of other dofs are negative; see analysis/modal.py).
            checks.append(_check(f"{c.mode} energy share", "energy_decoupling", value,
                                 c.min_percent, math.inf, "%", tol))
        elif isinstance(c, TRAResidualLimit):
            checks.append(_check("TRA residual (eq. 27)", "tra_residual", analysis.tra.residual,
                                 -math.inf, c.max_residual, "-", tol))
        elif isinstance(c, TRAFrequencyBand):
            checks.append(_check("TRA frequency", "tra_frequency",
                                 analysis.tra.rayleigh_frequency_hz, c.min_hz, c.max_hz, "Hz", tol))
        elif isinstance(c, StaticDeflectionLimit):
            load = qty.static_load(vehicle, c.load, c.torque_N_m)
            deflection = qty.static_deflection(analysis.matrices, load)
            for i, (dof, limit) in enumerate(zip(DOF_KEYS, c.limits)):
                if math.isfinite(limit):
                    unit, scale = ("mm", MM) if i < 3 else ("deg", DEG)
                    checks.append(_check(f"static {dof} under {c.load}", "static_deflection",
                                         deflection[i] / scale, -limit / scale, limit / scale,
                                         unit, tol))
        elif isinstance(c, MountDeflectionLimit):
            load = qty.static_load(vehicle, c.load, c.torque_N_m)
            deflection = qty.static_deflection(analysis.matrices, load)
            per_mount = qty.mount_deflections(vehicle, deflection)
            for name in c.mounts or tuple(per_mount):
                for axis, value, limit in zip("uvw", per_mount[name], c.limits):
                    if math.isfinite(limit):
                        checks.append(_check(f"mount {name} {axis} under {c.load}",
                                             "mount_deflection", value / MM, -limit / MM,
                                             limit / MM, "mm", tol))
        elif isinstance(c, ChassisCouplingLimit):
            checks += _chassis_coupling_checks(c, vehicle, analysis.matrices, tol)
        else:  # pragma: no cover - the parser only builds the classes above
            raise TypeError(f"unknown constraint {c!r}")
    return checks


CHASSIS_COUPLING_UNITS = ("N/rad",) * 3 + ("N·m/rad",) * 3
"""Units of the components of ``f = K(ce) q_TRA`` (forces, then moments, per rad of TRA)."""


def chassis_coupling_name(dof: int) -> str:
    """The verifier's (and the NLP's) name of component ``dof`` of ``f = K(ce) q_TRA``."""
    return f"chassis coupling {DOF_KEYS[dof]} per TRA rad (K(ce) q_TRA)"


def _chassis_coupling_checks(c: ChassisCouplingLimit, vehicle, matrices, tol) -> list:
    """``|f_r| ≤ limit_r`` for each finite limit (eq. 36); SI is already N/rad and N·m/rad."""
    f = qty.chassis_excitation(vehicle, matrices)
    scale = qty.chassis_excitation_scale(vehicle, matrices)
    return [_check(chassis_coupling_name(r), "chassis_coupling", f[r], -limit, limit,
                   CHASSIS_COUPLING_UNITS[r], tol, zero_scale=scale[r])
            for r, limit in enumerate(c.limits) if math.isfinite(limit)]


def objective_terms(problem: DesignProblem, x, analysis: Analysis | None = None) -> dict:
    """Raw value (SI) of each objective kind used by ``problem``, at design ``x``."""
    vehicle = problem.space.vehicle(x)
    analysis = analysis or analyze(vehicle)
    matrices = analysis.matrices
    terms = {}
    for objective in problem.objectives:
        kind = objective.kind
        if kind == "chassis_response":
            key = kind if objective.order is None else f"{kind}_order_{objective.order}"
            terms[key] = qty.chassis_response(vehicle, matrices, problem.idle.frequency_hz,
                                              problem.idle.torque_N_m, objective.order)
        elif kind == "transmitted_force":
            terms[kind] = qty.transmitted_force(vehicle, matrices, problem.idle.frequency_hz,
                                                problem.idle.torque_N_m)
        elif kind == "tra_residual":
            terms[kind] = analysis.tra.residual
        elif kind == "energy_decoupling":
            terms[kind] = float(np.mean(1.0 - analysis.grounded.dominant_energy_percent / 100.0))
        elif kind == "baseline_distance":
            step = (np.asarray(x) - problem.space.baseline) / problem.space.scale()
            terms[kind] = float(step @ step)
        elif kind == "total_stiffness":
            terms[kind] = float(sum(m.stiffness.sum() for m in vehicle.mounts))
        elif kind == "chassis_coupling":
            terms[kind] = qty.chassis_coupling(vehicle, matrices)
    return terms


def _term_key(objective) -> str:
    if objective.kind == "chassis_response" and objective.order is not None:
        return f"chassis_response_order_{objective.order}"
    return objective.kind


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
    checks += _constraint_checks(problem, vehicle, analysis)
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
