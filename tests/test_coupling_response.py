"""Forced response: exact (14), blocked (16), order N (24), (31)–(32), forces and excitations.

Every fast path is checked against the naive per-frequency solve to 1e-9; the approximations
against the exact response through identities that hold exactly, not loose tolerances.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from mountopt.coupling import (
    Resolvent,
    accelerations,
    blocked_response,
    chassis_first_order,
    chassis_inertia_approximation,
    coupling_blocks,
    coupling_model,
    coupling_spectrum,
    exact_response,
    ground_displacement,
    idle_torque,
    kinetic_energy_distribution,
    mount_forces,
    neumann_tail_bound,
    partial_sums,
    point_load,
    stiffness_inertia_ratio,
)
from mountopt.coupling import naive
from mountopt.units import rad_s_from_hz
from test_coupling_vehicles import DAMPINGS, passenger_car

IDENTICAL = 1e-9  # the "identical" for fast vs naive paths


def _rowwise(a, b):
    """Largest norm-wise relative difference over the frequencies: max_f ‖a − b‖ / ‖b‖."""
    return float((np.linalg.norm(a - b, axis=-1) / np.linalg.norm(b, axis=-1)).max())


def _mixed_excitation(vehicle):
    return (idle_torque(vehicle, 60.0)
            + point_load(vehicle, "powerplant", vehicle.powerplant.cg + [0.1, 0.2, -0.1],
                         force=[10.0, -20.0, 30.0], moment=[1.0, 0.0, 2.0])
            + ground_displacement(vehicle, {"front left": [0.0, 0.0, 1e-3],
                                            "rear right": [1e-4, 0.0, 2e-3j]}))


@pytest.mark.parametrize("damping", DAMPINGS)
def test_resolvent_method_and_exactness(damping):
    model = coupling_model(passenger_car(damping))
    expected = {"none": "modal", "hysteretic": "modal", "viscous": "state_space",
                "mixed": "state_space"}[damping]
    assert model.resolvents["coupled"].method == expected
    omegas = rad_s_from_hz(np.linspace(0.7, 45.0, 200))
    for name, resolvent in model.resolvents.items():
        Z_inv = resolvent.inverse(omegas)
        reference = np.linalg.inv(resolvent.system.dynamic_stiffness(omegas))
        err = np.linalg.norm(Z_inv - reference, axis=(1, 2)) / np.linalg.norm(reference,
                                                                               axis=(1, 2))
        assert err.max() <= IDENTICAL, name


def test_solve_fallback_when_eigenvectors_are_ill_conditioned():
    model = coupling_model(passenger_car("mixed"))
    system = model.coupled
    forced = Resolvent.of(system, max_condition=0.5)  # every matrix has cond ≥ 1
    assert forced.method == "solve"
    omegas = rad_s_from_hz(np.linspace(1.0, 30.0, 50))
    F = np.arange(12.0)
    assert _rowwise(forced.solve_vector(omegas, F),
                    model.resolvents["coupled"].solve_vector(omegas, F)) <= IDENTICAL
    with pytest.raises(ValueError, match="modal form needs C = 0"):
        Resolvent.of(system, method="modal")


@pytest.mark.parametrize("damping", DAMPINGS)
def test_exact_and_blocked_responses_equal_naive_loops(damping):
    vehicle = passenger_car(damping)
    model = coupling_model(vehicle)
    omegas = rad_s_from_hz(np.linspace(1.0, 40.0, 150))
    excitation = _mixed_excitation(vehicle)
    F = excitation.force(omegas)
    q = exact_response(model, omegas, excitation)
    q_ref = naive.exact_response_loop(model, omegas, F)
    q0 = blocked_response(model, omegas, excitation)
    q0_ref = naive.blocked_response_loop(model, omegas, F)
    for part in (slice(0, 6), slice(6, 12)):  # each body on its own, not hidden by the other
        assert _rowwise(q[:, part], q_ref[:, part]) <= IDENTICAL
        assert _rowwise(q0[:, part], q0_ref[:, part]) <= IDENTICAL


@pytest.mark.parametrize("order", (0, 1, 2, 5))
def test_order_n_response_equals_naive_loop(order):
    vehicle = passenger_car("mixed")
    model = coupling_model(vehicle)
    omegas = rad_s_from_hz(np.linspace(1.0, 40.0, 120))
    excitation = _mixed_excitation(vehicle)
    A, B = coupling_blocks(model, omegas)
    q0 = blocked_response(model, omegas, excitation)
    fast = partial_sums(A, B, q0, [order])[order]
    slow = naive.order_n_response_loop(model, omegas, excitation.force(omegas), order)
    assert _rowwise(fast, slow) <= IDENTICAL


@given(data=st.data())
def test_exact_response_on_random_vehicles(data, random_layout):
    vehicle = data.draw(random_layout(chassis=True))
    model = coupling_model(vehicle)
    f = data.draw(st.lists(st.floats(0.5, 60.0), min_size=1, max_size=4, unique=True))
    omegas = rad_s_from_hz(np.sort(np.array(f)))
    # The naive reference is itself only accurate to κ(Z)·eps near an undamped resonance.
    assume(np.linalg.cond(model.coupled.dynamic_stiffness(omegas)).max() < 1e6)
    F = np.linspace(-1.0, 1.0, 12) + 0.5j
    assert _rowwise(exact_response(model, omegas, F),
                    naive.exact_response_loop(model, omegas, F)) <= IDENTICAL


# --- Neumann series (20)–(24) ----------------------------------------------------------------

def _series_case(f_hz):
    vehicle = passenger_car("mixed")
    model = coupling_model(vehicle)
    omegas = rad_s_from_hz(np.asarray(f_hz, dtype=float))
    excitation = idle_torque(vehicle, 60.0)
    A, B = coupling_blocks(model, omegas)
    return model, omegas, A, B, blocked_response(model, omegas, excitation), \
        exact_response(model, omegas, excitation)


def test_neumann_partial_sums_converge_and_obey_the_bound():
    f = np.linspace(26.0, 40.0, 15)  # ‖D‖_F < 1 above 24.05 Hz on this vehicle
    model, omegas, A, B, q0, q = _series_case(f)
    spectrum = coupling_spectrum(model, omegas, (A, B))
    assert np.all(spectrum.norm_frobenius < 1.0)
    sums = partial_sums(A, B, q0, range(0, 41))
    error_prev = np.full(len(f), np.inf)
    for n, q_n in sums.items():
        error = np.linalg.norm(q - q_n, axis=1)
        for kind in ("2", "frobenius"):
            bound = neumann_tail_bound(spectrum.norm(kind), n) * np.linalg.norm(q0, axis=1)
            # The tail bound in the Euclidean norm; 1e-13 ‖q‖ absorbs the round-off floor.
            assert np.all(error <= bound + 1e-13 * np.linalg.norm(q, axis=1)), (n, kind)
        # The exact tail q − q_N = D^{N+1} q is at most ‖D‖₂^{N+1} ‖q‖.
        tight = spectrum.norm_2 ** (n + 1) * np.linalg.norm(q, axis=1)
        assert np.all(error <= tight + 1e-13 * np.linalg.norm(q, axis=1))
        if n % 2 == 1:  # errors fall every other order (each term feeds one body)
            assert np.all(error <= error_prev * (1 + 1e-9) + 1e-13 * np.linalg.norm(q, axis=1))
            error_prev = error
    # Converged to round-off (‖D‖₂ ≤ 0.63 here: 0.63^41 ≈ 6e-9, and faster in practice).
    assert _rowwise(sums[40], q) <= 1e-9


def test_series_converges_iff_spectral_radius_below_one():
    """ρ(D) < 1 suffices even where ‖D‖ > 1 (eq. 23 is only sufficient); ρ(D) > 1 diverges."""
    model, omegas, A, B, q0, q = _series_case([20.0, 3.0])
    spectrum = coupling_spectrum(model, omegas, (A, B))
    assert spectrum.spectral_radius[0] < 0.5 < 1.0 < spectrum.norm_frobenius[0]
    assert spectrum.spectral_radius[1] > 1.5
    sums = partial_sums(A, B, q0, [10, 60, 120])
    converged = np.linalg.norm(sums[120][0] - q[0]) / np.linalg.norm(q[0])
    # ρ = 0.13 at 20 Hz: ρ^120 underflows any tolerance; what remains is round-off.
    assert converged <= 1e-9
    diverging = [np.linalg.norm(sums[n][1] - q[1]) for n in (10, 60, 120)]
    assert diverging[0] < diverging[1] < diverging[2]
    assert diverging[2] > 1e6 * np.linalg.norm(q[1])


# --- approximations (31) and (32) -----------------------------------------------------------

def test_eq31_error_is_second_order_in_D():
    model, omegas, A, B, q0, q = _series_case(np.linspace(15.0, 40.0, 26))
    q31 = chassis_first_order(B, q0)
    q_c = q[:, 6:]
    # Exact identity: q(c) − q31 = B A q(c) (from q = q0 + D q with q0(c) = 0).
    BA_qc = np.einsum("fij,fjk,fk->fi", B, A, q_c)
    assert _rowwise(q_c - q31, BA_qc) <= 1e-9
    norm_A = np.linalg.norm(A, 2, axis=(1, 2))
    norm_B = np.linalg.norm(B, 2, axis=(1, 2))
    relative = np.linalg.norm(q_c - q31, axis=1) / np.linalg.norm(q_c, axis=1)
    assert np.all(relative <= norm_A * norm_B * (1 + 1e-9))
    # And it is the chassis at coupling order 1 (and 2: q0(c) = 0 feeds no new term).
    sums = partial_sums(A, B, q0, [1, 2])
    assert _rowwise(sums[1][:, 6:], q31) <= 1e-12
    assert _rowwise(sums[2][:, 6:], q31) <= 1e-12


def test_eq32_distance_is_bounded_by_the_stiffness_to_inertia_ratio():
    model, omegas, A, B, q0, q = _series_case(np.linspace(15.0, 40.0, 26))
    q31 = chassis_first_order(B, q0)
    q32 = chassis_inertia_approximation(model, omegas, q0[:, :6])
    ratio = stiffness_inertia_ratio(model, omegas, "mass_normalised")
    # Exact identity: q32 = (I − X) q31 with X = (ω² M(c))⁻¹ K̄(c).
    system = model.chassis
    K_bar = system.K + 1j * system.H + 1j * omegas[:, None, None] * system.C
    X = np.linalg.solve(system.M, K_bar) / omegas[:, None, None] ** 2
    assert _rowwise(q32, q31 - np.einsum("fij,fj->fi", X, q31)) <= 1e-9
    distance = np.linalg.norm(q32 - q31, axis=1) / np.linalg.norm(q31, axis=1)
    assert np.all(distance <= ratio * (1 + 1e-9))
    # Against the exact chassis: ‖BA‖ + ‖X‖ (1 + ‖BA‖).
    BA = np.linalg.norm(B @ A, 2, axis=(1, 2))
    exact_error = np.linalg.norm(q32 - q[:, 6:], axis=1) / np.linalg.norm(q[:, 6:], axis=1)
    assert np.all(exact_error <= (BA + ratio * (1 + BA)) * (1 + 1e-9))


def test_paper_check_of_eq32_on_the_demo_vehicle():
    """The paper: ‖K(c)‖/‖ω²M(c)‖ ≤ 0.05 at 25 Hz (its 4-cylinder). The demo chassis is not the
    paper's; its value (0.0318) is pinned."""
    model = coupling_model(passenger_car("mixed"))
    ratio = stiffness_inertia_ratio(model, rad_s_from_hz(np.array([25.0])), "paper")
    assert ratio[0] == pytest.approx(0.03183, rel=1e-3)  # pinned to 4 digits as printed
    with pytest.raises(ValueError, match="Valid options"):
        stiffness_inertia_ratio(model, rad_s_from_hz(np.array([25.0])), "bogus")


