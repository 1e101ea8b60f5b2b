"""mountopt: powerplant mounting-system design for automotive NVH.

The public API, in the order of a design loop:

* :func:`load_problem` reads a TOML problem file (``docs/problem-format.md``);
* :func:`analyze` computes the modes of the grounded powerplant, the blocked chassis and the
  coupled 12-dof vehicle, their kinetic-energy distribution, and the torque roll axis.

The model objects (:class:`Vehicle`, :class:`Mount`, …) are immutable and SI throughout.
"""

from .api import Analysis, analyze
from .errors import MountoptError, ProblemFileError
from .io.problem_file import Problem, load_problem, parse_problem
from .model.bodies import Chassis, Conventions, Mount, RigidBody, Suspension, Vehicle
from .solve_api import design_problem, solve
from ._version import __version__

__all__ = [
    "Analysis",
    "Chassis",
    "Conventions",
    "Mount",
    "MountoptError",
    "Problem",
    "ProblemFileError",
    "RigidBody",
    "Suspension",
    "Vehicle",
    "analyze",
    "design_problem",
    "load_problem",
    "parse_problem",
    "solve",
    "__version__",
]
