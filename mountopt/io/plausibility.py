"""Plausibility warnings: a valid problem file that looks like an engineer's slip.

These are not errors: every file warned about is a possible vehicle. Each warning catches a slip
that the ranges of :mod:`.ranges` cannot, because the slipped value is itself in range:

* stiffnesses entered in N/m under a ``_N_per_mm`` key (the grounded modes come out √1000 ≈ 32
  times too high: 165–562 Hz instead of 5–18 Hz);
* positions entered in metres under a ``_mm`` key (the mounts span a millimetre or so and the
  rotational modes come out near 0.006 Hz);
* angles entered in radians under ``euler_deg``;

Slips in an ``[[optimize.constraints]]`` entry (``min_percent = 0.85`` meant as 85 %, a mount
deflection limit on an axis with zero stiffness) are judged by the entry's own kind (the
``plausibility`` facet of :mod:`mountopt.design.kinds`); :mod:`mountopt.design.plausibility`
gathers both and is what the command line calls.

The thresholds and their reasons are documented in ``docs/problem-format.md`` (Plausibility
warnings). The command line prints each warning as one ``warning:`` line on stderr and records it
in its reports; ``--strict`` makes them errors (:class:`PlausibilityError`, exit status 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import ProblemFileError, _short_repr
from ..units import MM, N_PER_MM

__all__ = [
    "PlausibilityWarning",
    "PlausibilityError",
    "vehicle_warnings",
    "strict_check",
    "raw_entries",
    "HIGHEST_PLAUSIBLE_HZ",
    "SMALLEST_PLAUSIBLE_SPAN_MM",
    "RADIAN_LIMIT_DEG",
]

HIGHEST_PLAUSIBLE_HZ = 100.0
"""A grounded (rigid-body) mode above this [Hz] suggests stiffnesses in N/m. Mounts place these
six modes below the idle firing frequency (about 20–45 Hz for 3–6 cylinders at 750–900 rev/min);
the shipped layouts have them within 4–25 Hz. 100 Hz is 4× the highest, while an N/m slip
multiplies every frequency by √1000 ≈ 32."""

SMALLEST_PLAUSIBLE_SPAN_MM = 10.0
"""Mounts that all lie within this distance [mm] of each other suggest positions in metres. A
powerplant's mounts span 0.3–1.5 m; in metres that span reads 0.3–1.5 "mm"."""

RADIAN_LIMIT_DEG = 2.0 * math.pi
"""Euler angles all within ±2π "degrees", some of them not whole degrees, suggest radians."""

@dataclass(frozen=True)
class PlausibilityWarning:
    """One warning, worded like a :class:`~mountopt.errors.ProblemFileError`.

    Attributes
    ----------
    file, key : str
        The problem file and the key path.
    received : object
        The value found.
    message : str
        What looks wrong and what was probably meant.
    """

    file: str
    key: str
    received: object
    message: str

    def __str__(self) -> str:
        return f"{self.file}: key '{self.key}': got {_short_repr(self.received)}; {self.message}"

    def to_dict(self) -> dict:
        """JSON-ready: ``{"key", "message", "text"}``."""
        return {"key": self.key, "message": self.message, "text": str(self)}


class PlausibilityError(ProblemFileError):
    """A plausibility warning made an error by ``--strict``."""


def strict_check(found: list, strict: bool = False) -> list[PlausibilityWarning]:
    """``found`` unchanged; with ``strict``, raise the first warning as an error.

    Raises
    ------
    PlausibilityError
        With ``strict``, when there is any warning (it says how many more there are).
    """
    if strict and found:
        first = found[0]
        more = f" ({len(found) - 1} more warning{'s' * (len(found) > 2)})" if len(found) > 1 else ""
        raise PlausibilityError(first.file, first.key, first.received,
                                f"{first.message} (--strict: plausibility warnings are "
                                f"errors){more}")
    return found


