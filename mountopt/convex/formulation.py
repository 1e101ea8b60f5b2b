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

from ..analysis.tra import tra_direction, tra_parts
from ..design.kinds import Cone, constraint_title, kind_of, objective_kind
from ..design.spec import DesignProblem
from ..model.systems import vehicle_matrices
from ..verify.quantities import chassis_excitation_scale
from ..design.robust import scenarios as robust_scenarios
from .basis import StiffnessBasis, stiffness_basis
from .scaling import Scaling, reference_stiffness, system_scaling

__all__ = ["Piece", "Formulation", "ConvexContext", "formulate", "PHYSICAL", "BOUNDS"]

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
        Constraint group: the constraint's title (its ``name``, else ``"constraint #i"``,
        1-based), :data:`BOUNDS` or :data:`PHYSICAL`; the infeasibility diagnosis relaxes whole
        groups.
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

def _matrix_cone(K, shift, sign, extra=None) -> Cone:
    """PSD cone of ``sign (K̃(s) + shift I)`` (optionally bordered by ``extra = (F̂, ĉ)``)."""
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
    return Cone("psd", A, const.reshape(-1), side)


def _linear_cone(cone, A, b) -> Cone:
    return Cone(cone, np.atleast_2d(A), np.atleast_1d(b).astype(float))


def _linear(group, label, cone, A, b):
    c = _linear_cone(cone, A, b)
    return Piece(group, label, c.cone, c.A, c.b)


@dataclass(frozen=True)
class _TRA:
    lam_a: np.ndarray
    lam_b: float
    res_A: np.ndarray
    res_b: np.ndarray
    lam_ref: float


def _tra(basis: StiffnessBasis, grounded: Scaling) -> _TRA:
    """Eq. (27) in the whitened coordinates of the grounded system, affine in s.

    With ``K̃ = L⁻¹ K L⁻ᵀ`` (``M̃ = I``) and ``q̂ = Lᵀ q_TRA / ‖Lᵀ q_TRA‖``, the parts of eq. (27)
    (:func:`mountopt.analysis.tra.tra_parts`) are linear in K̃: ``λ̃ = q̂ᵀ K̃ q̂`` and the residual,
    whose components in an orthonormal basis N of ``q̂⊥`` are ``r = Nᵀ (K̃ q̂ − λ̃ q̂)``.
    """
    q = tra_direction(basis.M_e, basis.torque_axis)
    qh = grounded.L.T @ q
    qh /= np.linalg.norm(qh)
    N = np.linalg.svd(qh[None, :])[2][1:].T  # 6 × 5: orthonormal basis of q̂⊥
    K = grounded.K
    eye = np.eye(qh.size)
    parts = [tra_parts(G, eye, qh) for G in K.coefficients]
    constant = tra_parts(K.constant, eye, qh)
    lam_a = np.array([lam for _, lam, _ in parts])
    res_A = np.array([N.T @ r for _, _, r in parts]).T  # 5 × n_s
    return _TRA(lam_a, float(constant[1]), res_A, N.T @ constant[2], grounded.lam_ref)


class _Objective:
    """The convex objective as the kinds add to it: ``‖Q s + q‖² + c·s + c0`` or a ratio."""

    def __init__(self, size: int):
        self.rows_A, self.rows_b = [], []
        self.c = np.zeros(size)
        self.c0 = 0.0
        self.ratio = None
        self.ratio_weight = 0.0

    def squares(self, A, b) -> None:
        """Add ``‖A s + b‖²``."""
        self.rows_A.append(A)
        self.rows_b.append(b)


class ConvexContext:
    """What a kind's convex form is built from (NumPy only; :mod:`.model` makes it cvxpy).

    Attributes
    ----------
    problem : DesignProblem
    basis : StiffnessBasis
    scalings : dict
        System name → :class:`~mountopt.convex.scaling.Scaling` (whitened affine K̃(s)).
    tra : _TRA
        Eq. (27)'s affine parts in s (:func:`_tra`).
    k_ref : float [N/m]
    lower, upper : (n_s,) arrays
        Bounds of the scaled variables s.
    x : (n,) array
        The full design vector (its geometry).
    tolerance : float
        The verifier's relative feasibility tolerance.
    objective : _Objective
    """

    def __init__(self, problem, basis, scalings, tra, k_ref, lower, upper, x):
        self.problem, self.basis, self.scalings, self.tra = problem, basis, scalings, tra
        self.k_ref, self.lower, self.upper, self.x = k_ref, lower, upper, x
        self.tolerance = problem.settings.feasibility_tolerance
        self.objective = _Objective(basis.size)

    matrix_cone = staticmethod(_matrix_cone)
    linear_cone = staticmethod(_linear_cone)

    def tra_direction(self) -> np.ndarray:
        return tra_direction(self.basis.M_e, self.basis.torque_axis)

    def excitation_scale(self) -> np.ndarray:
        """The verifier's scales of ``f = K(ce) q_TRA`` at this geometry."""
        vehicle = self.problem.space.vehicle(self.x)
        return chassis_excitation_scale(vehicle, vehicle_matrices(vehicle))


