"""Numeric system matrices of a :class:`~mountopt.model.bodies.Vehicle` (eqs. 10–13).

Three systems are built, as in the paper:

* ``grounded``: the powerplant on its mounts, chassis held fixed (6 dof, ``K(e)``, ``M(e)``);
* ``blocked_chassis``: the chassis on mounts and suspensions, powerplant held fixed
  (6 dof, ``K(c)``, ``M(c)``);
* ``coupled``: both bodies (12 dof, eq. 10).

Damping is carried in two parts so that both models of the paper fit: a viscous matrix ``C``
(``jωC``) and a hysteretic matrix ``H = Σ η K_i`` (``jH``). The complex stiffness is
``K̄(ω) = K + jH + jωC``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .assembly import block_diagonal, coupled_matrix
from .blocks import assemble_blocks
from .bodies import Vehicle

__all__ = ["MechanicalSystem", "VehicleMatrices", "vehicle_matrices"]


@dataclass(frozen=True)
class MechanicalSystem:
    """Matrices of one linear system ``(K + jH + jωC − ω² M) q = F``.

    Parameters
    ----------
    name : str
        ``"grounded"``, ``"blocked_chassis"`` or ``"coupled"``.
    M, K, C, H : (n, n) arrays
        Mass [kg, kg·m²], stiffness [N/m, N·m/rad…], viscous damping and hysteretic damping.
    dof_labels : tuple of str
        One label per dof, e.g. ``"powerplant θ_y"``.
    """

    name: str
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray
    H: np.ndarray
    dof_labels: tuple

    @property
    def size(self) -> int:
        """Number of dofs."""
        return self.M.shape[0]

    def dynamic_stiffness(self, omega):
        """``K + jH + jωC − ω² M`` for one or many angular frequencies.

        Parameters
        ----------
        omega : float or (n_f,) array [rad/s]

        Returns
        -------
        (n, n) or (n_f, n, n) complex array
        """
        w = np.asarray(omega, dtype=float)[..., None, None]
        return self.K + 1j * self.H + 1j * w * self.C - w**2 * self.M


@dataclass(frozen=True)
class VehicleMatrices:
    """The blocks of eq. (10) for stiffness, viscous and hysteretic damping, and the masses.

    ``*_ec`` blocks are the coupling blocks ``Σ T(e)ᵀ K_i T(c)``; the 12×12 matrix has ``−K_ec``
    off the diagonal. Blocks that need a chassis are None when the vehicle has none.
    """

    M_e: np.ndarray
    K_e: np.ndarray
    C_e: np.ndarray
    H_e: np.ndarray
    M_c: np.ndarray | None = None
    K_c: np.ndarray | None = None
    C_c: np.ndarray | None = None
    H_c: np.ndarray | None = None
    K_ec: np.ndarray | None = None
    C_ec: np.ndarray | None = None
    H_ec: np.ndarray | None = None

    def system(self, name: str) -> MechanicalSystem:
        """One of ``"grounded"``, ``"blocked_chassis"``, ``"coupled"``."""
        from ..conventions import DOF_SYMBOLS

        pp = tuple(f"powerplant {s}" for s in DOF_SYMBOLS)
        ch = tuple(f"chassis {s}" for s in DOF_SYMBOLS)
        if name == "grounded":
            return MechanicalSystem(name, self.M_e, self.K_e, self.C_e, self.H_e, pp)
        if self.M_c is None:
            raise ValueError(f"system {name!r} needs a chassis; this vehicle has none.")
        if name == "blocked_chassis":
            return MechanicalSystem(name, self.M_c, self.K_c, self.C_c, self.H_c, ch)
        if name == "coupled":
            return MechanicalSystem(
                name,
                block_diagonal(self.M_e, self.M_c),
                coupled_matrix(self.K_e, self.K_ec, self.K_c),
                coupled_matrix(self.C_e, self.C_ec, self.C_c),
                coupled_matrix(self.H_e, self.H_ec, self.H_c),
                pp + ch,
            )
        raise ValueError(
            f"Bad value of system: {name!r}. Valid options are 'grounded', "
            "'blocked_chassis', 'coupled'."
        )


def vehicle_matrices(vehicle: Vehicle) -> VehicleMatrices:
    """Assemble every block of eqs. (10)–(13) for a vehicle, in numbers.

    The walk is :func:`mountopt.model.blocks.assemble_blocks`, the same one that builds the
    CasADi expressions of :func:`mountopt.symbolic.symbolic_matrices`.

    Parameters
    ----------
    vehicle : Vehicle

    Returns
    -------
    VehicleMatrices
    """
    b = assemble_blocks(vehicle)
    return VehicleMatrices(M_e=b.M_e, K_e=b.K_e, C_e=b.C_e, H_e=b.H_e, M_c=b.M_c, K_c=b.K_c,
                           C_c=b.C_c, H_c=b.H_c, K_ec=b.K_ec, C_ec=b.C_ec, H_ec=b.H_ec)
