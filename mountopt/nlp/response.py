"""Responses as NLP variables: static deflections and the idle response in real block form.

A linear solve ``A(x) u = b`` becomes variables ``u`` with the equations ``A(x) u − b = 0``: no
symbolic factorisation, exact first and second derivatives, and the starting value is the direct
solve at each start.

The complex idle system (eq. 12 with ``K̄ = K + jH + jωC``) ``(K̄ − ω² M) q = F`` is written in
real block form: with ``Z = A + jB``, ``A = K − ω²M`` and ``B = H + ωC``,

    [[A, −B], [B, A]] [Re q; Im q] = [Re F; Im F].

The order-N response (eq. 24) is ``Σ_{n=0..N} Dⁿ q0`` with the terms ``t⁰ = q0`` (eq. 16) and
``t^{n+1} = D tⁿ`` (eq. 17), i.e. ``Z(e) t^{n+1}_e = K̄(ec) tⁿ_c`` and
``Z(c) t^{n+1}_c = K̄(ce) tⁿ_e`` — one block of variables per term.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..units import rad_s_from_hz
from ..verify import quantities as qty
from .builder import NLPBuilder, StartContext

__all__ = ["static_deflection", "idle_response", "neumann_response", "chassis_acceleration",
           "mount_force_norm"]


def _scale(vector) -> float:
    size = float(np.max(np.abs(vector))) if np.size(vector) else 0.0
    return size if size > 0.0 else 1.0


def static_deflection(builder: NLPBuilder, symbolic, load: str, torque: float,
                      baseline: StartContext):
    """Variables ``d`` (6) with ``K(e) d = F`` for a static load [m, rad]."""
    force = qty.static_load(baseline.vehicle, load, torque)
    d0 = qty.static_deflection(baseline.matrices, force)

    def initial(context: StartContext):
        return qty.static_deflection(context.matrices, force)

    d = builder.variable(f"static_{load}_{torque:g}", 6, initial, _scale(d0))
    builder.equation(f"static equilibrium under {load}",
                     (ca.mtimes(symbolic.K_e, d) - ca.DM(force)) / float(np.linalg.norm(force)))
    return d


def _complex_parts(symbolic, omega: float, block: str):
    K = getattr(symbolic, f"K_{block}")
    H = getattr(symbolic, f"H_{block}")
    C = getattr(symbolic, f"C_{block}")
    return K, H + omega * C


def _dynamic_blocks(symbolic, matrices, omega: float, body: str):
    K, B = _complex_parts(symbolic, omega, body)
    M = matrices.M_e if body == "e" else matrices.M_c
    return K - omega**2 * ca.DM(M), B


def _real_form(A, B):
    return ca.vertcat(ca.horzcat(A, -B), ca.horzcat(B, A))


def _stack(q) -> np.ndarray:
    return np.concatenate([q.real, q.imag])


def idle_response(builder: NLPBuilder, symbolic, idle, baseline: StartContext):
    """Exact coupled response at idle (eq. 14) as 24 variables ``[Re q; Im q]`` [m, rad]."""
    omega = rad_s_from_hz(idle.frequency_hz)
    matrices = baseline.matrices
    A_e, B_e = _dynamic_blocks(symbolic, matrices, omega, "e")
    A_c, B_c = _dynamic_blocks(symbolic, matrices, omega, "c")
    K_ec, B_ec = _complex_parts(symbolic, omega, "ec")
    A = ca.vertcat(ca.horzcat(A_e, -K_ec), ca.horzcat(-K_ec.T, A_c))
    B = ca.vertcat(ca.horzcat(B_e, -B_ec), ca.horzcat(-B_ec.T, B_c))
    force = qty.idle_force(baseline.vehicle, idle.torque_N_m)
    rhs = np.concatenate([force, np.zeros(12)])

    def initial(context: StartContext):
        return _stack(qty.idle_response(context.vehicle, context.matrices, idle.frequency_hz,
                                        idle.torque_N_m))

    q = builder.variable("idle_response", 24, initial, _scale(initial(baseline)))
    builder.equation("idle response (eq. 14)",
                     (ca.mtimes(_real_form(A, B), q) - ca.DM(rhs)) / float(np.linalg.norm(rhs)))
    return q


def neumann_response(builder: NLPBuilder, symbolic, idle, order: int, baseline: StartContext):
    """Order-N response ``Σ_{n≤N} Dⁿ q0`` (eq. 24) as 24 real entries [m, rad]."""
    omega = rad_s_from_hz(idle.frequency_hz)
    matrices = baseline.matrices
    Z_e = _real_form(*_dynamic_blocks(symbolic, matrices, omega, "e"))
    Z_c = _real_form(*_dynamic_blocks(symbolic, matrices, omega, "c"))
    K_ec, B_ec = _complex_parts(symbolic, omega, "ec")
    coupling = _real_form(K_ec, B_ec)  # K̄(ec) in real form; K̄(ce) = K̄(ec)ᵀ entrywise
    coupling_t = _real_form(K_ec.T, B_ec.T)
    force = qty.idle_force(baseline.vehicle, idle.torque_N_m)
    f_e = np.concatenate([force[:6], np.zeros(6)])
    f_c = np.concatenate([force[6:], np.zeros(6)])
    reference = float(np.linalg.norm(force))

    cache = {}

    def terms_at(context):
        """[Re/Im of tⁿ_e, tⁿ_c] for n = 0..N, from the verifier's direct solves."""
        if cache.get("context") is context:
            return cache["terms"]
        out, previous = [], None
        for n in range(order + 1):
            total = qty.neumann_response(context.vehicle, context.matrices, idle.frequency_hz,
                                         idle.torque_N_m, n)
            term = total if previous is None else total - previous
            previous = total
            out.append((_stack(term[:6]), _stack(term[6:])))
        cache.update(context=context, terms=out)
        return out

    base_terms = terms_at(baseline)
    total = None
    previous = None
    for n in range(order + 1):
        scale_e = _scale(base_terms[n][0]) if np.any(base_terms[n][0]) else _scale(base_terms[0][0])
        scale_c = _scale(base_terms[n][1]) if np.any(base_terms[n][1]) else scale_e
        t_e = builder.variable(f"neumann_{n}_e", 12,
                               lambda c, n=n: terms_at(c)[n][0], scale_e)
        t_c = builder.variable(f"neumann_{n}_c", 12,
                               lambda c, n=n: terms_at(c)[n][1], scale_c)
        if previous is None:
            rhs_e, rhs_c = ca.DM(f_e), ca.DM(f_c)
        else:
            rhs_e = ca.mtimes(coupling, previous[1])
            rhs_c = ca.mtimes(coupling_t, previous[0])
        builder.equation(f"order-{order} term {n} (eq. 24)",
                         ca.vertcat(ca.mtimes(Z_e, t_e) - rhs_e,
                                    ca.mtimes(Z_c, t_c) - rhs_c) / reference)
        previous = (t_e, t_c)
        term = ca.vertcat(t_e[:6], t_c[:6], t_e[6:], t_c[6:])  # [Re q_e, Re q_c, Im q_e, Im q_c]
        total = term if total is None else total + term
    return total


