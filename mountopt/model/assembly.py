"""Assembly of the mass, stiffness and damping matrices (paper eqs. 1–13).

The functions take plain arrays (or CasADi symbols), not model objects, so that the same code
builds the numeric matrices of the analysis and the symbolic ones of the optimiser, with
positions, angles and stiffnesses as symbols.

Block notation of eq. (10)::

    K = [[ K(e),  −K(ec)],
         [−K(ce),  K(c) ]]     with K(ec) = Σ_i T_i(e)ᵀ K_i T_i(c),  K(ce) = K(ec)ᵀ
"""

from __future__ import annotations

from collections.abc import Sequence

from . import backend as bk
from .kinematics import transfer_matrix

__all__ = [
    "mount_global_matrix",
    "mount_blocks",
    "suspension_block",
    "mass_matrix",
    "coupled_matrix",
    "block_diagonal",
]


def mount_global_matrix(rotation, local_diagonal):
    """``Πᵀ diag(k_u, k_v, k_w) Π``: a mount's local matrix in the global frame (eq. 2).

    Parameters
    ----------
    rotation : (3, 3) array or casadi matrix
        Π, whose rows are the local u, v, w axes in R.
    local_diagonal : (3,) array or casadi column [N/m, or N·s/m for damping]
        The local principal values.
    """
    return bk.matmul(bk.matmul(bk.transpose(rotation), bk.diag(local_diagonal)), rotation)


def mount_blocks(
    powerplant_cg,
    chassis_cg,
    positions: Sequence,
    global_matrices: Sequence,
):
    """Sum the mounts' contributions to the blocks K(e), K(ec) and K(c) of eq. (10).

    Parameters
    ----------
    powerplant_cg, chassis_cg : (3,) arrays or casadi columns [m]
        G(e) and G(c) in R. ``chassis_cg`` may be ``None`` (grounded powerplant only).
    positions : sequence of (3,) arrays or casadi columns [m]
        Elastic centres p_i in R.
    global_matrices : sequence of (3, 3) arrays or casadi matrices
        ``K_i`` in R (from :func:`mount_global_matrix`), or the damping equivalent.

    Returns
    -------
    tuple
        ``(K_e, K_ec, K_c)``, 6×6 each; ``K_ec`` and ``K_c`` are ``None`` without a chassis.
    """
    K_e = K_ec = K_c = None
    for p, K_i in zip(positions, global_matrices, strict=True):
        T_e = transfer_matrix(p - powerplant_cg)
        T_e_t = bk.transpose(T_e)
        term_e = bk.matmul(bk.matmul(T_e_t, K_i), T_e)
        K_e = term_e if K_e is None else K_e + term_e
        if chassis_cg is not None:
            T_c = transfer_matrix(p - chassis_cg)
            term_ec = bk.matmul(bk.matmul(T_e_t, K_i), T_c)
            term_c = bk.matmul(bk.matmul(bk.transpose(T_c), K_i), T_c)
            K_ec = term_ec if K_ec is None else K_ec + term_ec
            K_c = term_c if K_c is None else K_c + term_c
    if K_e is None:
        raise ValueError("mount_blocks needs at least one mount.")
    return K_e, K_ec, K_c


def suspension_block(chassis_cg, positions: Sequence, global_matrices: Sequence):
    """``Σ_k T_k(c)ᵀ K_k T_k(c)``: the suspensions' part of K(c) (eq. 10).

    Parameters
    ----------
    chassis_cg : (3,) array or casadi column [m]
        G(c).
    positions : sequence of (3,) arrays [m]
        Suspension points s_k in R.
    global_matrices : sequence of (3, 3) arrays [N/m or N·s/m]
        Suspension stiffness (or damping) in R, between the chassis point and the ground.
    """
    total = None
    for s, K_k in zip(positions, global_matrices, strict=True):
        T = transfer_matrix(s - chassis_cg)
        term = bk.matmul(bk.matmul(bk.transpose(T), K_k), T)
        total = term if total is None else total + term
    return total


def mass_matrix(mass, inertia):
    """``blockdiag(m I₃, J)`` for one body (eq. 13).

    Parameters
    ----------
    mass : float [kg]
    inertia : (3, 3) array [kg·m²]
        Inertia tensor about the centre of gravity, axes of R.
    """
    zero = bk.zeros(3, 3, like=inertia)
    return bk.block([[mass * bk.eye(3), zero], [zero, inertia]])


def coupled_matrix(K_e, K_ec, K_c):
    """The 12×12 matrix of eq. (10) from its blocks (also used for damping)."""
    return bk.block([[K_e, -K_ec], [-bk.transpose(K_ec), K_c]])


def block_diagonal(M_e, M_c):
    """``blockdiag(M(e), M(c))``: the 12×12 mass matrix of eq. (13)."""
    zero = bk.zeros(6, 6, like=M_e)
    return bk.block([[M_e, zero], [zero, M_c]])