# --- outputs and excitations ------------------------------------------------------------------

@pytest.mark.parametrize("damping", ("none", "mixed"))
def test_chassis_equilibrium_with_mount_and_suspension_forces(damping):
    """−ω² M(c) q(c) = Σ_i T_iᵀ f_i(c) + Σ_k T_kᵀ f_k + F_load: the transmitted forces close
    Newton's law on the chassis, for a road input and a chassis load."""
    vehicle = passenger_car(damping)
    model = coupling_model(vehicle)
    omegas = rad_s_from_hz(np.linspace(2.0, 30.0, 30))
    road = {"front left": np.array([0.0, 0.0, 1e-3]), "rear right": np.array([0.0, 5e-4, 0.0])}
    load = point_load(vehicle, "chassis", [2.0, 0.3, 0.4], force=[0.0, 0.0, 50.0])
    excitation = idle_torque(vehicle, 60.0) + ground_displacement(vehicle, road) + load
    q = exact_response(model, omegas, excitation)
    mass_times_acceleration = accelerations(omegas, q[:, 6:]) @ model.chassis.M.T
    forces = mount_forces(model, omegas, q)
    total = load.static[6:] + np.zeros_like(mass_times_acceleration)
    for k, mount in enumerate(model.mounts):
        total += forces[:, k] @ model.transfer("chassis", mount.position)  # Tᵀ f, row-wise
    for s, data in zip(vehicle.chassis.suspensions, model.suspensions):
        T = model.transfer("chassis", data.position)
        stretch = q[:, 6:] @ T.T - road.get(s.name, np.zeros(3))
        total -= np.einsum("fij,fj->fi", data.complex_stiffness(omegas), stretch) @ T
    # Both sides are forces ~ N; the residual is round-off relative to the largest one.
    residual = np.linalg.norm(mass_times_acceleration - total, axis=1)
    assert residual.max() <= 1e-9 * np.abs(total).max()


