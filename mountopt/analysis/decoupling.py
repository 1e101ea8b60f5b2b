"""Decoupling in the terms NVH engineers use: the elastic torque axis, the TRA–eTRA
misalignment, the elastic centre, and coincident (double) modes.

Beside the residual ρ of eq. (27) (``analysis/tra.py``), a mount layout is judged by:

* the **elastic torque axis** (eTRA): the axis about which the powerplant turns under a
  *static* torque about the crank, ``q_s = K(e)⁻¹ T_A`` with ``T_A = [0, 0, 0, a]`` (eq. 25).
  A small rigid displacement ``(u, θ)`` at G is a screw: a rotation θ about an axis through
  ``G + θ × u / |θ|²`` plus a slide ``(θ·u) / |θ|²`` [m/rad] along it (its *pitch*);
* the **TRA–eTRA misalignment**: the angle between the TRA (the *dynamic* axis, ``M(e)⁻¹ T_A``,
  eq. 26, through G) and the eTRA, and the distance from G to the eTRA. Both vanish together
  (with the pitch) exactly when eq. (27) holds: if ``K q = λ M q`` with ``M q = T_A`` then
  ``K⁻¹ T_A = q / λ``, and conversely;
* the **elastic centre** of the mounts: the point about which their translation–rotation
  coupling block is symmetric (Lončarić's centre of stiffness). Where a point exists at which
  the coupling vanishes (a force there only translates, a torque only rotates) it is that point;
  ``coupling_left`` measures how far the layout is from having one;
* **coincident modes**: two frequencies closer than :data:`COINCIDENT_RELATIVE_GAP` (relative).
  Their shapes, labels and energy shares are then not determined by the data (any combination
  of the pair is a mode); only the pair's summed energy distribution is.

The functions that take ``K_e`` run on NumPy arrays or CasADi expressions of ``K_e`` through
:mod:`mountopt.model.backend`, so the optimiser's ``tra_misalignment_deg`` uses the same formula
as the verifier.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import backend as bk
from .modal import ModalResult

__all__ = [
    "COINCIDENT_RELATIVE_GAP",
    "Screw",
    "DecouplingResult",
    "CoincidentModes",
    "torque_load",
    "screw_of",
    "etra_displacement",
    "misalignment_components",
    "misalignment_terms",
    "misalignment_deg",
    "elastic_centre",
    "coincident_modes",
    "tra_leak_bound",
    "decoupling_analysis",
]

COINCIDENT_RELATIVE_GAP = 1e-4
"""Two modes coincide when ``|f_j − f_i| ≤ 1e-4 · max(f_i, f_j)``.

