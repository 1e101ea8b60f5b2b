"""Forced response of the coupled vehicle: exact, blocked, order-N and approximations.

All functions are vectorised over a frequency grid ``omegas`` [rad/s]; responses are
(n_f, 12) complex arrays ``q = [u(e), θ(e), u(c), θ(c)]`` [m, rad] at the two CGs.

* (14) exact: ``q = Z(ω)⁻¹ F`` with the 12×12 dynamic stiffness, from one eigendecomposition;
* (16) blocked uncoupled bodies: ``q0(b) = Z(b)⁻¹ F(b)``;
* (24) order N: ``Σ_{n=0..N} Dⁿ q0`` (:mod:`mountopt.coupling.order`);
* (31) first-order chassis: ``q(c) ≈ q0(c) + Z(c)⁻¹ K̄(ce) q0(e)`` (exactly the N = 1 chassis);
* (32) inertia-dominated chassis: ``q(c) ≈ −(ω² M(c))⁻¹ (F(c) + K̄(ce) q0(e))``, valid when
  the chassis stiffness is small against its inertia (:func:`stiffness_inertia_ratio`).

Error of the approximations (exact identities, tested): since ``q(c) = q0(c) + B q(e)`` and
``q(e) = q0(e) + A q(c)``, the (31) error is ``B A q(c)``, second order in D; and (32) equals
``(I − X) q31`` with ``X = (ω² M(c))⁻¹ K̄(c)``, so its distance to (31) is at most ``‖X‖₂ ‖q31‖``.
"""

from __future__ import annotations

import numpy as np

from .model import CouplingModel

__all__ = [
    "RATIO_KINDS",
    "exact_response",
    "blocked_response",
    "chassis_first_order",
    "chassis_inertia_approximation",
    "stiffness_inertia_ratio",
    "mount_forces",
    "accelerations",
    "kinetic_energy_distribution",
]

RATIO_KINDS = ("paper", "mass_normalised")


def _force_parts(force):
    """Split an excitation into its static and viscous parts (arrays pass as static)."""
    if hasattr(force, "static") and hasattr(force, "viscous"):
        viscous = force.viscous if np.any(force.viscous != 0.0) else None
        return np.asarray(force.static), viscous
    return np.asarray(force, dtype=complex), None


def exact_response(model: CouplingModel, omegas, force) -> np.ndarray:
    """Eq. (14): the coupled response ``q = Z(ω)⁻¹ F``.

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s]
    force : Excitation or (12,) or (n_f, 12) array [N, N·m]

    Returns
    -------
    (n_f, 12) complex array [m, rad]
    """
    static, viscous = _force_parts(force)
    return model.resolvents["coupled"].solve_vector(np.asarray(omegas, float), static, viscous)


def blocked_response(model: CouplingModel, omegas, force) -> np.ndarray:
    """Eq. (16): ``q0 = [Z(e)⁻¹ F(e); Z(c)⁻¹ F(c)]``, each body with the other held fixed.

    Parameters and returns as :func:`exact_response`.
    """
    omegas = np.asarray(omegas, dtype=float)
    static, viscous = _force_parts(force)
    out = []
    for name, part in (("powerplant", slice(0, 6)), ("chassis", slice(6, 12))):
        v = None if viscous is None else viscous[..., part]
        out.append(model.resolvents[name].solve_vector(omegas, static[..., part], v))
    return np.concatenate(out, axis=1)


def chassis_first_order(B: np.ndarray, q0: np.ndarray) -> np.ndarray:
    """Eq. (31): ``q(c) ≈ q0(c) + Z(c)⁻¹ K̄(ce) q0(e)``, the chassis at coupling order 1.

    With the chassis not excited directly (idle, ``q0(c) = 0``) this is the paper's (31).

    Parameters
    ----------
    B : (n_f, 6, 6) complex array
        Lower block of D (:func:`~mountopt.coupling.coupling_matrix.coupling_blocks`).
    q0 : (n_f, 12) complex array [m, rad]

    Returns
    -------
    (n_f, 6) complex array [m, rad]
    """
    return q0[:, 6:] + np.einsum("fij,fj->fi", B, q0[:, :6])


