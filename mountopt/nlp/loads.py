"""Load cases in the layout NLP: equilibrium states as variables, equilibrium as equations.

For each load case the constraints or objectives use, six variables q (the powerplant's
displacement at G) with the six equations ``(R(q; x) − F) / |F| = 0`` (``R`` of
:func:`mountopt.loads.expressions.restoring_terms`, the mounts' forces on the rate curves,
symbolic in the design's positions, angles and rates). Their derivatives are CasADi's, exact: the
curves are piecewise cubics (``if_else`` pieces), so IPOPT sees the true first and second
derivatives. Each start begins on the equilibrium: q is the verifier's Newton solution at the
start design. Rows (without a physical value: not part of the constraint table) keep every
tabulated axis inside its table, the rule the verifier's Newton solve applies.

With rate curves, the modes of the NLP are those at the curb equilibrium, as in the analysis:
:func:`curb_stiffness` gives the dynamic rates ``dynamic_to_static × f'(δ_curb)`` as the mounts'
stiffness fields of the symbolic assembly.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..loads.cases import generalized_load, preset_case
from ..loads.equilibrium import solve_case
from ..loads.expressions import restoring_terms
from ..loads.operating import is_nonlinear
from ..model.curves import AXES

__all__ = ["SymbolicLoadState", "load_state", "curb_stiffness", "mount_terms", "largest_travel"]


@dataclass(frozen=True)
class SymbolicLoadState:
    """A load case's equilibrium in the NLP (the verifier's is :class:`~mountopt.verify.context.
    NumericLoadState`): CasADi expressions with the same accessors."""

    case: object
    displacement: object
    states: dict
    travel_limits: dict
    force_limits: dict

    def deflection(self, name: str):
        """Local deflection (u, v, w) of mount ``name`` [m]."""
        return self.states[name][0]

    def force(self, name: str):
        """Local forces [N]."""
        return ca.vertcat(*[s.force for s in self.states[name][1]])

    def dynamic_rate(self, name: str):
        """Dynamic rates at the equilibrium [N/m]."""
        return ca.vertcat(*[s.dynamic_rate for s in self.states[name][1]])

    def travel_limit(self, name: str) -> np.ndarray:
        """The mount's travel limits [m] (inf: none)."""
        return self.travel_limits[name]

    def force_limit(self, name: str) -> np.ndarray:
        """The mount's force limits [N] (inf: none)."""
        return self.force_limits[name]


def mount_terms(formulation):
    """Per mount: (name, characteristic, Π, position, G, stiffness) of the symbolic assembly."""
    sym, vehicle = formulation.sym, formulation.vehicle
    return [(m.name, m.characteristic, sym.mount(m.name).rotation, sym.mount(m.name).position,
             sym.cg_e, sym.mount(m.name).stiffness) for m in vehicle.mounts]


def load_state(formulation, case, mount_terms=None) -> SymbolicLoadState:
    """The equilibrium block of ``case`` (variables, equations, table-range rows).

    Parameters
    ----------
    formulation : the NLP's symbolic context (``nlp/formulation.py``)
    case : LoadCase
    mount_terms : optional
        The mounts' symbolic terms (default: those of ``formulation.sym``).
    """
    b, space, vehicle = formulation.b, formulation.space, formulation.vehicle
    F = generalized_load(vehicle, case)
    baseline = solve_case(space.vehicle(space.baseline), case).displacement

    def initial(context):
        return solve_case(space.vehicle(context.x), case).displacement

    size = np.maximum(np.abs(baseline), np.array([1e-3] * 3 + [1e-3] * 3))
    q = b.variable(f"equilibrium {case.name}", 6, initial, size)
    states, R = restoring_terms(mount_terms or formulation.load_terms, q)
    norm = float(np.linalg.norm(F)) or 1.0
    b.equation(f"equilibrium under load case {case.name}", (R - ca.DM(F)) / norm)
    travel, force = {}, {}
    for m in vehicle.mounts:
        laws = m.characteristic
        travel[m.name] = np.full(3, np.inf) if laws is None else laws.travel_limit
        force[m.name] = np.full(3, np.inf) if laws is None else laws.force_limit
        if laws is None:
            continue
        for a, law in enumerate(laws.axes):
            if law.is_linear:
                continue
            low, high = law.table_range
            half, middle = 0.5 * (high - low), 0.5 * (high + low)
            b.inequality(f"mount {m.name} {AXES[a]} within its curve under {case.name}",
                         "load_case_curve", (states[m.name][0][a] - middle) / half, -1.0, 1.0)
    return SymbolicLoadState(case, q, states, travel, force)


def curb_stiffness(formulation) -> dict:
    """Stiffness fields at the curb equilibrium for a vehicle with rate curves (else ``{}``).

    Returns
    -------
    dict
        ``mounts[NAME].stiffness`` → the dynamic rates (3, CasADi) at the curb equilibrium, for
        every mount with a tabulated axis; the symbolic assembly takes them as the mounts'
        stiffness, so the NLP's modes and TRA are those of the analysis at curb.
    """
    vehicle = formulation.vehicle
    if not is_nonlinear(vehicle):
        return {}
    curb = formulation.load_case(preset_case("curb"))
    return {f"mounts[{m.name}].stiffness": curb.dynamic_rate(m.name) for m in vehicle.mounts
            if m.characteristic is not None and not m.characteristic.is_linear}


def largest_travel(formulation, state: SymbolicLoadState, mounts, axes):
    """A variable t ≥ 0 with ``−t ≤ δ_a ≤ t`` for every listed mount and axis; returns t [m].

    Minimising t minimises ``max |δ_a|`` exactly (epigraph form, smooth rows). Its start is the
    verifier's maximum at the start design.
    """
    b, space, case = formulation.b, formulation.space, state.case

    def largest(x):
        found = solve_case(space.vehicle(x), case)
        return max(abs(found.mount(n).deflection[a]) for n in mounts for a in axes)

    size = max(largest(space.baseline), 1e-4)
    t = b.variable(f"largest travel under {case.name}", 1, lambda c: [largest(c.x)], size,
                   0.0, np.inf)
    for n in mounts:
        delta = state.deflection(n)
        for a in axes:
            b.inequality(f"mount {n} {AXES[a]} travel bound under {case.name}",
                         "load_travel", ca.vertcat(delta[a] - t, -delta[a] - t) / size,
                         -np.inf, 0.0)
    return t