def _constraint_pieces(constraints, ctx: ConvexContext, suffix: str = "") -> list:
    """The pieces of ``(index, constraint)`` pairs, by their registered kinds; one group per
    constraint (its title), a robust scenario's pieces in the same group (``suffix``: its name)."""
    pieces = []
    for i, c in constraints:
        form = kind_of(c).convex_form(c, ctx)
        if form is None:
            continue
        group = constraint_title(c, i)
        label = f"{form.label} @ {suffix}" if suffix else form.label
        pieces += [Piece(group, label, k.cone, k.A, k.b, k.side) for k in form.cones]
    return pieces


def _scalings(basis: StiffnessBasis, k_ref: float, upper) -> dict:
    """System name → :class:`Scaling` of every system the basis has."""
    scalings = {"grounded": system_scaling(basis.K_e, basis.M_e, k_ref, upper)}
    if basis.K_c is not None:
        for name in ("blocked_chassis", "coupled"):
            K, M = basis.system(name)
            scalings[name] = system_scaling(K, M, k_ref, upper)
    return scalings


def _scenario_pieces(problem, x, k_ref, lower, upper) -> list:
    """A robust design's pieces at each scenario's rates (design/robust.py): the monotone
    bands' lower sides at ``k_lo`` (``K(k_lo) − ω_lo² M ⪰ 0``), their upper sides at ``k_hi``
    (``ω_hi² M − K(k_hi) ⪰ 0``), the other constraints at the exchange points."""
    pieces = []
    for scenario in robust_scenarios(problem):
        basis = stiffness_basis(problem.space, x, scenario.point)
        scalings = _scalings(basis, k_ref, upper)
        ctx = ConvexContext(problem, basis, scalings, _tra(basis, scalings["grounded"]), k_ref,
                            lower, upper, x)
        pieces += _constraint_pieces(scenario.constraints, ctx, scenario.name)
    return pieces


def _objective(problem, ctx: ConvexContext, scales):
    """Rows of the sum of squares, linear term, constant (unscaled), and the ratio term."""
    for o in problem.objectives:
        if o.weight == 0.0:
            continue
        kind = objective_kind(o)
        kind.convex_term(o, ctx, o.weight / scales[kind.key(o)])
    acc = ctx.objective
    Q = np.vstack(acc.rows_A) if acc.rows_A else np.zeros((0, ctx.basis.size))
    qv = np.concatenate(acc.rows_b) if acc.rows_b else np.zeros(0)
    return Q, qv, acc.c, acc.c0, acc.ratio, acc.ratio_weight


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
    scalings = _scalings(basis, k_ref, upper)
    tra = _tra(basis, scalings["grounded"])
    n = basis.size
    pieces = [_linear(BOUNDS, "stiffness bounds", "nonneg", np.vstack([np.eye(n), -np.eye(n)]),
                      np.concatenate([-lower, upper]))]
    moving = np.any(basis.local_factors != 0.0, axis=1)
    pieces.append(_linear(PHYSICAL, "every local stiffness ≥ 0", "nonneg",
                          basis.local_factors[moving], basis.local_constant[moving] / k_ref))
    ctx = ConvexContext(problem, basis, scalings, tra, k_ref, lower, upper, x)
    pieces += _constraint_pieces(enumerate(problem.constraints), ctx)
    pieces += _scenario_pieces(problem, x, k_ref, lower, upper)
    s_mid = 0.5 * (lower + upper)
    Q, q, c, c0, ratio, ratio_weight = _objective(problem, ctx, scales)
    quad = Q @ s_mid + q
    reference = abs(float(quad @ quad + c @ s_mid + c0))
    J_ref = reference if reference > 1e-300 and ratio is None else 1.0
    root = math.sqrt(J_ref)
    return Formulation(
        pieces=tuple(pieces), Q=Q / root, q=q / root, c=c / J_ref, c0=c0 / J_ref,
        ratio=ratio, ratio_weight=ratio_weight, objective_scale=J_ref, k_ref=k_ref,
        lower=lower, upper=upper, basis=basis,
    )
