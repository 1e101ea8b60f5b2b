"""The one walk over a vehicle that assembles every block of eqs. (10)–(13).

:func:`assemble_blocks` visits the bodies, the mounts and the suspensions once and builds M, K,
C (viscous) and H (hysteretic, ``Σ η K_i``) for the powerplant, the chassis and their coupling.
What it reads comes from a :class:`FieldSource`:

* the plain :class:`FieldSource` hands back the vehicle's own NumPy arrays (optionally with
  some fields overridden by numbers): :func:`mountopt.model.systems.vehicle_matrices`;
* its CasADi subclass in :mod:`mountopt.symbolic.matrices` hands back symbols for the fields it
  was given and CasADi constants for the rest: :func:`mountopt.symbolic.symbolic_matrices`.

So the numeric model the verifier checks and the symbolic one IPOPT and ``identify`` optimise
are the same code; only the source of each field differs (see :mod:`mountopt.model.fields`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import backend as bk
from .assembly import mass_matrix, mount_blocks, mount_global_matrix, suspension_block
from .bodies import Vehicle
from .dynamic import HYDRAULIC_PARAMETERS, TWO_PI, HydraulicMount, hydraulic_parts
from .fields import FIELD_SIZES, FieldError, inertia_tensor, parse_field
from .kinematics import euler_rotation

__all__ = ["FieldSource", "MountTerms", "Blocks", "assemble_blocks"]


class FieldSource:
    """Where the walk reads each field of a vehicle: numbers, possibly overridden.

    Parameters
    ----------
    overrides : dict, optional
        Field name (:mod:`mountopt.model.fields`) → value of the field's size, in SI. Every
        other field keeps the vehicle's value.
    turns : dict, optional
        Mount name → a fixed 3×3 rotation ``R`` (numbers): that mount's orientation becomes
        ``R Π``, whether Π is fixed or comes from free Euler angles (a robust scenario's angle
        scatter, :mod:`mountopt.design.robust`).

    Subclasses change :meth:`constant` (how a fixed value enters) and :meth:`free_value` (how an
    overriding value enters); the walk itself never looks at the types.
    """

    def __init__(self, overrides: dict | None = None, turns: dict | None = None):
        self.overrides = dict(overrides or {})
        for field in self.overrides:
            parse_field(field)
        self.turns = dict(turns or {})
        self.used: set = set()

    def constant(self, value):
        """A fixed value of the vehicle, as the assembly should see it (here: unchanged)."""
        return value

    def free_value(self, field: str, value):
        """An overriding value, checked for size (here: a 1-D NumPy array)."""
        value = np.asarray(value, dtype=float).ravel()
        size = FIELD_SIZES[parse_field(field)[2]]
        if value.size != size:
            raise FieldError(f"field {field!r} needs {size} values, got {value.size}")
        return value

    def is_free(self, field: str) -> bool:
        """True when ``field`` is overridden."""
        return field in self.overrides

    def field(self, field: str, current):
        """The field's value: the override if there is one, else ``constant(current)``."""
        if field in self.overrides:
            self.used.add(field)
            return self.free_value(field, self.overrides[field])
        return self.constant(current)

    def check_all_used(self, vehicle: Vehicle):
        """Refuse, by name, overrides that name nothing in this vehicle."""
        unused = sorted(set(self.overrides) - self.used)
        if unused:
            mounts = [m.name for m in vehicle.mounts]
            suspensions = ([s.name for s in vehicle.chassis.suspensions]
                           if vehicle.chassis is not None else [])
            raise FieldError(
                f"field(s) {unused} name nothing in vehicle {vehicle.name!r}: mounts are "
                f"{mounts}, suspensions are {suspensions}"
                + ("" if vehicle.chassis is not None else ", and it has no chassis"))