def chassis_acceleration(q, chassis_mass: float, M_c: np.ndarray, frequency_hz: float):
    """``ω² √(q_cᴴ M(c) q_c / m_c)`` [m/s²] from ``q = [Re q (12); Im q (12)]``."""
    omega = rad_s_from_hz(frequency_hz)
    re, im = q[6:12], q[18:24]
    Mc = ca.DM(M_c)
    energy = ca.dot(re, ca.mtimes(Mc, re)) + ca.dot(im, ca.mtimes(Mc, im))
    return omega**2 * ca.sqrt(energy / chassis_mass)


def mount_force_norm(q, vehicle, field_values: dict, rotations: dict, frequency_hz: float):
    """``√(Σ_i ‖K̄_i δ_i‖²)`` [N], the mount forces on the chassis at idle.

    ``rotations`` and ``field_values`` give each mount's symbolic Π and stiffness.
    """
    from ..model.kinematics import transfer_matrix

    omega = rad_s_from_hz(frequency_hz)
    G_e = ca.DM(vehicle.powerplant.cg)
    G_c = ca.DM(vehicle.chassis.body.cg)
    re_e, re_c, im_e, im_c = q[0:6], q[6:12], q[12:18], q[18:24]
    total = 0
    for m in vehicle.mounts:
        p = field_values[m.name]["position"]
        T_e, T_c = transfer_matrix(p - G_e), transfer_matrix(p - G_c)
        d_re = ca.mtimes(T_e, re_e) - ca.mtimes(T_c, re_c)
        d_im = ca.mtimes(T_e, im_e) - ca.mtimes(T_c, im_c)
        Pi = rotations[m.name]
        k = field_values[m.name]["stiffness"]
        real_local = k
        imag_local = m.loss_factor * k + omega * ca.DM(m.damping)
        l_re, l_im = ca.mtimes(Pi, d_re), ca.mtimes(Pi, d_im)
        f_re = ca.mtimes(Pi.T, real_local * l_re - imag_local * l_im)
        f_im = ca.mtimes(Pi.T, imag_local * l_re + real_local * l_im)
        total = total + ca.dot(f_re, f_re) + ca.dot(f_im, f_im)
    return ca.sqrt(total)