Why 1e-4: a relative change η of the stiffness rotates the shapes of two modes a relative
frequency gap g apart by about η / (2 g) rad (first-order perturbation, eigenvalue gap 2 g λ).
With g < 1e-4, a change of the data in its 7th significant digit (η = 1e-7, far below what any
problem file or mount data sheet states) moves the energy shares by ~0.1 %, the last printed
digit: below that gap a label or a share is an artefact of round-off, not of the design."""


def torque_load(torque_axis) -> np.ndarray:
    """``T_A = [0, 0, 0, a]``: a unit torque about the crank axis ``a`` (eq. 25) [N·m]."""
    a = np.asarray(torque_axis, dtype=float)
    return np.concatenate([np.zeros(3), a / np.linalg.norm(a)])


@dataclass(frozen=True)
class Screw:
    """A small rigid displacement of the powerplant read as a rotation about an axis.

    Attributes
    ----------
    direction : (3,) array
        Unit vector of the axis, with a positive component along the torque axis.
    point : (3,) array [m]
        The point of the axis closest to G, in R.
    offset : (3,) array [m]
        ``point − G``.
    pitch : float [m/rad]
        Translation along the axis per radian of rotation (0 for a pure rotation).
    """

    direction: np.ndarray
    point: np.ndarray
    offset: np.ndarray
    pitch: float

    @property
    def distance_to_cg(self) -> float:
        """Distance from G to the axis [m]."""
        return float(np.linalg.norm(self.offset))


def screw_of(q, cg, torque_axis) -> Screw:
    """The axis of a rigid displacement ``q = [u, θ]`` at G (numeric).

    The displacement of a point p is ``u + θ × (p − G)`` (eq. 6); it is parallel to θ on the
    line through ``G + θ × u / |θ|²``.

    Parameters
    ----------
    q : (6,) array [m, rad]
    cg : (3,) array [m]
        G in R.
    torque_axis : (3,) array
        Orients the direction (positive along the crank).
    """
    q = np.asarray(q, dtype=float)
    u, theta = q[:3], q[3:]
    norm_sq = float(theta @ theta)
    offset = np.cross(theta, u) / norm_sq
    sign = 1.0 if float(theta @ np.asarray(torque_axis, dtype=float)) >= 0.0 else -1.0
    return Screw(direction=sign * theta / np.sqrt(norm_sq), point=np.asarray(cg) + offset,
                 offset=offset, pitch=float(theta @ u) / norm_sq)


def etra_displacement(K_e, torque_axis):
    """``q_s = K(e)⁻¹ T_A``: static displacement at G under a unit crank torque [m/N·m, rad/N·m].

    NumPy or CasADi ``K_e``.
    """
    return bk.solve(K_e, torque_load(torque_axis))


def misalignment_components(tra_axis, e) -> tuple:
    """``(‖d × e‖², d · e, ‖e‖²)`` for the unit TRA direction d and an eTRA rotation e.

    The one formula of the misalignment: ``atan2(‖d × e‖, d · e)``. NumPy or CasADi ``e``.
    """
    d = np.asarray(tra_axis, dtype=float)
    c = bk.cross(d, e)
    return bk.dot(c, c), bk.dot(d, e), bk.dot(e, e)


def misalignment_terms(K_e, tra_axis, torque_axis):
    """``(|d × e|², (d · e)², d · e)`` for the TRA direction d and the eTRA rotation e.

    ``e`` is the rotation part of :func:`etra_displacement` (not normalised). The misalignment is
    ``atan2(|d × e|, d · e)``; an optimiser poses ``|d × e|² ≤ tan²(limit) (d · e)²`` with
    ``d · e ≥ 0``, smooth everywhere (the angle itself is not differentiable at 0).
    NumPy or CasADi ``K_e``; ``tra_axis`` numeric (it depends on the inertia only).
    """
    cross_sq, along, _ = misalignment_components(tra_axis, etra_displacement(K_e, torque_axis)[3:])
    return cross_sq, along * along, along


def misalignment_deg(K_e, tra_axis, torque_axis) -> float:
    """Angle between the TRA and the eTRA [deg] (numeric ``K_e``), in [0, 180)."""
    cross_sq, _, along = misalignment_terms(K_e, tra_axis, torque_axis)
    return float(np.degrees(np.arctan2(np.sqrt(cross_sq), along)))


def _skew_vector(A: np.ndarray) -> np.ndarray:
    """The axial vector of the skew part of a 3×3 matrix."""
    S = 0.5 * (A - A.T)
    return np.array([S[2, 1], S[0, 2], S[1, 0]])


def _cross_matrix(r: np.ndarray) -> np.ndarray:
    """``[r]×`` with ``[r]× θ = r × θ``."""
    return np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])


def elastic_centre(K_e: np.ndarray, cg) -> tuple:
    """The mounts' elastic centre and the coupling left there.

    Taking the dofs at ``p = G + r`` instead of G (``u_G = u_p + r × θ``) changes the
    translation–rotation block to ``K_tr(p) = K_tt [r]× + K_tr``. The elastic centre is the ``r``
    making it symmetric (3 linear equations); where ``K_tr(p)`` can vanish, it vanishes there.

    Parameters
    ----------
    K_e : (6, 6) array
        Mount stiffness at G (eq. 10).
    cg : (3,) array [m]

    Returns
    -------
    point : (3,) array [m] or None
        The elastic centre in R; None when the translational stiffness cannot fix it (e.g. all
        mounts acting along one line).
    coupling_left : float [-]
        ``‖K_tr(p)‖_F / √(‖K_tt‖_F ‖K_rr‖_F)`` at that point: 0 when a force there only
        translates the powerplant (a true elastic centre); nan when ``point`` is None.
    """
    K = np.asarray(K_e, dtype=float)
    K_tt, K_tr, K_rr = K[:3, :3], K[:3, 3:], K[3:, 3:]
    # The map r -> skew vector of K_tt [r]x is linear: build its 3x3 matrix column by column.
    L = np.column_stack([_skew_vector(K_tt @ _cross_matrix(e)) for e in np.eye(3)])
    rhs = -_skew_vector(K_tr)
    s = np.linalg.svd(L, compute_uv=False)
    if s[-1] <= 1e-9 * s[0]:
        return None, float("nan")
    r = np.linalg.solve(L, rhs)
    left = K_tt @ _cross_matrix(r) + K_tr
    scale = np.sqrt(np.linalg.norm(K_tt) * np.linalg.norm(K_rr))
    return np.asarray(cg, dtype=float) + r, float(np.linalg.norm(left) / scale)


@dataclass(frozen=True)
class CoincidentModes:
    """A group of modes whose frequencies coincide (a multiple eigenvalue).

    Attributes
    ----------
    indices : tuple of int
        0-based mode indices, ascending.
    spread_hz : float [Hz]
        Largest minus smallest frequency of the group.
    energy_percent : (n_dof,) array [%]
        The group's energy distribution summed over its modes, divided by their number: the one
        energy table of the group that does not depend on how its shapes were chosen.
    """

    indices: tuple
    spread_hz: float
    energy_percent: np.ndarray

    def describe(self, dof_labels) -> str:
        """``"modes 3 and 4 coincide (Δf = 2e-09 Hz): together 61 % u_y, 39 % θ_x"``."""
        numbers = [str(i + 1) for i in self.indices]
        which = " and ".join(numbers) if len(numbers) == 2 else \
            ", ".join(numbers[:-1]) + " and " + numbers[-1]
        order = np.argsort(self.energy_percent)[::-1]
        shares = [f"{self.energy_percent[k]:.0f} % {dof_labels[k]}" for k in order[:3]
                  if self.energy_percent[k] >= 1.0]
        return (f"modes {which} coincide (Δf = {self.spread_hz:.2g} Hz): their shapes are not "
                f"determined separately; together {', '.join(shares)}")


def coincident_modes(modal: ModalResult, relative_gap: float = COINCIDENT_RELATIVE_GAP) -> tuple:
    """Groups of coincident modes of one system (see :data:`COINCIDENT_RELATIVE_GAP`).

    Parameters
    ----------
    modal : ModalResult
    relative_gap : float [-]

    Returns
    -------
    tuple of CoincidentModes
        Empty when every frequency is distinct.
    """
    f = np.asarray(modal.frequencies_hz, dtype=float)
    groups, current = [], [0]
    for i in range(1, f.size):
        if abs(f[i] - f[current[-1]]) <= relative_gap * max(abs(f[i]), abs(f[current[-1]])):
            current.append(i)
        else:
            groups.append(current)
            current = [i]
    groups.append(current)
    return tuple(
        CoincidentModes(indices=tuple(g), spread_hz=float(f[g[-1]] - f[g[0]]),
                        energy_percent=modal.energy_percent[:, g].mean(axis=1))
        for g in groups if len(g) > 1)


def tra_leak_bound(K_e: np.ndarray, M_e: np.ndarray, q, mode_index: int,
                   grounded: ModalResult) -> float:
    """Upper bound on ``1 − E``, the TRA mode's energy *off* the TRA, from ρ and the gaps.

    Write the mass-normalised TRA ``x = M^{1/2} q / ‖M^{1/2} q‖ = Σ c_j φ_j`` over the modes and
    ``λ = xᵀ A x`` (A the mass-normalised stiffness, λ = ω² of the Rayleigh frequency). Then
    ``‖A x − λ x‖² = Σ c_j² (λ_j − λ)²`` exactly, and with ``ρ = ‖A x − λ x‖ / ‖A x‖`` (eq. 27)

        1 − E = Σ_{j≠i} c_j²  ≤  (ρ ‖A x‖ / min_{j≠i} |λ_j − λ|)².

    A small ρ buys a pure TRA mode only when the other modes are far (in ω²) from the TRA
    frequency; two modes close together mix even at a small ρ.

    Returns
    -------
    float [-]
        The bound, capped at 1 (nan when only one mode exists).
    """
    q = np.asarray(q, dtype=float)
    Kq = np.asarray(K_e, dtype=float) @ q
    norm_sq = float(q @ M_e @ q)
    lam = float(q @ Kq) / norm_sq
    r = Kq - lam * (M_e @ q)
    residual_sq = float(r @ np.linalg.solve(M_e, r)) / norm_sq  # ‖Ax − λx‖² for a unit x
    others = np.delete(grounded.omegas**2, mode_index)
    if others.size == 0:
        return float("nan")
    gap = float(np.min(np.abs(others - lam)))
    return 1.0 if gap == 0.0 else float(min(1.0, residual_sq / gap**2))


@dataclass(frozen=True)
class DecouplingResult:
    """Decoupling of the grounded powerplant in engineering terms.

    Attributes
    ----------
    tra : Screw
        The torque roll axis (eq. 26): through G, pitch 0.
    etra : Screw or None
        The elastic torque axis; None when K(e) is singular (a free rigid-body motion).
    misalignment_deg : float [deg]
        Angle between TRA and eTRA (nan without an eTRA).
    cg_to_etra_m : float [m]
        Distance from G to the eTRA (nan without an eTRA).
    residual : float [-]
        ρ of eq. (27), as in :class:`~mountopt.analysis.tra.TRAResult`.
    tra_mode_index : int
        The grounded mode closest to the TRA (0-based).
    tra_mode_energy_fraction : float [-]
        Share of that mode's kinetic energy along the TRA.
    tra_mode_leak_bound : float [-]
        Upper bound on ``1 − tra_mode_energy_fraction`` from ρ and the frequency gaps
        (:func:`tra_leak_bound`).
    elastic_centre : (3,) array [m] or None
    elastic_centre_coupling_left : float [-]
        See :func:`elastic_centre`.
    coincident : tuple of CoincidentModes
        Coincident grounded modes.
    tra_mode_coincident : bool
        True when the TRA mode belongs to a coincident group: its energy fraction and label are
        then not meaningful.
    """

    tra: Screw
    etra: Screw | None
    misalignment_deg: float
    cg_to_etra_m: float
    residual: float
    tra_mode_index: int
    tra_mode_energy_fraction: float
    tra_mode_leak_bound: float
    elastic_centre: np.ndarray | None
    elastic_centre_coupling_left: float
    coincident: tuple
    tra_mode_coincident: bool

    def to_dict(self) -> dict:
        """JSON-ready values in engineer's units (mm, deg, %)."""
        def mm(v):
            return None if v is None else [float(x) * 1e3 for x in v]

        etra = self.etra
        return {
            "tra_direction": self.tra.direction.tolist(),
            "etra_direction": None if etra is None else etra.direction.tolist(),
            "etra_point_mm": None if etra is None else mm(etra.point),
            "etra_pitch_mm_per_rad": None if etra is None else 1e3 * etra.pitch,
            "misalignment_deg": self.misalignment_deg,
            "cg_to_etra_mm": 1e3 * self.cg_to_etra_m,
            "residual": self.residual,
            "tra_mode": self.tra_mode_index + 1,
            "tra_mode_energy_percent": 100.0 * self.tra_mode_energy_fraction,
            "tra_mode_leak_bound_percent": 100.0 * self.tra_mode_leak_bound,
            "tra_mode_coincident": self.tra_mode_coincident,
            "elastic_centre_mm": mm(self.elastic_centre),
            "elastic_centre_coupling_left": self.elastic_centre_coupling_left,
            "coincident_modes": [{"modes": [i + 1 for i in c.indices], "spread_hz": c.spread_hz}
                                 for c in self.coincident],
        }


