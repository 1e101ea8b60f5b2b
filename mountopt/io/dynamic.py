"""The frequency-dependent keys of ``[[mounts]]``: ``reference_frequency_hz`` and ``dynamic``.

Read into :mod:`mountopt.model.dynamic` models (SI); the keys, their units and annotated
examples are in ``docs/problem-format.md`` ("Frequency-dependent mounts") and
``docs/dynamic-mounts.md``::

    [[mounts]]
    name = "engine"
    ...
    reference_frequency_hz = 25.0     # where the dynamic axes enter the constant-spring paths
    [mounts.dynamic.w]
    model = "hydraulic"
    main_rate_N_per_mm = 250.0
    ...
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import ModelError
from ..model.dynamic import (
    EXTRAPOLATION,
    ConstantStiffness,
    FittedStiffness,
    HydraulicMount,
    PronyElastomer,
    TabulatedStiffness,
)
from ..model.dynamic_fit import fit_rational
from ..units import DEG, N_PER_MM, N_S_PER_MM
from .validate import MISSING, FileReader

__all__ = ["DYNAMIC_KEYS", "MODEL_KEYS", "HYDRAULIC_FILE_KEYS", "PARAMETER_UNITS", "read_dynamic",
           "dynamic_entries"]

DYNAMIC_KEYS = ("dynamic", "reference_frequency_hz")
"""Optional keys of a ``[[mounts]]`` entry read here."""

AXES = ("u", "v", "w")

MM2 = 1e-6
"""One mm² in m²."""
MM5_PER_N = 1e-15
"""One mm⁵/N in m⁵/N (a chamber's volumetric compliance: mm³ of volume per N/mm² of pressure)."""

HYDRAULIC_FILE_KEYS = {
    # file key: (model attribute, factor to SI, may be zero)
    "main_rate_N_per_mm": ("main_rate", N_PER_MM, False),
    "main_damping_N_s_per_mm": ("main_damping", N_S_PER_MM, True),
    "upper_compliance_mm5_per_N": ("upper_compliance", MM5_PER_N, False),
    "lower_compliance_mm5_per_N": ("lower_compliance", MM5_PER_N, False),
    "track_inertia_kg_per_m4": ("track_inertia", 1.0, False),
    "track_resistance_N_s_per_m5": ("track_resistance", 1.0, False),
    "piston_area_mm2": ("piston_area", MM2, False),
}
"""The hydraulic model's file keys, in the order of ``HYDRAULIC_PARAMETERS``."""

_UNIT_LABELS = {"_N_per_mm": "N/mm", "_N_s_per_mm": "N·s/mm", "_mm5_per_N": "mm⁵/N",
                "_kg_per_m4": "kg/m⁴", "_N_s_per_m5": "N·s/m⁵", "_mm2": "mm²"}

PARAMETER_UNITS = {
    attribute: (next(label for suffix, label in _UNIT_LABELS.items() if key.endswith(suffix)),
                factor)
    for key, (attribute, factor, _) in HYDRAULIC_FILE_KEYS.items()}
"""Hydraulic parameter → ``(unit, size in SI)`` of its file key: how reports show a design
variable ``mounts[NAME].dynamic.A.PARAM`` (the field's last segment is PARAM)."""

_DECOUPLER_KEYS = ("decoupler_inertia_kg_per_m4", "decoupler_resistance_N_s_per_m5")

MODEL_KEYS = {
    "constant": ("stiffness_N_per_mm", "loss_factor", "damping_N_s_per_mm"),
    "table": ("frequency_hz", "stiffness_N_per_mm", "loss_angle_deg", "extrapolation",
              "fit_order"),
    "hydraulic": tuple(HYDRAULIC_FILE_KEYS) + _DECOUPLER_KEYS,
    "prony": ("equilibrium_rate_N_per_mm", "rates_N_per_mm", "relaxation_times_s"),
}
"""Keys of each ``model`` (besides ``model`` itself)."""


def _list(reader: FileReader, value, key: str, minimum=None, length=None) -> np.ndarray:
    if not isinstance(value, list) or not value:
        raise reader.error(key, value, "expected a non-empty list of numbers")
    return reader.vector(value, key, length=length or len(value), minimum=minimum)


def _column(reader, value, key, n, what, valid) -> np.ndarray:
    """A list of ``n`` numbers, each ``valid`` (the table's columns, one entry per frequency)."""
    raw = value[key.rsplit(".", 1)[1]]
    if not isinstance(raw, list) or len(raw) != n:
        raise reader.error(key, raw, f"expected {n} {what}, one per frequency")
    column = reader.vector(raw, key, length=n)
    if not np.all(valid(column)):
        raise reader.error(key, raw, f"expected {n} {what}, one per frequency")
    return column


def _constant(reader, value, key):
    rate = reader.number(value.get("stiffness_N_per_mm", MISSING), f"{key}.stiffness_N_per_mm",
                         minimum=0.0) * N_PER_MM
    if "loss_factor" in value and "damping_N_s_per_mm" in value:
        raise reader.error(f"{key}.loss_factor", value["loss_factor"],
                           "give either damping_N_s_per_mm (viscous) or loss_factor "
                           "(hysteretic), not both")
    loss = reader.number(value.get("loss_factor", 0.0), f"{key}.loss_factor", minimum=0.0,
                         maximum=2.0)
    damping = reader.number(value.get("damping_N_s_per_mm", 0.0), f"{key}.damping_N_s_per_mm",
                            minimum=0.0) * N_S_PER_MM
    return ConstantStiffness(rate=rate, loss_factor=loss, damping=damping)


def _table(reader, value, key):
    for name in ("frequency_hz", "stiffness_N_per_mm", "loss_angle_deg"):
        if name not in value:
            raise reader.error(f"{key}.{name}", MISSING,
                               "a table needs frequency_hz, stiffness_N_per_mm (|K*|) and "
                               "loss_angle_deg, one entry per frequency")
    f = _list(reader, value["frequency_hz"], f"{key}.frequency_hz", minimum=0.0)
    if f.size < 2 or np.any(np.diff(f) <= 0.0):
        raise reader.error(f"{key}.frequency_hz", value["frequency_hz"],
                           "expected at least 2 strictly increasing frequencies in Hz")
    magnitude = _column(reader, value, f"{key}.stiffness_N_per_mm", f.size,
                        "magnitudes |K*| > 0 in N/mm", lambda v: v > 0.0)
    angle = _column(reader, value, f"{key}.loss_angle_deg", f.size,
                    "loss angles in [0, 90) deg (a passive mount has a loss angle ≥ 0)",
                    lambda v: (v >= 0.0) & (v < 90.0))
    extrapolation = reader.choice(value.get("extrapolation", "refuse"), f"{key}.extrapolation",
                                  EXTRAPOLATION)
    table = TabulatedStiffness(frequency_hz=f, magnitude=magnitude * N_PER_MM,
                               loss_angle=angle * DEG, extrapolation=extrapolation)
    if "fit_order" not in value:
        return table
    order = reader.integer(value["fit_order"], f"{key}.fit_order", minimum=1, maximum=20)
    try:
        return fit_rational(table, order=order)
    except ModelError as exc:
        raise reader.error(f"{key}.fit_order", order, str(exc).removeprefix("fit: ")) from None


def _hydraulic(reader, value, key):
    kwargs = {}
    for name, (attribute, factor, zero_ok) in HYDRAULIC_FILE_KEYS.items():
        if name not in value:
            raise reader.error(f"{key}.{name}", MISSING,
                               f"a hydraulic mount needs {list(HYDRAULIC_FILE_KEYS)}")
        bound = {"minimum": 0.0} if zero_ok else {"exclusive_minimum": 0.0}
        kwargs[attribute] = reader.number(value[name], f"{key}.{name}", **bound) * factor
    given = [name for name in _DECOUPLER_KEYS if name in value]
    if given and len(given) != 2:
        missing = next(name for name in _DECOUPLER_KEYS if name not in value)
        raise reader.error(f"{key}.{missing}", MISSING,
                           f"a decoupler needs both {list(_DECOUPLER_KEYS)}")
    if given:
        kwargs["decoupler"] = tuple(reader.number(value[name], f"{key}.{name}",
                                                  exclusive_minimum=0.0)
                                    for name in _DECOUPLER_KEYS)
    try:
        return HydraulicMount(**kwargs)
    except ModelError as exc:  # a compliance whose chamber terms overflow: name its key
        attribute = getattr(exc, "parameter", None)
        name = next((n for n, (a, _, _) in HYDRAULIC_FILE_KEYS.items() if a == attribute), None)
        if name is None:
            raise
        raise reader.error(f"{key}.{name}", value[name],
                           "expected a compliance large enough that K* and its chamber terms "
                           "(1/C, A²/C², A²/(C1·C2)) are finite doubles with this piston area"
                           ) from None


def _prony(reader, value, key):
    for name in MODEL_KEYS["prony"]:
        if name not in value:
            raise reader.error(f"{key}.{name}", MISSING,
                               f"a Prony model needs {list(MODEL_KEYS['prony'])}")
    k0 = reader.number(value["equilibrium_rate_N_per_mm"], f"{key}.equilibrium_rate_N_per_mm",
                       minimum=0.0) * N_PER_MM
    rates = _list(reader, value["rates_N_per_mm"], f"{key}.rates_N_per_mm", minimum=0.0)
    taus = value["relaxation_times_s"]
    if not isinstance(taus, list) or len(taus) != rates.size:
        raise reader.error(f"{key}.relaxation_times_s", taus,
                           f"expected {rates.size} relaxation times > 0 s, one per rate")
    taus = _list(reader, taus, f"{key}.relaxation_times_s", length=rates.size)
    if np.any(taus <= 0.0):
        raise reader.error(f"{key}.relaxation_times_s", value["relaxation_times_s"],
                           "expected relaxation times > 0 s")
    return PronyElastomer(equilibrium_rate=k0, rates=rates * N_PER_MM, relaxation_times=taus)


_READERS = {"constant": _constant, "table": _table, "hydraulic": _hydraulic, "prony": _prony}


def read_dynamic(reader: FileReader, value: dict, key: str):
    """The ``dynamic`` models of one ``[[mounts]]`` entry and its reference frequency.

    Parameters
    ----------
    reader : FileReader
    value : dict
        The ``[[mounts]]`` entry (already checked for unknown keys).
    key : str
        Its key path, e.g. ``"mounts[0]"``.

    Returns
    -------
    tuple
        ``(dynamic, reference_frequency_hz)``: ``(None, None)`` without a ``dynamic`` table,
        else a 3-tuple of models or None (u, v, w) and the reference frequency [Hz].
    """
    if "dynamic" not in value:
        if "reference_frequency_hz" in value:
            raise reader.error(f"{key}.reference_frequency_hz", value["reference_frequency_hz"],
                               "reference_frequency_hz only applies with a [mounts.dynamic.*] "
                               "table")
        return None, None
    table = reader.table(value["dynamic"], f"{key}.dynamic", AXES)
    if not table:
        raise reader.error(f"{key}.dynamic", table, "expected at least one axis u, v or w")
    if "reference_frequency_hz" not in value:
        raise reader.error(f"{key}.reference_frequency_hz", MISSING,
                           "a mount with a dynamic axis needs reference_frequency_hz > 0 (the "
                           "frequency at which the modes and TRA see its dynamic axes)")
    f_ref = reader.number(value["reference_frequency_hz"], f"{key}.reference_frequency_hz",
                          exclusive_minimum=0.0)
    models = []
    for axis in AXES:
        if axis not in table:
            models.append(None)
            continue
        entry_key = f"{key}.dynamic.{axis}"
        raw = table[axis]
        # `model` first, so that an unknown key is reported against that model's keys only.
        entry = reader.table(raw, entry_key, list(raw) if isinstance(raw, dict) else (),
                             required=("model",))
        model = reader.choice(entry["model"], f"{entry_key}.model", MODEL_KEYS)
        reader.table(entry, entry_key, ("model",) + MODEL_KEYS[model])
        try:
            found = _READERS[model](reader, entry, entry_key)
        except ModelError as exc:
            raise reader.error(entry_key, dict(entry), str(exc)) from None
        try:
            K = complex(found.complex_stiffness(np.array([f_ref]))[0])
        except ModelError as exc:  # e.g. a table's band that does not hold f_ref
            raise reader.error(f"{key}.reference_frequency_hz", value["reference_frequency_hz"],
                               f"axis {axis} ({model}): {exc}") from None
        if K.real < 0.0:
            raise reader.error(entry_key, dict(entry),
                               f"its rate Re K* is negative ({K.real / N_PER_MM:.6g} N/mm) at "
                               f"reference_frequency_hz = {f_ref:g}; expected a model with a "
                               "positive rate there")
        models.append(found)
    return tuple(models), f_ref


def _round_list(round_to, values) -> list:
    return round_to(np.asarray(values, dtype=float))


def _model_entries(model, round_to) -> dict:
    if isinstance(model, ConstantStiffness):
        entry = {"model": "constant", "stiffness_N_per_mm": round_to([model.rate / N_PER_MM])[0]}
        if model.loss_factor:
            entry["loss_factor"] = float(model.loss_factor)
        if model.damping:
            entry["damping_N_s_per_mm"] = round_to([model.damping / N_S_PER_MM])[0]
        return entry
    if isinstance(model, (TabulatedStiffness, FittedStiffness)):
        table = model.table if isinstance(model, FittedStiffness) else model
        entry = {"model": "table", "frequency_hz": _round_list(round_to, table.frequency_hz),
                 "stiffness_N_per_mm": _round_list(round_to, table.magnitude / N_PER_MM),
                 "loss_angle_deg": _round_list(round_to, np.degrees(table.loss_angle))}
        if table.extrapolation != "refuse":
            entry["extrapolation"] = table.extrapolation
        if isinstance(model, FittedStiffness):
            entry["fit_order"] = model.fit.order
        return entry
    if isinstance(model, HydraulicMount):
        entry = {"model": "hydraulic"}
        for name, (attribute, factor, _) in HYDRAULIC_FILE_KEYS.items():
            entry[name] = round_to([getattr(model, attribute) / factor])[0]
        if model.decoupler is not None:
            entry.update(zip(_DECOUPLER_KEYS, round_to(model.decoupler)))
        return entry
    if isinstance(model, PronyElastomer):
        return {"model": "prony",
                "equilibrium_rate_N_per_mm": round_to([model.equilibrium_rate / N_PER_MM])[0],
                "rates_N_per_mm": _round_list(round_to, model.rates / N_PER_MM),
                "relaxation_times_s": _round_list(round_to, model.relaxation_times)}
    raise ValueError(f"a {type(model).__name__} cannot be written to a problem file")


def dynamic_entries(mount, round_to) -> dict:
    """The ``[[mounts]]`` keys of a mount's dynamic models, for writing a problem file.

    Parameters
    ----------
    mount : Mount
    round_to : callable
        Rounds a list of numbers for the file (the writer's significant digits).

    Returns
    -------
    dict
        ``{}`` for a mount without a dynamic axis; else ``reference_frequency_hz`` and
        ``dynamic`` (one table per dynamic axis).
    """
    if mount.dynamic is None:
        return {}
    tables = {axis: _model_entries(model, round_to)
              for axis, model in zip(AXES, mount.dynamic) if model is not None}
    f_ref = mount.reference_frequency_hz
    return {"reference_frequency_hz": f_ref if math.isfinite(f_ref) else None, "dynamic": tables}
