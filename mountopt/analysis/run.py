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
    """

    vehicle: Vehicle
    matrices: VehicleMatrices
    grounded: ModalResult
    blocked_chassis: ModalResult | None
    coupled: ModalResult | None
    tra: TRAResult

    @property
    def systems(self) -> dict:
        """The modal results present, by system name, in the order grounded, blocked, coupled."""
        found = {"grounded": self.grounded, "blocked_chassis": self.blocked_chassis,
                 "coupled": self.coupled}
        return {name: result for name, result in found.items() if result is not None}

    def to_dict(self) -> dict:
        """The stable JSON document of ``docs/json-output.md``."""
        from .document import analysis_document

        return analysis_document(self)


def analyze(problem) -> Analysis:
    """Modal analysis of the three systems and the TRA of the powerplant.

    Parameters
    ----------
    problem : Problem or Vehicle
        A loaded problem file (:func:`mountopt.load_problem`; anything with a ``vehicle``) or a
        vehicle built in Python.

    Returns
    -------
    Analysis
    """
    vehicle = problem if isinstance(problem, Vehicle) else problem.vehicle
    matrices = vehicle_matrices(vehicle)
    names = vehicle.conventions.mode_names
    grounded = modal_analysis(matrices.system("grounded"), names)
    blocked = coupled = None
    if vehicle.has_chassis:
        blocked = modal_analysis(matrices.system("blocked_chassis"), names)
        coupled = modal_analysis(matrices.system("coupled"), names)
    tra = tra_analysis(matrices.K_e, matrices.M_e, vehicle.conventions.torque_axis, grounded)
    return Analysis(vehicle, matrices, grounded, blocked, coupled, tra)
