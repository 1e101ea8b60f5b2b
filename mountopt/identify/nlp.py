"""The weighted least-squares NLP of model updating, in CasADi, solved by IPOPT.

Unknowns are the *scaled* parameters ``s ∈ [0, 1]ⁿ`` (each normalised to its bounds, so that
IPOPT sees numbers of order one whatever the units). For every target frequency ``f*_i`` of a
system, matched to the i-th mode of that system in ascending order (sorted matching, see
``docs/identify.md``), the residual is relative, weighted and counted in units of
:data:`RESIDUAL_UNIT` ``u`` (0.5 %, a typical modal-test accuracy),

    r_i(s) = w_i (f_i(s) − f*_i) / (u f*_i),        f_i = √λ_i / 2π,

with ``λ`` the generalized eigenvalues of the system's ``(K, M)`` built by
:func:`mountopt.symbolic.symbolic_matrices` (the assembly of eqs. 1–13 shared with the analysis).
The objective is ``½ ‖r‖²`` under the bound constraints ``0 ≤ s ≤ 1``: of order one when the
misfit is of the order of a measurement accuracy. ``u`` is a fixed unit, not the stated
accuracy ``identify.frequency_accuracy_percent``, so that the fit does not depend on what is
said about the data (only the uncertainties do, :mod:`mountopt.identify.identifiability`).

Derivatives are exact: ``∂λ/∂(K, M)`` from :func:`mountopt.symbolic.generalized_eigenvalues`
(eigenvector formula, no finite differences), chained by CasADi's algorithmic differentiation.
The Hessian given to IPOPT is the Gauss–Newton matrix ``JᵀJ`` of the exact Jacobian (positive
semi-definite, exact at a zero residual) plus a small Levenberg term (:data:`LEVENBERG`), or, on
request, IPOPT's limited-memory approximation.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..model.bodies import Vehicle
from ..nlp.status import SUCCESS
from ..nlp.status import map_status as ipopt_status
from ..model.fields import field_value
from ..symbolic import generalized_eigenvalues, symbolic_matrices
from .settings import IdentifySettings

__all__ = ["map_status", "StartResult", "ResidualModel", "build_model", "solve_start",
           "LEVENBERG", "MU_INIT", "RESIDUAL_UNIT"]

RESIDUAL_UNIT = 0.005
"""Relative frequency error [-] that is one unit of the NLP's residuals (0.5 %)."""

LEVENBERG = 1e-10
"""Levenberg term added to the Gauss–Newton Hessian, ``JᵀJ + ε I`` with ``ε = LEVENBERG / u²``.

In relative-residual units (``u = 1``) it damps only steps along directions whose singular
value is below about ``√1e-10 = 1e-5`` per unit of scaled parameter, that is directions along
which the frequencies do not move (a family of exact fits): without it, IPOPT's step along such
a direction of a near-singular ``JᵀJ`` is unbounded and throws an exact fit away.
"""

EXPLORE_TOL = 1e-2
"""Factor on ``tol`` for the ``"explore"`` runs, whose objective is in relative units: 1e-10 at
the default ``tol`` (1e-8), the tolerance of every run before issue 17."""

MU_INIT = 1e-8
"""IPOPT's initial barrier parameter (IPOPT's default is 0.1).

The objective is ½χ², which vanishes at an exact fit: a barrier of 0.1 would outweigh it and
pull every start towards the middle of the bounds, losing a start near a solution (issue 17).
"""

def map_status(return_status: str) -> str:
    """IPOPT ``return_status`` → ``"converged"``, ``"infeasible"`` or ``"failed"``.

    One status table serves every IPOPT call in mountopt (:data:`mountopt.nlp.status.IPOPT_STATUS`,
    where any unknown string is a failure); an identification start counts as ``"converged"``
    when IPOPT claims a local optimum there (its ``SUCCESS`` set). Even then it is accepted only
    after the NumPy analysis of the identified vehicle meets the tolerance
    (:mod:`mountopt.identify.run`).
    """
    status = ipopt_status(return_status)
    return "converged" if status in SUCCESS else status


@dataclass(frozen=True)
class StartResult:
    """What IPOPT returned for one start (before the NumPy re-check).

    Attributes
    ----------
    index : int
        0 for the file's own values, then 1, 2, ... for the seeded random starts.
    scaled_start, scaled : (n,) arrays [-]
        Start and end point in scaled parameters.
    return_status : str
        IPOPT's own status string.
    status : str
        :func:`map_status` of it.
    iterations : int
    objective : float
        ``½ ‖r‖²`` at the end point, as evaluated by CasADi.
    strategy : str
        ``"keep"`` or ``"explore"`` (:meth:`ResidualModel.solver`): every start is solved
        both ways.
    """

    index: int
    scaled_start: np.ndarray
    scaled: np.ndarray
    return_status: str
    status: str
    iterations: int
    objective: float
    strategy: str = "keep"


