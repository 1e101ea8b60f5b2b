"""The stiffness SDP as numbers: every constraint and objective term as a conic piece in ``s``.

This module is pure NumPy. It turns a :class:`~mountopt.design.spec.DesignProblem` at a fixed
geometry into pieces ``A s + b ∈ cone`` over the scaled stiffness variables ``s = x_s / k_ref``
(:mod:`mountopt.convex.scaling`); :mod:`mountopt.convex.model` gives them to cvxpy as
Parameters. The formulation, with the paper's equation numbers (docs/convex.md):

* every frequency of a system ≥ f_lo:  ``K − ω_lo² M ⪰ 0``  ⟺  ``K̃ − (ω_lo²/λ_ref) I ⪰ 0``;
* every frequency ≤ f_hi:  ``ω_hi² M − K ⪰ 0``;
* TRA decoupling, eq. (27) (with (28), (35) its special cases): with ``q̂ = Lᵀ q_TRA / ‖Lᵀ q_TRA‖``
  and ``N`` an orthonormal basis of ``q̂⊥``, ``r(s) = Nᵀ K̃(s) q̂`` is the mass-weighted residual and
  ``λ̃(s) = q̂ᵀ K̃(s) q̂`` the Rayleigh quotient, both linear in s. Exact decoupling is ``r = 0``.
  The verifier's residual is ``ρ = ‖r‖ / √(‖r‖² + λ̃²)``, so ``ρ ≤ ρ_max`` is exactly the
  second-order cone ``‖r‖ ≤ tan(arcsin ρ_max) λ̃``;
* the TRA frequency band: ``ω_lo² ≤ λ̃ λ_ref ≤ ω_hi²`` (linear);
* static compliance under a load F on the grounded powerplant:
  ``[[K, F], [Fᵀ, c]] ⪰ 0`` ⟺ ``Fᵀ K⁻¹ F ≤ c`` (Schur complement). When F acts along one dof i
  only (weight along Z, a torque about a coordinate axis), ``Fᵀ K⁻¹ F = F_i d_i ≥ 0`` with
  ``d = K⁻¹ F``, so ``|d_i| ≤ δ`` is exactly the LMI with ``c = |F_i| δ``. A limit on any other
  dof (or a load along several dofs) is not convex in K and is rejected;
* the chassis excitation per rad of TRA, ``f = K(ce) q_TRA`` (eqs. 33, 36), linear in s:
  ``|f_r| ≤ L_r`` as two linear inequalities ``1 ∓ f_r / L_r ≥ 0``, and ``L_r = 0`` as the
  equality ``f_r / R_r = 0`` with ``R_r`` the largest ``|f_r|`` over the box;
* stiffness bounds, and ``k ≥ 0`` for every local stiffness (never relaxed);
* ratios and shared stiffnesses are the design space's ties: they are the parametrisation.

What is *not* convex in the stiffnesses is refused beforehand (:mod:`mountopt.convex.convexity`).

Objectives (each divided by its verifier scale, :func:`mountopt.verify.objective_scales`):
``chassis_coupling`` (``‖L_c⁻¹ K(ce) q_TRA‖² / m_c``, the sums of eq. 36), ``baseline_distance``,
``total_stiffness`` (a weighted sum of squares plus a linear term), and ``tra_residual`` alone
(the quasi-convex ratio ρ, minimised exactly by the Charnes–Cooper transform in
:mod:`mountopt.convex.model`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from ..analysis.tra import tra_direction
from ..conventions import DOF_KEYS
from ..design.spec import (
    ChassisCouplingLimit,
    DesignProblem,
    FrequencyBand,
    StaticDeflectionLimit,
    TRAFrequencyBand,
    TRAResidualLimit,
)
from ..model.systems import vehicle_matrices
from ..units import DEG, MM, rad_s_from_hz
from ..verify import CHASSIS_COUPLING_UNITS
from ..verify.quantities import chassis_excitation_scale, static_load
from .basis import StiffnessBasis
from .convexity import SYSTEM_SIZES, band_sides, loaded_dof
from .scaling import Scaling, reference_stiffness, system_scaling

__all__ = ["Piece", "Formulation", "formulate", "PHYSICAL", "BOUNDS"]

PHYSICAL = "physical (k ≥ 0)"
"""Group of the non-negativity of every local stiffness: never relaxed by the diagnosis."""

BOUNDS = "stiffness bounds"
"""Group of the stiffness variables' bounds."""



