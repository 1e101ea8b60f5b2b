"""The elastic torque axis, the TRA–eTRA misalignment, the elastic centre and coincident modes
(mountopt/analysis/decoupling.py) against hand computations, CasADi parity and properties."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mountopt import analyze
from mountopt.analysis.decoupling import (
    COINCIDENT_RELATIVE_GAP,
    coincident_modes,
    decoupling_analysis,
    elastic_centre,
    etra_displacement,
    misalignment_deg,
    misalignment_terms,
    screw_of,
)
from mountopt.analysis.modal import modal_analysis
from mountopt.analysis.tra import tra_analysis
from mountopt.conventions import DEFAULT_MODE_NAMES
from mountopt.model.assembly import mass_matrix
from mountopt.model.bodies import Conventions, Mount, RigidBody, Vehicle
from mountopt.model.systems import MechanicalSystem

CG = np.array([0.1, 0.2, 0.3])


def _vehicle(offsets, stiffness, inertia=(10.0, 6.0, 9.0), torque_axis=(0.0, 1.0, 0.0),
             centre=CG):
    mounts = [Mount(name=f"m{i}", position=np.asarray(centre) + np.asarray(p), rotation=np.eye(3),
                    stiffness=np.asarray(stiffness, dtype=float)) for i, p in enumerate(offsets)]
    body = RigidBody(mass=150.0, cg=CG, inertia=np.diag(inertia))
    return Vehicle(name="hand", powerplant=body, mounts=mounts,
                   conventions=Conventions(torque_axis=np.asarray(torque_axis)))


SQUARE = [(0.3, 0.4, 0.0), (-0.3, 0.4, 0.0), (0.3, -0.4, 0.0), (-0.3, -0.4, 0.0)]


def _decoupling(vehicle):
    a = analyze(vehicle)
    return decoupling_analysis(a.matrices.K_e, a.matrices.M_e, vehicle.powerplant.cg,
                               vehicle.conventions.torque_axis, a.tra, a.grounded)


def test_symmetric_layout_decoupled_etra_is_the_tra():
    # Four equal mounts at (±0.3, ±0.4, 0) about G with axes along R: every coupling term of K(e)
    # cancels by symmetry, so a torque about Y turns the powerplant about Y through G, and the
    # TRA (J diagonal) is Y through G too. Round-off floors: K ~ 1e5, |q_s| ~ 1e-5.
    d = _decoupling(_vehicle(SQUARE, (1e5, 5e4, 2e5)))
    assert d.residual < 1e-12
    assert d.misalignment_deg < 1e-9
    assert d.cg_to_etra_m < 1e-12 and abs(d.etra.pitch) < 1e-12
    np.testing.assert_allclose(d.etra.direction, [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(d.elastic_centre, CG, atol=1e-12)
    assert d.elastic_centre_coupling_left < 1e-12
    assert d.tra_mode_energy_fraction == pytest.approx(1.0, abs=1e-12)


def test_known_misalignment_angle_by_hand():
    # K(e) = blockdiag(K_tt, diag(k_x, k_y, k_z)), M = blockdiag(m I, diag(J, J, J)),
    # torque axis at γ = 30° from Y towards Z. TRA ∝ J⁻¹ a: 30° from Y; eTRA ∝ K_rr⁻¹ a with
    # k_y / k_z = √3: atan(tan 30° · √3) = 45°. Misalignment 15° exactly (to round-off).
    gamma = np.radians(30.0)
    a = np.array([0.0, np.cos(gamma), np.sin(gamma)])
    K = np.diag([1e5, 1e5, 1e5, 2e4, 3e4 * np.sqrt(3.0), 3e4])
    M = mass_matrix(150.0, np.diag([7.0, 7.0, 7.0]))
    system = MechanicalSystem("grounded", M, K, np.zeros((6, 6)), np.zeros((6, 6)),
                              tuple(f"powerplant {k}" for k in "123456"))
    grounded = modal_analysis(system, dict(DEFAULT_MODE_NAMES))
    tra = tra_analysis(K, M, a, grounded)
    d = decoupling_analysis(K, M, CG, a, tra, grounded)
    assert d.misalignment_deg == pytest.approx(15.0, abs=1e-12)
    np.testing.assert_allclose(d.etra.direction, [0.0, np.sqrt(0.5), np.sqrt(0.5)], atol=1e-14)
    assert d.cg_to_etra_m == 0.0  # K_tr = 0: no translation at G at all
    assert d.residual > 0.1  # not decoupled: a 15° misalignment is a large residual


def test_offset_elastic_centre_axis_parallel_to_the_tra_but_away_from_g():
    # Isotropic equal mounts at C + (±0.3, ±0.4, 0): at C the mount system is decoupled, so a
    # torque about Y turns the powerplant about the line through C along Y. The TRA is Y through
    # G: misalignment 0, distance = |C − G| perpendicular to Y, and eq. (27) does NOT hold.
    shift = np.array([0.05, 0.1, -0.02])
    d = _decoupling(_vehicle(SQUARE, (1e5, 1e5, 1e5), centre=CG + shift))
    assert d.misalignment_deg < 1e-9
    assert d.cg_to_etra_m == pytest.approx(np.hypot(0.05, 0.02), rel=1e-10)
    np.testing.assert_allclose(d.elastic_centre, CG + shift, atol=1e-12)
    assert d.elastic_centre_coupling_left < 1e-12
    # The eTRA passes through C: its closest point to G is C's projection on the XZ plane of G.
    np.testing.assert_allclose(d.etra.point, [CG[0] + 0.05, CG[1], CG[2] - 0.02], atol=1e-12)
    assert d.residual > 1e-3


def test_misalignment_is_the_same_formula_on_casadi():
    # The optimiser's rows are these expressions: NumPy and CasADi agree to round-off.
    import casadi as ca

    vehicle = _vehicle(SQUARE[:3], (1e5, 5e4, 2e5), centre=CG + np.array([0.02, -0.03, 0.05]))
    a = analyze(vehicle)
    k = ca.SX.sym("k")
    K_sym = ca.DM(a.matrices.K_e) * k
    terms = misalignment_terms(K_sym, a.tra.axis, vehicle.conventions.torque_axis)
    f = ca.Function("f", [k], list(terms))
    numeric = misalignment_terms(a.matrices.K_e, a.tra.axis, vehicle.conventions.torque_axis)
    for sym, num in zip(f(1.0), numeric):
        assert float(sym) == pytest.approx(num, rel=1e-10, abs=1e-30)
    cross_sq, _, along = numeric
    assert misalignment_deg(a.matrices.K_e, a.tra.axis, vehicle.conventions.torque_axis) == \
        pytest.approx(np.degrees(np.arctan2(np.sqrt(cross_sq), along)), rel=1e-14)


@given(data=st.data())
def test_etra_screw_reproduces_the_static_deflection(data, random_layout):
    vehicle = data.draw(random_layout())
    a = analyze(vehicle)
    q = etra_displacement(a.matrices.K_e, vehicle.conventions.torque_axis)
    screw = screw_of(q, vehicle.powerplant.cg, vehicle.conventions.torque_axis)
    theta = q[3:]
    # The displacement of the point of the axis is its pitch times θ (parallel to the axis).
    at_point = q[:3] + np.cross(theta, screw.offset)
    scale = np.linalg.norm(q[:3]) + np.linalg.norm(theta) * np.linalg.norm(screw.offset)
    np.testing.assert_allclose(at_point, screw.pitch * theta, atol=1e-10 * scale)
    assert abs(np.linalg.norm(screw.direction) - 1.0) < 1e-12
    assert screw.direction @ vehicle.conventions.torque_axis >= 0.0


@given(data=st.data())
def test_elastic_centre_moves_with_the_layout(data, random_layout):
    # Translating every mount and G by s translates the elastic centre by s; the coupling left
    # there does not change (it is a property of the layout, not of the origin).
    vehicle = data.draw(random_layout())
    shift = np.array(data.draw(st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3)))
    moved = Vehicle(name="moved",
                    powerplant=RigidBody(vehicle.powerplant.mass, vehicle.powerplant.cg + shift,
                                         vehicle.powerplant.inertia),
                    mounts=[m.with_position(m.position + shift) for m in vehicle.mounts])
    p1, left1 = elastic_centre(analyze(vehicle).matrices.K_e, vehicle.powerplant.cg)
    p2, left2 = elastic_centre(analyze(moved).matrices.K_e, moved.powerplant.cg)
    # Floors: positions are O(1) m, the 3×3 solve is well conditioned for these layouts.
    np.testing.assert_allclose(p2, p1 + shift, atol=1e-9)
    assert left2 == pytest.approx(left1, rel=1e-8, abs=1e-12)
    K = analyze(vehicle).matrices.K_e
    r = p1 - vehicle.powerplant.cg
    R = np.array([[0.0, -r[2], r[1]], [r[2], 0.0, -r[0]], [-r[1], r[0], 0.0]])
    coupling = K[:3, :3] @ R + K[:3, 3:]
    np.testing.assert_allclose(coupling, coupling.T, atol=1e-9 * np.abs(K).max())


@given(data=st.data())
def test_leak_bound_holds(data, random_layout):
    # 1 − E ≤ (ρ ‖Ax‖ / min gap)² is an identity-derived bound: it holds for every layout.
    vehicle = data.draw(random_layout())
    d = _decoupling(vehicle)
    # Absolute floor 1e-9: on a decoupled draw both sides are 0 by symmetry, and 1 − E is then
    # the round-off of an energy fraction computed from an eigh eigenvector (a few ulps of 1).
    assert 1.0 - d.tra_mode_energy_fraction <= d.tra_mode_leak_bound + 1e-9


def test_coincident_modes_are_reported_not_labelled():
    # Isotropic mounts on a square (±0.4, ±0.4, 0) and J_x = J_y: u_x/u_y and θ_x/θ_y are double
    # eigenvalues by symmetry (round-off gap ~1e-15 relative).
    square = [(0.4, 0.4, 0.0), (-0.4, 0.4, 0.0), (0.4, -0.4, 0.0), (-0.4, -0.4, 0.0)]
    vehicle = _vehicle(square, (1e5, 1e5, 2e5), inertia=(8.0, 8.0, 9.0))
    a = analyze(vehicle)
    groups = coincident_modes(a.grounded)
    assert len(groups) == 2
    assert all(len(g.indices) == 2 and g.spread_hz < 1e-9 for g in groups)
    # The pair's summed energy is basis-independent: 50 % in each of the two dofs.
    by_dofs = sorted(tuple(np.flatnonzero(g.energy_percent > 1.0)) for g in groups)
    assert by_dofs == [(0, 1), (3, 4)]
    for g in groups:
        np.testing.assert_allclose(g.energy_percent[list(np.flatnonzero(g.energy_percent > 1))],
                                   [50.0, 50.0], atol=1e-6)
    text = groups[0].describe(a.grounded.dof_labels)
    assert text.startswith("modes 1 and 2 coincide (Δf = ") and "50 % powerplant" in text


def test_close_but_distinct_modes_are_not_coincident():
    # 0.26 Hz apart at ~10 Hz is a relative gap of 2.6e-2, far above the 1e-4 threshold.
    f = np.array([9.87, 10.13, 15.0])
    energy = np.eye(3) * 100.0
    from mountopt.analysis.modal import ModalResult

    modal = ModalResult("grounded", f, np.eye(3), energy, ("a", "b", "c"), ("x", "y", "z"))
    assert coincident_modes(modal) == ()
    near = ModalResult("grounded", np.array([10.0, 10.0 * (1 + 0.5 * COINCIDENT_RELATIVE_GAP),
                                             15.0]), np.eye(3), energy, ("a", "b", "c"),
                       ("x", "y", "z"))
    assert [g.indices for g in coincident_modes(near)] == [(0, 1)]
