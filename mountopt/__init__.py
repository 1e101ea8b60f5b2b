"""mountopt: powerplant mounting-system design for automotive NVH.

The public API, in the order of a design loop:

* :func:`load_problem` reads a TOML problem file (``docs/problem-format.md``);
* :func:`analyze` computes the modes of the grounded powerplant, the blocked chassis and the
  coupled 12-dof vehicle, their kinetic-energy distribution, and the torque roll axis.

The model objects (:class:`Vehicle`, :class:`Mount`, …) are immutable and SI throughout.

The names below are imported on first use (PEP 562), so that ``import mountopt`` — and the
``mountopt`` command — does not pay for NumPy, SciPy, CasADi or cvxpy before a command needs
them (docs/performance.md).
"""

from __future__ import annotations

import importlib

from ._version import __version__

_EXPORTS = {
    "Analysis": ".api",
    "analyze": ".api",
    "MountoptError": ".errors",
    "ProblemFileError": ".errors",
    "Problem": ".io.problem_file",
    "load_problem": ".io.problem_file",
    "parse_problem": ".io.problem_file",
    "Chassis": ".model.bodies",
    "Conventions": ".model.bodies",
    "Mount": ".model.bodies",
    "RigidBody": ".model.bodies",
    "Suspension": ".model.bodies",
    "Vehicle": ".model.bodies",
    "design_problem": ".solve_api",
    "solve": ".solve_api",
}
"""Public name → the module that defines it."""

__all__ = sorted(_EXPORTS) + ["__version__"]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'mountopt' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__():
    return sorted(set(globals()) | set(_EXPORTS))
