"""``chassis_coupling``: the chassis excitation per rad of TRA rotation, ``f = K(ce) q_TRA``
(eqs. 32–33, 36), bounded per component (constraint) or mass-weighted and squared (objective).

``f`` is linear in the mount stiffnesses, so both are convex: ``|f_r| ≤ L_r`` is two linear
inequalities, ``L_r = 0`` an equality, and ``fᵀ M(c)⁻¹ f / m_c`` a sum of squares.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...conventions import DOF_KEYS
from ...io.validate import MISSING
from ...model import backend as bk
from . import fields
from .base import ConstraintKind, ConvexForm, NamedConstraint, ObjectiveKind, Posed, Row, \
    register, row_label

__all__ = ["ChassisCouplingLimit", "CHASSIS_COUPLING_UNITS", "chassis_coupling_name",
           "chassis_excitation", "Excitation", "excitation_map"]

CHASSIS_COUPLING_UNITS = ("N/rad",) * 3 + ("N·m/rad",) * 3
"""Units of the components of ``f = K(ce) q_TRA`` (forces, then moments, per rad of TRA)."""


@dataclass(frozen=True)
class ChassisCouplingLimit(NamedConstraint):
    """The chassis excitation per unit TRA rotation of the powerplant, bounded per component.

    ``f = K(ce) q_TRA`` (eqs. 32–33, 36) is the generalized force that the mounts put on the
    chassis, held fixed, when the powerplant turns by 1 rad about its TRA (``q_TRA`` of eq. 26,
    :func:`mountopt.analysis.tra.tra_direction`): forces on G(c) along X, Y, Z [N/rad] and moments
    about G(c) about X, Y, Z [N·m/rad]. It is linear in the mount stiffnesses. Each component is
    bounded by ``|f_r| ≤ limits[r]``: inf leaves it free, 0 is the equality that removes that
    chassis dof from the response of eq. (33), e.g. ``θ_z(c)``: ``Σ −k_xx z(e) y(c) = 0``
    (eq. 36 for the layout of section 4.3).

    Attributes
    ----------
    limits : tuple of 6 floats
        Largest allowed ``|f_r|``: x, y, z [N/rad]; rx, ry, rz [N·m/rad]; inf = free.
    """

    limits: tuple


def chassis_coupling_name(dof: int) -> str:
    """The row name of component ``dof`` of ``f = K(ce) q_TRA``."""
    return f"chassis coupling {DOF_KEYS[dof]} per TRA rad (K(ce) q_TRA)"


def chassis_excitation(K_ec, q_tra):
    """``f = K(ce) q_TRA = K(ec)ᵀ q_TRA`` (eq. 10: ``K(ce) = K(ec)ᵀ``), NumPy or CasADi K(ec)."""
    return bk.matmul(bk.transpose(K_ec), q_tra)


@dataclass(frozen=True)
class Excitation:
    """``f(s) = f0 + F s = K(ce) q_TRA`` [N/rad, N·m/rad] over the SDP's scaled variables s."""

    f0: np.ndarray
    F: np.ndarray  # 6 × n_s, per unit of s

    def reach(self, lower, upper) -> np.ndarray:
        """Largest ``|f_r|`` over the box ``lower ≤ s ≤ upper`` (exact: f is affine)."""
        centre, half = 0.5 * (lower + upper), 0.5 * (upper - lower)
        return np.abs(self.f0 + self.F @ centre) + np.abs(self.F) @ half


def excitation_map(basis, k_ref: float, q_tra) -> Excitation:
    """The affine map ``s ↦ f`` from the SDP's stiffness basis (K(ec) = constant + Σ s_j G_j)."""
    # (K(ce) q)_i = Σ_j K(ec)_ji q_j for the constant and for each coefficient matrix.
    return Excitation(chassis_excitation(basis.K_ec.constant, q_tra),
                      k_ref * np.einsum("sji,j->is", basis.K_ec.coefficients, q_tra))


def _label(c: ChassisCouplingLimit) -> str:
    parts = []
    for r, limit in enumerate(c.limits):
        if math.isfinite(limit):
            name = f"f_{DOF_KEYS[r]}"
            parts.append(f"{name} = 0" if limit == 0.0
                         else f"|{name}| ≤ {limit:g} {CHASSIS_COUPLING_UNITS[r]}")
    return f"chassis_coupling: {', '.join(parts)} (f = K(ce) q_TRA, eq. 36)"