def test_point_load_at_the_cg_and_idle_torque():
    vehicle = passenger_car("none")
    at_cg = point_load(vehicle, "powerplant", vehicle.powerplant.cg, force=[1.0, 2.0, 3.0],
                       moment=[4.0, 5.0, 6.0])
    np.testing.assert_array_equal(at_cg.static[:6], [1, 2, 3, 4, 5, 6])
    offset = point_load(vehicle, "chassis", vehicle.chassis.body.cg + [0.0, 0.0, 1.0],
                        force=[10.0, 0.0, 0.0])
    # A force along X one metre above G(c) adds the moment r × f = (0, 10, 0) N·m.
    np.testing.assert_allclose(offset.static[6:], [10, 0, 0, 0, 10, 0], atol=1e-15)
    torque = idle_torque(vehicle, 60.0, cylinders=4, rpm=750)
    assert torque.frequency_hz == 25.0  # paper §4.2: 2nd order at 750 rpm
    assert idle_torque(vehicle, 1.0, cylinders=3, rpm=700).frequency_hz == pytest.approx(17.5)
    assert idle_torque(vehicle, 1.0, cylinders=6, rpm=800).frequency_hz == pytest.approx(40.0)
    np.testing.assert_array_equal(torque.static, [0, 0, 0, 0, 60, 0] + [0] * 6)
    assert not torque.loads_chassis and offset.loads_chassis
    with pytest.raises(ValueError, match="different own frequencies"):
        torque + idle_torque(vehicle, 1.0, cylinders=3, rpm=700)


