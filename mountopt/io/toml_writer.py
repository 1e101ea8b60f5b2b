"""Writing problem files: a vehicle back into the engineer's units, as TOML.

tomllib only reads, so this module holds a small emitter for the subset of TOML that problem
files use (strings, numbers, booleans, arrays, tables, arrays of tables). Written files
round-trip through :func:`~mountopt.io.problem_file.load_problem`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from ..model.bodies import RigidBody, Vehicle
from ..units import DEG, MM, N_PER_MM, N_S_PER_MM
from .characteristics import characteristic_entries
from .dynamic import dynamic_entries

__all__ = ["dumps_toml", "problem_document", "dumps_problem"]


def _scalar(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        value = float(value)
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)
    if isinstance(value, str):
        escaped = value.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
        return f'"{escaped}"'
    if isinstance(value, np.ndarray):
        return _scalar(value.tolist())
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_scalar(v) for v in value) + "]"
    if isinstance(value, Mapping):
        return "{ " + ", ".join(f"{_key(k)} = {_scalar(v)}" for k, v in value.items()) + " }"
    raise TypeError(f"cannot write {type(value).__name__} to TOML")


def _key(name: str) -> str:
    bare = name.replace("_", "").replace("-", "").isalnum()
    return name if bare else _scalar(name)


def _is_table_list(value) -> bool:
    return isinstance(value, list) and bool(value) and all(isinstance(v, Mapping) for v in value)


def _emit(table: Mapping, prefix: str, lines: list) -> None:
    plain = [(k, v) for k, v in table.items()
             if not isinstance(v, Mapping) and not _is_table_list(v) and v is not None]
    for key, value in plain:
        lines.append(f"{_key(key)} = {_scalar(value)}")
    for key, value in table.items():
        path = f"{prefix}.{_key(key)}" if prefix else _key(key)
        if isinstance(value, Mapping):
            lines.append("")
            lines.append(f"[{path}]")
            _emit(value, path, lines)
        elif _is_table_list(value):
            for entry in value:
                lines.append("")
                lines.append(f"[[{path}]]")
                _emit(entry, path, lines)


def dumps_toml(document: Mapping, header: str = "") -> str:
    """Serialise a nested mapping to TOML text.

    Parameters
    ----------
    document : mapping
        Tables, arrays of tables and plain values.
    header : str
        Comment lines put at the top (without the ``#``).
    """
    lines = [f"# {line}".rstrip() for line in header.splitlines()]
    _emit(document, "", lines)
    return "\n".join(lines).strip("\n") + "\n"


def _round(array, digits: int = 12):
    return [float(f"{v:.{digits}g}") for v in np.asarray(array, dtype=float).ravel()]


def _body_table(body: RigidBody, product_convention: str) -> dict:
    J = body.inertia
    sign = -1.0 if product_convention == "integral" else 1.0
    inertia = dict(zip(("xx", "yy", "zz", "xy", "xz", "yz"),
                       _round([J[0, 0], J[1, 1], J[2, 2],
                               sign * J[0, 1], sign * J[0, 2], sign * J[1, 2]])))
    return {"mass_kg": float(body.mass), "cg_mm": _round(body.cg / MM), "inertia_kg_m2": inertia}


def _damping_entries(damping_local, loss_factor) -> dict:
    if loss_factor > 0.0:
        return {"loss_factor": float(loss_factor)}
    if np.any(np.asarray(damping_local) > 0.0):
        return {"damping_N_s_per_mm": _round(np.asarray(damping_local) / N_S_PER_MM)}
    return {}


def problem_document(vehicle: Vehicle, sections: Mapping | None = None) -> dict:
    """The problem-file document (a nested dict, engineer's units) of a vehicle.

    Parameters
    ----------
    vehicle : Vehicle
    sections : mapping, optional
        Extension sections to carry over (``analysis``, ``optimize``, …).
    """
    conv = vehicle.conventions
    document: dict = {}
    meta = {k: v for k, v in vehicle.metadata.items() if v is not None}
    meta["name"] = vehicle.name
    document["meta"] = meta
    document["conventions"] = {
        "euler_sequence": conv.euler_sequence,
        "product_of_inertia": conv.product_of_inertia,
        "torque_axis": _round(conv.torque_axis),
        "mode_names": dict(conv.mode_names),
        "chassis_mode_names": dict(conv.chassis_mode_names),
    }
    document["powerplant"] = _body_table(vehicle.powerplant, conv.product_of_inertia)
    mounts = []
    for m in vehicle.mounts:
        entry = {"name": m.name, "position_mm": _round(m.position / MM)}
        if m.euler_angles is not None:
            entry["euler_deg"] = _round(m.euler_angles / DEG)
            if m.euler_sequence != conv.euler_sequence:
                entry["euler_sequence"] = m.euler_sequence
        else:
            entry["direction_cosines"] = [_round(row) for row in m.rotation]
        # stiffness_N_per_mm, or the rate curves and limits (docs/loads.md).
        entry.update(characteristic_entries(m, _round))
        entry.update(_damping_entries(m.damping, m.loss_factor))
        entry.update(dynamic_entries(m, _round))  # reference_frequency_hz, [mounts.dynamic.*]
        mounts.append(entry)
    document["mounts"] = mounts
    if vehicle.chassis is not None:
        chassis = _body_table(vehicle.chassis.body, conv.product_of_inertia)
        suspensions = []
        for s in vehicle.chassis.suspensions:
            for name, matrix in (("stiffness", s.stiffness), ("damping", s.damping)):
                if not np.allclose(matrix, np.diag(np.diag(matrix))):
                    raise ValueError(
                        f"suspension {s.name!r}: a non-diagonal {name} matrix cannot be "
                        "written to a problem file (the format gives it per global axis)"
                    )
            entry = {"name": s.name, "position_mm": _round(s.position / MM),
                     "stiffness_N_per_mm": _round(np.diag(s.stiffness) / N_PER_MM)}
            entry.update(_damping_entries(np.diag(s.damping), s.loss_factor))
            suspensions.append(entry)
        if suspensions:
            chassis["suspensions"] = suspensions
        document["chassis"] = chassis
    for name, value in (sections or {}).items():
        document[name] = value
    return document


def dumps_problem(vehicle: Vehicle, sections: Mapping | None = None, header: str = "") -> str:
    """A vehicle (and extension sections) as problem-file TOML text."""
    return dumps_toml(problem_document(vehicle, sections), header=header)
