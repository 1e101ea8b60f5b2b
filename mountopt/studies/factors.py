"""The study factors that are not plain vehicle fields (docs/studies.md).

* **curve scales**, ``field = "mounts[NAME].curve_scale"`` (components u v w, ``bounds``
  dimensionless): the factor multiplies the axis's force–deflection curve, relative to the
  file's own. It is a :class:`~mountopt.identify.settings.Parameter` on the mount's
  ``stiffness`` field with the nominal rate as its factor: a tabulated axis follows its mount's
  ``stiffness`` as ``stiffness / table_rate`` (:func:`mountopt.loads.equilibrium.
  characteristic_of`), so ``stiffness = s × k_nominal`` is the curve scaled by ``s``, and a
  linear axis's rate is scaled by ``s``.
* **load-case parameters**, ``field = "load_cases[NAME].acceleration"`` (components x y z,
  ``bounds_g``) and ``field = "load_cases[NAME].drive_torque"`` (``bounds_N_m``): a
  :class:`LoadFactor`, applied to the case by :func:`variant_cases`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

__all__ = ["LoadFactor", "CURVE_SCALE", "LOAD_QUANTITIES", "is_curve_scale", "is_load_factor",
           "read_curve_scale", "read_load_factor", "variant_cases"]

CURVE_SCALE = ".curve_scale"
"""The attribute of a curve-scale factor's field name."""

LOAD_QUANTITIES = {
    # field attribute: (LoadCase attribute, components, bounds key suffix, unit, SI per unit)
    "acceleration": ("acceleration_g", ("x", "y", "z"), "g", "g", 1.0),
    "drive_torque": ("drive_torque", ("value",), "N_m", "N·m", 1.0),
}
"""The load-case parameters a study may vary. The acceleration stays in g0 units, as
:class:`mountopt.loads.cases.LoadCase` holds it."""

_KEYS = ("name", "field", "components")


@dataclass(frozen=True)
class LoadFactor:
    """One scalar load-case parameter of a study.

    Attributes
    ----------
    name : str
        Label and column stem, e.g. ``"load_cases[bump_3g].acceleration.z"``.
    case : str
        The load case's name.
    quantity : {"acceleration_g", "drive_torque"}
        The :class:`~mountopt.loads.cases.LoadCase` attribute it sets.
    index : int
        Component (0 for the drive torque).
    lower, upper : float
        Bounds [g0 for an acceleration, N·m for a torque].
    unit : str
    scale : float
        Stored value per engineer's unit (1).
    fields : tuple
        Always empty: a load factor sets no vehicle field.
    """

    name: str
    case: str
    quantity: str
    index: int
    lower: float
    upper: float
    unit: str
    scale: float = 1.0
    fields: tuple = ()
    factors: tuple = ()


def is_curve_scale(entry) -> bool:
    """True for a ``[[study.factors]]`` entry whose field is ``mounts[NAME].curve_scale``."""
    field = entry.get("field") if isinstance(entry, dict) else None
    return isinstance(field, str) and field.endswith(CURVE_SCALE)


def is_load_factor(entry) -> bool:
    """True for a ``[[study.factors]]`` entry whose field is ``load_cases[NAME].…``."""
    field = entry.get("field") if isinstance(entry, dict) else None
    return isinstance(field, str) and field.startswith("load_cases[")


def _label(reader, entry, key, base, components, names, c) -> str:
    label = reader.string(entry["name"], f"{key}.name") if "name" in entry else None
    if len(names) == 1 or (label and len(components) == 1):
        return label or base
    return f"{label or base}.{c}"


