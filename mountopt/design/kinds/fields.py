"""File fields shared by several kinds: systems, modes, bands, loads, limits, mount names.

Each reader takes the :class:`~mountopt.io.validate.FileReader` of the problem file and the key
path of the entry (``optimize.constraints[2]``, 0-based like the TOML array), and raises its
one-line :class:`~mountopt.errors.ProblemFileError` naming file, key, value and what is allowed.
"""

from __future__ import annotations

import math

import numpy as np

from ...io.validate import MISSING
from ...loads.settings import read_load_settings
from ...model.curves import AXES
from ...model.engine import firing_frequency_hz
from ...units import DEG, G0, MM
from .base import ModeSelector

__all__ = ["SYSTEMS", "SYSTEM_SIZES", "system", "mode", "band", "load", "limits", "mount_name",
           "possible_labels", "label_dofs", "static_load", "load_case", "mount_list", "axis_list",
           "axis_limits"]

SYSTEMS = ("grounded", "blocked_chassis", "coupled")
SYSTEM_SIZES = {"grounded": 6, "blocked_chassis": 6, "coupled": 12}
"""Number of modes of each system."""

GRAVITY = G0
"""Standard gravity [m/s²] (:data:`mountopt.units.G0`); the weight acts along −Z of R."""


def system(reader, problem, entry, key) -> str:
    """``system`` (default ``"grounded"``); a chassis system needs a ``[chassis]``."""
    name = reader.choice(entry.get("system", "grounded"), f"{key}.system", SYSTEMS)
    if name != "grounded" and not problem.vehicle.has_chassis:
        raise reader.error(f"{key}.system", name, "this system needs a [chassis]")
    return name


def label_dofs(vehicle, system_name: str) -> list:
    """Mode labels of a system in dof order (coupled: ``"powerplant …"``, ``"chassis …"``)."""
    from ...analysis.modal import system_mode_labels  # the one vocabulary of mode labels

    return system_mode_labels(vehicle.conventions, system_name)


def possible_labels(problem, system_name: str) -> list:
    """The labels a ``mode`` key may name."""
    return label_dofs(problem.vehicle, system_name)


def mode(reader, problem, entry, key, required: bool):
    """``(system, ModeSelector or None)`` from ``system`` and ``mode`` or ``mode_index``."""
    name = system(reader, problem, entry, key)
    if "mode" in entry and "mode_index" in entry:
        raise reader.error(f"{key}.mode_index", entry["mode_index"],
                           "give mode (a label) or mode_index (1-based), not both")
    if "mode" in entry:
        label = reader.choice(entry["mode"], f"{key}.mode", possible_labels(problem, name))
        return name, ModeSelector(name, label=label)
    if "mode_index" in entry:
        index = reader.integer(entry["mode_index"], f"{key}.mode_index", minimum=1,
                               maximum=SYSTEM_SIZES[name])
        return name, ModeSelector(name, index=index - 1)
    if required:
        raise reader.error(f"{key}.mode", MISSING, "give mode (a label) or mode_index (1-based)")
    return name, None


def band(reader, entry, key) -> tuple:
    """``(min_hz, max_hz)``, defaults 0 and inf (the TOML literal ``inf``: no upper limit)."""
    lo = reader.number(entry.get("min_hz", 0.0), f"{key}.min_hz", minimum=0.0)
    hi_raw = entry.get("max_hz", math.inf)
    hi = math.inf if hi_raw == math.inf else reader.number(hi_raw, f"{key}.max_hz", minimum=0.0)
    if lo > hi:
        raise reader.error(f"{key}.max_hz", hi_raw, f"expected max_hz ≥ min_hz = {lo}")
    return lo, hi


def load(reader, entry, key) -> tuple:
    """``(load, torque_N_m)``: ``"weight"`` (default) or ``"torque"`` with ``torque_N_m`` > 0."""
    name = reader.choice(entry.get("load", "weight"), f"{key}.load", ("weight", "torque"))
    torque = 0.0
    if name == "torque":
        if "torque_N_m" not in entry:
            raise reader.error(f"{key}.torque_N_m", MISSING, "load = 'torque' needs torque_N_m")
        torque = reader.number(entry["torque_N_m"], f"{key}.torque_N_m", exclusive_minimum=0.0)
    return name, torque


