"""The mount-characteristic keys of ``[[mounts]]``: rate curves, dynamic/static factor, limits.

Read into a :class:`~mountopt.model.curves.MountCharacteristic` (SI). The keys and their meaning
are in ``docs/problem-format.md`` ("Mount characteristics") and ``docs/loads.md``.
"""

from __future__ import annotations

import numpy as np

from ..model.curves import AXES, AxisLaw, MountCharacteristic, curve_problem
from ..units import MM, N_PER_MM
from .validate import MISSING, FileReader

__all__ = ["CHARACTERISTIC_KEYS", "read_characteristic", "characteristic_entries"]

CHARACTERISTIC_KEYS = ("curves", "dynamic_to_static", "preload_offset_mm", "travel_limit_mm",
                       "force_limit_N")
"""Optional keys of a ``[[mounts]]`` entry read here."""

_CURVE_KEYS = ("stiffness_N_per_mm", "deflection_mm", "force_N")


def _per_axis(reader: FileReader, value, key: str, **bounds) -> np.ndarray:
    """A number for every axis, or a list of three."""
    if isinstance(value, list):
        return reader.vector(value, key, **bounds)
    return np.full(3, reader.number(value, key, **bounds))


def _limits(reader: FileReader, value, key: str, unit: float) -> np.ndarray:
    limits = reader.vector(value, key, allow_inf=True)
    if np.any(limits <= 0.0):
        raise reader.error(key, value, "expected three limits > 0 (u, v, w; inf = no limit)")
    return limits * unit


def _axis_law(reader: FileReader, value, key: str, mount: str, axis: str, factor: float,
              offset: float) -> AxisLaw:
    reader.table(value, key, _CURVE_KEYS)
    where = f"mount '{mount}', axis {axis}"
    if "stiffness_N_per_mm" in value:
        if "deflection_mm" in value or "force_N" in value:
            raise reader.error(f"{key}.stiffness_N_per_mm", value["stiffness_N_per_mm"],
                               f"{where}: give either stiffness_N_per_mm (linear) or "
                               "deflection_mm and force_N (a curve), not both")
        rate = reader.number(value["stiffness_N_per_mm"], f"{key}.stiffness_N_per_mm",
                             minimum=0.0)
        return AxisLaw.linear(rate * N_PER_MM, factor, offset)
    for name in ("deflection_mm", "force_N"):
        if name not in value:
            raise reader.error(f"{key}.{name}", MISSING,
                               f"{where}: a curve needs deflection_mm and force_N (or give "
                               "stiffness_N_per_mm for a linear axis)")
    if not isinstance(value["deflection_mm"], list) or not isinstance(value["force_N"], list):
        bad = "deflection_mm" if not isinstance(value["deflection_mm"], list) else "force_N"
        raise reader.error(f"{key}.{bad}", value[bad], f"{where}: expected a list of numbers")
    n = len(value["deflection_mm"])
    deflection = reader.vector(value["deflection_mm"], f"{key}.deflection_mm", length=n)
    if len(value["force_N"]) != n:
        raise reader.error(f"{key}.force_N", value["force_N"],
                           f"{where}: expected {n} forces, one per deflection "
                           f"(got {len(value['force_N'])})")
    force = reader.vector(value["force_N"], f"{key}.force_N", length=n)
    problem = curve_problem(deflection, force)
    if problem is not None:
        index, which, reason = problem
        bad_key = f"{which}_mm" if which == "deflection" else f"{which}_N"
        point = "" if index is None else f"point {index}: "
        raise reader.error(f"{key}.{bad_key}", value[bad_key], f"{where}: {point}{reason} "
                           "(deflection_mm in mm, force_N in N)")
    if offset == 0.0 and not np.any((deflection == 0.0) & (force == 0.0)):
        raise reader.error(f"{key}.deflection_mm", value["deflection_mm"],
                           f"{where}: the curve must pass through the origin (a point "
                           "deflection 0 mm, force 0 N) unless preload_offset_mm is declared "
                           "for this axis")
    return AxisLaw.tabulated(deflection * MM, force, factor, offset)


