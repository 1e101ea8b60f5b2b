"""Addressable fields of a vehicle: what can be made a symbol.

A *field* is a named, vector-valued quantity of a :class:`~mountopt.model.bodies.Vehicle`, in SI:

========================================  ====  ==========================================
field                                     size  meaning
========================================  ====  ==========================================
``powerplant.mass`` / ``chassis.mass``    1     mass [kg]
``powerplant.cg`` / ``chassis.cg``        3     centre of gravity in R [m]
``powerplant.inertia`` / ``chassis.…``    6     tensor entries (xx, yy, zz, xy, xz, yz)
                                                [kg·m²], *tensor* sign (−∫xy dm off-diagonal)
``mounts[NAME].position``                 3     elastic centre in R [m]
``mounts[NAME].euler``                    3     Euler angles in the mount's sequence [rad]
``mounts[NAME].stiffness``                3     local (k_u, k_v, k_w) [N/m]
``suspensions[NAME].position``            3     contact point in R [m]
``suspensions[NAME].stiffness``           3     diagonal of the stiffness in R [N/m]; a
                                                full (non-diagonal) matrix keeps its
                                                off-diagonal entries fixed
``mounts[NAME].dynamic.A.PARAM``          1     a parameter of the hydraulic model of local
                                                axis A (u, v, w): PARAM is one of
                                                ``HYDRAULIC_PARAMETERS`` (``main_rate`` [N/m],
                                                ``main_damping`` [N·s/m],
                                                ``upper_compliance``/``lower_compliance``
                                                [m⁵/N], ``track_inertia`` [kg/m⁴],
                                                ``track_resistance`` [N·s/m⁵],
                                                ``piston_area`` [m²])
========================================  ====  ==========================================

On a dynamic axis (``Mount.dynamic``) the axis's rate and damping are derived from its model
at the mount's reference frequency; ``mounts[NAME].stiffness`` components of such an axis are
never free (:mod:`mountopt.model.blocks` always takes the derived values), and a hydraulic
parameter moves them through ``Re K*(f_ref)`` and ``Im K*(f_ref)/ω_ref``.

Every other quantity of the model is fixed data, never a field: mount damping and loss factors,
suspension damping and loss factors, and the direction cosines of a mount given without Euler
angles (``mounts[NAME].euler`` is refused for such a mount). :func:`parse_field` names them
when they are asked for.

This module is pure NumPy: it reads fields from a vehicle and writes numbers back into a new
vehicle. The assembly (:mod:`mountopt.model.blocks`) reads every field through a source that
gives numbers or, in :mod:`mountopt.symbolic`, CasADi symbols.
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np

from .bodies import Chassis, RigidBody, Vehicle
from .dynamic import HYDRAULIC_PARAMETERS, HydraulicMount
from .kinematics import euler_rotation

__all__ = ["FIELD_SIZES", "FieldError", "parse_field", "field_value", "with_field_values",
           "inertia_tensor", "inertia_entries", "hydraulic_axis"]

FIELD_SIZES = {"mass": 1, "cg": 3, "inertia": 6, "position": 3, "euler": 3, "stiffness": 3}
FIELD_SIZES.update({f"dynamic.{axis}.{name}": 1 for axis in "uvw" for name in HYDRAULIC_PARAMETERS})

# Quantities the model holds that are fixed data, not fields (see the module docstring).
FIXED_QUANTITIES = {"damping", "loss_factor", "rotation", "direction_cosines"}


class FieldError(ValueError):
    """A field name, value or override the vehicle cannot take; the message names the field."""


_ITEM = re.compile(r"^(powerplant|chassis|mounts\[.+\]|suspensions\[.+\])\.(\w+)$")

_PATTERN = re.compile(r"^(powerplant|chassis)\.(mass|cg|inertia)$|"
                      r"^(mounts|suspensions)\[(.+)\]\.(position|euler|stiffness)$")

_DYNAMIC = re.compile(r"^mounts\[(.+)\]\.(dynamic\.[uvw]\.(" + "|".join(HYDRAULIC_PARAMETERS)
                      + r"))$")


def parse_field(field: str) -> tuple[str, str | None, str]:
    """Split a field name into ``(owner, item name or None, attribute)``.

    Raises
    ------
    FieldError
        For an unknown field, listing the valid forms, or a fixed quantity, naming it.
    """
    dynamic = _DYNAMIC.match(field)
    if dynamic:
        return "mounts", dynamic.group(1), dynamic.group(2)
    match = _PATTERN.match(field)
    item = _ITEM.match(field)
    if not match and item and item.group(2) in FIXED_QUANTITIES:
        raise FieldError(
            f"Bad field {field!r}: {item.group(2)} is fixed data of the model, not a field that "
            "can be a design or identification variable (damping, loss factors and direction "
            "cosines are never free; orient a mount by Euler angles to free its orientation)."
        )
    if not match:
        raise FieldError(
            f"Bad field {field!r}. Valid forms are 'powerplant.mass|cg|inertia', "
            "'chassis.mass|cg|inertia', 'mounts[NAME].position|euler|stiffness', "
            "'mounts[NAME].dynamic.u|v|w.PARAM' (PARAM one of "
            f"{', '.join(HYDRAULIC_PARAMETERS)}), 'suspensions[NAME].position|stiffness'."
        )
    if match.group(1):
        return match.group(1), None, match.group(2)
    owner, name, attr = match.group(3), match.group(4), match.group(5)
    if owner == "suspensions" and attr == "euler":
        raise FieldError(f"Bad field {field!r}: suspensions have no Euler angles.")
    return owner, name, attr


def inertia_entries(J) -> np.ndarray:
    """``(xx, yy, zz, xy, xz, yz)`` of a tensor (tensor sign)."""
    return np.array([J[0, 0], J[1, 1], J[2, 2], J[0, 1], J[0, 2], J[1, 2]])


def inertia_tensor(entries):
    """The symmetric tensor of :func:`inertia_entries` (numbers or CasADi scalars)."""
    from . import backend as bk

    xx, yy, zz, xy, xz, yz = (entries[i] for i in range(6))
    return bk.matrix([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def _item(vehicle: Vehicle, owner: str, name: str):
    items = vehicle.mounts if owner == "mounts" else (
        vehicle.chassis.suspensions if vehicle.chassis is not None else ())
    for item in items:
        if item.name == name:
            return item
    raise FieldError(f"no {owner[:-1]} named {name!r}; names are {[i.name for i in items]}")


def _body(vehicle: Vehicle, owner: str) -> RigidBody:
    if owner == "powerplant":
        return vehicle.powerplant
    if vehicle.chassis is None:
        raise FieldError("the vehicle has no chassis")
    return vehicle.chassis.body


def field_value(vehicle: Vehicle, field: str) -> np.ndarray:
    """Current value of a field, as a 1-D array in SI."""
    owner, name, attr = parse_field(field)
    if name is None:
        body = _body(vehicle, owner)
        if attr == "mass":
            return np.array([body.mass])
        if attr == "cg":
            return body.cg.copy()
        return inertia_entries(body.inertia)
    item = _item(vehicle, owner, name)
    if attr.startswith("dynamic."):
        model, parameter = hydraulic_axis(item, attr)
        return np.array([getattr(model, parameter)])
    if attr == "position":
        return item.position.copy()
    if attr == "stiffness":
        return np.diag(item.stiffness).copy() if owner == "suspensions" else item.stiffness.copy()
    if item.euler_angles is None:
        raise FieldError(f"mount {name!r} is oriented by direction cosines; it has no Euler angles")
    return item.euler_angles.copy()


def hydraulic_axis(mount, attr: str):
    """``(HydraulicMount, parameter)`` of a dynamic field's attribute ``dynamic.A.PARAM``."""
    _, axis, parameter = attr.split(".")
    model = mount.dynamic["uvw".index(axis)] if mount.dynamic is not None else None
    if not isinstance(model, HydraulicMount):
        found = "no dynamic model" if model is None else f"a {model.model} model"
        raise FieldError(f"field 'mounts[{mount.name}].{attr}': axis {axis} of mount "
                         f"{mount.name!r} has {found}; only a hydraulic model's parameters are "
                         "fields")
    return model, parameter


