"""The analysis entry point: modes of the three systems and the TRA of a vehicle.

:func:`analyze` is re-exported as :func:`mountopt.analyze` (``mountopt/api.py``); the verifier,
the optimisers, identification and the reports call it here, in the analysis layer
(``docs/architecture.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..model.bodies import Vehicle
from ..model.systems import VehicleMatrices, vehicle_matrices
from .modal import ModalResult, modal_analysis
from .tra import TRAResult, tra_analysis

__all__ = ["Analysis", "analyze", "analyze_vehicle"]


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

    @property
    def decoupling(self):
        """eTRA, TRA–eTRA misalignment, elastic centre, coincident modes
        (:class:`~mountopt.analysis.decoupling.DecouplingResult`, ``docs/decoupling.md``)."""
        from .decoupling import decoupling_analysis

        m = self.matrices
        return decoupling_analysis(m.K_e, m.M_e, self.vehicle.powerplant.cg,
                                   self.vehicle.conventions.torque_axis, self.tra, self.grounded)

    def to_dict(self) -> dict:
        """The stable JSON document of ``docs/json-output.md``."""
        from .document import analysis_document

        return analysis_document(self)


def analyze(problem, operating_point: str | None = None) -> Analysis:
    """Modal analysis of the three systems and the TRA of the powerplant.

    Parameters
    ----------
    problem : Problem or Vehicle
        A loaded problem file (:func:`mountopt.load_problem`; anything with a ``vehicle``) or a
        vehicle built in Python.
    operating_point : str, optional
        With rate curves (``docs/loads.md``): the load case whose equilibrium gives the dynamic
        rates (default ``[loads] modes_at``, ``"curb"``). Linear mounts are always analysed at
        their own rates (the argument is then ignored).

    Returns
    -------
    Analysis
    """
    vehicle = problem if isinstance(problem, Vehicle) else problem.vehicle
    from ..loads.operating import is_nonlinear

    if not is_nonlinear(vehicle):
        return analyze_vehicle(vehicle)
    from ..loads.operating import vehicle_at_case
    from ..loads.settings import default_settings, read_load_settings

    settings = default_settings() if isinstance(problem, Vehicle) else read_load_settings(problem)
    name = operating_point or settings.modes_at
    at, _ = vehicle_at_case(vehicle, settings.case_or_error(name))
    return analyze_vehicle(at, name)


def analyze_vehicle(vehicle: Vehicle, operating_point: str | None = None) -> Analysis:
    """The analysis of a vehicle at its mounts' ``stiffness`` as they stand (no load case).

    Parameters
    ----------
    vehicle : Vehicle
    operating_point : str, optional
        Recorded in the result: the case these stiffnesses were taken at.
    """
    matrices = vehicle_matrices(vehicle)
    names = vehicle.conventions  # labels per system: modal.system_mode_labels
    grounded = modal_analysis(matrices.system("grounded"), names)
    blocked = coupled = None
    if vehicle.has_chassis:
        blocked = modal_analysis(matrices.system("blocked_chassis"), names)
        coupled = modal_analysis(matrices.system("coupled"), names)
    tra = tra_analysis(matrices.K_e, matrices.M_e, vehicle.conventions.torque_axis, grounded)
    return Analysis(vehicle, matrices, grounded, blocked, coupled, tra, operating_point)
