"""The analysis with frequency-dependent mounts (issue 14, part B): K(ω) in the coupling layer,
the state-space augmentation, complex modes, idle isolation and engine shake."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from dynamic_helpers import (
    HYDRO,
    as_constant_models,
    demo_vehicle,
    hydro_vehicle,
    relative_rows,
    viscous_variant,
)
from mountopt.analysis.complex_modes import complex_modes, iterate_mode
from mountopt.analysis.dynamic_system import dynamic_vehicle, rational_at
from mountopt.analysis.modal import modal_analysis
from mountopt.coupling import (
    coupling_blocks,
    coupling_model,
    coupling_sweep,
    exact_response,
    blocked_response,
    idle_torque,
    mount_forces,
    naive,
    point_load,
)
from mountopt.coupling.dynamic import DynamicCouplingModel, dynamic_resolvent
from mountopt.coupling.isolation import engine_shake, idle_isolation
from mountopt.coupling.resolvent import Resolvent
from mountopt.errors import ModelError
from mountopt.model.dynamic import (
    ConstantStiffness,
    DynamicStiffness,
    HydraulicMount,
    TabulatedStiffness,
)
from mountopt.units import rad_s_from_hz

SWEEP_KEYS = ("exact", "blocked", "chassis_first_order", "chassis_inertia", "mount_forces",
              "chassis_acceleration", "energy_percent")


def _excitation(vehicle):
    return idle_torque(vehicle, 60.0) + point_load(vehicle, "chassis", [1.0, 0.5, 0.2],
                                                   force=[0.0, 0.0, 100.0])


def _assert_same_sweep(b, a):
    """The responses, D(ω)'s spectrum and the coupling order of two sweeps agree to 1e-12."""
    for key in SWEEP_KEYS:
        assert relative_rows(getattr(b, key), getattr(a, key)) <= 1e-12, key
    for field in ("spectral_radius", "norm_frobenius", "norm_2"):
        x, y = getattr(b.spectrum, field), getattr(a.spectrum, field)
        assert np.max(np.abs(x - y) / y) <= 1e-12, field
    assert np.array_equal(b.order.powerplant, a.order.powerplant)
    assert np.array_equal(b.order.chassis, a.order.chassis)


# --- a constant model through the new path is today's analysis -------------------------------

@pytest.mark.parametrize("viscous", (False, True))
def test_constant_models_through_the_new_path_equal_todays_results(viscous):
    today = demo_vehicle()
    if viscous:
        today = viscous_variant(today)
    constant = as_constant_models(today, viscous=viscous)
    assert all(m.is_dynamic for m in constant.mounts)
    old, new = coupling_model(today), coupling_model(constant)
    assert isinstance(new, DynamicCouplingModel) and new.is_constant
    f = np.linspace(1.0, 50.0, 400)
    a = coupling_sweep(old, f, _excitation(today))
    b = coupling_sweep(new, f, _excitation(constant))
    # 1e-12: the figure. The constant axes are assembled by the same walk in the same
    # order as today's, so the numbers agree to round-off (here exactly).
    _assert_same_sweep(b, a)
    assert np.array_equal(b.bound_order, a.bound_order)
    for name in ("blocked_powerplant", "blocked_chassis", "coupled"):
        assert np.allclose(b.modes[name].frequencies_hz, a.modes[name].frequencies_hz,
                           rtol=1e-12, atol=0.0), name
        assert b.modes[name].labels == a.modes[name].labels


@pytest.mark.parametrize("per_frequency", (False, True))
def test_one_mount_with_loss_factor_axes_equals_the_plain_loss_factor_mount(per_frequency):
    """ConstantStiffness(rate, loss_factor=η) on one mount's three axes, the other mounts plain:
    folded into H (the constant path) or evaluated as K*(ω) at every frequency (each axis seen
    only through complex_stiffness), the FRF, transmitted forces, D(ω) and the coupling order
    equal the same vehicle with a plain mount of loss factor η."""
    today = demo_vehicle()
    m = today.mounts[1]
    assert m.loss_factor > 0.0
    axes = tuple(ConstantStiffness(rate=k, loss_factor=m.loss_factor) for k in m.stiffness)
    dyn = dataclasses.replace(m, dynamic=axes, loss_factor=0.0, reference_frequency_hz=10.0)
    vehicle = dataclasses.replace(today, mounts=(today.mounts[0], dyn) + today.mounts[2:])
    models = None
    if per_frequency:
        models = {(n.name, a): (_Opaque(n.dynamic[i]) if n is dyn else None)
                  for n in vehicle.mounts if n.dynamic is not None
                  for i, a in enumerate("uvw")}
    old, new = coupling_model(today), coupling_model(vehicle, models=models)
    assert new.is_constant != per_frequency
    f = np.linspace(1.0, 50.0, 400)
    a = coupling_sweep(old, f, _excitation(today))
    b = coupling_sweep(new, f, _excitation(vehicle))
    # 1e-12: the figure. Folded, it is the same walk (exact here); per frequency, the
    # batched solves of the same matrices, round-off times κ(Z) ≤ 1e-12 on this vehicle.
    _assert_same_sweep(b, a)


