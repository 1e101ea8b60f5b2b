"""File fields shared by the load-case kinds: the case, the mounts, per-axis limits.

A load case is named by ``case`` (a ``[[load_cases]]`` name or a preset, ``docs/loads.md``);
the kinds keep the resolved :class:`~mountopt.loads.cases.LoadCase`, so the verifier and the NLP
need nothing else of the file.
"""

from __future__ import annotations

import math

from ...io.validate import MISSING
from ...loads.settings import read_load_settings
from ...model.curves import AXES
from . import fields

__all__ = ["case", "mounts", "axis_limits", "axes"]


def case(reader, problem, entry, key):
    """The :class:`LoadCase` named by ``case`` (required)."""
    if "case" not in entry:
        raise reader.error(f"{key}.case", MISSING, "name a load case (docs/loads.md)")
    name = reader.string(entry["case"], f"{key}.case")
    return read_load_settings(problem).case_or_error(name, reader.file, f"{key}.case")


def mounts(reader, problem, entry, key) -> tuple:
    """``mounts`` (default: every mount)."""
    return tuple(fields.mount_name(reader, problem, n, f"{key}.mounts[{j}]")
                 for j, n in enumerate(reader.string_list(entry.get("mounts", []),
                                                          f"{key}.mounts")))


def axes(reader, entry, key) -> tuple:
    """``axes`` (default ``["u", "v", "w"]``): a subset of the local axes, as indices."""
    names = reader.string_list(entry.get("axes", list(AXES)), f"{key}.axes")
    for j, name in enumerate(names):
        reader.choice(name, f"{key}.axes[{j}]", AXES)
    if not names:
        raise reader.error(f"{key}.axes", names, "expected at least one of ['u', 'v', 'w']")
    return tuple(AXES.index(n) for n in names)


def axis_limits(reader, entry, key, name: str, unit: float) -> tuple:
    """``name = [u, v, w]`` (required; each > 0, inf = free), in SI."""
    if name not in entry:
        raise reader.error(f"{key}.{name}", MISSING, f"give {name} = [u, v, w]")
    values = reader.vector(entry[name], f"{key}.{name}", allow_inf=True)
    if any(v <= 0.0 for v in values):
        raise reader.error(f"{key}.{name}", entry[name], "expected limits > 0 (inf = free)")
    if all(math.isinf(v) for v in values):
        raise reader.error(f"{key}.{name}", entry[name], "expected at least one finite limit")
    return tuple(float(v) * unit for v in values)
