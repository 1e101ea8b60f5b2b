"""Numerical analysis of a vehicle: modes, energy, labels and the torque roll axis."""

from .modal import ModalResult, energy_distribution, modal_analysis, mode_labels
from .tra import TRAResult, tra_analysis, tra_direction, tra_rayleigh_omega, tra_residual

__all__ = [
    "ModalResult",
    "TRAResult",
    "energy_distribution",
    "modal_analysis",
    "mode_labels",
    "tra_analysis",
    "tra_direction",
    "tra_rayleigh_omega",
    "tra_residual",
]
