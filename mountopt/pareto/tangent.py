"""First-order predictors along a Pareto front (``[optimize.pareto] predict``, docs/pareto.md).

At a verified optimum ``w*`` of the ε-problem ``min f(w)`` s.t. ``g(w) ∈ [lbg, ubg]``,
``lbw ≤ w ≤ ubw``, the optimum moves with the limits ``ε_j`` of the constrained terms as the
parametric sensitivity of the KKT conditions says (Fiacco 1976): on the active set ``C`` (the
equations, the active inequality rows, the active bounds), with ``H`` the Hessian of the
Lagrangian,

    [ H  Cᵀ ] [ dw ]   [ 0 ]
    [ C  0  ] [ dμ ] = [ r ]

with ``r`` zero for every active row but an active ε row, where it is the change of the
limit. An ε row is posed smoothly by its kind (``f_j / s_j ≤ ε_j / s_j``, or ``sin² θ ≤ sin² ε``
for the misalignment), a monotone function of the term held at its bound; its row of ``C`` is
here the gradient of the term itself (its row's physical value), so ``r_j = Δε_j`` in the
term's SI unit and the KKT matrix is the same up to the scaling of that row. Each column of
``S = dw/dε`` is the tangent of the Pareto set along one limit; an inactive ε limit has a zero
column (the optimum does not move: AUGMECON's jump).

``w*`` is rebuilt from the verified design (:meth:`~mountopt.nlp.formulation.LayoutNLP.start`:
the auxiliary blocks — eigenpairs, deflections, responses — from direct solves at ``x*``, one
analysis), so the multipliers are recomputed there as the least-squares solution of
stationarity on the active set (IPOPT's own belong to its eigenpair slots, which the rebuilt
point may order differently); the slacks, and IPOPT's multipliers, decide which rows are
active (:func:`active_rows`). The step (:meth:`Tangent.step`) adds the rows a linearised step
would cross, a second-order part from the rows' curvature, and aims the held rows
:data:`INSIDE` their bounds. The designs ``x_of(w* + dw)`` (clipped to the variable bounds) are
checked by the NumPy verifier, one model evaluation each, like interpolated designs: feasible
ones are labelled ``predicted``, never called optima.

Model evaluations, as everywhere in the sweep: the rebuilt start is one (an analysis), the KKT
pieces :data:`~mountopt.nlp.formulation.LayoutNLP.KKT_EVALUATIONS` (objective gradient,
constraint Jacobian, the rows' values' Jacobian, Lagrangian Hessian, the rows), so
:data:`TANGENT_EVALUATIONS` per front optimum, one per curvature call (one per pair of active
limits), and one verifier call per predicted design.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from ..nlp.builder import StartContext
from ..nlp.formulation import LayoutNLP

__all__ = ["Tangent", "active_rows", "sensitivity", "tangent", "offsets", "predicted_designs",
           "TANGENT_EVALUATIONS", "STATIONARITY_TOLERANCE", "KKT_TOLERANCE", "RADIUS_FRACTION",
           "ACTIVE_SLACK", "MAX_ADDED_ROUNDS"]

TANGENT_EVALUATIONS = 1 + LayoutNLP.KKT_EVALUATIONS
"""Model evaluations of one tangent before its curvature: the analysis behind the rebuilt
``w*`` and the KKT pieces; each curvature call (:attr:`Tangent.evaluations`) adds one."""

STATIONARITY_TOLERANCE = 1e-4
"""Largest relative stationarity residual ``‖∇f + Cᵀμ‖ / ‖∇f‖`` at the rebuilt ``w*`` for which
the tangent is used [-]: IPOPT stops at a dual infeasibility of ``tol`` (1e-8 scaled) and the
rebuilt auxiliaries agree with its own to round-off; a larger residual means the active set (or
the rebuilt point) is not IPOPT's, and the point gets no predictions."""

KKT_TOLERANCE = 1e-6
"""Largest relative residual of a direction's KKT system (:attr:`Tangent.kkt_residual`) for
which the tangent is used [-]. A direction solves ``[H Cᵀ; C 0]`` by least squares, which also
answers an inconsistent system (dependent active rows asked for different changes); there it
is no sensitivity, and the point gets no predictions. In the sweep of the shipped
pareto-4cyl (``mountopt pareto problems/pareto-4cyl.toml``, :func:`sensitivity` instrumented,
2026-12-15), the 17 directions had residuals of 4e-8 at most."""