@dataclass(frozen=True)
class Piece:
    """One conic constraint ``A s + b ∈ cone``.

    Attributes
    ----------
    group : str
        Constraint group (``"optimize.constraints[i]"``, :data:`BOUNDS` or :data:`PHYSICAL`);
        the infeasibility diagnosis relaxes whole groups.
    label : str
        What the group means, for messages.
    cone : {"zero", "nonneg", "soc", "psd"}
        ``soc``: the first row bounds the norm of the others. ``psd``: the rows are the
        column-major entries of a ``side × side`` matrix.
    A : (m, n_s) array
    b : (m,) array
    side : int
        Matrix side for ``psd`` (else 0).
    """

    group: str
    label: str
    cone: str
    A: np.ndarray
    b: np.ndarray
    side: int = 0

    def residual(self, s) -> np.ndarray:
        """``A s + b``."""
        return self.A @ s + self.b


@dataclass(frozen=True)
class Formulation:
    """The scaled SDP at one geometry.

    The objective in the model is ``‖Q s + q‖² + c·s + c0`` (``ratio`` is None), or the TRA
    residual ratio ``‖R s + r‖ / (a·s + a0)`` (``ratio = (R, r, a, a0)``), and the verifier's
    weighted objective is ``objective_scale ×`` the model's (after ρ's monotone map, see
    :meth:`objective_value`).

    Attributes
    ----------
    pieces : tuple of Piece
    Q, q, c : arrays
    c0 : float
    ratio : tuple or None
    ratio_weight : float
        ``w / scale`` of the tra_residual term (ratio mode only).
    objective_scale : float
        ``J_ref`` (direct mode only; 1 in ratio mode).
    k_ref : float [N/m]
    lower, upper : (n_s,) arrays
        Bounds of the scaled variables.
    basis : StiffnessBasis
    """

    pieces: tuple
    Q: np.ndarray
    q: np.ndarray
    c: np.ndarray
    c0: float
    ratio: tuple | None
    ratio_weight: float
    objective_scale: float
    k_ref: float
    lower: np.ndarray
    upper: np.ndarray
    basis: StiffnessBasis

    @property
    def size(self) -> int:
        """Number of scaled variables."""
        return self.lower.size

    @property
    def groups(self) -> tuple:
        """Relaxable groups, in problem order (bounds first; :data:`PHYSICAL` excluded)."""
        seen = []
        for p in self.pieces:
            if p.group != PHYSICAL and p.group not in seen:
                seen.append(p.group)
        return tuple(seen)

    def label(self, group: str) -> str:
        """The label of a group."""
        return next(p.label for p in self.pieces if p.group == group)

    def structure(self) -> tuple:
        """Shapes of every piece and objective array: equal ⟺ one cvxpy model fits both."""
        parts = [(p.group, p.cone, p.A.shape, p.side) for p in self.pieces]
        parts.append(("objective", self.Q.shape, self.c.shape, self.ratio is not None,
                      None if self.ratio is None else self.ratio[0].shape))
        return tuple(parts)

    def restricted(self, groups) -> "Formulation":
        """The same problem with only the pieces of ``groups`` (and :data:`PHYSICAL`)."""
        keep = set(groups) | {PHYSICAL}
        return dataclasses.replace(self, pieces=tuple(p for p in self.pieces if p.group in keep))

    def x_s(self, s) -> np.ndarray:
        """Stiffness variables [N/m] from the scaled ones."""
        return self.k_ref * np.asarray(s, dtype=float)

    def objective_value(self, s) -> float:
        """The verifier's weighted objective as the SDP models it, at scaled ``s``."""
        s = np.asarray(s, dtype=float)
        if self.ratio is not None:
            R, r, a, a0 = self.ratio
            res = float(np.linalg.norm(R @ s + r))
            lam = float(a @ s + a0)
            return self.ratio_weight * res / math.hypot(res, lam)
        quad = self.Q @ s + self.q
        return self.objective_scale * float(quad @ quad + self.c @ s + self.c0)


# --- pieces -------------------------------------------------------------------------------

def _matrix_piece(group, label, K, shift, sign, extra=None):
    """PSD piece of ``sign (K̃(s) + shift I)`` (optionally bordered by ``extra = (F̂, ĉ)``)."""
    n = K.constant.shape[0]
    const = sign * (K.constant + shift * np.eye(n))
    coeffs = sign * K.coefficients
    if extra is not None:
        vector, corner = extra
        side = n + 1
        big = np.zeros((side, side))
        big[:n, :n], big[:n, n], big[n, :n], big[n, n] = const, vector, vector, corner
        const = big
        grown = np.zeros((coeffs.shape[0], side, side))
        grown[:, :n, :n] = coeffs
        coeffs = grown
    side = const.shape[0]
    A = coeffs.reshape(coeffs.shape[0], side * side).T  # symmetric, so column-major = row-major
    return Piece(group, label, "psd", A, const.reshape(-1), side)


