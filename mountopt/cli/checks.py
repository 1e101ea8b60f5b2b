"""Checks every subcommand makes before it computes anything.

* :func:`plausibility`: the plausibility warnings of a loaded problem (one ``warning:`` line each
  on stderr; errors with ``--strict``), returned for the reports;
* :func:`output_folder` / :func:`output_file`: an output that could not be written, or a folder
  mountopt did not write, is refused now, not after a long solve.
"""

from __future__ import annotations

import sys
from pathlib import Path

__all__ = ["plausibility", "output_folder", "output_file", "count_flags", "MAX_STARTS"]

MAX_STARTS = 1000
"""Most starts a command accepts (``--starts``, ``starts`` of ``[optimize]`` and ``[identify]``)."""


def count_flags(args) -> None:
    """Check ``--starts`` (1 … :data:`MAX_STARTS`) and ``--seed`` (≥ 0) as a file's keys are."""
    from ..io.validate import FileReader

    reader = FileReader("command line")
    if getattr(args, "starts", None) is not None:
        reader.integer(args.starts, "--starts", minimum=1, maximum=MAX_STARTS)
    if getattr(args, "seed", None) is not None:
        reader.integer(args.seed, "--seed", minimum=0)


def plausibility(problem, args, command: str) -> list[dict]:
    """Print the warnings of ``problem``; raise the first with ``args.strict``.

    Returns
    -------
    list of dict
        The warnings, JSON-ready (:meth:`~mountopt.io.plausibility.PlausibilityWarning.to_dict`).
    """
    from ..io.plausibility import raw_entries

    strict = bool(getattr(args, "strict", False))
    if raw_entries(problem, "optimize", "constraints"):
        from ..design.plausibility import check_plausibility  # the kinds judge their entries

        found = check_plausibility(problem, strict=strict)
    else:
        # No constraint entry for a kind to judge: the vehicle's warnings are all of them, and
        # the design package (every kind module, 0.07 s) need not be imported.
        from ..io.plausibility import strict_check, vehicle_warnings

        found = strict_check(vehicle_warnings(problem), strict)
    for warning in found:
        print(f"mountopt {command}: warning: {warning}", file=sys.stderr)
    return [w.to_dict() for w in found]


def output_folder(folder) -> Path:
    """Refuse ``folder`` unless mountopt may write it (absent, empty or marked) and can."""
    from ..io.atomic import check_replaceable_folder, check_writable

    check_replaceable_folder(folder)
    return check_writable(folder, folder=True)


def output_file(path, flag: str = "output") -> Path | None:
    """Refuse a file output that could not be written (``None`` and ``"-"`` pass).

    Parameters
    ----------
    path : str or Path or None
    flag : str
        The option that named it (``"--json"``), which the one-line error names with what is
        allowed.
    """
    from ..io.atomic import check_writable

    if path is None or str(path) == "-":
        return None
    try:
        return check_writable(path)
    except OSError as exc:
        raise OSError(exc.errno, f"{flag}: {exc.strerror}; {flag} takes the path of a file in a "
                      "folder that can be written", exc.filename) from None