RADIUS_FRACTION = 0.25
"""The predictions around a front optimum reach this fraction of the distance to its farthest
neighbour on the front (normalised constrained terms) [-]. Measured on pareto-4cyl (adaptive
6, predict 60, docs/pareto.md): 0.1 / 0.15 / 0.25 / 0.5 / 0.75 / 1.0 gave normalised
hypervolumes 1.1287 / 1.1305 / 1.1304 / 1.1209 / 1.1134 / 1.1059 with INSIDE = 1e-4, and
0.25 / 0.35 gave 1.1434 / 1.1395 with INSIDE = 5e-3: a farther reach covers more of the gaps, but
the third-order error then rejects more of the designs."""

_GOLDEN_ANGLE = np.pi * (3.0 - np.sqrt(5.0))


@dataclass(frozen=True)
class Tangent:
    """The first-order sensitivity of an ε-optimum to its limits, and what :meth:`step` needs.

    Attributes
    ----------
    w : (n_w,) array
        The optimum in IPOPT's variables (rebuilt from the verified design).
    directions : (n_w, m) array
        ``dw/dε_j`` on the active set at ``w`` [IPOPT units per SI unit of term j], one column
        per constrained term; zero for an inactive limit.
    active : (m,) bool array
        Which ε limits are active.
    residual : float [-]
        Relative stationarity residual at ``w`` with the least-squares multipliers.
    kkt_residual : float [-]
        The largest relative residual of the KKT systems of the directions
        (:func:`sensitivity`): a direction is a sensitivity only where it is round-off (NaN:
        not computed, and the tangent is not used).
    g, lbg, ubg : (n_g,) arrays
        The scaled rows at ``w`` and their bounds; ``J`` their Jacobian.
    lbw, ubw : (n_w,) arrays
        The variable bounds.
    H : (n_w, n_w) array
        The Lagrangian's Hessian.
    held_g, held_w : (n_g,), (n_w,) bool arrays
        The active rows and bounds (:func:`active_rows`), ε rows excluded.
    limit_rows : (m, n_w) array
        The gradient of each constrained term [its SI unit per IPOPT unit].
    limit_mask : (n_g,) bool array
        The rows of ``g`` that pose the ε limits (never held: their terms move instead).
    curvature_g, curvature_limits : (m, m, n_g), (m, m, m) arrays
        ``s_iᵀ ∇²c s_j`` of every row and of every constrained term along the directions
        ``s_i`` (zero for inactive limits): the second-order part of :meth:`step`.
    evaluations : int
        Model evaluations this tangent cost (the rebuilt optimum's analysis, the KKT pieces,
        one curvature call per pair of active limits).
    """

    w: np.ndarray
    directions: np.ndarray
    active: np.ndarray
    residual: float
    g: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray
    J: np.ndarray
    lbw: np.ndarray
    ubw: np.ndarray
    H: np.ndarray
    held_g: np.ndarray
    held_w: np.ndarray
    limit_rows: np.ndarray
    limit_mask: np.ndarray
    kkt_residual: float = np.nan
    curvature_g: np.ndarray = None
    curvature_limits: np.ndarray = None
    evaluations: int = 0
    clusters: np.ndarray = None

    def _solve(self, moved, held_g, held_w, target_g, target_w,
               with_residual: bool = False) -> np.ndarray | tuple:
        """The KKT step with the held rows at ``target_g``, the bounds at ``target_w`` and the
        active constrained terms moved by ``moved`` [SI] (:func:`sensitivity`)."""
        active = np.flatnonzero(self.active)
        rows_g, rows_w = np.flatnonzero(held_g), np.flatnonzero(held_w)
        clusters = np.zeros((0, len(self.w))) if self.clusters is None else self.clusters
        C = np.vstack([self.J[rows_g], self.limit_rows[active], np.eye(len(self.w))[rows_w],
                       clusters])
        rhs = np.concatenate([target_g[rows_g], np.asarray(moved, float)[active],
                              target_w[rows_w], np.zeros(len(clusters))])
        out = sensitivity(self.H, C, rhs[:, None], with_residual=with_residual)
        return (out[0][:, 0], out[1]) if with_residual else out[:, 0]

    def step(self, delta) -> np.ndarray:
        """``dw`` for the limits moved by ``delta`` [SI, per constrained term].

        The active rows and bounds are held, each active ε limit moves by its ``delta``
        (an inactive one cannot move the optimum). A row or bound the linearised step would
        cross is then held at its bound too, and the step solved again (at most
        :data:`MAX_ADDED_ROUNDS` rounds): the first-order optimum with the inequalities, as far
        as their linearisation tells, instead of a step out of the feasible set. Held rows can
        then outnumber what the variables can move: that system is solved by least squares (in
        the shipped sweep, measured as for :data:`KKT_TOLERANCE`, 488 of its 1 410 step solves
        had relative residuals above 1e-6, up to 0.43), so a step is a proposal, and only the
        verifier decides whether its design is kept.
        """
        held_g, held_w = self.held_g.copy(), self.held_w.copy()
        upper = np.abs(self.ubg - self.g) < np.abs(self.g - self.lbg)
        inward = np.where(upper, -1.0, 1.0)
        slack = np.minimum(np.abs(self.ubg - self.g), np.abs(self.g - self.lbg))
        # held inequality rows end at least INSIDE from their bound (equations exactly held)
        target_g = np.where(self.lbg == self.ubg, 0.0,
                            inward * np.maximum(INSIDE - slack, 0.0)) * held_g
        target_w = np.zeros(len(self.w))
        dw = self._solve(delta, held_g, held_w, target_g, target_w)
        for _ in range(MAX_ADDED_ROUNDS):
            moved_g, moved_w = self.g + self.J @ dw, self.w + dw
            high, low = moved_g > self.ubg - INSIDE, moved_g < self.lbg + INSIDE
            over_g = ~held_g & ~self.limit_mask & (high | low)
            over_w = ~held_w & ((moved_w > self.ubw) | (moved_w < self.lbw))
            if not (over_g.any() or over_w.any()):
                break
            target_g[over_g] = np.where(high, self.ubg - INSIDE, self.lbg + INSIDE)[over_g] \
                - self.g[over_g]
            target_w[over_w] = np.where(moved_w > self.ubw, self.ubw, self.lbw)[over_w] \
                - self.w[over_w]
            held_g |= over_g
            held_w |= over_w
            dw = self._solve(delta, held_g, held_w, target_g, target_w)
        if self.curvature_g is None:
            return dw
        # Second order: the held rows and the terms keep their first-order values to O(Δ³)
        # (the rows' curvature along the path, ½ Σ Δ_i Δ_j s_iᵀ∇²c s_j, taken back out).
        delta = np.asarray(delta, dtype=float)
        bend_g = 0.5 * np.einsum("i,j,ijk->k", delta, delta, self.curvature_g)
        bend_t = 0.5 * np.einsum("i,j,ijk->k", delta, delta, self.curvature_limits)
        return dw + self._solve(-bend_t, held_g, held_w, -bend_g, np.zeros(len(self.w)))