@dataclass(frozen=True)
class MountTerms:
    """One mount as the assembly saw it (numbers or expressions, SI).

    Attributes
    ----------
    name : str
    position : (3,) [m]
        Elastic centre p_i in R.
    rotation : (3, 3)
        Π (rows: local u, v, w in R).
    stiffness, damping : (3,) [N/m, N·s/m]
        Local principal values; on a dynamic axis ``Re K*(f_ref)`` and ``Im K*(f_ref)/ω_ref``.
    loss_factor : float [-]
    hydraulic : tuple of 3
        Per local axis, the 7 parameters ``HYDRAULIC_PARAMETERS`` of its hydraulic model
        (numbers, or expressions where they are free fields), or None for another axis.
    """

    name: str
    position: object
    rotation: object
    stiffness: object
    damping: object
    loss_factor: float
    hydraulic: tuple = (None, None, None)


@dataclass(frozen=True)
class Blocks:
    """Every block of eqs. (10)–(13), and the terms they were built from.

    ``*_ec`` are the coupling blocks ``Σ T(e)ᵀ K_i T(c)`` (the 12×12 matrix has ``−K_ec`` off the
    diagonal). Blocks that need a chassis are None without one. ``C_*`` viscous, ``H_*``
    hysteretic. ``cg_e``/``cg_c`` are G(e), G(c) [m] and ``mounts`` the :class:`MountTerms`.
    """

    M_e: object
    K_e: object
    C_e: object
    H_e: object
    M_c: object = None
    K_c: object = None
    C_c: object = None
    H_c: object = None
    K_ec: object = None
    C_ec: object = None
    H_ec: object = None
    cg_e: object = None
    cg_c: object = None
    mounts: tuple = ()


def _body(source: FieldSource, owner: str, body):
    mass = source.field(f"{owner}.mass", np.array([body.mass]))
    cg = source.field(f"{owner}.cg", body.cg)
    inertia_field = f"{owner}.inertia"
    if source.is_free(inertia_field):
        inertia = inertia_tensor(source.field(inertia_field, None))
    else:
        inertia = source.constant(body.inertia)
    return mass_matrix(mass, inertia), cg


def _rotation(source: FieldSource, mount):
    """Π of a mount: from its (possibly free) Euler angles, or its fixed direction cosines;
    turned by ``source.turns`` when it names the mount."""
    field = f"mounts[{mount.name}].euler"
    if source.is_free(field):
        if mount.euler_angles is None:
            raise FieldError(
                f"field {field!r} cannot be free: mount {mount.name!r} is oriented by direction "
                "cosines, which have no Euler angles to vary; give it euler_deg instead")
        rotation = euler_rotation(mount.euler_sequence, source.field(field, None))
    else:
        rotation = source.constant(mount.rotation)
    turn = source.turns.get(mount.name)
    return rotation if turn is None else bk.matmul(source.constant(turn), rotation)


def _suspension_stiffness(source: FieldSource, suspension):
    """The suspension's 3×3 stiffness in R; a free field replaces its diagonal only."""
    field = f"suspensions[{suspension.name}].stiffness"
    K = np.asarray(suspension.stiffness)
    if not source.is_free(field):
        return source.constant(K)
    diagonal = bk.diag(source.field(field, None))
    off_diagonal = K - np.diag(np.diag(K))
    if not np.any(off_diagonal):
        return diagonal
    return source.constant(off_diagonal) + diagonal


def _hydraulic_parameters(source: FieldSource, m):
    """Per axis: the hydraulic parameters (free ones from ``source``), and whether any is free."""
    parameters, free = [], False
    for axis, model in enumerate(m.dynamic or (None, None, None)):
        fields = [f"mounts[{m.name}].dynamic.{'uvw'[axis]}.{name}" for name in HYDRAULIC_PARAMETERS]
        if not isinstance(model, HydraulicMount):
            named = [f for f in fields if source.is_free(f)]
            if named:
                raise FieldError(f"field {named[0]!r}: axis {'uvw'[axis]} of mount {m.name!r} "
                                 "has no hydraulic model")
            parameters.append(None)
            continue
        entries = []
        for field, value in zip(fields, model.parameters):
            if source.is_free(field):
                free = True
                entries.append(source.field(field, None)[0])
            else:
                entries.append(value)
        parameters.append(tuple(entries))
    return tuple(parameters), free


