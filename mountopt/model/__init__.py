"""The mechanical model: bodies, mounts, kinematics and matrix assembly (eqs. 1–13)."""

from .bodies import Chassis, Conventions, Mount, RigidBody, Suspension, Vehicle
from .systems import MechanicalSystem, VehicleMatrices, vehicle_matrices

__all__ = [
    "Chassis",
    "Conventions",
    "Mount",
    "RigidBody",
    "Suspension",
    "Vehicle",
    "MechanicalSystem",
    "VehicleMatrices",
    "vehicle_matrices",
]
