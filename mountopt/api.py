"""The public API: load a problem, analyse it, inspect the result.

Example
-------
>>> import mountopt
>>> problem = mountopt.load_problem("problems/paper-6cyl.toml")
>>> result = mountopt.analyze(problem)
>>> [round(f, 2) for f in result.grounded.frequencies_hz]
[4.53, 5.32, 7.74, 9.09, 9.52, 12.84]
>>> result.tra.residual < 1.0
True
"""

from __future__ import annotations

from dataclasses import dataclass

from .analysis.modal import ModalResult, modal_analysis
from .analysis.tra import TRAResult, tra_analysis
from .io.problem_file import Problem
from .model.bodies import Vehicle
from .model.systems import VehicleMatrices, vehicle_matrices

__all__ = ["Analysis", "analyze"]


@dataclass(frozen=True)
class Analysis:
    """Modal and TRA analysis of a vehicle.

    Attributes
    ----------
    vehicle : Vehicle
    matrices : VehicleMatrices
        All blocks of eq. (10).
    grounded : ModalResult
        The powerplant on its mounts, chassis held fixed (6 dof).
    blocked_chassis : ModalResult or None
        The chassis on mounts and suspensions, powerplant held fixed (None without a chassis).
    coupled : ModalResult or None
        Powerplant and chassis together (12 dof; None without a chassis).
    tra : TRAResult
        Torque roll axis of the grounded powerplant (eqs. 26–27).
    operating_point : str or None
        The load case at whose equilibrium the mounts' dynamic rates were taken (mounts with
        rate curves, ``docs/loads.md``); None for linear mounts, whose rates are the file's.
    """

    vehicle: Vehicle
    matrices: VehicleMatrices
    grounded: ModalResult
    blocked_chassis: ModalResult | None
    coupled: ModalResult | None
    tra: TRAResult
    operating_point: str | None = None

    @property
    def systems(self) -> dict:
        """The modal results present, by system name, in the order grounded, blocked, coupled."""
        found = {"grounded": self.grounded, "blocked_chassis": self.blocked_chassis,
                 "coupled": self.coupled}
        return {name: result for name, result in found.items() if result is not None}

    def to_dict(self) -> dict:
        """The stable JSON document of ``docs/json-output.md``."""
        from .report.json_document import analysis_document

        return analysis_document(self)


def analyze(problem: Problem | Vehicle, operating_point: str | None = None) -> Analysis:
    """Modal analysis of the three systems and the TRA of the powerplant.

    Parameters
    ----------
    problem : Problem or Vehicle
        A loaded problem file (:func:`mountopt.load_problem`) or a vehicle built in Python.
    operating_point : str, optional
        With rate curves (``docs/loads.md``): the load case whose equilibrium gives the dynamic
        rates (default ``[loads] modes_at``, ``"curb"``). Ignored for linear mounts, whose
        analysis is always at the file's rates.

    Returns
    -------
    Analysis
    """
    vehicle = problem.vehicle if isinstance(problem, Problem) else problem
    from .loads.operating import is_nonlinear

    if is_nonlinear(vehicle):
        from .loads.operating import vehicle_at_case
        from .loads.settings import default_settings, read_load_settings

        settings = (read_load_settings(problem) if isinstance(problem, Problem)
                    else default_settings())
        name = operating_point or settings.modes_at
        vehicle, _ = vehicle_at_case(vehicle, settings.case_or_error(name))
        return _analyze_vehicle(vehicle, name)
    return _analyze_vehicle(vehicle, None)


def _analyze_vehicle(vehicle: Vehicle, operating_point: str | None) -> Analysis:
    matrices = vehicle_matrices(vehicle)
    names = vehicle.conventions.mode_names
    grounded = modal_analysis(matrices.system("grounded"), names)
    blocked = coupled = None
    if vehicle.has_chassis:
        blocked = modal_analysis(matrices.system("blocked_chassis"), names)
        coupled = modal_analysis(matrices.system("coupled"), names)
    tra = tra_analysis(matrices.K_e, matrices.M_e, vehicle.conventions.torque_axis, grounded)
    return Analysis(vehicle, matrices, grounded, blocked, coupled, tra, operating_point)
