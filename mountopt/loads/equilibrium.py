"""Static equilibrium of the powerplant on its mounts, by Newton's method with a line search.

The powerplant's six dofs ``q = (u, θ)`` at G are small, as in the rest of the model, so a mount's
local deflection is linear in q: ``δ_i = Π_i T_i(e) q`` (eqs. 5–7 with the chassis held). Each
axis exerts ``f_a(δ_a)`` (:mod:`mountopt.model.curves`), and the mounts' restoring force on the
powerplant is ``R(q) = Σ_i T_iᵀ Π_iᵀ f_i``. Equilibrium is ``R(q) = F`` for the generalized load
F of the case (:func:`mountopt.loads.cases.generalized_load`).

``R`` is the gradient of the potential ``U(q) = Σ_i Σ_a E_a(δ_a)`` with ``E_a' = f_a``; with
strictly increasing laws every ``E_a`` is strictly convex, so ``U(q) − Fᵀq`` has one minimiser
whenever the tangent stiffness ``K_t(q) = Σ_i T_iᵀ Π_iᵀ diag(f_a'(δ_a)) Π_i T_i`` is
positive definite (the same support condition as the linear K(e)). Newton's direction
``K_t⁻¹ (F − R)`` is then a descent direction of that merit function, and the Armijo line search
on it makes the iteration converge from rest (q = 0) for any monotone curves.

Failures are reported by name (:attr:`Equilibrium.failure`), never silently: an operating point
beyond a curve's table (the curve's straight-line continuation is only Newton's, not the mount's),
no convergence within the iteration limit, or a singular tangent stiffness.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..model.curves import AXES, AxisLaw, MountCharacteristic, piece_polynomial
from ..model.kinematics import transfer_matrix
from ..units import MM
from .cases import LoadCase, generalized_load

__all__ = [
    "TOLERANCE",
    "MAX_ITERATIONS",
    "MountState",
    "Equilibrium",
    "characteristic_of",
    "mount_states",
    "restoring_force",
    "tangent_stiffness",
    "solve_equilibrium",
    "solve_case",
    "solve_cases",
]

TOLERANCE = 1e-12
"""Converged when ``‖F − R(q)‖∞`` is at most this times the force scale (see :func:`solve_equilibrium`)."""

MAX_ITERATIONS = 100
"""Newton iterations before the solve is reported as not converged."""

_ARMIJO = 1e-4
_SMALLEST_STEP = 2.0**-40


def characteristic_of(mount) -> MountCharacteristic:
    """The mount's characteristic, following its ``stiffness``; linear at it when it has none.

    ``Mount.stiffness`` is what the optimiser's rate variables change. A linear axis takes its
    rate from it (with the characteristic's dynamic-to-static factor and preload offset); a
    tabulated axis is scaled by ``stiffness / table_rate``, so that a rate variable on it scales
    the whole curve, as a harder rubber does (scale 1 for the file's own curve, exactly).
    """
    found = mount.characteristic
    if found is None:
        return MountCharacteristic.linear(mount.stiffness)
    axes = []
    for law, k in zip(found.axes, mount.stiffness):
        if law.is_linear:
            axes.append(law if law.dynamic_rate == k else
                        AxisLaw.linear(k, law.dynamic_to_static, law.preload_offset))
        else:
            axes.append(law.scaled(float(k) / law.table_rate))
    if all(a is b for a, b in zip(axes, found.axes)):
        return found
    return dataclasses.replace(found, axes=tuple(axes))


@dataclass(frozen=True)
class MountState:
    """One mount at an equilibrium, per local axis u, v, w.

    Attributes
    ----------
    name : str
    deflection : (3,) array [m]
        Local deflection δ (along the rows of Π).
    force : (3,) array [N]
        Force the mount exerts against δ, ``f(δ)``.
    rate : (3,) array [N/m]
        Static tangent rate ``f'(δ)``.
    dynamic_rate : (3,) array [N/m]
        ``dynamic_to_static × f'(δ)`` (a linear axis: its rate).
    travel_margin : (3,) array [m]
        ``travel_limit − |δ|`` (inf without a limit; negative when exceeded).
    force_margin : (3,) array [N]
        ``force_limit − |f|``.
    beyond_table : tuple of str
        Axes whose δ lies outside their curve's table.
    """

    name: str
    deflection: np.ndarray
    force: np.ndarray
    rate: np.ndarray
    dynamic_rate: np.ndarray
    travel_margin: np.ndarray
    force_margin: np.ndarray
    beyond_table: tuple = ()


@dataclass(frozen=True)
class Equilibrium:
    """The static equilibrium of one load case.

    Attributes
    ----------
    case : LoadCase
    load : (6,) array [N, N·m]
        Generalized load at G.
    displacement : (6,) array [m, rad]
        q = (u_x, u_y, u_z, θ_x, θ_y, θ_z) of G.
    mounts : tuple of MountState
    residual : float [-]
        ``‖F − R(q)‖∞`` over the force scale.
    iterations : int
        Newton iterations taken.
    converged : bool
        The residual reached :data:`TOLERANCE`.
    failure : str or None
        Why the case failed (None when it did not): names the mount and axis.
    """

    case: LoadCase
    load: np.ndarray
    displacement: np.ndarray
    mounts: tuple
    residual: float
    iterations: int
    converged: bool
    failure: str | None = None

    @property
    def ok(self) -> bool:
        """Converged, within every curve's table."""
        return self.failure is None

    def mount(self, name: str) -> MountState:
        """The state of mount ``name``."""
        for state in self.mounts:
            if state.name == name:
                return state
        raise KeyError(f"no mount named {name!r}")


class _Laws:
    """Every axis of every mount, stacked: ``δ = L q`` and the laws evaluated all at once.

    ``L`` stacks ``Π_i T_i(e)`` (3 rows per mount); the pieces of the axis laws
    (:attr:`mountopt.model.curves.AxisLaw.pieces`) are padded to a common length so that one
    vectorised lookup serves all axes (the NumPy counterpart of :func:`mountopt.model.backend.
    lookup`, with the same piece polynomial).
    """

    def __init__(self, vehicle):
        G = vehicle.powerplant.cg
        self.vehicle = vehicle
        self.sets = [characteristic_of(m) for m in vehicle.mounts]
        self.L = np.vstack([m.rotation @ transfer_matrix(m.position - G) for m in vehicle.mounts])
        laws = [law for law_set in self.sets for law in law_set.axes]
        self.offset = np.array([law.preload_offset for law in laws])
        width = max(law.breaks.size for law in laws)
        self.breaks = np.full((len(laws), width), np.inf)
        self.pieces = np.zeros((6, len(laws), width + 1))
        for i, law in enumerate(laws):
            n = law.breaks.size
            self.breaks[i, :n] = law.breaks
            for c, column in enumerate(law.pieces):
                self.pieces[c, i, :n + 1] = column
                self.pieces[c, i, n + 1:] = column[-1]
        self.rows = np.arange(len(laws))

    def evaluate(self, q):
        """Local deflections, forces, rates and energies of every axis at q."""
        delta = self.L @ q
        z = delta + self.offset
        index = np.sum(self.breaks <= z[:, None], axis=1)
        origin, a, b, c, d, e = self.pieces[:, self.rows, index]
        s = z - origin
        return (delta, piece_polynomial("force", s, a, b, c, d, e),
                piece_polynomial("rate", s, a, b, c, d, e),
                piece_polynomial("energy", s, a, b, c, d, e))


def mount_states(vehicle, displacement, laws: _Laws | None = None) -> tuple:
    """Every mount's deflection, force, rates and margins for a powerplant displacement q.

    Parameters
    ----------
    vehicle : Vehicle
    displacement : (6,) array [m, rad]
    laws : optional
        The vehicle's stacked laws, when already built.
    """
    laws = laws if laws is not None else _Laws(vehicle)
    delta, force, rate, _ = laws.evaluate(np.asarray(displacement, dtype=float))
    states = []
    for i, (mount, law_set) in enumerate(zip(vehicle.mounts, laws.sets)):
        part = slice(3 * i, 3 * i + 3)
        d, f = delta[part], force[part]
        dynamic = np.array([mount.stiffness[a] if law.is_linear
                            else float(law.dynamic_to_static * rate[3 * i + a])
                            for a, law in enumerate(law_set.axes)])
        outside = tuple(AXES[a] for a, law in enumerate(law_set.axes)
                        if not law.table_range[0] <= d[a] <= law.table_range[1])
        states.append(MountState(
            name=mount.name, deflection=d, force=f, rate=rate[part], dynamic_rate=dynamic,
            travel_margin=law_set.travel_limit - np.abs(d),
            force_margin=law_set.force_limit - np.abs(f), beyond_table=outside))
    return tuple(states)


def restoring_force(vehicle, displacement) -> np.ndarray:
    """``R(q) = Σ_i T_iᵀ Π_iᵀ f_i(Π_i T_i q)`` [N, N·m]: the mounts' force on the powerplant."""
    laws = _Laws(vehicle)
    _, force, _, _ = laws.evaluate(np.asarray(displacement, dtype=float))
    return laws.L.T @ force


def tangent_stiffness(vehicle, displacement) -> np.ndarray:
    """``K_t(q) = ∂R/∂q = Σ_i (Π_i T_i)ᵀ diag(f'(δ_i)) Π_i T_i`` [N/m, N/rad, N·m/rad].

    The block K(e) of eq. (10) with the static tangent rates: for linear mounts with
    ``dynamic_to_static = 1`` it is K(e) itself.
    """
    laws = _Laws(vehicle)
    _, _, rate, _ = laws.evaluate(np.asarray(displacement, dtype=float))
    return laws.L.T @ (rate[:, None] * laws.L)


def solve_equilibrium(vehicle, load, case: LoadCase | None = None,
                      tolerance: float = TOLERANCE,
                      max_iterations: int = MAX_ITERATIONS, laws: _Laws | None = None
                      ) -> Equilibrium:
    """Solve ``R(q) = F`` from rest by Newton's method with an Armijo line search.

    The merit function is the potential ``U(q) − Fᵀq``, whose gradient is ``R(q) − F``; the
    residual is measured against the force scale ``max(‖F‖∞, max_i ‖(Π_i T_i)ᵀ f_i‖∞)``.

    Parameters
    ----------
    vehicle : Vehicle
    load : (6,) array [N, N·m]
        Generalized load at G.
    case : LoadCase, optional
        Carried into the result (a nameless case when omitted).
    tolerance : float
        Relative residual at which the solve stops (:data:`TOLERANCE`).
    max_iterations : int
    laws : optional
        The vehicle's stacked laws, when already built (:func:`solve_cases`).

    Returns
    -------
    Equilibrium
        Always returned; ``failure`` says why when the case failed.
    """
    F = np.asarray(load, dtype=float)
    case = case if case is not None else LoadCase(name="load")
    laws = laws if laws is not None else _Laws(vehicle)
    L = laws.L
    q = np.zeros(6)
    _, force, rate, energy = laws.evaluate(q)
    failure = None
    iterations = 0
    while True:
        terms = L.T * force  # column i: axis i's contribution to R
        residual_vector = F - terms.sum(axis=1)
        scale = max(float(np.max(np.abs(F))), float(np.max(np.abs(terms))))
        residual = float(np.max(np.abs(residual_vector))) / (scale if scale > 0.0 else 1.0)
        if residual <= tolerance:
            break
        if iterations >= max_iterations:
            failure = (f"no equilibrium within {max_iterations} Newton iterations "
                       f"(relative residual {residual:.2e})")
            break
        K = L.T @ (rate[:, None] * L)
        try:
            step = np.linalg.solve(K, residual_vector)
        except np.linalg.LinAlgError:
            step = None
        if step is None or not np.all(np.isfinite(step)):
            failure = "the tangent stiffness is singular: the mounts cannot hold the powerplant"
            break
        merit = float(energy.sum() - F @ q)
        magnitude = float(np.abs(energy).sum() + abs(F @ q))
        slope = -float(residual_vector @ step)  # directional derivative of the merit, < 0
        alpha = 1.0
        while alpha >= _SMALLEST_STEP:
            trial_q = q + alpha * step
            trial = laws.evaluate(trial_q)
            # Round-off allowance: near the solution the merit changes by less than its own
            # rounding, and the full Newton step is right.
            if (float(trial[3].sum() - F @ trial_q)
                    <= merit + _ARMIJO * alpha * slope + 1e-14 * magnitude):
                break
            alpha *= 0.5
        if alpha < _SMALLEST_STEP:
            failure = f"the line search stalled (relative residual {residual:.2e})"
            break
        q = trial_q
        _, force, rate, energy = trial
        iterations += 1
    states = mount_states(vehicle, q, laws)
    if failure is None:
        failure = _beyond_table(vehicle, states)
    return Equilibrium(case=case, load=F, displacement=q, mounts=states, residual=residual,
                       iterations=iterations, converged=residual <= tolerance, failure=failure)


def _beyond_table(vehicle, states) -> str | None:
    for mount, state in zip(vehicle.mounts, states):
        for axis in state.beyond_table:
            a = AXES.index(axis)
            low, high = characteristic_of(mount).axes[a].table_range
            return (f"load beyond the curve of mount '{mount.name}' axis {axis}: the "
                    f"equilibrium needs δ = {state.deflection[a] / MM:.3g} mm, the curve covers "
                    f"{low / MM:.3g} to {high / MM:.3g} mm (extend the curve or its snubber)")
    return None


def solve_case(vehicle, case: LoadCase, **options) -> Equilibrium:
    """The equilibrium of one load case (see :func:`solve_equilibrium`)."""
    return solve_equilibrium(vehicle, generalized_load(vehicle, case), case, **options)


def solve_cases(vehicle, cases, **options) -> tuple:
    """The equilibria of several load cases, in order (each from rest)."""
    laws = _Laws(vehicle)
    return tuple(solve_equilibrium(vehicle, generalized_load(vehicle, case), case, laws=laws,
                                   **options) for case in cases)