def with_field_values(vehicle: Vehicle, values: dict) -> Vehicle:
    """A new vehicle with the given fields replaced by numbers (SI).

    Parameters
    ----------
    vehicle : Vehicle
    values : dict
        Field name → array of the field's size.
    """
    bodies = {}
    mounts = {m.name: m for m in vehicle.mounts}
    suspensions = {s.name: s for s in vehicle.chassis.suspensions} if vehicle.chassis else {}
    for field, value in values.items():
        owner, name, attr = parse_field(field)
        value = np.asarray(value, dtype=float).ravel()
        if value.size != FIELD_SIZES[attr]:
            raise FieldError(f"field {field!r} needs {FIELD_SIZES[attr]} values, got {value.size}")
        if name is None:
            body = bodies.get(owner, _body(vehicle, owner))
            change = {"mass": value[0]} if attr == "mass" else (
                {"cg": value} if attr == "cg" else {"inertia": inertia_tensor(value)})
            bodies[owner] = dataclasses.replace(body, **change)
        elif owner == "mounts":
            m = mounts[_item(vehicle, owner, name).name]
            if attr.startswith("dynamic."):
                # Mount.__post_init__ re-derives the axis's rate and damping at f_ref.
                model, parameter = hydraulic_axis(m, attr)
                axis = "uvw".index(attr.split(".")[1])
                dynamic = list(m.dynamic)
                dynamic[axis] = dataclasses.replace(model, **{parameter: float(value[0])})
                m = dataclasses.replace(m, dynamic=tuple(dynamic))
            elif attr == "euler":
                if m.euler_angles is None:
                    raise FieldError(f"field {field!r}: mount {name!r} is oriented by direction "
                                     "cosines; it has no Euler angles")
                m = dataclasses.replace(m, euler_angles=value,
                                        rotation=euler_rotation(m.euler_sequence, value))
            else:
                m = dataclasses.replace(m, **{attr: value})
            mounts[name] = m
        else:
            s = suspensions[_item(vehicle, owner, name).name]
            if attr == "position":
                suspensions[name] = dataclasses.replace(s, position=value)
            else:  # the field is the diagonal: off-diagonal entries stay (model/blocks.py)
                off_diagonal = s.stiffness - np.diag(np.diag(s.stiffness))
                suspensions[name] = dataclasses.replace(s, stiffness=off_diagonal + np.diag(value))
    chassis = vehicle.chassis
    if chassis is not None:
        chassis = Chassis(body=bodies.get("chassis", chassis.body),
                          suspensions=tuple(suspensions[s.name] for s in chassis.suspensions))
    return dataclasses.replace(
        vehicle,
        powerplant=bodies.get("powerplant", vehicle.powerplant),
        mounts=tuple(mounts[m.name] for m in vehicle.mounts),
        chassis=chassis,
    )
