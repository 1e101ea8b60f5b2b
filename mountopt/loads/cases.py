"""Static load cases on the powerplant: inertial g-loads, drive torque, loads at a point.

Sign convention (``docs/loads.md``): ``acceleration_g`` is the acceleration of the chassis (the
vehicle) in R, in units of standard gravity g0. In the chassis frame the powerplant feels the
d'Alembert force ``−m g0 a`` at its centre of gravity, plus its weight ``−m g0 Z`` unless
``gravity = false``. A 3 g bump is therefore ``a = (0, 0, 2)``: with the weight, 3 m g0 downwards.
A drive torque ``T`` is the moment the mounts must react, ``T`` about the torque axis
(``conventions.torque_axis``, right-handed); from the engine, ``T = T_e × i_gear × i_final × η``,
which assumes the final drive is in the powerplant (a transaxle); for a longitudinal powerplant
driving a separate axle use ``final_drive_ratio = 1`` (``docs/loads.md``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..errors import ProblemFileError
from ..units import G0

__all__ = ["G0", "PointLoad", "LoadCase", "Drivetrain", "PRESETS", "preset_case", "generalized_load"]

@dataclass(frozen=True)
class PointLoad:
    """A force and a moment applied to the powerplant at a point.

    Parameters
    ----------
    point : (3,) array [m]
        Where the force acts, in R.
    force : (3,) array [N]
    moment : (3,) array [N·m]
        A couple (the same about any point).
    """

    point: np.ndarray
    force: np.ndarray = field(default_factory=lambda: np.zeros(3))
    moment: np.ndarray = field(default_factory=lambda: np.zeros(3))


@dataclass(frozen=True)
class LoadCase:
    """One static load case.

    Parameters
    ----------
    name : str
    acceleration_g : (3,) array [g0]
        Chassis acceleration along X, Y, Z of R (the d'Alembert force on the powerplant is
        ``−m g0 a``).
    gravity : bool
        Add the weight ``−m g0 Z``.
    drive_torque : float [N·m]
        Moment reacted by the mounts about the torque axis.
    point_loads : tuple of PointLoad
    description : str
        One line, in reports.
    """

    name: str
    acceleration_g: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: bool = True
    drive_torque: float = 0.0
    point_loads: tuple = ()
    description: str = ""


@dataclass(frozen=True)
class Drivetrain:
    """What the full-load presets need (``[loads.drivetrain]``).

    Parameters
    ----------
    engine_torque : float [N·m]
        Peak engine torque.
    first_gear_ratio, reverse_gear_ratio, final_drive_ratio : float [-]
        Ratios, all > 0 (reverse's sign is the preset's).
    efficiency : float [-]
        Driveline efficiency, in (0, 1].
    """

    engine_torque: float
    first_gear_ratio: float
    reverse_gear_ratio: float
    final_drive_ratio: float
    efficiency: float = 1.0

    def drive_torque(self, gear: str) -> float:
        """``T_e × i_gear × i_final × η`` [N·m]; negative in reverse."""
        ratio = {"first": self.first_gear_ratio, "reverse": -self.reverse_gear_ratio}[gear]
        return self.engine_torque * ratio * self.final_drive_ratio * self.efficiency


# name → (acceleration_g, drivetrain gear or None, description). Numbers stated in docs/loads.md.
PRESETS = {
    "curb": ((0.0, 0.0, 0.0), None, "weight only (1 g down)"),
    "bump_3g": ((0.0, 0.0, 2.0), None, "3 g vertical: chassis +2 g along Z, with the weight"),
    "braking_1g": ((-1.0, 0.0, 0.0), None, "1 g braking: chassis −1 g along X, with the weight"),
    "cornering_plus_y_1g": ((0.0, 1.0, 0.0), None,
                            "1 g cornering: chassis +1 g along Y, with the weight"),
    "cornering_minus_y_1g": ((0.0, -1.0, 0.0), None,
                             "1 g cornering: chassis −1 g along Y, with the weight"),
    "full_load_first": ((0.0, 0.0, 0.0), "first",
                        "peak engine torque in first gear, with the weight"),
    "full_load_reverse": ((0.0, 0.0, 0.0), "reverse",
                          "peak engine torque in reverse, with the weight"),
}
"""The preset load cases (``docs/loads.md`` states every number)."""


def preset_case(name: str, drivetrain: Drivetrain | None = None, source: str = "<dict>",
                key: str = "load_cases") -> LoadCase:
    """The preset called ``name``.

    Parameters
    ----------
    name : str
        One of :data:`PRESETS`.
    drivetrain : Drivetrain or None
        Needed by the full-load presets.
    source, key : str
        File and key for the error message.
    """
    if name not in PRESETS:
        import difflib

        close = difflib.get_close_matches(name, list(PRESETS), n=1, cutoff=0.6)
        hint = f" (did you mean '{close[0]}'?)" if close else ""
        raise ProblemFileError(source, key, name, f"expected a preset of {list(PRESETS)}{hint}")
    acceleration, gear, description = PRESETS[name]
    torque = 0.0
    if gear is not None:
        if drivetrain is None:
            raise ProblemFileError(source, key, name,
                                   "this preset needs [loads.drivetrain] (engine_torque_N_m, "
                                   "first_gear_ratio, reverse_gear_ratio, final_drive_ratio, "
                                   "efficiency)")
        torque = drivetrain.drive_torque(gear)
    return LoadCase(name=name, acceleration_g=np.array(acceleration), drive_torque=torque,
                    description=description)


def generalized_load(vehicle, case: LoadCase) -> np.ndarray:
    """The load of a case on the powerplant, reduced to its centre of gravity G.

    Parameters
    ----------
    vehicle : Vehicle
    case : LoadCase

    Returns
    -------
    (6,) array
        Force along X, Y, Z [N] and moment about G about X, Y, Z [N·m]: the generalized force
        dual to ``q(e) = (u, θ)``, since a point's displacement is ``u + θ × r`` (eq. 5) and
        ``F · (θ × r) = θ · (r × F)``.
    """
    m = vehicle.powerplant.mass
    G = vehicle.powerplant.cg
    acceleration = np.asarray(case.acceleration_g, dtype=float)
    if case.gravity:
        acceleration = acceleration + np.array([0.0, 0.0, 1.0])
    force = -m * G0 * acceleration
    moment = case.drive_torque * vehicle.conventions.torque_axis
    for load in case.point_loads:
        force = force + load.force
        moment = moment + np.cross(load.point - G, load.force) + load.moment
    return np.concatenate([force, moment])
