"""The layout NLP: every constraint and objective of a :class:`DesignProblem` in CasADi.

Variables (all scaled to O(1)):

* ``z ∈ [0, 1]ⁿ`` — the design variables, ``x = lower + (upper − lower) z``;
* eigenpairs of each system a modal constraint or objective needs (:mod:`.modal`);
* static deflections, the exact idle response and the order-N terms (:mod:`.response`).

Every function is built from the analysis code on CasADi SX symbols (the shared assembly,
:func:`mountopt.symbolic.symbolic_matrices`, :func:`mountopt.analysis.tra.tra_parts`), so
IPOPT gets exact first and second derivatives. The rows are those of the registered kinds
(:mod:`mountopt.design.kinds`), written once over an evaluation context: ``_Formulation`` is the
symbolic one (the verifier's, :class:`mountopt.verify.context.NumericContext`, gives numbers).
They carry the verifier's names and units; ``LayoutNLP.quantities`` evaluates them, and the
objective terms, for parity tests.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from ..analysis.tra import tra_direction, tra_parts, tra_residual
from ..analysis.run import analyze
from ..design.kinds import kind_of, objective_kind
from ..design.robust import perturbed, perturbed_fields, scenarios as robust_scenarios, turns
from ..design.kinds.tra_residual import TRA_SMOOTHING
from ..design.spec import DesignProblem
from ..symbolic import symbolic_matrices
from ..verify import objective_scales
from ..verify.quantities import chassis_excitation_scale
from ..loads.cases import generalized_load
from . import loads
from . import modal as md
from . import response as rs
from .builder import NLPBuilder, StartContext

__all__ = ["LayoutNLP", "build_layout_nlp", "TRA_SMOOTHING"]

_TWO_PI = 2.0 * np.pi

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

    KKT_EVALUATIONS = 5
    """Model evaluations of the KKT pieces at a point: :attr:`kkt` (the objective gradient, the
    constraint Jacobian and the Jacobian of the rows' physical values: three, as IPOPT's
    ``nlp_grad_f`` and ``nlp_jac_g`` count one each), one :attr:`lagrangian_hessian` call
    (``nlp_hess_l``) and one :attr:`constraints` call (``nlp_g``)."""

    @cached_property
    def kkt(self) -> ca.Function:
        """``(w, p) ↦ (∇f, ∂g/∂w, ∂v/∂w)``: the first-order pieces of the KKT matrix.

        ``f`` and ``g`` the scaled objective and rows IPOPT sees; ``v`` the stacked physical
        values of :attr:`inequality_rows` (the first output of :attr:`quantities`). Dense
        outputs; :data:`KKT_EVALUATIONS` counts them (:mod:`mountopt.pareto.tangent`).
        """
        b = self.builder
        values = [r.value for r in self.inequality_rows]
        v = ca.vertcat(*values) if values else ca.SX(0, 1)
        return ca.Function("kkt", [b.w, b.p],
                           [ca.gradient(self.objective, b.w), ca.jacobian(b.g_expr(), b.w),
                            ca.jacobian(v, b.w)])

    @cached_property
    def lagrangian_hessian(self) -> ca.Function:
        """``(w, p, lam_g) ↦ ∇²L``, ``L = f + lam_gᵀ g`` (objective multiplier 1, as IPOPT's
        ``nlp_hess_l``); dense."""
        b = self.builder
        g = b.g_expr()
        lam = ca.SX.sym("lam_g", g.numel())
        return ca.Function("hess_l", [b.w, b.p, lam],
                           [ca.hessian(self.objective + ca.dot(lam, g), b.w)[0]])

    @cached_property
    def curvature(self) -> ca.Function:
        """``(w, p, u, v) ↦ (uᵀ ∇²g_i v, uᵀ ∇²v_i v)``: second directional derivatives of every
        scaled row and of every physical row value (as :attr:`kkt`'s), by forward-over-forward
        AD; one call counts one model evaluation (:mod:`mountopt.pareto.tangent`)."""
        b = self.builder
        u, v = ca.SX.sym("u", b.w.numel()), ca.SX.sym("v", b.w.numel())
        values = [r.value for r in self.inequality_rows]
        stacked = ca.vertcat(b.g_expr(), *values)
        second = ca.jtimes(ca.jtimes(stacked, b.w, u), b.w, v)
        n = int(b.g_expr().numel())
        return ca.Function("curvature", [b.w, b.p, u, v], [second[:n], second[n:]])

    def solver(self, max_iter: int, tol: float, warm: bool = False,
               options: tuple = ()) -> ca.Function:
        """The IPOPT solver (exact Hessian), built once per option set.

        Parameters
        ----------
        max_iter : int
        tol : float
            IPOPT's ``tol``.
        warm : bool
            Start from given primal and dual values (``warm_start_init_point``, small pushes
            off the bounds, ``mu_init = 1e-6``).
        options : tuple of (str, value) pairs
            Further IPOPT options, applied last (e.g. the ε-solves' of
            :data:`mountopt.pareto.front.EPSILON_IPOPT`).
        """
        key = (max_iter, tol, warm, tuple(options))
        cache = self.__dict__.setdefault("_solvers", {})
        if key not in cache:
            ipopt = {"print_level": 0, "sb": "yes", "max_iter": int(max_iter), "tol": float(tol),
                     "hessian_approximation": "exact",
                     # No relaxation of the bounds: the verifier checks the original ones.
                     "bound_relax_factor": 0.0}
            if warm:
                ipopt.update(warm_start_init_point="yes", warm_start_bound_push=1e-9,
                             warm_start_mult_bound_push=1e-9, mu_init=1e-6)
            ipopt.update(dict(options))
            b = self.builder
            cache[key] = ca.nlpsol("layout", "ipopt",
                                   {"x": b.w, "p": b.p, "f": self.objective, "g": b.g_expr()},
                                   {"print_time": False, "ipopt": ipopt})
        return cache[key]


class _SymbolicModes:
    """The eigenpair slots of one system as a kind sees them (:meth:`_Formulation.modes`)."""

    def __init__(self, block: md.ModalBlock):
        self.block = block
        self.count = block.n
        self.eigenvalue_scale = block.lam_ref

    def frequency_hz(self, i: int):
        return self.block.frequency_hz(i)

    def eigenvalue(self, i: int):
        return self.block.lam[i]


class _SymbolicMode:
    """A selected mode: its λ, frequency and (on first use) its dominant dof's energy share."""

    def __init__(self, formulation, selector, name: str):
        block = formulation.modal(selector.system)
        self._block, self._selector, self._name = block, selector, name
        self.eigenvalue_scale = block.lam_ref
        if selector.index is not None:
            block.order()
            self.eigenvalue = block.lam[selector.index]
            self._column, self._dof = block.energy[:, selector.index], None
        else:
            onehot, self._dof = formulation.label(selector.system, selector.label, name)
            self.eigenvalue = ca.dot(onehot, block.lam)
            self._column = ca.mtimes(block.energy, onehot)
        self.frequency_hz = ca.sqrt(self.eigenvalue) / _TWO_PI
        self._share = None

    @property
    def dominant_share(self):
        if self._share is None:
            if self._dof is None:  # by index: the dof dominant at the start (docs/optimize.md)
                onehot = md.dominant_dof_selector(self._block, self._name, self._selector.index)
                self._share = ca.dot(onehot, self._column)
            else:
                self._share = self._column[self._dof]
        return self._share


class _ScenarioBuilder:
    """The NLP's builder as a robust scenario sees it: its variables' starting values and its
    parameters are computed at the start's design perturbed to the scenario's box point."""

    def __init__(self, builder: NLPBuilder, scenario):
        self._builder, self._name, self._point = builder, scenario.name, scenario.point
        self._cache = (None, None)

    def __getattr__(self, name):
        return getattr(self._builder, name)

    def scenario_context(self, context: StartContext) -> StartContext:
        """The start's context at the scenario's point (one analysis per start)."""
        if self._cache[0] is not context:
            vehicle = perturbed(context.vehicle, self._point)
            self._cache = (context, StartContext(context.x, analyze(vehicle)))
        return self._cache[1]

    def variable(self, name, size, initial, scale=1.0, lower=-np.inf, upper=np.inf):
        return self._builder.variable(f"{name} @ {self._name}", size,
                                      lambda c: initial(self.scenario_context(c)), scale,
                                      lower, upper)

    def parameter(self, name, size, value):
        return self._builder.parameter(f"{name} @ {self._name}", size,
                                       lambda c: value(self.scenario_context(c)))

    def equation(self, name, expr):
        return self._builder.equation(f"{name} @ {self._name}", expr)

    def inequality(self, name, kind, expr, lower, upper, value=None, bounds=(-np.inf, np.inf),
                   unit="-"):
        return self._builder.inequality(f"{name} @ {self._name}", kind, expr, lower, upper,
                                        value, bounds, unit)


class _Formulation:
    """Builds a :class:`LayoutNLP` (one instance per build); the symbolic evaluation context of
    the kinds' rows (the verifier's is :class:`mountopt.verify.context.NumericContext`)."""

    def __init__(self, problem: DesignProblem, scales: dict | None, parent=None,
                 scenario=None):
        self.problem = problem
        self.space = problem.space
        if parent is None:
            self.vehicle = self.space.base
            self.b = NLPBuilder()
            self.baseline = StartContext.at(self.space, self.space.baseline)
            self.scales = scales or objective_scales(problem)
            lower, width = self.space.lower, self.space.upper - self.space.lower
            self.z = self.b.variable("z", self.space.size,
                                     lambda c: (c.x - lower) / width, 1.0, 0.0, 1.0)
            self.x = ca.DM(lower) + ca.DM(width) * self.z
            self.fields = self.space.field_values(self.x)
            self._turns = None
        else:
            # A robust scenario (design/robust.py): the same design variables, every mount
            # rate × (1 + rate factor), position p(x) + δ and orientation exp([α]×) Π(x) (the
            # turns applied by the assembly itself, so free Euler angles stay free); its own
            # eigenpairs, started from the scenario's analysis.
            point = scenario.point
            self.vehicle = perturbed(self.space.base, point, orient=False)
            self._turns = turns(self.space.base, point)
            self.b = _ScenarioBuilder(parent.b, scenario)
            self.baseline = self.b.scenario_context(parent.baseline)
            self.scales, self.z, self.x = parent.scales, parent.z, parent.x
            self.fields = perturbed_fields(self.vehicle, self.space.field_values(self.x), point)
        self.sym = symbolic_matrices(self.vehicle, self.fields, self._turns)
        # Load cases on the rate curves (nlp/loads.py): the equilibria read the mounts' own
        # terms (positions, Π, stiffness as the rate variables give it); with rate curves the
        # assembly then takes the dynamic rates at the curb equilibrium, as the analysis does.
        self._load_states = {}
        self.load_terms = loads.mount_terms(self)
        at_curb = loads.curb_stiffness(self)
        if at_curb:
            self.sym = symbolic_matrices(self.vehicle, {**self.fields, **at_curb}, self._turns)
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

    # --- the evaluation context of the kinds (mountopt.design.kinds.base) -------------------
    def modes(self, system: str, ordered: bool = False) -> _SymbolicModes:
        """The eigenpair slots of a system; ``ordered`` adds ``λ_r ≤ λ_{r+1}`` (once)."""
        block = self.modal(system)
        if ordered:
            block.order()
        return _SymbolicModes(block)

    def mode(self, selector, name: str) -> _SymbolicMode:
        return _SymbolicMode(self, selector, name)

    def dominant_shares(self, system: str):
        """The shares [%] of the dof dominant at each start, one per slot (a 1 × n row)."""
        block = self.modal(system)
        n = block.n

        def dominant(context):
            share = context.analysis.systems[system].energy_percent
            onehot = np.zeros((n, n))
            onehot[np.argmax(share, axis=0), np.arange(n)] = 1.0
            return onehot.ravel(order="F")

        label = "dominant dofs (energy objective)" if system == "grounded" else \
            f"dominant dofs of {system}"
        P = ca.reshape(self.b.parameter(label, n * n, dominant), n, n)
        return ca.sum1(P * block.energy)

    def tra_residual(self):
        return tra_residual(self.sym.K_e, self.M_e, self.q_tra)

    def tra_whitened(self):
        """Eq. (27) in the metric M⁻¹: ``(L⁻¹ r, L⁻¹ K q, λ_TRA)`` (``L Lᵀ = M(e)``)."""
        L_inv = np.linalg.inv(np.linalg.cholesky(self.M_e))
        Kq, lam, r = tra_parts(self.sym.K_e, self.M_e, self.q_tra)
        return ca.mtimes(ca.DM(L_inv), r), ca.mtimes(ca.DM(L_inv), Kq), lam

    def tra_image_size(self) -> float:
        """``‖L⁻¹ K q_TRA‖`` at the baseline: the scale of eq. (27)'s rows."""
        Kq = tra_parts(self.baseline.matrices.K_e, self.M_e, self.q_tra)[0]
        return float(np.linalg.norm(np.linalg.solve(np.linalg.cholesky(self.M_e), Kq)))

    def tra_mass_direction(self) -> np.ndarray:
        """``Lᵀ q_TRA``: ``(Lᵀq)ᵀ L⁻¹ r = qᵀ r ≡ 0``, the combination of eq. (27) that vanishes."""
        return np.linalg.cholesky(self.M_e).T @ self.q_tra

    def tra_frequency_hz(self):
        return ca.sqrt(self.tra_whitened()[2]) / _TWO_PI

    def tra_eigenvalue_scale(self) -> float:
        return float(self.baseline.analysis.tra.rayleigh_frequency_hz * _TWO_PI) ** 2

    def tra_direction(self) -> np.ndarray:
        return self.q_tra

    def load_case(self, case):
        """The case's equilibrium block (variables and equations, once per case)."""
        key = (case.name, generalized_load(self.vehicle, case).tobytes())
        if key not in self._load_states:
            self._load_states[key] = loads.load_state(self, case, self.load_terms)
        return self._load_states[key]

    def largest_travel(self, case, mounts, axes):
        """``max |δ_a|`` in epigraph form: a variable t with ``−t ≤ δ_a ≤ t`` [m]."""
        return loads.largest_travel(self, self.load_case(case), mounts, axes)

    def static_deflection(self, load: str, torque_N_m: float):
        return self.static(load, torque_N_m)

    def mount_names(self) -> tuple:
        return tuple(m.name for m in self.vehicle.mounts)

    def mount_rotation(self, name: str):
        return self.rotation(self.vehicle.mount(name))

    def mount_position(self, name: str):
        return self.mount_field(self.vehicle.mount(name), "position")

    def mount_stiffness(self, name: str):
        return self.mount_field(self.vehicle.mount(name), "stiffness")

    def powerplant_cg(self):
        return self.sym.cg_e

    def hydraulic_parameters(self, name: str, axis: int) -> tuple:
        """The hydraulic parameters of a mount axis as the shared assembly built them (free ones
        are expressions of the design, :mod:`mountopt.model.blocks`)."""
        return self.sym.mount(name).hydraulic[axis]

    def coupling_stiffness(self):
        if self.sym.K_ec is None:
            raise ValueError("chassis coupling needs a chassis; this vehicle has none")
        return self.sym.K_ec

    def excitation_scale(self) -> np.ndarray:
        """The verifier's scales of ``f = K(ce) q_TRA`` at the baseline."""
        return chassis_excitation_scale(self.baseline.vehicle, self.baseline.matrices)

    def chassis_energy(self, f):
        M_c = self.baseline.matrices.M_c
        return ca.dot(f, ca.mtimes(ca.DM(np.linalg.inv(M_c)), f)) / \
            self.vehicle.chassis.body.mass

    def chassis_response(self, order):
        idle = self.problem.idle
        q = self.idle() if order is None else rs.neumann_response(self.b, self.sym, idle, order,
                                                                  self.baseline)
        return rs.chassis_acceleration(q, self.vehicle.chassis.body.mass,
                                       self.baseline.matrices.M_c, idle.frequency_hz)

    def transmitted_force(self):
        per_mount = {m.name: {"position": self.mount_field(m, "position"),
                              "stiffness": self.mount_field(m, "stiffness")}
                     for m in self.vehicle.mounts}
        rotations = {m.name: self.rotation(m) for m in self.vehicle.mounts}
        return rs.mount_force_norm(self.idle(), self.vehicle, per_mount, rotations,
                                   self.problem.idle.frequency_hz)

    def design_step(self):
        z0 = (self.space.baseline - self.space.lower) / (self.space.upper - self.space.lower)
        return self.z - ca.DM(z0)

    def objective_scale(self, key: str) -> float:
        return self.scales[key]

    @staticmethod
    def mean(values):
        return ca.sum2(values) / values.numel()

    @staticmethod
    def total(values):
        return ca.sum1(values)

    @staticmethod
    def scalar(value):
        return value

    # --- posing equations -------------------------------------------------------------------
    def independent_equations(self, residual, redundant, size: float):
        """Independent equations of ``residual = 0`` given one redundant combination.

        ``redundantᵀ residual ≡ 0`` (for eq. 27, ``(Lᵀq)ᵀ L⁻¹ r = qᵀ r``), so one combination is
        redundant. Entries that no design variable can move are constants (zero when the layout
        allows decoupling at all, e.g. the terms of eq. 34 for RHM/LHM at x(e) = 0), and are left
        out, as IPOPT rejects more equations than it can satisfy independently. The rest is
        projected on an orthonormal basis of the complement of the redundant direction.
        """
        n = residual.numel()
        moving = [i for i in range(n) if ca.depends_on(residual[i], self.b.blocks[0].symbol)]
        constant = [i for i in range(n) if i not in moving]
        offsets = np.array(ca.evalf(ca.vertcat(*[residual[i] for i in constant]))).ravel() \
            if constant else np.zeros(0)
        direction = redundant[moving]
        if np.linalg.norm(direction) > 1e-12 * np.linalg.norm(self.q_tra):
            basis = np.linalg.svd(direction[None, :])[2][1:]
        else:
            basis = np.eye(len(moving))
        rows = [ca.mtimes(ca.DM(basis), ca.vertcat(*[residual[i] for i in moving]))] \
            if len(moving) else []
        # A constant non-zero entry (beyond round-off of the baseline's size) makes the
        # equations impossible: keep it, IPOPT reports the problem infeasible.
        rows += [ca.DM(v) for v in offsets if abs(v) > 1e-12 * size]
        return ca.vertcat(*rows)

    def negligible(self, row) -> bool:
        """True if the scaled equation ``row = 0`` need not be posed: it holds to the verifier's
        tolerance over the whole box (to first order from the baseline; IPOPT rejects equations
        it cannot move, such as ``f_y`` of mounts with axes along R, 0 up to the round-off of the
        rotations), or it follows from the design equations posed so far (:meth:`implied`)."""
        tol = self.problem.settings.feasibility_tolerance
        z = self.b.blocks[0].symbol
        z0 = (self.space.baseline - self.space.lower) / (self.space.upper - self.space.lower)
        reach = ca.Function("reach", [z], [row, ca.jacobian(row, z)])
        r0, J = (np.array(v) for v in reach(z0))
        largest = float(np.abs(r0).max() + (np.abs(J) @ np.maximum(z0, 1.0 - z0)).max())
        return largest <= tol or self.implied(row, z0, tol)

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

    # --- constraints and objective ----------------------------------------------------------
    def add_constraint(self, c):
        """Every row of ``c``, by its registered kind, posed as the kind says (in a robust
        scenario, the scenario's builder appends its name to every row's label)."""
        kind = kind_of(c)
        for row in kind.rows(c, self):
            label = row.label
            posed = row.posed() if row.posed is not None else None
            if posed is None:
                self.b.inequality(label, kind.kind, row.value, row.lower, row.upper,
                                  row.value, (row.lower, row.upper), row.unit)
                continue
            if posed.droppable and self.negligible(posed.expr):
                continue
            if posed.design_equation:
                self._design_equations.append(posed.expr)
            self.b.inequality(label, kind.kind, posed.expr, posed.lower, posed.upper,
                              row.value, (row.lower, row.upper), row.unit)

    def build(self) -> LayoutNLP:
        # Stable by nlp_order: e.g. the chassis coupling's equations are tested against
        # eq. (27)'s, posed first (``implied``).
        for c in sorted(self.problem.constraints, key=lambda c: kind_of(c).nlp_order):
            self.add_constraint(c)
        # Robust design: each scenario's constraints on the stiffness at its rate vector
        # (vertices: one side of each monotone constraint, exact over the box).
        for scenario in robust_scenarios(self.problem):
            sub = _Formulation(self.problem, self.scales, parent=self, scenario=scenario)
            for _, c in sorted(scenario.constraints, key=lambda ic: kind_of(ic[1]).nlp_order):
                sub.add_constraint(c)
        terms, objective = {}, 0
        for o in self.problem.objectives:
            kind = objective_kind(o)
            key = kind.key(o)
            terms[key] = kind.value(o, self)
            minimised = kind.minimised(o, self)
            minimised = terms[key] if minimised is None else minimised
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