class _Opaque(DynamicStiffness):
    """A model seen only through complex_stiffness (no rational form): evaluated per ω."""

    def __init__(self, inner):
        self.inner = inner

    def complex_stiffness(self, frequency_hz):
        return self.inner.complex_stiffness(frequency_hz)


def test_per_axis_loss_factors_are_folded_exactly():
    """Constant axes with different loss factors on one mount (no mount-wide η) are folded into
    H; the result equals the same axis evaluated per frequency as a K*(ω) term."""
    vehicle = as_constant_models(demo_vehicle())
    m = vehicle.mounts[0]
    axes = list(m.dynamic)
    axes[1] = dataclasses.replace(axes[1], loss_factor=0.25)
    m = dataclasses.replace(m, dynamic=tuple(axes))
    vehicle = dataclasses.replace(vehicle, mounts=(m,) + vehicle.mounts[1:])
    folded = coupling_model(vehicle)
    assert folded.is_constant
    models = {(n.name, a): n.dynamic[i] for n in vehicle.mounts for i, a in enumerate("uvw")}
    models[(m.name, "v")] = _Opaque(axes[1])
    per_frequency = coupling_model(vehicle, models=models)
    assert [t.label for t in per_frequency.dynamic.terms] == [f"{m.name} v"]
    w = rad_s_from_hz(np.linspace(1.0, 40.0, 60))
    F = _excitation(vehicle).force(w)
    # Two exact evaluations of one damped system (modal factorisation against batched solves):
    # κ(Z)·eps ≤ 1e-12 here.
    assert relative_rows(exact_response(folded, w, F), exact_response(per_frequency, w, F)) \
        <= 1e-10
    assert relative_rows(mount_forces(folded, w, exact_response(folded, w, F)),
                         mount_forces(per_frequency, w, exact_response(folded, w, F))) <= 1e-13


# --- the state space of rational models against the per-frequency direct solve ---------------

def test_state_space_frf_equals_the_direct_solve_at_10000_points():
    vehicle = hydro_vehicle()
    model = coupling_model(vehicle)
    assert [t.label for t in model.dynamic.terms] == ["1 w", "2 u"]
    assert model.resolvents["coupled"].method == "state_space"
    f = np.linspace(0.5, 60.0, 10_000)
    w = rad_s_from_hz(f)
    excitation = _excitation(vehicle)
    fast = exact_response(model, w, excitation)
    slow = naive.exact_response_loop(model, w, excitation.force(w))
    # 1e-9: the figure; the factorised form loses log10(cond W) ≈ 2–3 digits.
    for part in (slice(0, 6), slice(6, 12)):
        assert relative_rows(fast[:, part], slow[:, part]) <= 1e-9
    assert relative_rows(blocked_response(model, w, excitation),
                         naive.blocked_response_loop(model, w, excitation.force(w))) <= 1e-9


def test_coupling_matrix_and_sweep_with_k_of_omega_equal_the_naive_loops():
    vehicle = hydro_vehicle()
    model = coupling_model(vehicle)
    f = np.linspace(1.0, 40.0, 120)
    w = rad_s_from_hz(f)
    A, B = coupling_blocks(model, w)
    D = np.array([naive.coupling_matrix_at(model, x) for x in w])
    assert relative_rows(A, D[:, :6, 6:]) <= 1e-9  # as the FRF: the state space vs solves
    assert relative_rows(B, D[:, 6:, :6]) <= 1e-9
    sweep = coupling_sweep(model, f, _excitation(vehicle))
    rho = naive.spectral_radius_loop(model, w)
    assert np.max(np.abs(sweep.spectrum.spectral_radius - rho) / rho) <= 1e-8  # √ of eig(AB)
    fro, two = naive.norms_loop(model, w)
    assert np.max(np.abs(sweep.spectrum.norm_frobenius - fro) / fro) <= 1e-9
    assert np.max(np.abs(sweep.spectrum.norm_2 - two) / two) <= 1e-9
    q2 = naive.order_n_response_loop(model, w, _excitation(vehicle).force(w), 2)
    assert relative_rows(sweep.orders[2], q2) <= 1e-9
    # The mount forces use K̄_i(ω) of each mount: the hydromount's at its own frequency.
    q = sweep.exact
    m = vehicle.mounts[0]
    T_e = model.transfer("powerplant", m.position)
    T_c = model.transfer("chassis", m.position)
    delta = q[:, :6] @ T_e.T - q[:, 6:] @ T_c.T
    local = (delta @ np.asarray(m.rotation).T) * m.local_complex_stiffness(f)
    assert relative_rows(sweep.mount_forces[:, 0], local @ np.asarray(m.rotation)) <= 1e-12


