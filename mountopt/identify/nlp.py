"""The weighted least-squares NLP of model updating, in CasADi, solved by IPOPT.

Unknowns are the *scaled* parameters ``s ∈ [0, 1]ⁿ`` (each normalised to its bounds, so that
IPOPT sees numbers of order one whatever the units). For every target frequency ``f*_i`` of a
system, matched to the i-th mode of that system in ascending order (sorted matching, see
``docs/identify.md``), the residual is relative and weighted,

    r_i(s) = w_i (f_i(s) − f*_i) / f*_i,        f_i = √λ_i / 2π,

with ``λ`` the generalized eigenvalues of the system's ``(K, M)`` built by
:func:`mountopt.symbolic.symbolic_matrices` (the assembly of eqs. 1–13 shared with the analysis).
The objective is ``½ ‖r‖²`` under the bound constraints ``0 ≤ s ≤ 1``.

Derivatives are exact: ``∂λ/∂(K, M)`` from :func:`mountopt.symbolic.generalized_eigenvalues`
(eigenvector formula, no finite differences), chained by CasADi's algorithmic differentiation.
The Hessian given to IPOPT is the Gauss–Newton matrix ``JᵀJ`` of the exact Jacobian (positive
semi-definite, exact at a zero residual) or, on request, IPOPT's limited-memory approximation.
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

__all__ = ["map_status", "StartResult", "ResidualModel", "build_model", "solve_start"]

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
    """

    index: int
    scaled_start: np.ndarray
    scaled: np.ndarray
    return_status: str
    status: str
    iterations: int
    objective: float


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
        ``s ↦ r`` (scaled parameters to weighted relative residuals).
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
                residuals.append(w * (f - f_star) / f_star)
        r = ca.vertcat(*residuals)
        J = ca.jacobian(r, s)
        self.constraints = _physical_inertia(matrices, s)
        self.residuals = ca.Function("identify_residuals", [s], [r])
        self.jacobian = ca.Function("identify_jacobian", [s], [J])
        self.frequencies = ca.Function("identify_frequencies", [s], [ca.vertcat(*freqs)])
        self._r, self._J = r, J

    def solver(self, resume: bool = False) -> ca.Function:
        """The IPOPT solver of ``min ½‖r(s)‖²``, ``0 ≤ s ≤ 1``.

        Parameters
        ----------
        resume : bool
            A solver to resume from an end point: it does not push the start away from the
            bounds (IPOPT's default ``bound_push`` would move a fit that rests on a bound into
            another basin) and starts with a small barrier parameter.
        """
        st = self.settings
        s, r, J, g = self.symbol, self._r, self._J, self.constraints
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": st.max_iter, "tol": st.tol,
                 "acceptable_tol": max(1e3 * st.tol, 1e-8)}
        if resume:
            ipopt.update({"bound_push": 1e-10, "bound_frac": 1e-10, "mu_init": 1e-8})
        opts = {"print_time": False, "ipopt": ipopt}
        if st.hessian == "gauss-newton":
            # Gauss–Newton: the constraints are linear in s, so they add nothing to the Hessian.
            lam_f = ca.MX.sym("lam_f")
            lam_g = ca.MX.sym("lam_g", g.numel(), 1)
            hess = ca.triu(lam_f * ca.mtimes(J.T, J))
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
                resume: ca.Function | None = None, restarts: int = 2) -> StartResult:
    """Run IPOPT from one scaled start point and map its status.

    A start that ends without converging (stalled, iteration limit, failed step) is resumed
    from its end point with ``resume`` (:meth:`ResidualModel.solver` with ``resume=True``), at
    most ``restarts`` times: IPOPT's barrier starts afresh, which often gets a stalled
    least-squares fit going. The status reported is the last run's; ``iterations`` counts all.

    Parameters
    ----------
    solver : casadi.Function
        From :meth:`ResidualModel.solver`.
    index : int
    scaled_start : (n,) array [-]
    resume : casadi.Function, optional
        Solver for the resumed runs (none without it).
    restarts : int
    """
    n = scaled_start.size
    ng = solver.size1_in("lbg")
    point, iterations = np.asarray(scaled_start, dtype=float), 0
    best = None
    for run in range(1 + (restarts if resume is not None else 0)):
        solve = solver if run == 0 else resume
        solution = solve(x0=point, lbx=np.zeros(n), ubx=np.ones(n), lbg=np.zeros(ng),
                         ubg=np.full(ng, np.inf))
        stats = solve.stats()  # the run just made (a resumed run has its own stats)
        return_status = str(stats.get("return_status", "unknown"))
        iterations += int(stats.get("iter_count", 0))
        point = np.clip(np.array(solution["x"]).ravel(), 0.0, 1.0)
        result = (float(solution["f"]), point, return_status)
        # Keep the run with the lowest objective (a resumed run could wander off).
        if best is None or result[0] <= best[0] or map_status(return_status) == "converged":
            best = result
        if map_status(return_status) == "converged":
            break
    return StartResult(
        index=index,
        scaled_start=np.asarray(scaled_start, dtype=float).copy(),
        scaled=best[1],
        return_status=best[2],
        status=map_status(best[2]),
        iterations=iterations,
        objective=best[0],
    )