def _mount_terms(source: FieldSource, m) -> MountTerms:
    stiffness = source.field(f"mounts[{m.name}].stiffness", m.stiffness)
    damping = source.constant(m.damping)
    hydraulic, free = _hydraulic_parameters(source, m)
    if m.dynamic is not None and (free or source.is_free(f"mounts[{m.name}].stiffness")):
        # A dynamic axis's rate and damping are its model's at f_ref (Mount.dynamic), whatever
        # a free stiffness field says; free hydraulic parameters move them.
        omega = TWO_PI * m.reference_frequency_hz
        k = [stiffness[a] for a in range(3)]
        c = [damping[a] for a in range(3)]
        for a, model in enumerate(m.dynamic):
            if hydraulic[a] is not None:
                re, im = hydraulic_parts(hydraulic[a], omega, model.decoupler)
                k[a], c[a] = re, im / omega
            elif model is not None:
                k[a] = float(m.stiffness[a])
        stiffness, damping = bk.column(k), bk.column(c)
    return MountTerms(
        name=m.name,
        position=source.field(f"mounts[{m.name}].position", m.position),
        rotation=_rotation(source, m),
        stiffness=stiffness,
        damping=damping,
        loss_factor=m.loss_factor,
        hydraulic=hydraulic,
    )


def assemble_blocks(vehicle: Vehicle, source: FieldSource | None = None) -> Blocks:
    """Assemble M, K, C and H of every system of ``vehicle`` (eqs. 1–13).

    Parameters
    ----------
    vehicle : Vehicle
        Supplies every value ``source`` does not override.
    source : FieldSource, optional
        Numbers (default) or symbols per field.

    Returns
    -------
    Blocks

    Raises
    ------
    FieldError
        For an override the vehicle cannot take (named in the message).
    """
    source = source or FieldSource()
    M_e, cg_e = _body(source, "powerplant", vehicle.powerplant)
    chassis = vehicle.chassis
    M_c = cg_c = None
    if chassis is not None:
        M_c, cg_c = _body(source, "chassis", chassis.body)
    mounts = tuple(_mount_terms(source, m) for m in vehicle.mounts)
    positions = [t.position for t in mounts]

    def blocks(local_of):
        globals_ = [mount_global_matrix(t.rotation, local_of(t)) for t in mounts]
        return mount_blocks(cg_e, cg_c, positions, globals_)

    K_e, K_ec, K_c = blocks(lambda t: t.stiffness)
    C_e, C_ec, C_c = blocks(lambda t: t.damping)
    H_e, H_ec, H_c = blocks(lambda t: t.loss_factor * t.stiffness)
    if chassis is not None and chassis.suspensions:
        s_pos = [source.field(f"suspensions[{s.name}].position", s.position)
                 for s in chassis.suspensions]
        s_k = [_suspension_stiffness(source, s) for s in chassis.suspensions]
        K_c = K_c + suspension_block(cg_c, s_pos, s_k)
        C_c = C_c + suspension_block(cg_c, s_pos,
                                     [source.constant(s.damping) for s in chassis.suspensions])
        H_c = H_c + suspension_block(
            cg_c, s_pos, [s.loss_factor * k for s, k in zip(chassis.suspensions, s_k)])
    source.check_all_used(vehicle)
    return Blocks(M_e=M_e, K_e=K_e, C_e=C_e, H_e=H_e, M_c=M_c, K_c=K_c, C_c=C_c, H_c=H_c,
                  K_ec=K_ec, C_ec=C_ec, H_ec=H_ec, cg_e=cg_e, cg_c=cg_c, mounts=mounts)
