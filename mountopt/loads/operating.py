"""The vehicle at an operating point: each mount's dynamic rates at a load case's equilibrium.

The modal, energy and TRA analysis of a vehicle with rate curves is that of its linearisation
at the equilibrium of a load case (the curb case by default): every tabulated axis takes the
dynamic rate ``dynamic_to_static × f'(δ)`` there. A linear axis keeps its rate bit for bit, so a
vehicle with linear mounts only gives today's analysis exactly.
"""

from __future__ import annotations

import dataclasses

from ..errors import ModelError
from .equilibrium import Equilibrium, solve_case

__all__ = ["is_nonlinear", "operating_vehicle", "vehicle_at_case"]


def is_nonlinear(vehicle) -> bool:
    """True when some mount axis has a tabulated curve (its rates depend on the load)."""
    return any(m.characteristic is not None and not m.characteristic.is_linear
               for m in vehicle.mounts)


def operating_vehicle(vehicle, equilibrium: Equilibrium):
    """The vehicle whose mount stiffnesses are the dynamic rates at ``equilibrium``.

    Parameters
    ----------
    vehicle : Vehicle
    equilibrium : Equilibrium
        Of this vehicle (:func:`mountopt.loads.equilibrium.solve_case`).

    Returns
    -------
    Vehicle
        The linearisation: same geometry, ``Mount.stiffness`` = dynamic rates at the operating
        point (linear axes unchanged, bit for bit), and no characteristics (its rates no longer
        follow a curve; solve load cases on the vehicle itself).
    """
    mounts = [dataclasses.replace(m, stiffness=state.dynamic_rate, characteristic=None)
              for m, state in zip(vehicle.mounts, equilibrium.mounts, strict=True)]
    return vehicle.with_mounts(mounts)


def vehicle_at_case(vehicle, case):
    """Solve ``case`` and return ``(operating vehicle, equilibrium)``.

    Raises
    ------
    ModelError
        When the case has no equilibrium (the reason names the mount and axis).
    """
    equilibrium = solve_case(vehicle, case)
    if not equilibrium.ok:
        raise ModelError(f"load case '{case.name}' (modes at its equilibrium): "
                         f"{equilibrium.failure}")
    return operating_vehicle(vehicle, equilibrium), equilibrium
