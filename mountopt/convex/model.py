"""The cvxpy model of the stiffness SDP, solved by Clarabel (the only module importing cvxpy).

Every number of a :class:`~mountopt.convex.formulation.Formulation` enters as a cvxpy
``Parameter``, and every expression is DPP (a parameter times a variable), so a re-solve after a
change of geometry, bounds or targets only refills the parameters: cvxpy's cached
affine map replaces the canonicalisation (``benchmarks/bench_convex.py`` measures it).

The problem is solved through ``get_problem_data`` / ``solve_via_data`` rather than
``Problem.solve`` so that Clarabel's own status (``"Solved"``, ``"AlmostSolved"``, …) and its
primal and dual objectives reach the status table of :mod:`mountopt.convex.status`.

Charnes–Cooper transform (tra_residual as the objective). The verifier's residual
``ρ = ‖r‖ / √(‖r‖² + λ̃²)`` is increasing in ``‖r(s)‖ / λ̃(s)``, a ratio of a norm of an affine
map to an affine function: quasi-convex. With ``y = s τ`` and ``τ = 1 / λ̃(s) > 0`` every
constraint ``A s + b ∈ cone`` becomes ``A y + b τ ∈ cone`` (cones are invariant under positive
scaling), the normalisation is ``λ̃(y, τ) = 1``, and the objective ``‖R y + r τ‖`` is convex; the
design is ``s = y / τ``. The box bounds keep τ away from 0.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import cvxpy as cp
import numpy as np

from .formulation import Formulation

__all__ = ["ConicModel", "ModelSolution"]


@dataclass(frozen=True)
class ModelSolution:
    """What one Clarabel run returned.

    Attributes
    ----------
    clarabel_status : str
        Clarabel's status, e.g. ``"Solved"`` (``"Exception"`` if the call raised).
    cvxpy_status : str
        cvxpy's status for the same run, e.g. ``"optimal"``.
    s : (n_s,) array or None
        Scaled stiffness variables (None without a solution).
    primal_objective, dual_objective : float
        Clarabel's objectives of the scaled problem (NaN when absent).
    iterations : int
    compile_s : float [s]
        Time in ``get_problem_data`` (canonicalisation the first time, parameter refill after).
    solve_s : float [s]
        Time in Clarabel.
    error : str
        The exception text when the solver raised, else "".
    """

    clarabel_status: str
    cvxpy_status: str
    s: np.ndarray | None
    primal_objective: float
    dual_objective: float
    iterations: int
    compile_s: float
    solve_s: float
    error: str = ""

    @property
    def relative_gap(self) -> float:
        """``|primal − dual| / max(1, |primal|, |dual|)`` of the scaled problem."""
        p, d = self.primal_objective, self.dual_objective
        if not (np.isfinite(p) and np.isfinite(d)):
            return float("nan")
        return abs(p - d) / max(1.0, abs(p), abs(d))


class ConicModel:
    """A parametrised cvxpy problem for every formulation with one structure.

    Parameters
    ----------
    formulation : Formulation
        Supplies the structure and the first parameter values.
    with_objective : bool
        False for a pure feasibility problem (used by the infeasibility diagnosis).
    """

    def __init__(self, formulation: Formulation, with_objective: bool = True):
        self.structure = (formulation.structure(), with_objective)
        self.ratio = with_objective and formulation.ratio is not None
        n = formulation.size
        self.solves = 0
        if self.ratio:
            self._y = cp.Variable(n, name="y")
            self._tau = cp.Variable(nonneg=True, name="tau")
        else:
            self._s = cp.Variable(n, name="s")
        self._slots = []  # (Parameter, function of the formulation giving its value)
        constraints = []
        for k, piece in enumerate(formulation.pieces):
            expr = self._affine(piece.A.shape, lambda f, k=k: f.pieces[k].A,
                                lambda f, k=k: f.pieces[k].b, f"piece{k}")
            if piece.cone == "zero":
                constraints.append(expr == 0)
            elif piece.cone == "nonneg":
                constraints.append(expr >= 0)
            elif piece.cone == "soc":
                constraints.append(cp.SOC(expr[0], expr[1:]))
            elif piece.cone == "psd":
                constraints.append(cp.reshape(expr, (piece.side, piece.side), order="F") >> 0)
            else:  # pragma: no cover - formulation builds only the cones above
                raise ValueError(f"unknown cone {piece.cone!r}")
        objective = 0
        if self.ratio:
            R_shape = formulation.ratio[0].shape
            residual = self._affine(R_shape, lambda f: f.ratio[0], lambda f: f.ratio[1], "R")
            lam = self._affine((1, n), lambda f: f.ratio[2][None, :],
                               lambda f: np.array([f.ratio[3]]), "lam")
            constraints.append(lam == 1)
            # The norm itself (a second-order cone), not its square: at a residual near 0 the
            # square would be resolved only to Clarabel's gap tolerance, the norm to its root.
            objective = cp.norm(residual, 2)
        elif with_objective:
            if formulation.Q.shape[0]:
                objective = cp.sum_squares(self._affine(formulation.Q.shape, lambda f: f.Q,
                                                        lambda f: f.q, "Q"))
            c = self._parameter((n,), lambda f: f.c, "c")
            objective = objective + c @ self._s
        self.problem = cp.Problem(cp.Minimize(objective), constraints)
        self.update(formulation)

    def _parameter(self, shape, value_of, name):
        parameter = cp.Parameter(shape, name=name)
        self._slots.append((parameter, value_of))
        return parameter

    def _affine(self, shape, A_of, b_of, name):
        A = self._parameter(shape, A_of, f"{name}_A")
        b = self._parameter((shape[0],), b_of, f"{name}_b")
        if self.ratio:
            return A @ self._y + b * self._tau
        return A @ self._s + b

    def fits(self, formulation: Formulation, with_objective: bool = True) -> bool:
        """True if ``formulation`` has this model's structure (a re-solve can reuse it)."""
        return self.structure == (formulation.structure(), with_objective)

    def update(self, formulation: Formulation) -> None:
        """Refill every parameter from ``formulation`` (same structure)."""
        if (formulation.structure(), self.structure[1]) != self.structure:
            raise ValueError("the formulation's structure differs from the model's; build a new "
                             "ConicModel")
        for parameter, value_of in self._slots:
            parameter.value = np.asarray(value_of(formulation), dtype=float).reshape(
                parameter.shape)

    def solve(self, settings: dict | None = None) -> ModelSolution:
        """Solve with Clarabel (default tolerances unless ``settings`` override them)."""
        options = dict(settings or {})
        start = time.perf_counter()
        data, chain, inverse = self.problem.get_problem_data(cp.CLARABEL, enforce_dpp=True,
                                                             solver_opts=options)
        compiled = time.perf_counter()
        try:
            raw = chain.solve_via_data(self.problem, data, warm_start=False, verbose=False,
                                       solver_opts=options)
        except Exception as exc:  # Clarabel panics and cvxpy errors end as a failure status
            return ModelSolution("Exception", "solver_error", None, np.nan, np.nan, 0,
                                 compiled - start, time.perf_counter() - compiled,
                                 f"{type(exc).__name__}: {exc}")
        solved = time.perf_counter()
        self.solves += 1
        solution = chain.invert(raw, inverse)
        s = None
        if solution.status in cp.settings.SOLUTION_PRESENT:
            self.problem.unpack(solution)
            if self.ratio:
                tau = float(self._tau.value)
                s = np.asarray(self._y.value, dtype=float) / tau if tau > 0.0 else None
            else:
                s = np.asarray(self._s.value, dtype=float)
        return ModelSolution(
            clarabel_status=str(raw.status),
            cvxpy_status=str(solution.status),
            s=s,
            primal_objective=float(getattr(raw, "obj_val", np.nan)),
            dual_objective=float(getattr(raw, "obj_val_dual", np.nan)),
            iterations=int(getattr(raw, "iterations", 0)),
            compile_s=compiled - start,
            solve_s=solved - compiled,
        )
