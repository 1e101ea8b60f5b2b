"""Rigid-body kinematics of the mount points (paper eqs. 1–7).

Every function here accepts numbers or CasADi symbols (see :mod:`mountopt.model.backend`).
"""

from __future__ import annotations

from . import backend as bk

__all__ = ["elementary_rotation", "euler_rotation", "lever_matrix", "transfer_matrix"]


def elementary_rotation(axis: str, angle):
    """Rotation matrix about a global axis.

    Parameters
    ----------
    axis : {"X", "Y", "Z"}
        Axis of rotation.
    angle : float or casadi.SX [rad]
        Rotation angle, right-handed.

    Returns
    -------
    (3, 3) array or casadi matrix
        The usual active rotation matrix (``Rz(a) = [[c, -s, 0], [s, c, 0], [0, 0, 1]]``).
    """
    c, s = bk.cos(angle), bk.sin(angle)
    if axis == "X":
        return bk.matrix([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])
    if axis == "Y":
        return bk.matrix([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    if axis == "Z":
        return bk.matrix([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    raise ValueError(f"Bad value of axis: {axis!r}. Valid options are 'X', 'Y', 'Z'.")


def euler_rotation(sequence: str, angles):
    """The mount orientation matrix Π from three Euler angles (paper eq. 2, Table 1).

    ``Π = R_a(Φ) · R_b(Θ) · R_c(Ψ)`` for ``sequence = "abc"`` (intrinsic rotations, scipy's
    upper-case sequence). The **rows** of Π are the mount's local u, v, w axes written in the
    global frame R, so that the global stiffness is ``Πᵀ K_m Π``. With ``"ZYZ"`` this reproduces
    the paper's Table 3 (see ``docs/conventions.md``).

    Parameters
    ----------
    sequence : str
        Three axis letters, e.g. ``"ZYZ"`` (the paper) or ``"ZYX"`` (Cardan).
    angles : sequence of 3 floats or casadi scalars [rad]
        (Φ, Θ, Ψ).

    Returns
    -------
    (3, 3) array or casadi matrix
    """
    if len(sequence) != 3:
        raise ValueError(f"Bad Euler sequence {sequence!r}: expected three axis letters.")
    first = elementary_rotation(sequence[0], angles[0])
    second = elementary_rotation(sequence[1], angles[1])
    third = elementary_rotation(sequence[2], angles[2])
    return bk.matmul(bk.matmul(first, second), third)


def lever_matrix(r):
    """The matrix ``A`` of eq. (5), with ``A θ = θ × r`` for the lever arm ``r = p − G``.

    Parameters
    ----------
    r : (3,) array or casadi column [m]
        Mount point relative to the body's centre of gravity.
    """
    x, y, z = r[0], r[1], r[2]
    return bk.matrix([[0.0, z, -y], [-z, 0.0, x], [y, -x, 0.0]])


def transfer_matrix(r):
    """The 3×6 matrix ``T = [I₃ | A]`` of eq. (6): translation of the body at a point.

    Parameters
    ----------
    r : (3,) array or casadi column [m]
        Point relative to the body's centre of gravity.
    """
    return bk.block([[bk.eye(3), lever_matrix(r)]])