def decoupling_analysis(K_e: np.ndarray, M_e: np.ndarray, cg, torque_axis, tra,
                        grounded: ModalResult) -> DecouplingResult:
    """eTRA, misalignment, elastic centre and coincident modes of a grounded powerplant.

    Parameters
    ----------
    K_e, M_e : (6, 6) arrays
        Powerplant stiffness and mass at G (eqs. 10, 13).
    cg : (3,) array [m]
        G in R.
    torque_axis : (3,) array
        Crank direction in R.
    tra : TRAResult
        From :func:`~mountopt.analysis.tra.tra_analysis`.
    grounded : ModalResult

    Returns
    -------
    DecouplingResult
    """
    cg = np.asarray(cg, dtype=float)
    tra_screw = screw_of(tra.direction, cg, torque_axis)
    K = np.asarray(K_e, dtype=float)
    s = np.linalg.svd(K, compute_uv=False)
    etra = None
    angle = distance = float("nan")
    if s[-1] > 1e-12 * s[0]:
        etra = screw_of(etra_displacement(K, torque_axis), cg, torque_axis)
        angle = misalignment_deg(K, tra_screw.direction, torque_axis)
        distance = etra.distance_to_cg
    centre, left = elastic_centre(K, cg)
    groups = coincident_modes(grounded)
    return DecouplingResult(
        tra=tra_screw, etra=etra, misalignment_deg=angle, cg_to_etra_m=distance,
        residual=float(tra.residual), tra_mode_index=int(tra.mode_index),
        tra_mode_energy_fraction=float(tra.energy_fraction),
        tra_mode_leak_bound=tra_leak_bound(K, M_e, tra.direction, tra.mode_index, grounded),
        elastic_centre=centre,
        elastic_centre_coupling_left=left, coincident=groups,
        tra_mode_coincident=any(tra.mode_index in g.indices for g in groups))
