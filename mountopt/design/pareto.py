"""Read ``[optimize.pareto]``: which objective terms a Pareto front trades off, and how finely.

The keys are documented in ``docs/pareto.md``. The terms are entries of
``[[optimize.objectives]]``, named by their key (``"chassis_response"``,
``"load_travel[full_load_first]"``, as the verifier's ``terms`` name them) or by their 1-based
position in that list; their weights are ignored by the front.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from ..io.problem_file import Problem
from ..io.validate import MISSING, FileReader
from .kinds import objective_kind
from .spec import DesignProblem

__all__ = ["ParetoSettings", "pareto_settings", "DEFAULT_POINTS", "DEFAULT_ADAPTIVE_POINTS",
           "METHODS", "PREDICT_MAX", "COUNT_RANGES", "ROBUST_REFUSED", "checked_overrides"]

METHODS = ("grid", "adaptive")
"""How the ε limits are placed: a uniform grid swept in warm-started chains, or one at a time
where the front is predicted to gain the most hypervolume (docs/pareto.md)."""

DEFAULT_POINTS = {2: 9, 3: 5}
"""``method = "grid"``: ε values per constrained term when ``points`` is not given: 9 points
for two terms, a 5 × 5 grid for three."""

PREDICT_MAX = 100
"""Largest ``predict``: designs predicted per front optimum (each one verifier call)."""

DEFAULT_ADAPTIVE_POINTS = 20
"""``method = "adaptive"``: ε-problems solved at most when ``points`` is not given."""

COUNT_RANGES = {"points": (2, 50), "interpolate": (0, 20), "predict": (0, PREDICT_MAX)}
"""The integers each count of ``[optimize.pareto]`` allows, ``(lowest, highest)``: in the file,
on the command line (``--points``, ``--interpolate``, ``--predict``) and as
:func:`mountopt.pareto_front`'s keywords."""


ROBUST_REFUSED = ("no [optimize] robust with a Pareto front: the sweep poses and verifies "
                  "the constraints at the nominal design only; remove it for a nominal front, "
                  "or solve the robust design with mountopt solve (docs/pareto.md)")
"""Why a robust design has no Pareto front (yet): its optima would be called verified while
no scenario of the tolerance box was posed or checked."""


def checked_overrides(source: str, flags: bool = False, **changes) -> dict:
    """``changes`` (``method``, ``points``, ``interpolate``, ``predict``; None: not given),
    each checked as its file key is.

    Parameters
    ----------
    source : str
        What the values come from, for the message (``"command line"``, ``"pareto_front"``).
    flags : bool
        Name them ``--points`` … (the command line) instead of ``points`` ….

    Raises
    ------
    ProblemFileError
        One line naming the source, the key, the value and what is allowed.
    """
    reader = FileReader(source)
    for name, value in changes.items():
        if value is None:
            continue
        key = f"--{name}" if flags else name
        if name == "method":
            if value not in METHODS:
                raise reader.error(key, value, f"expected one of {list(METHODS)}")
        else:
            low, high = COUNT_RANGES[name]
            reader.integer(value, key, minimum=low, maximum=high)
    return changes


@dataclass(frozen=True)
class ParetoSettings:
    """The front to compute.

    Attributes
    ----------
    objectives : tuple of int
        0-based indices into ``DesignProblem.objectives``, 2 or 3 of them; the first is
        minimised, the others become ε-constraints.
    points : int
        ``method = "grid"``: ε values per constrained term (a line of ``points`` for two terms,
        a ``points × points`` grid for three). ``method = "adaptive"``: the largest number of
        ε-problems solved, each placed where the front gains the most hypervolume.
    method : {"grid", "adaptive"}
        How the ε limits are placed (docs/pareto.md).
    interpolate : int
        Designs verified on each edge between neighbouring front points after the sweep
        (:mod:`mountopt.pareto.interpolate`); 0: none.
    predict : int
        Designs predicted along the tangent of each ε-optimum on the front after the sweep,
        each verified (:mod:`mountopt.pareto.tangent`); 0: none.
    """

    objectives: tuple
    points: int
    method: str = "grid"
    interpolate: int = 0
    predict: int = 0

    def overridden(self, **changes) -> "ParetoSettings":
        """These settings with every given, non-None field replaced (``--method``,
        ``--points``, ``--interpolate`` and ``--predict`` of the command line and the
        benchmark)."""
        return dataclasses.replace(self, **{k: v for k, v in changes.items() if v is not None})

    def terms(self, design: DesignProblem) -> tuple:
        """The :class:`~mountopt.design.spec.Objective` of each traded-off term, in order."""
        return tuple(design.objectives[i] for i in self.objectives)


def pareto_settings(problem: Problem, design: DesignProblem) -> ParetoSettings:
    """The ``[optimize.pareto]`` table of a problem file (already read into ``design``).

    Raises
    ------
    ProblemFileError
        No such table, or a bad key: one line naming file, key, value and what is allowed.
    """
    reader = problem.reader()
    key = "optimize.pareto"
    section = problem.sections.get("optimize", {})
    if "pareto" not in section:
        raise reader.error(key, MISSING, "an [optimize.pareto] table is needed for a Pareto "
                                         "front (docs/pareto.md)")
    if design.robust is not None:
        raise reader.error("optimize.robust", section.get("robust"), ROBUST_REFUSED)
    table = reader.table(section["pareto"], key, ("objectives", "points", "method", "interpolate",
                                                     "predict"),
                         required=("objectives",))
    names = [objective_kind(o).key(o) for o in design.objectives]
    raw = table["objectives"]
    if not isinstance(raw, list) or len(raw) not in (2, 3):
        raise reader.error(f"{key}.objectives", raw,
                           f"expected a list of 2 or 3 objective terms out of {names} (their "
                           "keys, or their 1-based positions in [[optimize.objectives]])")
    chosen = []
    for i, item in enumerate(raw):
        where = f"{key}.objectives[{i}]"
        if isinstance(item, int) and not isinstance(item, bool) and 1 <= item <= len(names):
            index = item - 1
        elif isinstance(item, str) and item in names:
            index = names.index(item)
        else:
            raise reader.error(where, item, f"expected one of {names} or a position 1 … "
                                            f"{len(names)} in [[optimize.objectives]]")
        if index in chosen:
            raise reader.error(where, item, "expected each objective term once")
        chosen.append(index)
    method = table.get("method", "grid")
    if method not in METHODS:
        raise reader.error(f"{key}.method", method, f"expected one of {list(METHODS)}")
    default = DEFAULT_POINTS[len(chosen)] if method == "grid" else DEFAULT_ADAPTIVE_POINTS
    points, interpolate, predict = (
        reader.integer(table.get(name, fallback), f"{key}.{name}", minimum=COUNT_RANGES[name][0],
                       maximum=COUNT_RANGES[name][1])
        for name, fallback in (("points", default), ("interpolate", 0), ("predict", 0)))
    return ParetoSettings(tuple(chosen), points, method, interpolate, predict)
