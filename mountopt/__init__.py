"""mountopt: powerplant mounting-system design for automotive NVH.

The public API, in the order of a design loop:

* :func:`load_problem` reads a TOML problem file (``docs/problem-format.md``);
* :func:`analyze` computes the modes of the grounded powerplant, the blocked chassis and the
  coupled 12-dof vehicle, their kinetic-energy distribution, and the torque roll axis;
* :func:`analyze_loads` solves the static load cases on the mounts' rate curves
  (``docs/loads.md``).

The model objects (:class:`Vehicle`, :class:`Mount`, …) are immutable and SI throughout.
"""

from importlib import import_module as _import_module

from ._version import __version__

# The public names are imported on first use (PEP 562), so that ``import mountopt.cli`` costs
# almost nothing: the command line handles SIGINT from its first line on (no traceback from an
# interrupted ``import numpy``), and ``mountopt --help`` stays fast.
_EXPORTS = {
    "Analysis": ".api", "analyze": ".api",
    "MountoptError": ".errors", "ProblemFileError": ".errors",
    "Problem": ".io.problem_file", "load_problem": ".io.problem_file",
    "parse_problem": ".io.problem_file",
    "Chassis": ".model.bodies", "Conventions": ".model.bodies", "Mount": ".model.bodies",
    "RigidBody": ".model.bodies", "Suspension": ".model.bodies", "Vehicle": ".model.bodies",
    "design_problem": ".solve_api", "solve": ".solve_api", "pareto_front": ".solve_api",
    "LoadsAnalysis": ".loads_api", "analyze_loads": ".loads_api",
}


def __getattr__(name: str):
    if name in _EXPORTS:
        value = getattr(_import_module(_EXPORTS[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))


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
    "pareto_front",
    "solve",
    "__version__",
]