def _linear(group, label, cone, A, b):
    return Piece(group, label, cone, np.atleast_2d(A), np.atleast_1d(b).astype(float))


@dataclass(frozen=True)
class _TRA:
    lam_a: np.ndarray
    lam_b: float
    res_A: np.ndarray
    res_b: np.ndarray
    lam_ref: float


def _tra(basis: StiffnessBasis, grounded: Scaling) -> _TRA:
    q = tra_direction(basis.M_e, basis.torque_axis)
    qh = grounded.L.T @ q
    qh /= np.linalg.norm(qh)
    N = np.linalg.svd(qh[None, :])[2][1:].T  # 6 × 5: orthonormal basis of q̂⊥
    K = grounded.K
    lam_a = np.array([qh @ G @ qh for G in K.coefficients])
    res_A = np.array([N.T @ G @ qh for G in K.coefficients]).T  # 5 × n_s
    return _TRA(lam_a, float(qh @ K.constant @ qh), res_A, N.T @ K.constant @ qh,
                grounded.lam_ref)


def _fmt_hz(value):
    return f"{value:g} Hz"


def _band_label(c: FrequencyBand, lower: bool, upper: bool) -> str:
    which = f"every {c.system} mode" if c.mode is None else str(c.mode)
    parts = []
    if lower:
        parts.append(f"≥ {_fmt_hz(c.min_hz)}")
    if upper:
        parts.append(f"≤ {_fmt_hz(c.max_hz)}")
    return f"frequency_band: {which} {' and '.join(parts)}"


def _static_label(c: StaticDeflectionLimit, dof: int) -> str:
    limit = c.limits[dof]
    shown = f"{limit / MM:g} mm" if dof < 3 else f"{limit / DEG:g} deg"
    return f"static_deflection: |{DOF_KEYS[dof]}| ≤ {shown} under {c.load}"


@dataclass(frozen=True)
class _Excitation:
    """``f(s) = f0 + F s = K(ce) q_TRA`` [N/rad, N·m/rad] over the scaled variables s."""

    f0: np.ndarray
    F: np.ndarray  # 6 × n_s, per unit of s

    def reach(self, lower, upper) -> np.ndarray:
        """Largest ``|f_r|`` over the box ``lower ≤ s ≤ upper`` (exact: f is affine)."""
        centre, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
        return np.abs(self.f0 + self.F @ centre) + np.abs(self.F) @ half


def _excitation(basis: StiffnessBasis, k_ref: float) -> _Excitation:
    q = tra_direction(basis.M_e, basis.torque_axis)
    # (K(ce) q)_i = Σ_j K(ec)_ji q_j for the constant and for each coefficient matrix.
    return _Excitation(basis.K_ec.constant.T @ q,
                       k_ref * np.einsum("sji,j->is", basis.K_ec.coefficients, q))


def _coupling_label(c: ChassisCouplingLimit) -> str:
    parts = []
    for r, limit in enumerate(c.limits):
        if math.isfinite(limit):
            name = f"f_{DOF_KEYS[r]}"
            parts.append(f"{name} = 0" if limit == 0.0
                         else f"|{name}| ≤ {limit:g} {CHASSIS_COUPLING_UNITS[r]}")
    return f"chassis_coupling: {', '.join(parts)} (f = K(ce) q_TRA, eq. 36)"