def parameter_symbols(vehicle: Vehicle, settings: IdentifySettings, values):
    """Field → CasADi column with the parameters (SI) in place of the freed components.

    Parameters
    ----------
    vehicle : Vehicle
        Supplies the components that stay fixed.
    settings : IdentifySettings
    values : casadi column
        The parameters in SI, in the order of ``settings.parameters``.
    """
    entries = {}
    for j, p in enumerate(settings.parameters):
        for field, factor in zip(p.fields, p.factors, strict=True):
            if field not in entries:
                entries[field] = [ca.MX(v) for v in field_value(vehicle, field)]
            entries[field][p.index] = factor * values[j]
    return {field: ca.vertcat(*column) for field, column in entries.items()}


def parameter_values(vehicle: Vehicle, settings: IdentifySettings, values) -> dict:
    """Field → NumPy array, the numeric twin of :func:`parameter_symbols` (SI)."""
    fields = {}
    for p, v in zip(settings.parameters, np.asarray(values, dtype=float), strict=True):
        for field, factor in zip(p.fields, p.factors, strict=True):
            if field not in fields:
                fields[field] = field_value(vehicle, field).astype(float)
            fields[field][p.index] = factor * v
    return fields


class ResidualModel:
    """CasADi functions of the weighted residuals and their exact Jacobian.

    Parameters
    ----------
    vehicle : Vehicle
    settings : IdentifySettings

    Attributes
    ----------
    residuals : casadi.Function
        ``s ↦ r`` (scaled parameters to weighted relative residuals in units of the
        :data:`RESIDUAL_UNIT`).
    jacobian : casadi.Function
        ``s ↦ ∂r/∂s``.
    frequencies : casadi.Function
        ``s ↦`` the matched model frequencies [Hz], in target order.
    """

    def __init__(self, vehicle: Vehicle, settings: IdentifySettings):
        self.settings = settings
        n = len(settings.parameters)
        s = ca.MX.sym("s", n)
        self.symbol = s
        si = ca.vertcat(*[p.from_scaled(s[j]) for j, p in enumerate(settings.parameters)])
        matrices = symbolic_matrices(vehicle, parameter_symbols(vehicle, settings, si))
        pairs = {"grounded": lambda: (matrices.K_e, matrices.M_e),
                 "blocked_chassis": lambda: (matrices.K_c, matrices.M_c),
                 "coupled": lambda: (matrices.K, matrices.M)}
        eigen = {}
        freqs, residuals = [], []
        for target in settings.targets:
            if target.system not in eigen:
                eigen[target.system] = generalized_eigenvalues(*pairs[target.system]())
            lam = eigen[target.system]
            for i, f_star, w in zip(target.modes, target.frequencies_hz, target.weights,
                                    strict=True):
                # fmax guards √ at a free (zero-stiffness) mode; the bounds keep λ > 0 otherwise.
                f = ca.sqrt(ca.fmax(lam[int(i)], 1e-12)) / (2.0 * np.pi)
                freqs.append(f)
                residuals.append(w * (f - f_star) / (RESIDUAL_UNIT * f_star))
        r = ca.vertcat(*residuals)
        J = ca.jacobian(r, s)
        self.constraints = _physical_inertia(matrices, s)
        self.residuals = ca.Function("identify_residuals", [s], [r])
        self.jacobian = ca.Function("identify_jacobian", [s], [J])
        self.frequencies = ca.Function("identify_frequencies", [s], [ca.vertcat(*freqs)])
        self._r, self._J = r, J
        self._levenberg = LEVENBERG / RESIDUAL_UNIT**2

    def solver(self, kind: str = "keep") -> ca.Function:
        """The IPOPT solver of ``min ½‖r(s)‖²``, ``0 ≤ s ≤ 1``.

        Parameters
        ----------
        kind : {"keep", "explore", "resume"}
            ``"keep"``: barrier parameter :data:`MU_INIT` and no IPOPT scaling (the problem is
            scaled by construction: parameters to their bounds, residuals to
            :data:`RESIDUAL_UNIT`, so ``tol`` is a tolerance on ``Jᵀr`` in those units); a
            start near a solution stays there. ``"explore"``: IPOPT's default barrier (0.1)
            and gradient-based scaling, whose central path pulls the start towards the middle
            of the bounds; from a start far from any solution it often reaches a better basin.
            ``"resume"``: as ``"keep"``, and it does not push the start away from the bounds
            (IPOPT's default ``bound_push`` would move a fit that rests on a bound into
            another basin).
        """
        st = self.settings
        s, r, J, g = self.symbol, self._r, self._J, self.constraints
        if kind not in ("keep", "explore", "resume"):
            raise ValueError(f"kind must be 'keep', 'explore' or 'resume', not {kind!r}")
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": st.max_iter, "tol": st.tol,
                 "acceptable_tol": max(1e3 * st.tol, 1e-8)}
        if kind == "explore":
            # IPOPT sees the objective in relative units (½‖e‖²), as with its default barrier.
            ipopt.update({"obj_scaling_factor": RESIDUAL_UNIT**2,
                          "tol": st.tol * EXPLORE_TOL,
                          "acceptable_tol": max(1e3 * st.tol * EXPLORE_TOL, 1e-8)})
        else:
            ipopt.update({"mu_init": MU_INIT, "nlp_scaling_method": "none"})
        if kind == "resume":
            ipopt.update({"bound_push": 1e-10, "bound_frac": 1e-10})
        opts = {"print_time": False, "ipopt": ipopt}
        if st.hessian == "gauss-newton":
            # Gauss–Newton: the constraints are linear in s, so they add nothing to the Hessian.
            lam_f = ca.MX.sym("lam_f")
            lam_g = ca.MX.sym("lam_g", g.numel(), 1)
            gn = ca.mtimes(J.T, J) + self._levenberg * ca.MX.eye(s.numel())
            hess = ca.triu(lam_f * gn)
            opts["hess_lag"] = ca.Function("nlp_hess_l", [s, ca.MX.sym("p", 0, 1), lam_f, lam_g],
                                           [hess], ["x", "p", "lam_f", "lam_g"],
                                           ["triu_hess_gamma_x_x"])
        else:
            ipopt["hessian_approximation"] = "limited-memory"
        return ca.nlpsol("identify", "ipopt", {"x": s, "f": 0.5 * ca.dot(r, r), "g": g}, opts)