def chassis_inertia_approximation(model: CouplingModel, omegas, q0_e, force_c=None) -> np.ndarray:
    """Eq. (32): ``q(c) ≈ −(ω² M(c))⁻¹ (F(c) + K̄(ce) q0(e))``, chassis stiffness neglected.

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s], all > 0
    q0_e : (n_f, 6) complex array [m, rad]
        Blocked powerplant response (eq. 16).
    force_c : (n_f, 6) complex array, optional [N, N·m]
        Direct load on the chassis (zero at idle, as in the paper).

    Returns
    -------
    (n_f, 6) complex array [m, rad]
    """
    omegas = np.asarray(omegas, dtype=float)
    if np.any(omegas <= 0.0):
        raise ValueError("eq. (32) needs ω > 0 (it divides by ω²).")
    K_ce = np.swapaxes(model.coupling_stiffness(omegas), 1, 2)
    load = np.einsum("fij,fj->fi", K_ce, q0_e)
    if force_c is not None:
        load = load + force_c
    return -np.linalg.solve(model.chassis.M, load.T).T / omegas[:, None] ** 2


def stiffness_inertia_ratio(model: CouplingModel, omegas, kind: str = "paper") -> np.ndarray:
    """How small the chassis stiffness is against its inertia: the check of eq. (32).

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s]
    kind : {"paper", "mass_normalised"}
        ``"paper"``: ``‖K̄(c)‖_F / ‖ω² M(c)‖_F`` in SI, the paper's check (≤ 0.05 at 25 Hz for
        its 4-cylinder). ``"mass_normalised"``: ``‖M(c)⁻¹ K̄(c)‖₂ / ω²``, independent of units;
        it bounds the relative distance between (32) and (31).

    Returns
    -------
    (n_f,) array [-]
    """
    omegas = np.asarray(omegas, dtype=float)
    system = model.chassis
    K_bar = model.chassis_stiffness(omegas)
    if kind == "paper":
        return np.linalg.norm(K_bar, "fro", axis=(1, 2)) / (
            omegas**2 * np.linalg.norm(system.M, "fro"))
    if kind == "mass_normalised":
        X = np.linalg.solve(system.M, K_bar)
        return np.linalg.norm(X, 2, axis=(1, 2)) / omegas**2
    raise ValueError(f"Bad value of kind: {kind!r}. Valid options are {RATIO_KINDS}.")


def mount_forces(model: CouplingModel, omegas, q) -> np.ndarray:
    """Forces transmitted by each mount to the chassis, in R.

    ``f_i(c) = K̄_i δ_i`` with the deflection ``δ_i = T_i(e) q(e) − T_i(c) q(c)`` (eq. 7).

    Parameters
    ----------
    model : CouplingModel
    omegas : (n_f,) array [rad/s]
    q : (n_f, 12) complex array [m, rad]

    Returns
    -------
    (n_f, n_mounts, 3) complex array [N]
    """
    omegas = np.asarray(omegas, dtype=float)
    out = np.empty((len(omegas), len(model.mounts), 3), dtype=complex)
    for i, mount in enumerate(model.mounts):
        delta = (q[:, :6] @ model.transfer("powerplant", mount.position).T
                 - q[:, 6:] @ model.transfer("chassis", mount.position).T)
        out[:, i] = np.einsum("fij,fj->fi", mount.complex_stiffness(omegas), delta)
    return out


def accelerations(omegas, q) -> np.ndarray:
    """``−ω² q``: accelerations of a response [m/s², rad/s²], same shape as ``q``."""
    omegas = np.asarray(omegas, dtype=float)
    return -(omegas**2)[:, None] * q


def kinetic_energy_distribution(M: np.ndarray, q) -> np.ndarray:
    """Share of the time-averaged kinetic energy per dof of a harmonic response [%].

    ``E_k = Re(conj(q_k) (M q)_k)``, normalised by its sum over the dofs (the factor ``ω²/4``
    cancels). Each row sums to 100; with products of inertia an entry can be slightly
    negative, as in the modal energy distribution.

    Parameters
    ----------
    M : (n, n) array
    q : (n_f, n) complex array

    Returns
    -------
    (n_f, n) array [%]
    """
    per_dof = np.real(np.conj(q) * (q @ M.T))
    total = per_dof.sum(axis=1, keepdims=True)
    return 100.0 * np.divide(per_dof, total, out=np.zeros_like(per_dof), where=total > 0.0)