def _coupling_pieces(group, c, excitation, lower, upper, scale, tol) -> list:
    """``|f_r| ≤ L_r`` (two rows ``1 ∓ f_r/L_r ≥ 0``) and ``f_r / R_r = 0`` for ``L_r = 0``.

    For ``L_r = 0``, with ``ε_r = tol × scale_r`` the verifier's slack: a component that moves by
    at most ε_r over the box is not posed as an equality (on its round-off it would be an
    arbitrary hyperplane). It is left out when it holds everywhere (``R_r ≤ ε_r``: a component
    that the layout makes 0, up to the round-off of the rotations), and otherwise posed as the
    verifier's own test ``|f_r| ≤ ε_r``, which then fails with a clean certificate (a constant
    equality that cannot hold is only "almost" infeasible for Clarabel).
    """
    label = _coupling_label(c)
    reach = excitation.reach(lower, upper)
    moves = np.abs(excitation.F) @ (upper - lower)
    f0, F = excitation.f0, excitation.F
    slack = tol * scale
    rows_A, rows_b = [], []
    for r, limit in enumerate(c.limits):
        if limit > 0.0 and math.isfinite(limit):
            rows_A += [-F[r] / limit, F[r] / limit]
            rows_b += [1.0 - f0[r] / limit, 1.0 + f0[r] / limit]
        elif limit == 0.0 and moves[r] <= slack[r] < reach[r]:
            rows_A += [-F[r] / reach[r], F[r] / reach[r]]
            rows_b += [(slack[r] - f0[r]) / reach[r], (slack[r] + f0[r]) / reach[r]]
    pieces = [_linear(group, label, "nonneg", np.array(rows_A), np.array(rows_b))] \
        if rows_A else []
    zero = [r for r, v in enumerate(c.limits) if v == 0.0 and moves[r] > slack[r]]
    if zero:
        pieces.append(_linear(group, label, "zero", F[zero] / reach[zero, None],
                              f0[zero] / reach[zero]))
    return pieces


def _constraint_pieces(problem, basis, scalings, tra, box) -> list:
    """Every constraint's pieces; ``box = (k_ref, lower, upper, x)`` of the formulation."""
    k_ref, s_lower, s_upper, x = box
    pieces = []
    for i, c in enumerate(problem.constraints):
        group = f"optimize.constraints[{i}]"
        if isinstance(c, FrequencyBand):
            lower, upper, _ = band_sides(c, SYSTEM_SIZES[c.system])
            sc = scalings[c.system]
            label = _band_label(c, lower, upper)
            if lower:
                w2 = rad_s_from_hz(c.min_hz) ** 2 / sc.lam_ref
                pieces.append(_matrix_piece(group, label, sc.K, -w2, 1.0))
            if upper:
                w2 = rad_s_from_hz(c.max_hz) ** 2 / sc.lam_ref
                pieces.append(_matrix_piece(group, label, sc.K, -w2, -1.0))
        elif isinstance(c, TRAResidualLimit):
            if c.max_residual == 0.0:
                pieces.append(_linear(group, "tra_residual: eq. (27) exactly (TRA decoupled)",
                                      "zero", tra.res_A, tra.res_b))
            elif c.max_residual < 1.0:
                t = math.tan(math.asin(c.max_residual))
                pieces.append(_linear(group, f"tra_residual: ρ ≤ {c.max_residual:g} (eq. 27)",
                                      "soc", np.vstack([t * tra.lam_a, tra.res_A]),
                                      np.concatenate([[t * tra.lam_b], tra.res_b])))
            # ρ ≤ 1 always holds: no piece.
        elif isinstance(c, TRAFrequencyBand):
            label = f"tra_frequency: {c.min_hz:g} ≤ f_TRA ≤ {c.max_hz:g} Hz"
            if c.min_hz > 0.0:
                w2 = rad_s_from_hz(c.min_hz) ** 2 / tra.lam_ref
                pieces.append(_linear(group, label, "nonneg", tra.lam_a, tra.lam_b - w2))
            if math.isfinite(c.max_hz):
                w2 = rad_s_from_hz(c.max_hz) ** 2 / tra.lam_ref
                pieces.append(_linear(group, label, "nonneg", -tra.lam_a, w2 - tra.lam_b))
        elif isinstance(c, StaticDeflectionLimit):
            sc = scalings["grounded"]
            load = static_load(problem.space.base, c.load, c.torque_N_m)
            dof = loaded_dof(load)
            limited = [j for j, v in enumerate(c.limits) if math.isfinite(v)]
            if not limited:
                continue
            white = sc.whiten(load)
            norm2 = float(white @ white)
            compliance = abs(load[dof]) * c.limits[dof]  # bound on Fᵀ K⁻¹ F [J]
            pieces.append(_matrix_piece(group, _static_label(c, dof), sc.K, 0.0, 1.0,
                                        extra=(white / math.sqrt(norm2),
                                               compliance * sc.lam_ref / norm2)))
        elif isinstance(c, ChassisCouplingLimit):
            vehicle = problem.space.vehicle(x)
            scale = chassis_excitation_scale(vehicle, vehicle_matrices(vehicle))
            pieces += _coupling_pieces(group, c, _excitation(basis, k_ref), s_lower, s_upper,
                                       scale, problem.settings.feasibility_tolerance)
    return pieces