@register
class ChassisCouplingKind(ConstraintKind):
    kind = "chassis_coupling"
    doc_order = 80
    spec = ChassisCouplingLimit
    keys = ("max_N_per_rad", "max_N_m_per_rad")
    nlp_order = 1  # its equations are tested against eq. (27)'s (posed first)
    doc_keys = ("`max_N_per_rad = [x, y, z]`, `max_N_m_per_rad = [rx, ry, rz]` (inf = free; at "
                "least one finite); needs a `[chassis]`")
    doc_meaning = ("the chassis excitation per rad of TRA rotation, `f = K(ce) q_TRA` (eqs. "
                   "32–33, 36): forces on G(c) along X, Y, Z [N/rad] and moments about G(c) "
                   "[N·m/rad], `\\|f_r\\| ≤ limit`; a limit of **0** is the equality that removes "
                   "that chassis dof from eq. (33), e.g. `max_N_m_per_rad = [inf, inf, 0]` is "
                   "θ_z(c): `Σ −k_xx z(e) y(c) = 0` for the layout of section 4.3")

    def parse(self, reader, problem, entry, key):
        if not problem.vehicle.has_chassis:
            raise reader.error(f"{key}.kind", entry["kind"],
                               "this constraint needs a [chassis] in the problem file")
        # f = K(ce) q_TRA is already in SI per radian: forces [N/rad], moments [N·m/rad].
        names = ("max_N_per_rad", "max_N_m_per_rad")
        given = [name for name in names if name in entry]
        if not given:
            raise reader.error(f"{key}.max_N_per_rad", MISSING,
                               "give max_N_per_rad = [x, y, z] and/or max_N_m_per_rad = "
                               "[rx, ry, rz]")
        limits = fields.limits(reader, entry, key, ((name, 1.0) for name in names))
        if all(math.isinf(v) for v in limits):
            raise reader.error(f"{key}.{given[-1]}", entry[given[-1]],
                               "every limit is inf (free): give at least one finite limit")
        return ChassisCouplingLimit(limits=limits, name=entry.get("name"))

    def rows(self, c, ctx):
        f = chassis_excitation(ctx.coupling_stiffness(), ctx.tra_direction())
        scale = ctx.excitation_scale()
        rows = []
        for r, limit in enumerate(c.limits):
            if not math.isfinite(limit):
                continue
            if limit > 0.0:
                def posed(r=r, limit=limit):
                    return Posed(f[r] / limit, -1.0, 1.0)
            else:  # the equation f_r / s_r = 0, s_r the verifier's scale of the equality
                def posed(r=r):
                    return Posed(f[r] / scale[r], 0.0, 0.0, design_equation=True,
                                 droppable=True)
            rows.append(Row(row_label(c, chassis_coupling_name(r)), f[r], -limit, limit,
                            CHASSIS_COUPLING_UNITS[r], posed, zero_scale=scale[r]))
        return rows

    def convex_refusal(self, c, problem):
        if not problem.space.base.has_chassis:
            return "chassis_coupling: needs a [chassis]"  # linear in k (eq. 36) otherwise
        return None

    def convex_form(self, c, ctx):
        """``|f_r| ≤ L_r`` (two rows ``1 ∓ f_r/L_r ≥ 0``) and ``f_r / R_r = 0`` for ``L_r = 0``.

        For ``L_r = 0``, with ``ε_r = tol × scale_r`` the verifier's slack: a component that moves
        by at most ε_r over the box is not posed as an equality (on its round-off it would be an
        arbitrary hyperplane). It is left out when it holds everywhere (``R_r ≤ ε_r``: a
        component that the layout makes 0, up to the round-off of the rotations), and otherwise
        posed as the verifier's own test ``|f_r| ≤ ε_r``, which then fails with a clean
        certificate (a constant equality that cannot hold is only "almost" infeasible for
        Clarabel).
        """
        excitation = excitation_map(ctx.basis, ctx.k_ref, ctx.tra_direction())
        lower, upper = ctx.lower, ctx.upper
        reach = excitation.reach(lower, upper)
        moves = np.abs(excitation.F) @ (upper - lower)
        f0, F = excitation.f0, excitation.F
        slack = ctx.tolerance * ctx.excitation_scale()
        rows_A, rows_b = [], []
        for r, limit in enumerate(c.limits):
            if limit > 0.0 and math.isfinite(limit):
                rows_A += [-F[r] / limit, F[r] / limit]
                rows_b += [1.0 - f0[r] / limit, 1.0 + f0[r] / limit]
            elif limit == 0.0 and moves[r] <= slack[r] < reach[r]:
                rows_A += [-F[r] / reach[r], F[r] / reach[r]]
                rows_b += [(slack[r] - f0[r]) / reach[r], (slack[r] + f0[r]) / reach[r]]
        cones = [ctx.linear_cone("nonneg", np.array(rows_A), np.array(rows_b))] if rows_A else []
        zero = [r for r, v in enumerate(c.limits) if v == 0.0 and moves[r] > slack[r]]
        if zero:
            cones.append(ctx.linear_cone("zero", F[zero] / reach[zero, None],
                                         f0[zero] / reach[zero]))
        return ConvexForm(_label(c), tuple(cones))


@register
class ChassisCouplingObjective(ObjectiveKind):
    kind = "chassis_coupling"
    unit = "m²/s⁴/rad²"
    doc_order = 70
    needs_chassis = True
    doc_term = ("`fᵀ M(c)⁻¹ f / m_c`, `f = K(ce) q_TRA` [m²/s⁴ per rad²]: approximation "
                "(32)–(33), the lever of eq. (36)")

    def value(self, objective, ctx):
        return ctx.chassis_energy(chassis_excitation(ctx.coupling_stiffness(),
                                                     ctx.tra_direction()))

    def convex_refusal(self, objective, problem, active):
        return None if problem.space.base.has_chassis else "needs a [chassis]"

    def convex_term(self, objective, ctx, weight):
        excitation = excitation_map(ctx.basis, ctx.k_ref, ctx.tra_direction())
        chassis = ctx.scalings["blocked_chassis"]
        root = math.sqrt(weight / float(ctx.basis.M_c[0, 0]))
        ctx.objective.squares(root * chassis.whiten(excitation.F),
                              root * chassis.whiten(excitation.f0))