INSIDE = 5e-3
"""Where :meth:`Tangent.step` aims the held inequality rows: this far inside their bounds, in
IPOPT's scaled units [-] (rows O(1): a band row is ``λ/λ_ref``, an objective limit
``f/s``), so that the step's third-order error (large where two modes meet at a band edge)
and IPOPT's last few 1e-6 of slack stay on the feasible side. Measured on pareto-4cyl
(adaptive 6, predict 60, radius 0.25): 1e-4 / 1e-3 / 3e-3 / 5e-3 / 1e-2 / 3e-2 accepted 107 /
146 / 166 / 177 / 191 / 223 of 300 predicted designs, normalised hypervolume 1.1304 / 1.1395
/ 1.1419 / 1.1434 / 1.1429 / 1.1358: aimed farther inside, more are feasible but each is
farther from the front."""

MAX_ADDED_ROUNDS = 5
"""Rounds of :meth:`Tangent.step` that hold the rows and bounds a linearised step crosses."""

ACTIVE_SLACK = 1e-4
"""A row (or bound) within this of its bound, in IPOPT's scaled units (rows and variables are
O(1)), is held by the tangent [-]. IPOPT ends an active row a few 1e-6 from its bound (its
barrier parameter at ``tol`` = 1e-8 and the warm start's ``mu_init``); holding a row that
only nearly touches keeps the predictions on the feasible side of it."""