def _objective(problem, basis, scalings, tra, scales, k_ref, x):
    """Rows of the sum of squares, linear term, constant (unscaled), and the ratio term."""
    space = problem.space
    rows_A, rows_b = [], []
    c = np.zeros(basis.size)
    c0 = 0.0
    ratio = None
    ratio_weight = 0.0
    exact_tra = any(isinstance(k, TRAResidualLimit) and k.max_residual == 0.0
                    for k in problem.constraints)
    for o in problem.objectives:
        if o.weight == 0.0:
            continue
        w = o.weight / scales[o.kind]
        if o.kind == "baseline_distance":
            scale = space.scale()
            x0 = space.baseline
            stiff = list(basis.variables)
            geometry = [j for j in range(space.size) if j not in stiff]
            step = (np.asarray(x, dtype=float)[geometry] - x0[geometry]) / scale[geometry]
            c0 += w * float(step @ step)
            root = math.sqrt(w)
            rows_A.append(np.diag(root * k_ref / scale[stiff]))
            rows_b.append(-root * x0[stiff] / scale[stiff])
        elif o.kind == "total_stiffness":
            c += w * k_ref * basis.local_factors.sum(axis=0)
            c0 += w * float(basis.local_constant.sum())
        elif o.kind == "chassis_coupling":
            excitation = _excitation(basis, k_ref)
            chassis = scalings["blocked_chassis"]
            root = math.sqrt(w / float(basis.M_c[0, 0]))
            rows_A.append(root * chassis.whiten(excitation.F))
            rows_b.append(root * chassis.whiten(excitation.f0))
        elif o.kind == "tra_residual":
            if exact_tra:
                continue  # ρ = 0 on the whole feasible set: a constant 0 term
            ratio = (tra.res_A, tra.res_b, tra.lam_a, tra.lam_b)
            ratio_weight = w
    Q = np.vstack(rows_A) if rows_A else np.zeros((0, basis.size))
    qv = np.concatenate(rows_b) if rows_b else np.zeros(0)
    return Q, qv, c, c0, ratio, ratio_weight


def formulate(problem: DesignProblem, basis: StiffnessBasis, x, scales: dict) -> Formulation:
    """The scaled SDP of ``problem`` at the geometry of ``basis``.

    Parameters
    ----------
    problem : DesignProblem
        Must pass :func:`mountopt.convex.convexity.check_convex`.
    basis : StiffnessBasis
        From :func:`mountopt.convex.basis.stiffness_basis` at the design ``x``.
    x : (n,) array
        The full design vector (its geometry enters the baseline-distance constant).
    scales : dict
        Objective divisors (:func:`mountopt.verify.objective_scales`).
    """
    space = problem.space
    idx = list(basis.variables)
    k_ref = reference_stiffness(space.upper[idx])
    lower, upper = space.lower[idx] / k_ref, space.upper[idx] / k_ref
    scalings = {"grounded": system_scaling(basis.K_e, basis.M_e, k_ref, upper)}
    if basis.K_c is not None:
        for name in ("blocked_chassis", "coupled"):
            K, M = basis.system(name)
            scalings[name] = system_scaling(K, M, k_ref, upper)
    tra = _tra(basis, scalings["grounded"])
    n = basis.size
    pieces = [_linear(BOUNDS, "stiffness bounds", "nonneg", np.vstack([np.eye(n), -np.eye(n)]),
                      np.concatenate([-lower, upper]))]
    moving = np.any(basis.local_factors != 0.0, axis=1)
    pieces.append(_linear(PHYSICAL, "every local stiffness ≥ 0", "nonneg",
                          basis.local_factors[moving], basis.local_constant[moving] / k_ref))
    pieces += _constraint_pieces(problem, basis, scalings, tra, (k_ref, lower, upper, x))
    s_mid = 0.5 * (lower + upper)
    Q, q, c, c0, ratio, ratio_weight = _objective(problem, basis, scalings, tra, scales, k_ref, x)
    quad = Q @ s_mid + q
    reference = abs(float(quad @ quad + c @ s_mid + c0))
    J_ref = reference if reference > 1e-300 and ratio is None else 1.0
    root = math.sqrt(J_ref)
    return Formulation(
        pieces=tuple(pieces), Q=Q / root, q=q / root, c=c / J_ref, c0=c0 / J_ref,
        ratio=ratio, ratio_weight=ratio_weight, objective_scale=J_ref, k_ref=k_ref,
        lower=lower, upper=upper, basis=basis,
    )