def static_load(vehicle, load_name: str, torque_N_m: float = 0.0) -> np.ndarray:
    """Generalized static load on the powerplant [N, N·m].

    ``"weight"``: m g along −Z at G (no moment about G). ``"torque"``: ``torque_N_m`` about the
    torque axis.
    """
    if load_name == "weight":
        return np.array([0.0, 0.0, -vehicle.powerplant.mass * GRAVITY, 0.0, 0.0, 0.0])
    if load_name == "torque":
        return np.concatenate([np.zeros(3), torque_N_m * vehicle.conventions.torque_axis])
    raise ValueError(f"Bad value of load: {load_name!r}. Valid options are 'weight', 'torque'.")


def limits(reader, entry, key, names_units, zero_allowed: bool = True) -> tuple:
    """Per-dof limits [SI] from keys of 3 values each (inf where a key is absent)."""
    out = []
    for name, unit in names_units:
        if name in entry:
            values = reader.vector(entry[name], f"{key}.{name}", minimum=0.0, allow_inf=True)
            if not zero_allowed and np.any(values == 0.0):
                raise reader.error(f"{key}.{name}", entry[name],
                                   "expected limits > 0: no layout deflects by exactly 0 under a "
                                   "load (use inf, or omit the key, to leave a dof free)")
            out.extend(values * unit)
        else:
            out.extend([np.inf] * 3)
    return tuple(float(v) for v in out)


def mount_name(reader, problem, value, key) -> str:
    """A mount name of the vehicle."""
    name = reader.string(value, key)
    names = [m.name for m in problem.vehicle.mounts]
    if name not in names:
        raise reader.error(key, value, f"expected a mount name, one of {names}")
    return name


def dof_unit(dof: int) -> tuple:
    """``(unit, SI per unit)`` of a powerplant dof: mm for translations, deg for rotations."""
    return ("mm", MM) if dof < 3 else ("deg", DEG)


# --- the load-case kinds (docs/loads.md) -------------------------------------------------------
def load_case(reader, problem, entry, key):
    """The :class:`LoadCase` named by ``case`` (required)."""
    if "case" not in entry:
        raise reader.error(f"{key}.case", MISSING, "name a load case (docs/loads.md)")
    name = reader.string(entry["case"], f"{key}.case")
    return read_load_settings(problem).case_or_error(name, reader.file, f"{key}.case")


def mount_list(reader, problem, entry, key) -> tuple:
    """``mounts`` (default: every mount)."""
    return tuple(mount_name(reader, problem, n, f"{key}.mounts[{j}]")
                 for j, n in enumerate(reader.string_list(entry.get("mounts", []),
                                                          f"{key}.mounts")))


def axis_list(reader, entry, key) -> tuple:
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


def idle_excitation(reader, value) -> tuple[float, float]:
    """``(firing frequency [Hz], torque [N·m])`` of an ``[optimize.idle]`` table: the one reader
    of it (the design parser and the ``dynamic_stiffness`` kind's ``at_idle``)."""
    key = "optimize.idle"
    reader.table(value, key, ("cylinders", "rpm", "frequency_hz", "torque_N_m"))
    torque = reader.number(value.get("torque_N_m", 1.0), f"{key}.torque_N_m", exclusive_minimum=0)
    if "frequency_hz" in value:
        if "rpm" in value or "cylinders" in value:
            raise reader.error(f"{key}.frequency_hz", value["frequency_hz"],
                               "give either frequency_hz or cylinders and rpm, not both")
        return reader.number(value["frequency_hz"], f"{key}.frequency_hz",
                             exclusive_minimum=0.0), torque
    for name in ("cylinders", "rpm"):
        if name not in value:
            raise reader.error(f"{key}.{name}", MISSING,
                               "give cylinders and rpm (or frequency_hz) for the idle excitation")
    cylinders = reader.integer(value["cylinders"], f"{key}.cylinders", minimum=1, maximum=16)
    rpm = reader.number(value["rpm"], f"{key}.rpm", exclusive_minimum=0.0)
    return firing_frequency_hz(cylinders, rpm), torque