def active_rows(g, lbg, ubg, lam_g=None) -> np.ndarray:
    """Which constraint rows (or variable bounds) the tangent holds.

    Equations (``lbg == ubg``) always; an inequality row when its slack is at most
    :data:`ACTIVE_SLACK`, or, given IPOPT's multipliers, when its multiplier exceeds its slack
    (the interior-point iterates keep ``|λ| · slack ≈ μ``, so an active row has
    ``|λ| ≫ slack``). The slack decides first: IPOPT's multipliers of eigenvalue rows belong
    to its own slots, which the rebuilt optimum may order differently.

    Parameters
    ----------
    g, lbg, ubg : (n_g,) arrays
        Row values and bounds (scaled rows).
    lam_g : (n_g,) array, optional
        IPOPT's multipliers.

    Returns
    -------
    (n_g,) bool array
    """
    g, lbg, ubg = (np.asarray(a, dtype=float).ravel() for a in (g, lbg, ubg))
    slack = np.minimum(np.abs(g - lbg), np.abs(ubg - g))
    held = (lbg == ubg) | (slack <= ACTIVE_SLACK)
    if lam_g is not None:
        held |= np.abs(np.asarray(lam_g, dtype=float).ravel()) > slack
    return held


def sensitivity(H, C, rhs, *, with_residual: bool = False):
    """``dw`` of the KKT system ``[H Cᵀ; C 0] [dw; dμ] = [0; r]`` for each column of ``rhs``.

    Parameters
    ----------
    H : (n, n) array
        Hessian of the Lagrangian.
    C : (a, n) array
        Gradients of the active rows (and bounds).
    rhs : (a, m) array
        The change of each active row's bound, per column.
    with_residual : bool
        Also return the relative residual of the system.

    Returns
    -------
    dw : (n, m) array
        Least squares (the minimum-norm solution when the matrix is singular, e.g. dependent
        active rows).
    residual : float [-]
        Only with ``with_residual``: ``‖K z − b‖ / ‖b‖``, round-off where the system is
        consistent; larger where the rows asked for cannot all be held (more rows than the
        variables can move, or contradictory ones), and ``dw`` is then only their
        least-squares compromise.
    """
    H, C, rhs = (np.atleast_2d(np.asarray(a, dtype=float)) for a in (H, C, rhs))
    n, a = H.shape[0], C.shape[0]
    K = np.block([[H, C.T], [C, np.zeros((a, a))]])
    b = np.vstack([np.zeros((n, rhs.shape[1])), rhs])
    z = np.linalg.lstsq(K, b, rcond=None)[0]
    if not with_residual:
        return z[:n]
    return z[:n], float(np.linalg.norm(K @ z - b) / max(np.linalg.norm(b), 1e-300))


def _limit_groups(nlp: LayoutNLP, limits) -> list:
    """For each ε limit, ``(rows of g, index in the values)`` of the row group bounding it.

    The ε rows are the last inequality groups whose physical upper bound is the limit itself
    (the ε-problem appends them to the file's constraints, sorted stably by kind)."""
    offset = 0
    found = [None] * len(limits)
    for r in nlp.inequality_rows:
        size = int(r.value.numel())
        for j, eps in enumerate(limits):
            if size == 1 and np.isclose(r.upper, eps, rtol=1e-12, atol=0.0):
                found[j] = (np.arange(r.start, r.start + r.size), offset)
        offset += size
    for j, item in enumerate(found):
        if item is None:
            raise ValueError(f"no constraint row bounds the term at its limit {limits[j]:.6g}")
    return found


