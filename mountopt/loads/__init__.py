"""Static load cases on the mounts' rate curves (``docs/loads.md``).

* :mod:`.cases`: load cases (inertial g-loads with gravity, drive torque, point loads) and the
  presets; :func:`generalized_load` reduces a case to G;
* :mod:`.settings`: the ``[loads]`` and ``[[load_cases]]`` sections;
* :mod:`.equilibrium`: Newton's method with a line search on the six dofs, the mounts' states;
* :mod:`.operating`: the vehicle linearised at an equilibrium (modes at the operating point);
* :mod:`.tables`: the engineer's table as text, CSV, markdown and JSON.

NumPy only; the rate curves themselves are :mod:`mountopt.model.curves`.
"""

from .cases import PRESETS, Drivetrain, LoadCase, PointLoad, generalized_load, preset_case
from .equilibrium import (
    Equilibrium,
    MountState,
    characteristic_of,
    mount_states,
    restoring_force,
    solve_case,
    solve_cases,
    solve_equilibrium,
    tangent_stiffness,
)
from .operating import is_nonlinear, operating_vehicle, vehicle_at_case
from .settings import LoadSettings, read_load_settings

__all__ = [
    "PRESETS", "Drivetrain", "LoadCase", "PointLoad", "generalized_load", "preset_case",
    "Equilibrium", "MountState", "characteristic_of", "mount_states", "restoring_force",
    "solve_case", "solve_cases", "solve_equilibrium", "tangent_stiffness", "is_nonlinear",
    "operating_vehicle", "vehicle_at_case", "LoadSettings", "read_load_settings",
]