def vehicle_warnings(problem) -> list[PlausibilityWarning]:
    """The plausibility warnings of a loaded problem's vehicle (units of stiffnesses, positions
    and angles); :func:`mountopt.design.plausibility.plausibility_warnings` adds those of the
    ``[optimize]`` entries.

    Parameters
    ----------
    problem : Problem
        A problem read by :func:`~mountopt.io.problem_file.load_problem`. The extension sections
        are read raw and need not be valid (their own readers report what is invalid).
    """
    checks = (_stiffness_units, _position_units, _angle_units)
    return [w for check in checks for w in check(problem)]


def _warning(problem, key, received, message) -> PlausibilityWarning:
    return PlausibilityWarning(problem.source, key, received, message)


def _grounded_hz(vehicle) -> np.ndarray:
    from ..lapack import eigh

    from ..model.systems import vehicle_matrices

    matrices = vehicle_matrices(vehicle)
    values = eigh(matrices.K_e, matrices.M_e, eigvals_only=True)
    return np.sqrt(np.clip(values, 0.0, None)) / (2.0 * math.pi)


def _stiffness_units(problem):
    hz = _grounded_hz(problem.vehicle)
    if hz[-1] <= HIGHEST_PLAUSIBLE_HZ:
        return []
    mounts = problem.vehicle.mounts
    i = int(np.argmax([np.max(m.stiffness) for m in mounts]))  # the stiffest mount, shown
    return [_warning(problem, f"mounts[{i}].stiffness_N_per_mm",
                     [float(f"{k / N_PER_MM:.6g}") for k in mounts[i].stiffness],
                     f"the grounded modes are {hz[0]:.3g}–{hz[-1]:.3g} Hz, and a mounted "
                     f"powerplant's rigid-body modes lie below {HIGHEST_PLAUSIBLE_HZ:g} Hz; were "
                     "the stiffnesses entered in N/m? stiffness_N_per_mm is in N/mm "
                     "(1 N/mm = 1000 N/m)")]


def _position_units(problem):
    mounts = problem.vehicle.mounts
    if len(mounts) < 2:
        return []
    points = np.array([m.position for m in mounts]) / MM
    span = float(max(np.linalg.norm(a - b) for a in points for b in points))
    if span >= SMALLEST_PLAUSIBLE_SPAN_MM:
        return []
    hz = _grounded_hz(problem.vehicle)
    return [_warning(problem, "mounts[0].position_mm", [float(f"{v:.6g}") for v in points[0]],
                     f"the mounts lie within {span:.3g} mm of each other (grounded modes from "
                     f"{hz[0]:.3g} Hz); were the positions entered in metres? position_mm is "
                     "in mm")]


def _angle_units(problem):
    from ..units import DEG

    angles = [(i, m.euler_angles / DEG) for i, m in enumerate(problem.vehicle.mounts)
              if m.euler_angles is not None]
    if not angles or max(float(np.max(np.abs(a))) for _, a in angles) > RADIAN_LIMIT_DEG:
        return []
    # Whole degrees up to the round trip deg → rad → deg (1e-9 deg).
    fractional = [(i, a) for i, a in angles if np.any(np.abs(a - np.round(a)) > 1e-9)]
    if not fractional:
        return []
    i, a = fractional[0]
    return [_warning(problem, f"mounts[{i}].euler_deg", [float(f"{v:.6g}") for v in a],
                     f"every euler_deg of the file is within ±{RADIAN_LIMIT_DEG:.4g} and some "
                     "are not whole degrees, as angles in radians would be; euler_deg is in "
                     "degrees (π/2 rad = 90 deg)")]


def raw_entries(problem, *path) -> list:
    """The tables at ``path`` of the raw extension sections (empty when absent or not tables)."""
    return _entries(problem, *path)


def _entries(problem, *path) -> list:
    """The tables at ``path`` of the raw extension sections (empty when absent or not tables)."""
    node = problem.sections
    for key in path:
        node = node.get(key) if isinstance(node, dict) else None
    return [e for e in node if isinstance(e, dict)] if isinstance(node, list) else []