def tangent(nlp: LayoutNLP, x, multipliers: dict, limits) -> Tangent:
    """The sensitivity of the ε-problem ``nlp`` at its verified optimum ``x``.

    Parameters
    ----------
    nlp : LayoutNLP
        The ε-problem's NLP (its ε rows bound the constrained terms at ``limits``).
    x : (n,) array [SI]
        The verified optimum.
    multipliers : dict
        IPOPT's ``lam_g`` and ``lam_x`` there (with the slacks, they decide the active set).
    limits : sequence of float [SI]
        ``ε_j`` of the constrained terms.

    Returns
    -------
    Tangent
    """
    b = nlp.builder
    context = StartContext.at(nlp.space, x)  # the one analysis: as LayoutNLP.start
    w, p = b.initial(context), b.parameters(context)
    lbg, ubg = b.bounds_g()
    lbw, ubw = b.lbw, b.ubw
    grad, J, V = (np.array(v) for v in nlp.kkt(w, p))
    grad = grad.ravel()
    g = np.array(nlp.constraints(w, p)).ravel()
    held_g = active_rows(g, lbg, ubg, multipliers["lam_g"])
    held_w = active_rows(w, lbw, ubw, multipliers["lam_x"])  # fixed variables included
    # stationarity with the posed rows, ∇f + J_Aᵀ μ_g + E_Aᵀ μ_w = 0, by least squares
    rows_g, rows_w = np.flatnonzero(held_g), np.flatnonzero(held_w)
    A = np.vstack([J[rows_g], np.eye(len(w))[rows_w]])
    mu = np.linalg.lstsq(A.T, -grad, rcond=None)[0]
    residual = float(np.linalg.norm(grad + A.T @ mu) / max(np.linalg.norm(grad), 1e-300))
    lam = np.zeros(len(g))
    lam[rows_g] = mu[: len(rows_g)]
    H = np.array(nlp.lagrangian_hessian(w, p, lam))
    limit_mask = np.zeros(len(g), dtype=bool)
    limit_rows, active = np.zeros((len(limits), len(w))), np.zeros(len(limits), dtype=bool)
    groups = _limit_groups(nlp, limits)
    for j, (rows, value_index) in enumerate(groups):
        active[j] = bool(held_g[rows].any())
        limit_mask[rows] = True
        limit_rows[j] = V[value_index]  # the term itself held at its limit, not its posed rows
    t = Tangent(w, np.zeros((len(w), len(limits))), active, residual, g, lbg, ubg, J, lbw, ubw,
                H, held_g & ~limit_mask, held_w, limit_rows, limit_mask,
                clusters=cluster_rows(b, context, w))
    zero = np.zeros(len(g)), np.zeros(len(w))
    solved = [t._solve(np.eye(len(limits))[j], t.held_g, t.held_w, *zero, with_residual=True)
              if active[j] else (np.zeros(len(w)), 0.0) for j in range(len(limits))]
    directions = np.column_stack([dw for dw, _ in solved])
    # the curvature of every row along each pair of active directions (one call per pair)
    m = len(limits)
    curvature_g, curvature_limits = np.zeros((m, m, len(g))), np.zeros((m, m, m))
    calls = 0
    index = np.array([value_index for _, value_index in groups])
    for i in np.flatnonzero(active):
        for j in np.flatnonzero(active):
            if j < i:
                continue
            q_g, q_v = (np.array(v).ravel() for v in nlp.curvature(w, p, directions[:, i],
                                                                     directions[:, j]))
            calls += 1
            curvature_g[i, j] = curvature_g[j, i] = q_g
            curvature_limits[i, j] = curvature_limits[j, i] = q_v[index]
    return replace(t, directions=directions, kkt_residual=max(r for _, r in solved),
                   curvature_g=curvature_g,
                   curvature_limits=curvature_limits, evaluations=TANGENT_EVALUATIONS + calls)


CLUSTER = 1e-3
"""Eigenvalues closer than this, relative to the larger, are a cluster for the tangent [-]."""


