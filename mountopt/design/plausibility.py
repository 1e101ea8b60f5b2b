"""Plausibility warnings of a whole problem: its vehicle's and its ``[optimize]`` entries'.

The vehicle's slips (stiffnesses in N/m, positions in metres, angles in radians) are judged in
:mod:`mountopt.io.plausibility`; each constraint entry is judged by its own kind (the
``plausibility`` facet of :mod:`mountopt.design.kinds`), so no module outside the kind names it.
Thresholds and reasons: ``docs/problem-format.md`` (Plausibility warnings).
"""

from __future__ import annotations

from ..io.plausibility import PlausibilityWarning, raw_entries, strict_check, vehicle_warnings
from .kinds import CONSTRAINT_KINDS

__all__ = ["plausibility_warnings", "check_plausibility"]


def plausibility_warnings(problem) -> list[PlausibilityWarning]:
    """Every plausibility warning of a loaded problem (empty for a plausible one).

    Parameters
    ----------
    problem : Problem
        A problem read by :func:`~mountopt.io.problem_file.load_problem`. The extension sections
        are read raw and need not be valid (their own readers report what is invalid).

    Returns
    -------
    list of PlausibilityWarning
        The vehicle's first, then each constraint entry's in file order.
    """
    found = vehicle_warnings(problem)
    for i, entry in enumerate(raw_entries(problem, "optimize", "constraints")):
        kind = entry.get("kind")
        if isinstance(kind, str) and kind in CONSTRAINT_KINDS:
            for key, received, message in CONSTRAINT_KINDS[kind].plausibility(
                    problem, entry, f"optimize.constraints[{i}]"):
                found.append(PlausibilityWarning(problem.source, key, received, message))
    return found


def check_plausibility(problem, strict: bool = False) -> list[PlausibilityWarning]:
    """The warnings of ``problem``; with ``strict``, raise the first as an error.

    Raises
    ------
    mountopt.io.plausibility.PlausibilityError
        With ``strict``, when there is any warning (it says how many more there are).
    """
    return strict_check(plausibility_warnings(problem), strict)
