"""CasADi expressions of the system matrices, with chosen fields as symbols.

The walk is the analysis's own (:func:`mountopt.model.blocks.assemble_blocks`); only the source
of the fields differs: a field (see :mod:`mountopt.model.fields`) given in ``symbols`` enters as
a CasADi expression, every other value as a CasADi constant of the vehicle's number.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.assembly import block_diagonal, coupled_matrix
from ..model.bodies import Vehicle
from ..model.blocks import FieldSource, MountTerms, assemble_blocks
from ..model.fields import FIELD_SIZES, FieldError, parse_field

__all__ = ["SymbolicMatrices", "SymbolicSource", "symbolic_matrices"]


@dataclass(frozen=True)
class SymbolicMatrices:
    """CasADi expressions of the blocks of eq. (10) and the mass matrices (eq. 13).

    ``K_ec``, ``K_c``, ``M_c`` are None without a chassis. ``K`` and ``M`` are the 12×12 (or the
    6×6 grounded ones without a chassis). ``C_*`` (viscous) and ``H_*`` (hysteretic, ``Σ η K_i``)
    are the damping blocks of eq. (11), assembled the same way (None where K's block is None).
    ``cg_e``, ``cg_c`` [m] and ``mounts`` (:class:`~mountopt.model.blocks.MountTerms`: position,
    Π, local stiffness and damping of each mount) are the terms the blocks were built from, for
    the quantities of the NLP that need them (mount deflections and forces).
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
    cg_e: ca.MX | None = None
    cg_c: ca.MX | None = None
    mounts: tuple = ()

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
        return block_diagonal(self.M_e, self.M_c)

    def mount(self, name: str) -> MountTerms:
        """The terms of the mount called ``name``."""
        for terms in self.mounts:
            if terms.name == name:
                return terms
        raise KeyError(f"no mount named {name!r}; mounts are {[t.name for t in self.mounts]}")


class SymbolicSource(FieldSource):
    """Fields from CasADi expressions; every fixed value as a CasADi constant."""

    def constant(self, value):
        return ca.DM(np.asarray(value, dtype=float))

    def free_value(self, field: str, value):
        size = FIELD_SIZES[parse_field(field)[2]]
        if not hasattr(value, "numel"):
            value = ca.DM(np.asarray(value, dtype=float).ravel())
        if value.numel() != size:
            raise FieldError(f"symbol for {field!r} must have {size} entries, got {value.numel()}")
        return ca.reshape(value, size, 1)


def symbolic_matrices(vehicle: Vehicle, symbols: dict, turns: dict | None = None
                      ) -> SymbolicMatrices:
    """Assemble every block with some fields symbolic.

    Parameters
    ----------
    vehicle : Vehicle
        Supplies every field not in ``symbols``.
    symbols : dict
        Field name → CasADi expression (SX or MX) of the field's size, in SI.
    turns : dict, optional
        Mount name → fixed 3×3 rotation ``R``: the mount's Π becomes ``R Π``
        (:class:`~mountopt.model.blocks.FieldSource`; a robust scenario's angles).

    Returns
    -------
    SymbolicMatrices

    Raises
    ------
    FieldError
        For a field the vehicle cannot take as a symbol, named in the message.
    """
    b = assemble_blocks(vehicle, SymbolicSource(symbols, turns))
    return SymbolicMatrices(M_e=b.M_e, K_e=b.K_e, M_c=b.M_c, K_c=b.K_c, K_ec=b.K_ec,
                            C_e=b.C_e, C_ec=b.C_ec, C_c=b.C_c, H_e=b.H_e, H_ec=b.H_ec,
                            H_c=b.H_c, cg_e=b.cg_e, cg_c=b.cg_c, mounts=b.mounts)
