"""The layout NLP: every constraint and objective of a :class:`DesignProblem` in CasADi.

Variables (all scaled to O(1)):

* ``z ∈ [0, 1]ⁿ`` — the design variables, ``x = lower + (upper − lower) z``;
* eigenpairs of each system a modal constraint or objective needs (:mod:`.modal`);
* static deflections, the exact idle response and the order-N terms (:mod:`.response`).

Every function is built from the analysis code on CasADi SX symbols (the shared assembly,
:func:`mountopt.symbolic.symbolic_matrices`, :func:`mountopt.analysis.tra.tra_residual`), so
IPOPT gets exact first and second derivatives. The constraint rows carry the verifier's names
and units; ``LayoutNLP.quantities`` evaluates them, and the objective terms, for parity tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..analysis.tra import tra_direction, tra_residual
from ..conventions import DOF_KEYS
from ..design.spec import (
    ChassisCouplingLimit,
    DesignProblem,
    EnergyDecoupling,
    FrequencyBand,
    ModeSeparation,
    MountDeflectionLimit,
    StaticDeflectionLimit,
    TRAFrequencyBand,
    TRAResidualLimit,
)
from ..model.kinematics import transfer_matrix
from ..symbolic import symbolic_matrices
from ..units import DEG, MM
from ..verify import CHASSIS_COUPLING_UNITS, chassis_coupling_name, objective_scales
from ..verify.quantities import chassis_excitation_scale
from . import modal as md
from . import response as rs
from .builder import NLPBuilder, StartContext

__all__ = ["LayoutNLP", "build_layout_nlp", "TRA_SMOOTHING"]

_TWO_PI = 2.0 * np.pi

TRA_SMOOTHING = 1e-5
"""The ``tra_residual`` *objective* is minimised as ``√(ρ² + ε²)`` with ``ε = TRA_SMOOTHING × s``
(``s`` its normalisation): ρ itself is not differentiable at 0, its target. The value differs
from ρ by at most ε; the verifier reports ρ. The *constraint* ``ρ ≤ tol`` needs no smoothing
(``ρ = 0`` is the five linear equations of eq. 27, ``ρ ≤ tol`` a quadratic inequality)."""


@dataclass
class LayoutNLP:
    """A built layout NLP, reusable for every start.

    Attributes
    ----------
    problem : DesignProblem
    builder : NLPBuilder
    objective : casadi.SX
        ``Σ w_k f_k / s_k`` (with the smoothed TRA residual, see :data:`TRA_SMOOTHING`).
    terms : dict
        Verifier key → exact CasADi value of each objective term (SI).
    scales : dict
        The verifier's objective divisors.
    """

    problem: DesignProblem
    builder: NLPBuilder
    objective: ca.SX
    terms: dict
    scales: dict

    @property
    def space(self):
        """The design space."""
        return self.problem.space

    @property
    def size(self) -> tuple:
        """``(number of IPOPT variables, number of constraint rows)``."""
        return int(self.builder.w.numel()), int(self.builder.g_expr().numel())

    def z_of(self, x) -> np.ndarray:
        """Scaled design ``z ∈ [0, 1]`` of ``x`` [SI]."""
        lower, upper = self.space.lower, self.space.upper
        return (np.asarray(x, dtype=float) - lower) / (upper - lower)

    def x_of(self, w) -> np.ndarray:
        """Design ``x`` [SI] from an IPOPT vector (clipped into the bounds: IPOPT may relax
        them by ``bound_relax_factor``)."""
        lower, upper = self.space.lower, self.space.upper
        z = np.clip(np.asarray(w, dtype=float).ravel()[: self.space.size], 0.0, 1.0)
        return lower + (upper - lower) * z

    def start(self, x) -> tuple:
        """``(w0, p)`` of a start at design ``x``: every auxiliary block from direct solves."""
        context = StartContext.at(self.space, x)
        return self.builder.initial(context), self.builder.parameters(context)

    @cached_property
    def quantities(self) -> ca.Function:
        """``(w, p) ↦ (inequality values in the verifier's units, objective terms SI)``."""
        b = self.builder
        values = [r.value for r in b.rows if r.value is not None]
        return ca.Function("quantities", [b.w, b.p],
                           [ca.vertcat(*values) if values else ca.SX(0, 1),
                            ca.vertcat(*self.terms.values()) if self.terms else ca.SX(0, 1)])

    @property
    def inequality_rows(self) -> list:
        """The rows that carry a physical value (same order as ``quantities``' first output)."""
        return [r for r in self.builder.rows if r.value is not None]

    @cached_property
    def constraints(self) -> ca.Function:
        """``(w, p) ↦ g`` (scaled rows, for residual checks)."""
        return ca.Function("g", [self.builder.w, self.builder.p], [self.builder.g_expr()])

    def solver(self, max_iter: int, tol: float, warm: bool = False) -> ca.Function:
        """The IPOPT solver (exact Hessian), built once per option set."""
        key = (max_iter, tol, warm)
        cache = self.__dict__.setdefault("_solvers", {})
        if key not in cache:
            ipopt = {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": float(tol),
                     "hessian_approximation": "exact",
                     # No relaxation of the bounds: the verifier checks the original ones.
                     "bound_relax_factor": 0.0}
            if warm:
                ipopt.update(warm_start_init_point="yes", warm_start_bound_push=1e-9,
                             warm_start_mult_bound_push=1e-9, mu_init=1e-6)
            b = self.builder
            cache[key] = ca.nlpsol("layout", "ipopt",
                                   {"x": b.w, "p": b.p, "f": self.objective, "g": b.g_expr()},
                                   {"print_time": False, "ipopt": ipopt})
        return cache[key]


class _Formulation:
    """Builds a :class:`LayoutNLP` (one instance per build)."""

    def __init__(self, problem: DesignProblem, scales: dict | None):
        self.problem = problem
        self.space = problem.space
        self.vehicle = self.space.base
        self.b = NLPBuilder()
        self.baseline = StartContext.at(self.space, self.space.baseline)
        self.scales = scales or objective_scales(problem)
        lower, width = self.space.lower, self.space.upper - self.space.lower
        self.z = self.b.variable("z", self.space.size,
                                 lambda c: (c.x - lower) / width, 1.0, 0.0, 1.0)
        self.x = ca.DM(lower) + ca.DM(width) * self.z
        self.fields = self.space.field_values(self.x)
        self.sym = symbolic_matrices(self.vehicle, self.fields)
        self._modal, self._labels, self._static = {}, {}, {}
        self._idle = None
        self._design_equations = []  # scaled equations in z alone: eq. (27) exactly, f_r = 0
        self.M_e = self.baseline.matrices.M_e
        self.q_tra = tra_direction(self.M_e, self.vehicle.conventions.torque_axis)

    # --- shared pieces ----------------------------------------------------------------------
    def mount_field(self, m, attr):
        """A mount's position, stiffness or Π (``"rotation"``) as the shared assembly built it."""
        return getattr(self.sym.mount(m.name), attr)

    def rotation(self, m):
        return self.mount_field(m, "rotation")

    def modal(self, system: str) -> md.ModalBlock:
        if system not in self._modal:
            self._modal[system] = md.modal_block(self.b, self.sym, system, self.baseline)
        return self._modal[system]

    def label(self, system: str, label: str, name: str):
        key = (system, label)
        if key not in self._labels:
            self._labels[key] = md.label_selection(self.modal(system), self.vehicle, label, name)
        return self._labels[key]

    def selected(self, selector, name: str):
        """``(block, λ of the mode, energy column of the mode)`` for a ModeSelector."""
        block = self.modal(selector.system)
        if selector.index is not None:
            block.order()
            return block, block.lam[selector.index], block.energy[:, selector.index], None
        onehot, dof = self.label(selector.system, selector.label, name)
        return block, ca.dot(onehot, block.lam), ca.mtimes(block.energy, onehot), dof

    def static(self, load: str, torque: float):
        key = (load, torque)
        if key not in self._static:
            self._static[key] = rs.static_deflection(self.b, self.sym, load, torque,
                                                     self.baseline)
        return self._static[key]

    def idle(self):
        if self._idle is None:
            self._idle = rs.idle_response(self.b, self.sym, self.problem.idle, self.baseline)
        return self._idle

    def tra_parts(self):
        """Residual of eq. (27) in the metric M⁻¹: ``(L⁻¹ r, L⁻¹ K q, λ_TRA)``."""
        q, M = self.q_tra, self.M_e
        L_inv = np.linalg.inv(np.linalg.cholesky(M))
        Kq = ca.mtimes(self.sym.K_e, ca.DM(q))
        lam = ca.dot(ca.DM(q), Kq) / float(q @ M @ q)
        r = Kq - lam * ca.DM(M @ q)
        return ca.mtimes(ca.DM(L_inv), r), ca.mtimes(ca.DM(L_inv), Kq), lam

    def tra_equations(self, residual, size: float):
        """Independent equations of ``L⁻¹ r = 0`` (eq. 27).

        ``(Lᵀq)ᵀ L⁻¹ r = qᵀ r ≡ 0``, so one combination is redundant. Entries that no design
        variable can move are constants (zero when the layout allows decoupling at all, e.g.
        the terms of eq. 34 for RHM/LHM at x(e) = 0), and are left out, as IPOPT rejects more
        equations than it can satisfy independently. The rest is projected on an orthonormal
        basis of the complement of the redundant direction.
        """
        moving = [i for i in range(6) if ca.depends_on(residual[i], self.b.blocks[0].symbol)]
        constant = [i for i in range(6) if i not in moving]
        offsets = np.array(ca.evalf(ca.vertcat(*[residual[i] for i in constant]))).ravel() \
            if constant else np.zeros(0)
        direction = (np.linalg.cholesky(self.M_e).T @ self.q_tra)[moving]
        if np.linalg.norm(direction) > 1e-12 * np.linalg.norm(self.q_tra):
            basis = np.linalg.svd(direction[None, :])[2][1:]
        else:
            basis = np.eye(len(moving))
        rows = [ca.mtimes(ca.DM(basis), ca.vertcat(*[residual[i] for i in moving]))] \
            if len(moving) else []
        # A constant non-zero entry (beyond round-off of the baseline's |L⁻¹Kq|) makes eq. (27)
        # impossible: keep it, IPOPT reports the problem infeasible.
        rows += [ca.DM(v) for v in offsets if abs(v) > 1e-12 * size]
        return ca.vertcat(*rows)

    def chassis_excitation(self):
        """``f = K(ce) q_TRA`` from the symbolic K(ec) [N/rad, N·m/rad] (eqs. 33, 36)."""
        if self.sym.K_ec is None:
            raise ValueError("chassis coupling needs a chassis; this vehicle has none")
        return ca.mtimes(self.sym.K_ec.T, ca.DM(self.q_tra))

    def chassis_coupling(self, c: ChassisCouplingLimit):
        """``|f_r| ≤ limit_r``: rows linear in the stiffnesses (bilinear once positions move).

        A finite limit is the row ``f_r / limit ∈ [−1, 1]``. A limit of 0 is the equation
        ``f_r / s_r = 0`` with ``s_r`` the verifier's scale of that equality at the baseline
        (:func:`~mountopt.verify.quantities.chassis_excitation_scale`). An equation that holds
        to the verifier's tolerance over the whole box (to first order from the baseline), such
        as ``f_y`` of mounts with axes along R (0 up to the round-off of the rotations), is left
        out, as IPOPT rejects equations it cannot move; one that cannot hold is kept (IPOPT then
        reports the problem infeasible). So is an equation implied by those already posed
        (:meth:`implied`).
        """
        f = self.chassis_excitation()
        scale = chassis_excitation_scale(self.baseline.vehicle, self.baseline.matrices)
        tol = self.problem.settings.feasibility_tolerance
        z = self.b.blocks[0].symbol
        z0 = (self.space.baseline - self.space.lower) / (self.space.upper - self.space.lower)
        reach = ca.Function("reach", [z], [f, ca.jacobian(f, z)])
        f0, J = (np.array(v) for v in reach(z0))
        # Largest |f_r| over z ∈ [0, 1]ⁿ, to first order from the baseline.
        largest = np.abs(f0.ravel()) + np.abs(J) @ np.maximum(z0, 1.0 - z0)
        for r, limit in enumerate(c.limits):
            if not np.isfinite(limit):
                continue
            name, unit = chassis_coupling_name(r), CHASSIS_COUPLING_UNITS[r]
            if limit > 0.0:
                self.b.inequality(name, "chassis_coupling", f[r] / limit, -1.0, 1.0, f[r],
                                  (-limit, limit), unit)
            elif largest[r] > tol * scale[r] and not self.implied(f[r] / scale[r], z0, tol):
                self._design_equations.append(f[r] / scale[r])
                self.b.inequality(name, "chassis_coupling", f[r] / scale[r], 0.0, 0.0, f[r],
                                  (-limit, limit), unit)

    def implied(self, row, z0, tol: float) -> bool:
        """True if the scaled equation ``row = 0`` follows from the design equations posed so far.

        Its gradient at the baseline ``z0`` is a combination of theirs and its value the same
        combination of their values (to ``tol``). IPOPT rejects dependent equations even when
        they are consistent (Not_Enough_Degrees_Of_Freedom once they outnumber the variables).
        The chassis coupling meets eq. (27) this way: ``T_i(c) = T_i(e) P`` with the same
        transport ``P = [[I, A(G(e) − G(c))], [0, I]]`` for every mount, so ``K(ec) = K(e) P`` and
        ``f = Pᵀ K(e) q_TRA``, which eq. (27) makes ``λ_TRA Pᵀ M(e) q_TRA``: with the principal axes
        along R, ``f_θy = I_yy ω_TRA²`` and every other component is implied to be 0.
        """
        if not self._design_equations:
            return False
        z = self.b.blocks[0].symbol
        posed = ca.vertcat(*self._design_equations)
        values = ca.Function("implied", [z], [posed, ca.jacobian(posed, z), row,
                                              ca.jacobian(row, z)])
        g, G, h, H = (np.array(v, dtype=float) for v in values(z0))
        H = H.ravel()
        coefficients = np.linalg.lstsq(G.T, H, rcond=None)[0]
        # Rows are O(1) by their scaling: a gradient left over below 1e-9 is round-off.
        dependent = np.abs(H - G.T @ coefficients).max() <= 1e-9 * max(1.0, np.abs(H).max())
        return bool(dependent and abs(h.item() - coefficients @ g.ravel()) <= tol)

    # --- constraints ------------------------------------------------------------------------
    def band(self, name, lam, value, lo_hz, hi_hz, lam_ref, kind="frequency_band"):
        """``lo ≤ f ≤ hi`` written on λ = (2πf)², which is smooth (f = √λ / 2π is reported)."""
        lo = (_TWO_PI * lo_hz) ** 2 / lam_ref
        hi = (_TWO_PI * hi_hz) ** 2 / lam_ref if np.isfinite(hi_hz) else np.inf
        self.b.inequality(name, kind, lam / lam_ref, lo, hi, value, (lo_hz, hi_hz), "Hz")

    def add_constraint(self, c):
        b = self.b
        if isinstance(c, FrequencyBand):
            if c.mode is None:
                block = self.modal(c.system)
                for i in range(block.n):
                    self.band(f"{c.system} mode #{i + 1} in band", block.lam[i],
                              block.frequency_hz(i), c.min_hz, c.max_hz, block.lam_ref)
            else:
                block, lam, _, _ = self.selected(c.mode, str(c.mode))
                self.band(f"{c.mode} in band", lam, ca.sqrt(lam) / _TWO_PI, c.min_hz, c.max_hz,
                          block.lam_ref)
        elif isinstance(c, ModeSeparation):
            block = self.modal(c.system)
            block.order()
            for i in range(block.n - 1):
                gap = block.frequency_hz(i + 1) - block.frequency_hz(i)
                b.inequality(f"{c.system} modes #{i + 1}-#{i + 2} separation", "mode_separation",
                             gap, c.min_hz, np.inf, gap, (c.min_hz, np.inf), "Hz")
        elif isinstance(c, EnergyDecoupling):
            name = str(c.mode)
            block, _, column, dof = self.selected(c.mode, name)
            if dof is None:  # by index: the dof dominant at the start (docs/optimize.md)
                onehot = md.dominant_dof_selector(block, name, c.mode.index)
                share = ca.dot(onehot, column)
            else:
                share = column[dof]
            b.inequality(f"{name} energy share", "energy_decoupling", share / 100.0,
                         c.min_percent / 100.0, np.inf, share, (c.min_percent, np.inf), "%")
        elif isinstance(c, TRAResidualLimit):
            residual, image, _ = self.tra_parts()
            value = tra_residual(self.sym.K_e, self.M_e, self.q_tra)
            size = float(np.linalg.norm(np.linalg.solve(np.linalg.cholesky(self.M_e),
                                                        self.baseline.matrices.K_e @ self.q_tra)))
            if c.max_residual == 0.0:
                # L⁻¹r ⊥ Lᵀq identically (qᵀr = 0), so its 5 components in an orthonormal
                # basis N of the complement are independent linear equations (eq. 27).
                rows = self.tra_equations(residual, size) / size
                self._design_equations.append(rows)
                b.inequality("TRA residual (eq. 27)", "tra_residual", rows, 0.0, 0.0, value,
                             (-np.inf, 0.0))
            else:
                tol = c.max_residual
                g = (ca.dot(residual, residual) - tol**2 * ca.dot(image, image)) / size**2
                b.inequality("TRA residual (eq. 27)", "tra_residual", g, -np.inf, 0.0, value,
                             (-np.inf, tol))
        elif isinstance(c, TRAFrequencyBand):
            _, _, lam = self.tra_parts()
            self.band("TRA frequency", lam, ca.sqrt(lam) / _TWO_PI, c.min_hz, c.max_hz,
                      float(self.baseline.analysis.tra.rayleigh_frequency_hz * _TWO_PI) ** 2,
                      kind="tra_frequency")
        elif isinstance(c, StaticDeflectionLimit):
            d = self.static(c.load, c.torque_N_m)
            for i, (dof, limit) in enumerate(zip(DOF_KEYS, c.limits)):
                if np.isfinite(limit):
                    unit, scale = ("mm", MM) if i < 3 else ("deg", DEG)
                    b.inequality(f"static {dof} under {c.load}", "static_deflection",
                                 d[i] / limit, -1.0, 1.0, d[i] / scale,
                                 (-limit / scale, limit / scale), unit)
        elif isinstance(c, MountDeflectionLimit):
            d = self.static(c.load, c.torque_N_m)
            G = self.sym.cg_e
            names = c.mounts or tuple(m.name for m in self.vehicle.mounts)
            for name in names:
                m = self.vehicle.mount(name)
                local = ca.mtimes(self.rotation(m),
                                  ca.mtimes(transfer_matrix(self.mount_field(m, "position") - G),
                                            d))
                for j, (axis, limit) in enumerate(zip("uvw", c.limits)):
                    if np.isfinite(limit):
                        b.inequality(f"mount {name} {axis} under {c.load}", "mount_deflection",
                                     local[j] / limit, -1.0, 1.0, local[j] / MM,
                                     (-limit / MM, limit / MM), "mm")
        elif isinstance(c, ChassisCouplingLimit):
            self.chassis_coupling(c)
        else:  # pragma: no cover - the parser only builds the classes above
            raise TypeError(f"unknown constraint {c!r}")

    # --- objective terms --------------------------------------------------------------------
    def term(self, objective):
        """``(key, exact value, value minimised)`` of one objective term."""
        kind, problem = objective.kind, self.problem
        if kind == "chassis_response":
            if objective.order is None:
                q, key = self.idle(), kind
            else:
                q = rs.neumann_response(self.b, self.sym, problem.idle, objective.order,
                                        self.baseline)
                key = f"{kind}_order_{objective.order}"
            value = rs.chassis_acceleration(q, self.vehicle.chassis.body.mass,
                                            self.baseline.matrices.M_c, problem.idle.frequency_hz)
            return key, value, value
        if kind == "transmitted_force":
            per_mount = {m.name: {"position": self.mount_field(m, "position"),
                                  "stiffness": self.mount_field(m, "stiffness")}
                         for m in self.vehicle.mounts}
            rotations = {m.name: self.rotation(m) for m in self.vehicle.mounts}
            value = rs.mount_force_norm(self.idle(), self.vehicle, per_mount, rotations,
                                        problem.idle.frequency_hz)
            return kind, value, value
        if kind == "tra_residual":
            residual, image, _ = self.tra_parts()
            squared = ca.dot(residual, residual) / ca.dot(image, image)
            eps = TRA_SMOOTHING * self.scales[kind]
            return kind, tra_residual(self.sym.K_e, self.M_e, self.q_tra), ca.sqrt(squared + eps**2)
        if kind == "energy_decoupling":
            block = self.modal("grounded")
            n = block.n

            def dominant(context):
                share = context.analysis.grounded.energy_percent
                onehot = np.zeros((n, n))
                onehot[np.argmax(share, axis=0), np.arange(n)] = 1.0
                return onehot.ravel(order="F")

            P = ca.reshape(self.b.parameter("dominant dofs (energy objective)", n * n, dominant),
                           n, n)
            shares = ca.sum1(P * block.energy)
            value = ca.sum2(1.0 - shares / 100.0) / n
            return kind, value, value
        if kind == "baseline_distance":
            z0 = (self.space.baseline - self.space.lower) / (self.space.upper - self.space.lower)
            step = self.z - ca.DM(z0)
            value = ca.dot(step, step)
            return kind, value, value
        if kind == "total_stiffness":
            value = sum(ca.sum1(self.mount_field(m, "stiffness")) for m in self.vehicle.mounts)
            return kind, value, value
        if kind == "chassis_coupling":
            f = self.chassis_excitation()
            M_c = self.baseline.matrices.M_c
            value = ca.dot(f, ca.mtimes(ca.DM(np.linalg.inv(M_c)), f)) / \
                self.vehicle.chassis.body.mass
            return kind, value, value
        raise TypeError(f"unknown objective {kind!r}")  # pragma: no cover

    def build(self) -> LayoutNLP:
        # Chassis coupling last: its equations are tested against eq. (27)'s (``implied``).
        for c in sorted(self.problem.constraints,
                        key=lambda c: isinstance(c, ChassisCouplingLimit)):
            self.add_constraint(c)
        terms, objective = {}, 0
        for o in self.problem.objectives:
            key, exact, minimised = self.term(o)
            terms[key] = exact
            objective = objective + o.weight * minimised / self.scales[key]
        return LayoutNLP(self.problem, self.b, ca.SX(objective), terms, self.scales)


def build_layout_nlp(problem: DesignProblem, scales: dict | None = None) -> LayoutNLP:
    """Formulate a design problem as a CasADi NLP (see the module docstring).

    Parameters
    ----------
    problem : DesignProblem
    scales : dict, optional
        Objective divisors (:func:`mountopt.verify.objective_scales`); computed when omitted.

    Returns
    -------
    LayoutNLP
    """
    return _Formulation(problem, scales).build()