def read_characteristic(reader: FileReader, value, key: str, mount: str):
    """The characteristic of one ``[[mounts]]`` entry, and its reference dynamic rates.

    Parameters
    ----------
    reader : FileReader
    value : dict
        The ``[[mounts]]`` entry (already checked for unknown keys).
    key : str
        Its key path, e.g. ``"mounts[0]"``.
    mount : str
        Its name, for messages.

    Returns
    -------
    tuple
        ``(characteristic, stiffness)``: a MountCharacteristic or None (no characteristic key
        given: the mount is linear at ``stiffness_N_per_mm``), and the local dynamic rates at
        δ = 0 [N/m] that the Mount holds.
    """
    given = [name for name in CHARACTERISTIC_KEYS if name in value]
    has_curves = "curves" in value
    if has_curves and "stiffness_N_per_mm" in value:
        raise reader.error(f"{key}.stiffness_N_per_mm", value["stiffness_N_per_mm"],
                           f"mount '{mount}': with curves, give every axis in curves (a "
                           "linear axis as curves.u = {stiffness_N_per_mm = …}), not "
                           "stiffness_N_per_mm")
    if not has_curves and "stiffness_N_per_mm" not in value:
        raise reader.error(f"{key}.stiffness_N_per_mm", MISSING,
                           "this key is required (or give curves for u, v and w)")
    stiffness = None
    if not has_curves:
        stiffness = reader.vector(value["stiffness_N_per_mm"], f"{key}.stiffness_N_per_mm",
                                  minimum=0.0) * N_PER_MM
    if not given:
        return None, stiffness
    factors = np.ones(3)
    if "dynamic_to_static" in value:
        factors = _per_axis(reader, value["dynamic_to_static"], f"{key}.dynamic_to_static",
                            exclusive_minimum=0.0)
    offsets = np.zeros(3)
    if "preload_offset_mm" in value:
        offsets = reader.vector(value["preload_offset_mm"], f"{key}.preload_offset_mm") * MM
    limits = {}
    if "travel_limit_mm" in value:
        limits["travel_limit"] = _limits(reader, value["travel_limit_mm"],
                                         f"{key}.travel_limit_mm", MM)
    if "force_limit_N" in value:
        limits["force_limit"] = _limits(reader, value["force_limit_N"], f"{key}.force_limit_N",
                                        1.0)
    if has_curves:
        curves = reader.table(value["curves"], f"{key}.curves", AXES, required=AXES)
        axes = tuple(_axis_law(reader, curves[a], f"{key}.curves.{a}", mount, a, factors[i],
                               offsets[i]) for i, a in enumerate(AXES))
    else:
        axes = tuple(AxisLaw.linear(stiffness[i], factors[i], offsets[i]) for i in range(3))
    characteristic = MountCharacteristic(axes, **limits)
    if stiffness is None:
        stiffness = characteristic.reference_dynamic_rates()
    return characteristic, stiffness


def characteristic_entries(mount, round_to) -> dict:
    """The ``[[mounts]]`` keys of a mount's characteristic, for writing a problem file.

    Parameters
    ----------
    mount : Mount
    round_to : callable
        Rounds a list of numbers for the file (the writer's significant digits).

    Returns
    -------
    dict
        ``stiffness_N_per_mm`` or ``curves``, and the factor, offset and limits that differ from
        their defaults; ``{"stiffness_N_per_mm": …}`` alone for a mount without a characteristic.
    """
    found = mount.characteristic
    rates = round_to(mount.stiffness / N_PER_MM)
    if found is None:
        return {"stiffness_N_per_mm": rates}
    entries: dict = {}
    if found.is_linear:
        entries["stiffness_N_per_mm"] = rates
    else:
        curves = {}
        for a, (axis, law) in enumerate(zip(AXES, found.axes)):
            if law.is_linear:
                curves[axis] = {"stiffness_N_per_mm": rates[a]}
            else:
                # The rate on a curve axis scales the whole curve (docs/loads.md): the file
                # gets the scaled curve, whose own rate at rest is then the mount's.
                scale = float(mount.stiffness[a]) / law.table_rate
                curves[axis] = {"deflection_mm": round_to(law.deflection / MM),
                                "force_N": round_to(law.force * scale)}
        entries["curves"] = curves
    factors = [law.dynamic_to_static for law in found.axes]
    if any(f != 1.0 for f in factors):
        entries["dynamic_to_static"] = (factors[0] if len(set(factors)) == 1
                                        else round_to(factors))
    offsets = np.array([law.preload_offset for law in found.axes])
    if np.any(offsets != 0.0):
        entries["preload_offset_mm"] = round_to(offsets / MM)
    if np.any(np.isfinite(found.travel_limit)):
        entries["travel_limit_mm"] = [float(v) for v in found.travel_limit / MM]
    if np.any(np.isfinite(found.force_limit)):
        entries["force_limit_N"] = [float(v) for v in found.force_limit]
    return entries