def test_ground_displacement_is_static_equilibrium_of_a_lifted_chassis():
    """Lifting all four wheels by d lifts the whole undamped vehicle by d at ω → 0."""
    vehicle = passenger_car("none")
    model = coupling_model(vehicle)
    d = 1e-3
    lift = ground_displacement(vehicle, {s.name: [0.0, 0.0, d]
                                         for s in vehicle.chassis.suspensions})
    q = exact_response(model, rad_s_from_hz(np.array([1e-4])), lift)[0]
    # At 1e-4 Hz the inertia terms are ~1e-8 of the stiffness: a rigid lift to that accuracy.
    expected = np.array([0, 0, d, 0, 0, 0] * 2, dtype=float)
    np.testing.assert_allclose(q.real, expected, atol=1e-8 * d)
    with pytest.raises(ValueError, match="Bad suspension name"):
        ground_displacement(vehicle, {"nowhere": [0, 0, 1]})


def test_kinetic_energy_distribution_sums_to_100():
    model = coupling_model(passenger_car("mixed"))
    omegas = rad_s_from_hz(np.linspace(1.0, 40.0, 50))
    q = exact_response(model, omegas, idle_torque(model, 60.0))
    shares = kinetic_energy_distribution(model.M, q)
    np.testing.assert_allclose(shares.sum(axis=1), 100.0, rtol=1e-12)
