"""The verifier's evaluation context: the quantities a kind's rows are written over, in NumPy.

Every constraint and objective kind (:mod:`mountopt.design.kinds`) writes its rows once over a
context; this one answers with numbers from the ordinary analysis (``scipy.linalg.eigh``) and
direct solves (:mod:`.quantities`). The NLP's context (:mod:`mountopt.nlp.formulation`) answers
the same questions with CasADi expressions.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.tra import tra_direction
from . import quantities as qty

__all__ = ["NumericContext"]


@dataclass(frozen=True)
class _Modes:
    """The modes of one system: numbers from the analysis."""

    result: object

    @property
    def count(self) -> int:
        return len(self.result.frequencies_hz)

    def frequency_hz(self, i: int) -> float:
        return self.result.frequencies_hz[i]

    def eigenvalue(self, i: int) -> float:  # only the NLP poses rows on λ
        return float(self.result.omegas[i] ** 2)

    eigenvalue_scale = 1.0


@dataclass(frozen=True)
class _Mode:
    """One selected mode; NaN values when no mode carries the label (or no such system)."""

    modal: object
    index: int | None

    @property
    def frequency_hz(self) -> float:
        return self.modal.frequencies_hz[self.index] if self.index is not None else math.nan

    @property
    def eigenvalue(self) -> float:
        return float(self.modal.omegas[self.index] ** 2) if self.index is not None else math.nan

    eigenvalue_scale = 1.0

    @property
    def dominant_share(self) -> float:
        return self.modal.dominant_energy_percent[self.index] if self.index is not None \
            else math.nan


class NumericContext:
    """The quantities of design ``x`` of ``problem``, from its vehicle and analysis.

    Parameters
    ----------
    problem : DesignProblem
    x : (n,) array [SI]
    vehicle : Vehicle
        ``problem.space.vehicle(x)``.
    analysis : Analysis
        The ordinary analysis of ``vehicle``.

    Attributes
    ----------
    vehicle : Vehicle
        The analysed vehicle: ``analysis.vehicle``, i.e. ``vehicle`` itself, or with rate curves
        its linearisation at the curb equilibrium (the stiffnesses of the modes, the idle
        response and the mount rows), as the NLP's symbolic assembly has it.
    design_vehicle : Vehicle
        ``vehicle`` as given, with its rate curves: the load cases are solved on it.
    """

    def __init__(self, problem, x, vehicle, analysis):
        self.problem, self.x, self.analysis = problem, x, analysis
        self.vehicle, self.design_vehicle = analysis.vehicle, vehicle
        self.matrices = analysis.matrices

    # --- modes ------------------------------------------------------------------------------
    def modes(self, system: str, ordered: bool = False) -> _Modes:
        """Every mode of a system, ascending (the analysis sorts them)."""
        return _Modes(self.analysis.systems[system])

    def mode(self, selector, name: str) -> _Mode:
        """A mode by label (the lowest carrying it) or by index."""
        modal = self.analysis.systems.get(selector.system)
        if modal is None:
            return _Mode(None, None)
        if selector.index is not None:
            return _Mode(modal, selector.index)
        if selector.label in modal.labels:
            return _Mode(modal, modal.labels.index(selector.label))
        return _Mode(modal, None)

    def dominant_shares(self, system: str) -> np.ndarray:
        """Dominant dof's kinetic-energy share of each mode [%]."""
        return self.analysis.systems[system].dominant_energy_percent

    # --- TRA (eq. 27) -----------------------------------------------------------------------
    def tra_residual(self) -> float:
        return self.analysis.tra.residual

    def tra_frequency_hz(self) -> float:
        return self.analysis.tra.rayleigh_frequency_hz

    def tra_direction(self) -> np.ndarray:
        return tra_direction(self.matrices.M_e, self.vehicle.conventions.torque_axis)

    # --- statics and mounts -----------------------------------------------------------------
    def static_deflection(self, load: str, torque_N_m: float) -> np.ndarray:
        return qty.static_deflection(self.matrices, qty.static_load(self.vehicle, load,
                                                                    torque_N_m))

    def mount_names(self) -> tuple:
        return tuple(m.name for m in self.vehicle.mounts)

    def mount_rotation(self, name: str) -> np.ndarray:
        return self.vehicle.mount(name).rotation

    def mount_position(self, name: str) -> np.ndarray:
        return self.vehicle.mount(name).position

    def mount_stiffness(self, name: str) -> np.ndarray:
        return self.vehicle.mount(name).stiffness

    def powerplant_cg(self) -> np.ndarray:
        return self.vehicle.powerplant.cg

    def hydraulic_parameters(self, name: str, axis: int) -> tuple:
        """The hydraulic model's parameters of a mount axis (``HYDRAULIC_PARAMETERS``, SI)."""
        return self.design_vehicle.mount(name).dynamic[axis].parameters

    # --- chassis ----------------------------------------------------------------------------
    def coupling_stiffness(self) -> np.ndarray:
        if not self.vehicle.has_chassis:
            raise ValueError("the chassis excitation K(ce) q_TRA needs a chassis; this vehicle "
                             "has none")
        return self.matrices.K_ec

    def excitation_scale(self) -> np.ndarray:
        return qty.chassis_excitation_scale(self.vehicle, self.matrices)

    def chassis_energy(self, f) -> float:
        return qty.chassis_energy(self.vehicle, self.matrices, f)

    def chassis_response(self, order) -> float:
        idle = self.problem.idle
        return qty.chassis_response(self.vehicle, self.matrices, idle.frequency_hz,
                                    idle.torque_N_m, order)

    def transmitted_force(self) -> float:
        idle = self.problem.idle
        return qty.transmitted_force(self.vehicle, self.matrices, idle.frequency_hz,
                                     idle.torque_N_m)

    # --- load cases on the rate curves (docs/loads.md) -------------------------------------------
    def load_case(self, case) -> "NumericLoadState":
        """The case's equilibrium by the verifier's own Newton solve (cached per case)."""
        from ..loads.equilibrium import solve_case

        cache = self.__dict__.setdefault("_load_cases", {})
        if case.name not in cache:
            cache[case.name] = NumericLoadState(self.design_vehicle,
                                                solve_case(self.design_vehicle, case))
        return cache[case.name]

    def largest_travel(self, case, mounts, axes) -> float:
        """``max |δ_a|`` over the mounts and axes [m] (NaN when the case failed)."""
        state = self.load_case(case)
        return float(max(abs(state.deflection(n)[a]) for n in mounts for a in axes))

    # --- design vector and reductions --------------------------------------------------------
    def design_step(self) -> np.ndarray:
        space = self.problem.space
        return (np.asarray(self.x) - space.baseline) / space.scale()

    @staticmethod
    def mean(values) -> float:
        return float(np.mean(values))

    @staticmethod
    def total(values):
        return values.sum()

    @staticmethod
    def scalar(value) -> float:
        return float(value)


class NumericLoadState:
    """A load case's equilibrium as the kinds see it; every value is NaN when the case failed
    (no equilibrium within the curves), so its rows fail the verifier, named."""

    def __init__(self, vehicle, equilibrium):
        from ..loads.equilibrium import characteristic_of

        self.equilibrium = equilibrium
        self.failure = equilibrium.failure
        self._laws = {m.name: characteristic_of(m) for m in vehicle.mounts}

    def _get(self, name: str, what: str) -> np.ndarray:
        value = getattr(self.equilibrium.mount(name), what)
        return value if self.failure is None else np.full(3, math.nan)

    def deflection(self, name: str) -> np.ndarray:
        return self._get(name, "deflection")

    def force(self, name: str) -> np.ndarray:
        return self._get(name, "force")

    def dynamic_rate(self, name: str) -> np.ndarray:
        return self._get(name, "dynamic_rate")

    def travel_limit(self, name: str) -> np.ndarray:
        return self._laws[name].travel_limit

    def force_limit(self, name: str) -> np.ndarray:
        return self._laws[name].force_limit