def _physical_inertia(matrices, s) -> ca.MX:
    """Triangle inequalities ``J_aa + J_bb − J_cc ≥ 0`` on both bodies' inertia diagonals.

    They are linear in the inertia entries (so in ``s``), necessary for a physical tensor and
    sufficient for a diagonal one; the NumPy check of the result tests the principal moments.
    Rows that do not depend on the unknowns are left out (IPOPT dislikes constant rows).
    """
    rows = []
    for M in (matrices.M_e, matrices.M_c):
        if M is None:
            continue
        d = [M[3 + k, 3 + k] for k in range(3)]
        rows += [d[0] + d[1] - d[2], d[1] + d[2] - d[0], d[2] + d[0] - d[1]]
    rows = [row for row in rows if ca.depends_on(row, s)]
    return ca.vertcat(*rows) if rows else ca.MX(0, 1)


def build_model(vehicle: Vehicle, settings: IdentifySettings) -> ResidualModel:
    """The :class:`ResidualModel` of a vehicle and its settings."""
    return ResidualModel(vehicle, settings)


def solve_start(solver: ca.Function, index: int, scaled_start: np.ndarray,
                resume: ca.Function | None = None, restarts: int = 2,
                strategy: str = "keep") -> StartResult:
    """Run IPOPT from one scaled start point and map its status.

    A run that ends without converging (stalled, iteration limit, failed step) is resumed from
    its end point with ``resume`` (:meth:`ResidualModel.solver` with ``kind="resume"``), at
    most ``restarts`` times: IPOPT's barrier starts afresh, which often gets a stalled
    least-squares fit going. The status reported is the kept run's; ``iterations`` counts all.

    Parameters
    ----------
    solver : casadi.Function
        From :meth:`ResidualModel.solver` (``"keep"`` or ``"explore"``).
    index : int
    scaled_start : (n,) array [-]
    resume : casadi.Function, optional
        Solver for the resumed runs (none without it).
    restarts : int
    strategy : str
        The solver's kind, recorded in the result.
    """
    start = np.asarray(scaled_start, dtype=float)
    n = start.size
    ng = solver.size1_in("lbg")
    iterations = 0

    def run(solve, point):
        nonlocal iterations
        solution = solve(x0=point, lbx=np.zeros(n), ubx=np.ones(n), lbg=np.zeros(ng),
                         ubg=np.full(ng, np.inf))
        stats = solve.stats()  # the run just made (each solver has its own stats)
        iterations += int(stats.get("iter_count", 0))
        return (float(solution["f"]), np.clip(np.array(solution["x"]).ravel(), 0.0, 1.0),
                str(stats.get("return_status", "unknown")))

    best = run(solver, start)
    for _ in range(restarts if resume is not None else 0):
        if map_status(best[2]) == "converged":
            break
        result = run(resume, best[1])
        # Keep the run with the lowest objective (a resumed run could wander off).
        if result[0] <= best[0] or map_status(result[2]) == "converged":
            best = result
    return StartResult(
        index=index,
        scaled_start=start.copy(),
        scaled=best[1],
        return_status=best[2],
        status=map_status(best[2]),
        iterations=iterations,
        objective=best[0],
        strategy=strategy,
    )