def test_direct_method_and_tables_equal_the_loop():
    vehicle = hydro_vehicle()
    direct = coupling_model(vehicle, method="direct")
    assert direct.resolvents["coupled"].method == "solve"
    f = np.linspace(2.0, 30.0, 50)
    w = rad_s_from_hz(f)
    F = _excitation(vehicle).force(w)
    slow = naive.exact_response_loop(direct, w, F)
    assert relative_rows(exact_response(direct, w, F), slow) <= 1e-12  # same solves, batched
    # A measured table (no rational form) goes the direct way automatically.
    h = HydraulicMount(**HYDRO)
    grid = np.linspace(1.0, 40.0, 79)
    K = h.complex_stiffness(grid)
    table = TabulatedStiffness(frequency_hz=grid, magnitude=np.abs(K), loss_angle=np.angle(K))
    tabled = coupling_model(vehicle, models={("1", "w"): table})
    assert tabled.resolvents["coupled"].method == "solve"
    assert relative_rows(exact_response(tabled, w, F), naive.exact_response_loop(tabled, w, F)) \
        <= 1e-12  # same solves, batched


def test_a_frequency_dependent_system_is_not_factorised_as_a_constant_one():
    model = coupling_model(hydro_vehicle())
    with pytest.raises(ValueError, match="frequency-dependent system"):
        Resolvent.of(model.coupled)
    with pytest.raises(ValueError, match="Bad value of method"):
        dynamic_resolvent(model.coupled, "modal")


def test_rational_at_the_jw_axis_is_the_models_own_stiffness():
    h = HydraulicMount(**HYDRO)
    f = np.linspace(0.1, 100.0, 500)
    assert np.allclose(rational_at(h.rational(), 2j * np.pi * f), h.complex_stiffness(f),
                       rtol=1e-12, atol=0.0)  # two exact evaluations of one rational function


def test_unknown_mount_axis_is_refused():
    with pytest.raises(ModelError, match="no mount axis"):
        dynamic_vehicle(demo_vehicle(), {("nope", "w"): HydraulicMount(**HYDRO)}, 10.0)


# --- complex modes ---------------------------------------------------------------------------

@pytest.mark.parametrize("name", ("grounded", "blocked_chassis", "coupled"))
def test_complex_modes_of_a_rational_model_agree_with_the_per_mode_iteration(name):
    vehicle = hydro_vehicle()
    system = dynamic_vehicle(vehicle).system(name)
    exact = complex_modes(system, vehicle.conventions)
    iterated = complex_modes(system, vehicle.conventions, method="iteration")
    assert exact.method == "state space" and iterated.method == "iteration"
    n = system.size
    assert len(exact.structural) == n and len(iterated.modes) == n
    for a, b in zip(exact.structural, iterated.modes):
        assert b.converged
        assert a.label == b.label
        # The iteration freezes K̄ at the pole itself: the same root of det(s²M + K̄(s)), to
        # the tolerance of the iteration (1e-11) times the root's conditioning.
        assert abs(a.pole - b.pole) <= 1e-8 * abs(a.pole)
    # Every pole is accounted for: n structural, the rest the mounts' internal states.
    poles = np.linalg.eigvals(system.state_space().A)
    upper = np.count_nonzero(poles.imag > 1e-3 * np.abs(poles))
    real = np.count_nonzero(np.abs(poles.imag) <= 1e-3 * np.abs(poles))
    assert len(exact.modes) == upper + real
    for m in exact.internal:
        assert m.label in ("1 w", "2 u")
    assert exact.reference_hz == 10.0


