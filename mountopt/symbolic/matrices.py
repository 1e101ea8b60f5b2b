"""CasADi expressions of the system matrices, with chosen fields as symbols.

The same assembly code as the analysis (:mod:`mountopt.model.assembly`) runs here on CasADi
types: only the inputs differ. A field (see :mod:`mountopt.model.fields`) given in ``symbols``
enters as a CasADi expression; every other field keeps its numeric value from the vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca

from ..model.assembly import coupled_matrix, mass_matrix, mount_blocks, mount_global_matrix, suspension_block
from ..model.bodies import Vehicle
from ..model.fields import FIELD_SIZES, field_value, inertia_tensor, parse_field
from ..model.kinematics import euler_rotation

__all__ = ["SymbolicMatrices", "symbolic_matrices"]


@dataclass(frozen=True)
class SymbolicMatrices:
    """CasADi expressions of the blocks of eq. (10) and the mass matrices (eq. 13).

    ``K_ec``, ``K_c``, ``M_c`` are None without a chassis. ``K`` and ``M`` are the 12×12 (or the
    6×6 grounded ones without a chassis). ``C_*`` (viscous) and ``H_*`` (hysteretic, ``Σ η K_i``)
    are the damping blocks of eq. (11), assembled the same way (None where K's block is None).
    """

    M_e: ca.MX
    K_e: ca.MX
    M_c: ca.MX | None
    K_c: ca.MX | None
    K_ec: ca.MX | None
    C_e: ca.MX | None = None
    C_ec: ca.MX | None = None
    C_c: ca.MX | None = None
    H_e: ca.MX | None = None
    H_ec: ca.MX | None = None
    H_c: ca.MX | None = None

    @property
    def K(self):
        """The coupled stiffness (eq. 10), or K(e) without a chassis."""
        if self.K_c is None:
            return self.K_e
        return coupled_matrix(self.K_e, self.K_ec, self.K_c)

    @property
    def M(self):
        """The coupled mass matrix (eq. 13), or M(e) without a chassis."""
        if self.M_c is None:
            return self.M_e
        return ca.diagcat(self.M_e, self.M_c)


def _value(vehicle: Vehicle, symbols: dict, field: str):
    if field in symbols:
        expr = symbols[field]
        size = FIELD_SIZES[parse_field(field)[2]]
        if expr.numel() != size:
            raise ValueError(f"symbol for {field!r} must have {size} entries, got {expr.numel()}")
        return ca.reshape(expr, size, 1)
    return ca.DM(field_value(vehicle, field))


def symbolic_matrices(vehicle: Vehicle, symbols: dict) -> SymbolicMatrices:
    """Assemble the stiffness and mass blocks with some fields symbolic.

    Parameters
    ----------
    vehicle : Vehicle
        Supplies every field not in ``symbols``.
    symbols : dict
        Field name → CasADi expression (SX or MX) of the field's size, in SI.

    Returns
    -------
    SymbolicMatrices
    """
    for field in symbols:
        parse_field(field)

    def body(owner):
        mass = _value(vehicle, symbols, f"{owner}.mass")
        cg = _value(vehicle, symbols, f"{owner}.cg")
        inertia = inertia_tensor(_value(vehicle, symbols, f"{owner}.inertia"))
        return mass, cg, inertia

    m_e, cg_e, J_e = body("powerplant")
    cg_c = None
    if vehicle.chassis is not None:
        m_c, cg_c, J_c = body("chassis")
    positions, stiffness_matrices, viscous, hysteretic = [], [], [], []
    for m in vehicle.mounts:
        positions.append(_value(vehicle, symbols, f"mounts[{m.name}].position"))
        if m.euler_angles is not None:
            rotation = euler_rotation(m.euler_sequence,
                                      _value(vehicle, symbols, f"mounts[{m.name}].euler"))
        else:
            if f"mounts[{m.name}].euler" in symbols:
                raise ValueError(f"mount {m.name!r} has direction cosines, not Euler angles")
            rotation = ca.DM(m.rotation)
        k = _value(vehicle, symbols, f"mounts[{m.name}].stiffness")
        stiffness_matrices.append(mount_global_matrix(rotation, k))
        viscous.append(mount_global_matrix(rotation, ca.DM(m.damping)))
        hysteretic.append(mount_global_matrix(rotation, m.loss_factor * k))
    K_e, K_ec, K_c = mount_blocks(cg_e, cg_c, positions, stiffness_matrices)
    C_e, C_ec, C_c = mount_blocks(cg_e, cg_c, positions, viscous)
    H_e, H_ec, H_c = mount_blocks(cg_e, cg_c, positions, hysteretic)
    M_e = mass_matrix(m_e, J_e)
    if vehicle.chassis is None:
        return SymbolicMatrices(M_e=M_e, K_e=K_e, M_c=None, K_c=None, K_ec=None,
                                C_e=C_e, H_e=H_e)
    suspensions = vehicle.chassis.suspensions
    if suspensions:
        s_pos = [_value(vehicle, symbols, f"suspensions[{s.name}].position") for s in suspensions]
        s_k = [ca.diag(_value(vehicle, symbols, f"suspensions[{s.name}].stiffness"))
               for s in suspensions]
        K_c = K_c + suspension_block(cg_c, s_pos, s_k)
        C_c = C_c + suspension_block(cg_c, s_pos, [ca.DM(s.damping) for s in suspensions])
        H_c = H_c + suspension_block(cg_c, s_pos,
                                     [s.loss_factor * k for s, k in zip(suspensions, s_k)])
    return SymbolicMatrices(M_e=M_e, K_e=K_e, M_c=mass_matrix(m_c, J_c), K_c=K_c, K_ec=K_ec,
                            C_e=C_e, C_ec=C_ec, C_c=C_c, H_e=H_e, H_ec=H_ec, H_c=H_c)