def read_curve_scale(reader, entry, key, vehicle) -> list:
    """The factors of one ``mounts[NAME].curve_scale`` entry (one per component).

    Returns
    -------
    list of Parameter
        On the mount's ``stiffness`` field, factor = the nominal rate [N/m], bounds the scale.
    """
    from ..identify.settings import Parameter, _read_bounds, read_components
    from ..model.fields import field_value

    reader.table(entry, key, _KEYS + ("bounds",), required=("field", "bounds"))
    base = reader.string(entry["field"], f"{key}.field")
    stiffness = base[: -len(CURVE_SCALE)] + ".stiffness"
    try:
        if not base.startswith("mounts["):
            raise ValueError("a curve scale belongs to a mount: 'mounts[NAME].curve_scale'")
        nominal = field_value(vehicle, stiffness)
    except ValueError as exc:
        raise reader.error(f"{key}.field", base, str(exc).rstrip(".")) from None
    names = ("u", "v", "w")
    components = read_components(reader, entry, key, names)
    bounds = _read_bounds(reader, entry["bounds"], f"{key}.bounds", len(components))
    result = []
    for c, (lo, hi) in zip(components, bounds, strict=True):
        index = names.index(c)
        k = float(nominal[index])
        if k == 0.0:
            raise reader.error(f"{key}.components", c, f"axis {c} of '{stiffness}' has no rate "
                               "(0 N/mm): a curve scale has nothing to scale")
        if lo <= 0.0:
            raise reader.error(f"{key}.bounds", entry["bounds"], "a curve scale must stay > 0 "
                               "(1 is the file's curve)")
        result.append(Parameter(
            name=_label(reader, entry, key, base, components, names, c), fields=(stiffness,),
            index=index, factors=(k,), lower=lo, upper=hi, start=float(np.clip(1.0, lo, hi)),
            unit="", scale=1.0))
    return result


def read_load_factor(reader, entry, key, settings, has_cases: bool) -> list:
    """The factors of one ``load_cases[NAME].acceleration|drive_torque`` entry.

    Parameters
    ----------
    settings : LoadSettings
        The problem's load cases (:func:`mountopt.loads.settings.read_load_settings`).
    has_cases : bool
        The problem has ``[[load_cases]]`` (load factors need them).
    """
    from ..identify.settings import _read_bounds, read_components

    field = reader.string(entry.get("field"), f"{key}.field")
    head, _, attr = field.partition("].")
    case = head[len("load_cases["):]
    if attr not in LOAD_QUANTITIES:
        raise reader.error(f"{key}.field", field, "expected 'load_cases[NAME].<quantity>' with "
                           f"a quantity of {list(LOAD_QUANTITIES)}")
    if not has_cases:
        raise reader.error(f"{key}.field", field, "a load-case factor needs the file's "
                           "[[load_cases]] (docs/loads.md)")
    if case not in settings.names:
        raise reader.error(f"{key}.field", field, f"no load case named '{case}'; the cases are "
                           f"{settings.names}")
    quantity, names, suffix, unit, scale = LOAD_QUANTITIES[attr]
    reader.table(entry, key, _KEYS + (f"bounds_{suffix}",),
                 required=("field", f"bounds_{suffix}"))
    components = read_components(reader, entry, key, names)
    bounds = _read_bounds(reader, entry[f"bounds_{suffix}"], f"{key}.bounds_{suffix}",
                          len(components))
    return [LoadFactor(name=_label(reader, entry, key, field, components, names, c), case=case,
                       quantity=quantity, index=names.index(c), lower=lo * scale,
                       upper=hi * scale, unit=unit, scale=scale)
            for c, (lo, hi) in zip(components, bounds, strict=True)]


def variant_cases(cases, factors, values) -> tuple:
    """The load cases of one variant: each :class:`LoadFactor`'s value set in its case.

    Parameters
    ----------
    cases : tuple of LoadCase
    factors : sequence
        Every factor of the study (the vehicle factors are skipped).
    values : (factors,) array
    """
    changes = {}
    for p, v in zip(factors, values):
        if not isinstance(p, LoadFactor):
            continue
        case = next(c for c in cases if c.name == p.case)
        updates = changes.setdefault(p.case, {})
        if p.quantity == "acceleration_g":
            vector = updates.get("acceleration_g",
                                 np.array(case.acceleration_g, dtype=float).copy())
            vector[p.index] = v
            updates["acceleration_g"] = vector
        else:
            updates[p.quantity] = float(v)
    return tuple(dataclasses.replace(c, **changes[c.name]) if c.name in changes else c
                 for c in cases)