def test_real_axis_iteration_is_close_to_the_exact_poles():
    """For tables K* is known on the jω axis only: freezing it at j Im s instead of s moves the
    pole by a term of first order in ζ times the log-slope |d ln K*/d ln ω| of the mounts."""
    vehicle = hydro_vehicle()
    system = dynamic_vehicle(vehicle).system("coupled")
    exact = complex_modes(system, vehicle.conventions)
    real = complex_modes(system, vehicle.conventions, method="iteration", evaluation="real")
    f = np.geomspace(0.2, 40.0, 4000)
    slope = max(np.abs(np.gradient(np.log(t.stiffness(f)), np.log(f))).max()
                for t in system.terms)
    for a, b in zip(exact.structural, real.modes):
        assert b.converged
        assert abs(b.pole - a.pole) <= a.damping_ratio * slope * abs(a.pole), a.label


def test_iteration_on_a_constant_system_is_the_reference_mode():
    vehicle = hydro_vehicle(prony=False)
    system = dynamic_vehicle(vehicle, reference_hz=7.0).system("grounded")
    reference = modal_analysis(system.reference(), vehicle.conventions)
    s, iterations, converged = iterate_mode(system, reference.frequencies_hz[0],
                                            reference.shapes[:, 0], "real")
    assert converged and iterations >= 1
    # A self-consistent frequency: K̄ frozen at the mode's own frequency gives that mode again.
    again, _, _ = iterate_mode(dataclasses.replace(system), s.imag / (2 * np.pi),
                               reference.shapes[:, 0], "real")
    assert abs(again - s) <= 1e-9 * abs(s)  # the iteration's tolerance, with margin


def test_hydromount_has_an_internal_fluid_mode_near_its_resonance():
    vehicle = hydro_vehicle(prony=False, loss_factor_elsewhere=False)
    system = dynamic_vehicle(vehicle).system("grounded")
    modes = complex_modes(system, vehicle.conventions)
    internal = modes.internal
    assert [m.label for m in internal] == ["1 w"] * len(internal) and internal
    h = HydraulicMount(**HYDRO)
    # The fluid column's pole: its frequency within a factor 3 of the track resonance with the
    # mount fixed (the powerplant's motion and R = 1.2e9 N·s/m⁵ move it; it stays a fluid mode).
    f = max(m.frequency_hz for m in internal)
    assert h.resonance_frequency_hz / 3 <= f <= 3 * h.resonance_frequency_hz


# --- idle isolation and engine shake ---------------------------------------------------------

def test_idle_isolation_at_the_firing_orders():
    vehicle = hydro_vehicle()
    model = coupling_model(vehicle)
    speeds = np.linspace(600.0, 1000.0, 9)
    result = idle_isolation(model, speeds, cylinders=4, torque_N_m=[60.0, 20.0],
                            harmonics=(1, 2))
    assert result.engine_orders == (2.0, 4.0)
    assert np.allclose(result.frequencies_hz[0], 2.0 * speeds / 60.0, rtol=1e-15)
    assert np.allclose(result.frequencies_hz[1], 4.0 * speeds / 60.0, rtol=1e-15)
    for h, torque in enumerate((60.0, 20.0)):
        w = rad_s_from_hz(result.frequencies_hz[h])
        q = naive.exact_response_loop(model, w, idle_torque(vehicle, torque).force(w))
        forces = np.sqrt(np.sum(np.abs(mount_forces(model, w, q)) ** 2, axis=-1))
        assert relative_rows(result.mount_force_N[h], forces) <= 1e-9  # the FRF's figure
        accel = -(w**2)[:, None] * q[:, 6:]
        assert relative_rows(result.chassis_acceleration[h], accel) <= 1e-9
    assert result.total_force_N.shape == (2, 9)


def test_engine_shake_response_to_a_vertical_wheel_input():
    vehicle = hydro_vehicle()
    model = coupling_model(vehicle)
    f = np.linspace(5.0, 20.0, 61)
    shake = engine_shake(model, f, 1e-3)
    names = [s.name for s in vehicle.chassis.suspensions]
    assert shake.suspensions == tuple(names)
    from mountopt.coupling import ground_displacement

    w = rad_s_from_hz(f)
    excitation = ground_displacement(vehicle, {n: [0.0, 0.0, 1e-3] for n in names})
    q = naive.exact_response_loop(model, w, excitation.force(w))
    assert relative_rows(-(w**2)[:, None] * q[:, 6:], shake.chassis_acceleration) <= 1e-9
    assert shake.peak_hz == f[np.argmax(np.abs(q[:, 8]) * w**2)]
    # Relative vertical motion: the powerplant CG against the chassis point under it.
    r = vehicle.powerplant.cg - vehicle.chassis.body.cg
    chassis_z = q[:, 8] + q[:, 9] * r[1] - q[:, 10] * r[0]
    assert np.allclose(shake.powerplant_relative_z, q[:, 2] - chassis_z, rtol=1e-9, atol=1e-15)