def cluster_rows(builder, context, w) -> np.ndarray:
    """Rows ``ψ_bᵀ dψ_a = 0`` for every pair of a cluster of eigenvalues (:data:`CLUSTER`).

    The NLP's eigenpairs (:mod:`mountopt.nlp.modal`: ``Ψᵀ Ψ = I``, ``offdiag(Ψᵀ K̃ Ψ) = 0``) are
    regular where the eigenvalues are distinct, the rotation of ``ψ_a, ψ_b`` into each other
    weighted by ``λ_a − λ_b``. An optimum often brings two modes to one band edge; there that
    rotation is nearly free, and the tangent would turn the pair instead of keeping it
    together: ``ψ_bᵀ dK̃ ψ_a`` left free splits the pair at first order and one mode leaves the
    band. Holding the rotation makes ``ψ_bᵀ dK̃ ψ_a = 0``: the cluster moves as one.

    Parameters
    ----------
    builder : NLPBuilder
    context : StartContext
        The analysis at the optimum (its eigenvalues).
    w : (n_w,) array
        The optimum in IPOPT's variables (``Ψ`` blocks named ``psi_<system>``).

    Returns
    -------
    (r, n_w) array
    """
    rows, offset = [], 0
    for block in builder.blocks:
        size = int(block.symbol.numel())
        system = block.name[4:] if block.name.startswith("psi_") else None
        if system in context.analysis.systems:  # the nominal system (not a robust scenario's)
            lam = np.asarray(context.analysis.systems[system].omegas, dtype=float) ** 2
            n = len(lam)
            psi = np.asarray(w[offset: offset + size]).reshape(n, n, order="F")
            for a in range(n):
                for c in range(a + 1, n):
                    if abs(lam[a] - lam[c]) <= CLUSTER * max(abs(lam[a]), abs(lam[c])):
                        row = np.zeros(len(w))
                        row[offset + a * n: offset + (a + 1) * n] = psi[:, c]
                        rows.append(row)
        offset += size
    return np.array(rows).reshape(-1, len(w))


def offsets(count: int, dimensions: int, radius: float) -> np.ndarray:
    """``count`` deterministic offsets in a ball of ``radius`` (normalised limits).

    One dimension: ``±radius · i / ⌈count/2⌉``, alternating, ``i = 1, 2, …``. Two: Vogel's
    sunflower spiral, ``ρ_i = radius √((i + ½)/count)`` at the golden angle ``i · π(3 − √5)``
    (evenly spread over the disc for every count).

    Returns
    -------
    (count, dimensions) array [-]
    """
    if count <= 0 or dimensions == 0:
        return np.zeros((0, dimensions))
    if dimensions == 1:
        half = -(-count // 2)
        steps = np.repeat(np.arange(1, half + 1), 2)[:count] / half
        signs = np.tile([1.0, -1.0], half)[:count]
        return (radius * signs * steps)[:, None]
    i = np.arange(count)
    rho = radius * np.sqrt((i + 0.5) / count)
    angle = i * _GOLDEN_ANGLE
    return np.column_stack([rho * np.cos(angle), rho * np.sin(angle)])


def predicted_designs(nlp: LayoutNLP, t: Tangent, span, radius: float, count: int) -> tuple:
    """Designs predicted around an ε-optimum along its tangent.

    Parameters
    ----------
    nlp : LayoutNLP
        The ε-problem's NLP.
    t : Tangent
        Its tangent at the verified optimum (:func:`tangent`).
    span : (m,) array [SI]
        ``nadir − ideal`` of the constrained terms (the normalisation of the offsets).
    radius : float [-]
        The offsets' reach in normalised limits (:func:`offsets`).
    count : int
        Designs predicted (:func:`offsets` in the active limits; none if no limit is active).

    Returns
    -------
    designs : list of (n,) arrays [SI]
        ``x_of(w* + dw)`` of :meth:`Tangent.step`, clipped to the variable bounds; not
        verified yet.
    steps : list of (m,) arrays [SI]
        The ``Δε`` of each.
    """
    active = np.flatnonzero(t.active)
    designs, steps = [], []
    for offset in offsets(count, len(active), radius):
        step = np.zeros(len(t.active))
        step[active] = np.asarray(span, dtype=float)[active] * offset
        designs.append(nlp.x_of(t.w + t.step(step)))
        steps.append(step)
    return designs, steps
