"""mountopt: powerplant mounting-system design for automotive NVH.

The public API, in the order of a design loop:

* :func:`load_problem` reads a TOML problem file (``docs/problem-format.md``);
* :func:`analyze` computes the modes of the grounded powerplant, the blocked chassis and the
  coupled 12-dof vehicle, their kinetic-energy distribution, and the torque roll axis;
* :func:`analyze_loads` solves the static load cases on the mounts' rate curves
  (``docs/loads.md``).

The model objects (:class:`Vehicle`, :class:`Mount`, …) are immutable and SI throughout.
"""

from .api import Analysis, analyze
from .errors import MountoptError, ProblemFileError
from .io.problem_file import Problem, load_problem, parse_problem
from .loads_api import LoadsAnalysis, analyze_loads
from .model.bodies import Chassis, Conventions, Mount, RigidBody, Suspension, Vehicle
from .solve_api import design_problem, solve

__version__ = "0.1.0"

__all__ = [
    "Analysis",
    "Chassis",
    "Conventions",
    "LoadsAnalysis",
    "Mount",
    "MountoptError",
    "Problem",
    "ProblemFileError",
    "RigidBody",
    "Suspension",
    "Vehicle",
    "analyze",
    "analyze_loads",
    "design_problem",
    "load_problem",
    "parse_problem",
    "solve",
    "__version__",
]
