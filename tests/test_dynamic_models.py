"""The frequency-dependent mount models (mountopt.model.dynamic, docs/dynamic-mounts.md).

Reference tier: the hydraulic mount's limits and its notch, resonance and loss-peak frequencies
against their closed forms; parity tier: every rational form against its model's own formula,
the constant model against today's complex stiffness to 1e-12.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mountopt.errors import ModelError
from mountopt.model.bodies import Mount
from mountopt.model.dynamic import (
    ConstantStiffness,
    HydraulicMount,
    PronyElastomer,
    RationalModel,
    TabulatedStiffness,
    dense_passivity_check,
    hydraulic_parts,
    loss_angle,
    passivity_violation,
)

# An engine hydromount of the usual proportions (main rate 250 N/mm, dynamic hardening ×2.5,
# fluid resonance near 10 Hz): docs/dynamic-mounts.md, "A worked example".
HYDRO = dict(main_rate=2.5e5, main_damping=150.0, upper_compliance=2.25e-11,
             lower_compliance=2.25e-9, track_inertia=6e6, track_resistance=4.5e8,
             piston_area=3e-3)


def hydro(**changes) -> HydraulicMount:
    return HydraulicMount(**{**HYDRO, **changes})


GRID = np.linspace(0.05, 60.0, 600_001)  # 1e-4 Hz spacing over the band of interest


def test_constant_model_equals_todays_complex_stiffness_to_1e_12():
    f = np.linspace(0.0, 200.0, 1001)
    for k, eta, c in ((2.0e5, 0.1, 0.0), (3.0e5, 0.0, 250.0), (1.0e5, 0.0, 0.0)):
        todays = k + 1j * (eta * k) + 1j * 2 * np.pi * f * c  # K + jωC + jH (blocks.py, H = ηK)
        model = ConstantStiffness(rate=k, loss_factor=eta, damping=c)
        assert np.max(np.abs(model.complex_stiffness(f) - todays)) <= 1e-12 * k
        rational = model.rational()
        if eta:
            assert rational is None  # a hysteretic loss has no rational form
        else:
            assert np.max(np.abs(rational.complex_stiffness(f) - todays)) <= 1e-12 * k


def test_mount_without_dynamic_axis_keeps_todays_local_complex_stiffness():
    mount = Mount(name="m", position=[0, 0, 0], rotation=np.eye(3),
                  stiffness=[1e5, 2e5, 3e5], damping=[10.0, 0.0, 30.0], loss_factor=0.05)
    f = np.array([0.0, 5.0, 50.0])
    expected = (mount.stiffness * (1 + 0.05j))[None, :] + 1j * 2 * np.pi * f[:, None] * mount.damping
    assert np.max(np.abs(mount.local_complex_stiffness(f) - expected)) <= 1e-12 * 3e5
    assert not mount.is_dynamic


def test_mount_with_constant_dynamic_axes_equals_the_plain_mount_to_1e_12():
    plain = Mount(name="m", position=[0, 0, 0], rotation=np.eye(3), stiffness=[1e5, 2e5, 3e5],
                  damping=[10.0, 20.0, 30.0])
    dynamic = Mount(name="m", position=[0, 0, 0], rotation=np.eye(3), stiffness=[0, 0, 0],
                    dynamic=tuple(ConstantStiffness(k, damping=c)
                                  for k, c in zip(plain.stiffness, plain.damping)),
                    reference_frequency_hz=12.0)
    f = np.linspace(0.0, 100.0, 101)
    assert np.max(np.abs(dynamic.local_complex_stiffness(f)
                         - plain.local_complex_stiffness(f))) <= 1e-12 * 3e5
    assert np.allclose(dynamic.stiffness, plain.stiffness, rtol=1e-15, atol=0.0)
    assert np.allclose(dynamic.damping, plain.damping, rtol=1e-12, atol=0.0)


def test_dynamic_axis_rate_and_damping_are_its_value_at_the_reference_frequency():
    model = hydro()
    mount = Mount(name="e", position=[0, 0, 0], rotation=np.eye(3), stiffness=[1e5, 1e5, 0.0],
                  dynamic=(None, None, model), reference_frequency_hz=25.0)
    K = model.complex_stiffness(25.0)[0]
    assert mount.stiffness[2] == pytest.approx(K.real, rel=1e-15)
    assert mount.damping[2] * 2 * np.pi * 25.0 == pytest.approx(K.imag, rel=1e-14)
    # K + jωC at f_ref is K*(f_ref) on the dynamic axis (what every constant-spring path sees).
    assert mount.stiffness[2] + 1j * 2 * np.pi * 25.0 * mount.damping[2] == pytest.approx(K, rel=1e-14)


@pytest.mark.parametrize("changes, message", [
    (dict(reference_frequency_hz=None), "reference frequency"),
    (dict(loss_factor=0.1), "loss factor"),
    (dict(dynamic=(None, "hydraulic", None)), "DynamicStiffness"),
])
def test_mount_refuses_a_bad_dynamic_description(changes, message):
    kwargs = dict(name="e", position=[0, 0, 0], rotation=np.eye(3), stiffness=[1e5] * 3,
                  dynamic=(None, None, hydro()), reference_frequency_hz=10.0)
    with pytest.raises(ModelError, match=message):
        Mount(**{**kwargs, **changes})


def test_hydraulic_limits_match_their_formulas():
    model = hydro()
    k_r, C1, C2, A = model.main_rate, model.upper_compliance, model.lower_compliance, model.piston_area
    assert model.static_rate == pytest.approx(k_r + A ** 2 / (C1 + C2), rel=1e-15)
    assert model.high_frequency_rate == pytest.approx(k_r + A ** 2 / C1, rel=1e-15)
    # ω → 0: the fluid term's deviation is O(ω) relative; at 1e-7 Hz it is < 1e-9.
    assert model.complex_stiffness(1e-7)[0].real == pytest.approx(model.static_rate, rel=1e-9)
    # ω → ∞: K' → k_r + A²/C1 and K''/ω → b_r, at rate O(1/ω²) and O(1/ω) resp.: 1e-8 at 1 MHz.
    K = model.complex_stiffness(1e6)[0]
    assert K.real == pytest.approx(model.high_frequency_rate, rel=1e-8)
    assert K.imag / (2 * np.pi * 1e6) == pytest.approx(model.main_damping, rel=1e-8)


def test_hydraulic_notch_and_resonance_frequencies_match_their_formulas():
    model = hydro()
    p = list(model.parameters)
    p[5] = 0.0  # R = 0: the fluid force vanishes at the notch and diverges at the resonance.
    w_z = 2 * np.pi * model.notch_frequency_hz
    assert model.notch_frequency_hz == pytest.approx(
        1 / (2 * np.pi * math.sqrt(model.track_inertia * model.lower_compliance)), rel=1e-15)
    re, im = hydraulic_parts(p, w_z)
    assert re == pytest.approx(model.main_rate, rel=1e-9)  # round-off of A²/C1 − β·(1/C2)/κ… ≈ 1e-12
    w_p = 2 * np.pi * model.resonance_frequency_hz
    for side in (1 - 1e-6, 1 + 1e-6):  # the pole: |K'| ≫ K∞ on both sides, opposite signs
        re_side, _ = hydraulic_parts(p, w_p * side)
        assert abs(re_side) > 1e4 * model.high_frequency_rate
    assert np.sign(hydraulic_parts(p, w_p * (1 - 1e-6))[0]) != np.sign(
        hydraulic_parts(p, w_p * (1 + 1e-6))[0])


@pytest.mark.parametrize("main_damping", [0.0, 150.0, 600.0])
def test_hydraulic_loss_peak_frequency_is_the_argmax_of_the_loss_angle(main_damping):
    model = hydro(main_damping=main_damping)
    phi = loss_angle(model.complex_stiffness(GRID))
    interior = np.argmax(phi)
    assert 0 < interior < GRID.size - 1
    # The grid's spacing is 1e-4 Hz: the argmax lies within one spacing of the true peak.
    assert model.loss_peak_frequency_hz == pytest.approx(GRID[interior], abs=1.5e-4)


def test_hydraulic_rational_form_equals_the_formula():
    for model in (hydro(), hydro(decoupler=(2e5, 5e8))):
        rational = model.rational()
        assert np.max(rational.poles().real) < 0.0
        K = model.complex_stiffness(GRID[::100])
        # Companion-form solves in double precision: a few ulps times the conditioning, ≤ 1e-11.
        assert np.max(np.abs(rational.complex_stiffness(GRID[::100]) - K) / np.abs(K)) <= 1e-11
        assert passivity_violation(rational) is None
        assert dense_passivity_check(model, GRID[::100]) >= 0.0


def test_prony_model_limits_rational_form_and_passivity():
    model = PronyElastomer(equilibrium_rate=1e5, rates=[5e4, 3e4], relaxation_times=[1e-2, 1e-3])
    assert model.complex_stiffness(0.0)[0] == pytest.approx(1e5, rel=1e-15)
    assert model.complex_stiffness(1e9)[0].real == pytest.approx(1.8e5, rel=1e-9)
    f = np.geomspace(0.1, 1e4, 2001)
    K = model.complex_stiffness(f)
    assert np.max(np.abs(model.rational().complex_stiffness(f) - K) / np.abs(K)) <= 1e-13
    assert passivity_violation(model.rational()) is None
    # The single branch's loss K'' = k τω/(1+τ²ω²) peaks at ω = 1/τ with the value k/2.
    one = PronyElastomer(1e5, [4e4], [1e-2])
    assert one.complex_stiffness(1 / (2 * np.pi * 1e-2))[0].imag == pytest.approx(2e4, rel=1e-14)


def test_passivity_test_finds_an_active_model():
    # K* = 2e5 + 3e5/(s + 10): K'' = −3e5 ω/(ω² + 100) < 0 at every ω > 0 (a negative dashpot);
    # with c = −3e5 it is a Maxwell branch, passive.
    active = RationalModel(a=[[-10.0]], b=[1.0], c=[3e5], d0=2e5)
    assert passivity_violation(RationalModel(a=[[-10.0]], b=[1.0], c=[-3e5], d0=2e5)) is None
    assert passivity_violation(active) is not None
    assert dense_passivity_check(active, np.geomspace(0.01, 100, 100)) < 0.0


def test_rational_model_refuses_an_unstable_state_matrix():
    with pytest.raises(ModelError, match="stable"):
        RationalModel(a=[[1.0]], b=[1.0], c=[1.0], d0=1.0)


def test_table_interpolates_and_refuses_extrapolation():
    table = TabulatedStiffness(frequency_hz=[1.0, 10.0, 20.0], magnitude=[2e5, 4e5, 5e5],
                               loss_angle=np.radians([5.0, 30.0, 10.0]))
    K = table.complex_stiffness([5.5, 15.0])
    assert np.abs(K) == pytest.approx([3e5, 4.5e5], rel=1e-15)
    assert np.degrees(loss_angle(K)) == pytest.approx([17.5, 20.0], rel=1e-13)
    with pytest.raises(ModelError, match=r"outside the measured band \[1, 20\] Hz"):
        table.complex_stiffness([0.5])
    held = TabulatedStiffness(table.frequency_hz, table.magnitude, table.loss_angle,
                              extrapolation="hold")
    assert held.complex_stiffness([30.0])[0] == pytest.approx(table.complex_stiffness([20.0])[0],
                                                              rel=1e-15)
    assert "held" in held.describe()
    assert table.rational() is None


@pytest.mark.parametrize("kwargs, message", [
    (dict(frequency_hz=[1.0, 1.0], magnitude=[1.0, 1.0], loss_angle=[0.0, 0.0]), "increasing"),
    (dict(frequency_hz=[1.0, 2.0], magnitude=[1.0, -1.0], loss_angle=[0.0, 0.0]), "magnitude"),
    (dict(frequency_hz=[1.0, 2.0], magnitude=[1.0, 1.0], loss_angle=[0.0, -0.1]), "passive"),
    (dict(frequency_hz=[1.0, 2.0], magnitude=[1.0, 1.0], loss_angle=[0.0, 0.1],
          extrapolation="linear"), "extrapolation"),
])
def test_table_refuses_bad_data(kwargs, message):
    with pytest.raises(ModelError, match=message):
        TabulatedStiffness(**kwargs)


# --- the fit (mountopt.model.dynamic_fit) ---------------------------------------------------------
# A measured-looking datasheet: an engine hydromount with elastomer stiffening, |K*| read to
# 1 N/mm and the loss angle to 0.1° (the rounding a test rig's report carries).
SHEET_HZ = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 17, 20, 25, 30, 35, 40, 45, 50]
SHEET_N_PER_MM = [256, 261, 270, 285, 305, 334, 374, 426, 491, 567, 648, 727, 793, 842, 872, 888,
                  862, 808, 773, 752, 739, 730, 725]
SHEET_DEG = [6.8, 13.6, 20.2, 26.8, 33.2, 39.0, 44.0, 47.7, 49.6, 49.6, 47.7, 44.2, 39.7, 34.8,
             30.1, 22.1, 14.5, 8.8, 6.8, 6.1, 5.9, 6.0, 6.1]


def sheet() -> TabulatedStiffness:
    return TabulatedStiffness(np.array(SHEET_HZ, float), np.array(SHEET_N_PER_MM) * 1e3,
                              np.radians(SHEET_DEG))


def _check_fit(fitted, table):
    """The issue's criteria: ≤ 2 % in |K*|, ≤ 1° in loss angle over the band, passive."""
    K_fit = fitted.complex_stiffness(table.frequency_hz)
    K_meas = table.complex_stiffness(table.frequency_hz)
    magnitude = np.max(np.abs(np.abs(K_fit) - np.abs(K_meas)) / np.abs(K_meas))
    angle = np.degrees(np.max(np.abs(loss_angle(K_fit) - loss_angle(K_meas))))
    assert magnitude <= 0.02 and angle <= 1.0
    assert fitted.magnitude_error == pytest.approx(magnitude, rel=1e-12)
    assert math.degrees(fitted.loss_angle_error) == pytest.approx(angle, rel=1e-12)
    assert np.max(fitted.fit.poles().real) < 0.0
    assert passivity_violation(fitted.fit) is None
    dense = np.linspace(0.0, 10 * table.band[1], 20001)
    assert np.min(fitted.complex_stiffness(dense).imag) >= 0.0
    return magnitude, angle


def test_fit_of_a_measured_looking_table_meets_2_percent_and_1_degree_and_is_passive():
    from mountopt.model.dynamic_fit import fit_rational

    table = sheet()
    fitted = fit_rational(table, order=4)
    magnitude, angle = _check_fit(fitted, table)
    # The datasheet's own rounding (0.5 N/mm of ≥ 256, 0.05°) bounds how well any model can do;
    # the fit lands within a few times that.
    assert magnitude <= 0.005 and angle <= 0.3


def test_fit_of_a_sampled_hydraulic_table_recovers_the_model():
    from mountopt.model.dynamic_fit import fit_rational

    model = hydro()
    f = np.geomspace(1.0, 50.0, 40)
    K = model.complex_stiffness(f)
    table = TabulatedStiffness(f, np.abs(K), loss_angle(K))
    fitted = fit_rational(table, order=2)
    _check_fit(fitted, table)
    # Same order and structure as the model: the poles are its fluid resonance's, to round-off
    # of the least-squares solve (its condition number times 1e-16 stays below 1e-8).
    assert np.sort_complex(fitted.fit.poles()) == pytest.approx(
        np.sort_complex(model.rational().poles()), rel=1e-8)
    between = np.geomspace(1.0, 50.0, 997)
    assert np.max(np.abs(fitted.complex_stiffness(between) - model.complex_stiffness(between))
                  / np.abs(model.complex_stiffness(between))) <= 1e-9


@pytest.mark.parametrize("order, message", [(0, "order must be"), (30, "order must be"),
                                            (21, "order must be")])
def test_fit_refuses_a_bad_order(order, message):
    from mountopt.model.dynamic_fit import fit_rational

    with pytest.raises(ModelError, match=message):
        fit_rational(sheet(), order=order)


def test_fit_refuses_an_order_the_table_cannot_support():
    from mountopt.model.dynamic_fit import fit_rational

    short = TabulatedStiffness([1.0, 2.0, 3.0], [1e5, 2e5, 3e5], np.radians([1.0, 2.0, 3.0]))
    with pytest.raises(ModelError, match="needs at least 6 table points"):
        fit_rational(short, order=4)


# --- properties over the physical range of a hydraulic mount ------------------------------------
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def _log_uniform(low, high):
    return st.floats(math.log10(low), math.log10(high)).map(lambda e: 10.0 ** e)


HYDRAULIC_RANGE = st.builds(
    HydraulicMount,
    main_rate=_log_uniform(5e4, 1e6), main_damping=st.floats(0.0, 1e3),
    upper_compliance=_log_uniform(5e-12, 1e-10), lower_compliance=_log_uniform(1e-10, 1e-8),
    track_inertia=_log_uniform(1e6, 1e8), track_resistance=_log_uniform(1e7, 1e10),
    piston_area=_log_uniform(5e-4, 5e-3),
    decoupler=st.none() | st.tuples(_log_uniform(1e4, 1e6), _log_uniform(1e7, 1e10)))


@given(model=HYDRAULIC_RANGE)
def test_every_hydraulic_mount_is_stable_passive_and_equals_its_rational_form(model):
    f = np.geomspace(0.01, 1e3, 400)
    K = model.complex_stiffness(f)
    rational = model.rational()
    assert np.max(rational.poles().real) < 0.0
    # Companion-form solves: the relative error is round-off times the conditioning of
    # (sI − a), bounded over this range by 1e-9 (the widest ratio of pole magnitudes).
    assert np.max(np.abs(rational.complex_stiffness(f) - K) / np.abs(K)) <= 1e-9
    assert passivity_violation(rational, rtol=1e-9) is None
    assert np.min(K.imag) >= 0.0  # K'' = b_r ω + β Y/|W + κ|² with Y ≥ 0: passive term by term
    # The limits hold for every parameter set: at 1e-9 Hz and 1e9 Hz the fluid term is within
    # 1e-6 of its limit (its deviation is O(ω) and O(1/ω) in these units).
    assert model.complex_stiffness(1e-9)[0].real == pytest.approx(model.static_rate, rel=1e-6)
    assert model.complex_stiffness(1e9)[0].real == pytest.approx(model.high_frequency_rate,
                                                                 rel=1e-6)


@given(k0=_log_uniform(1e4, 1e6),
       branches=st.lists(st.tuples(_log_uniform(1e3, 1e6), _log_uniform(1e-5, 1.0)),
                         min_size=1, max_size=5))
def test_every_prony_model_is_passive_and_equals_its_rational_form(k0, branches):
    rates, taus = zip(*branches)
    model = PronyElastomer(k0, rates, taus)
    f = np.geomspace(0.01, 1e4, 300)
    K = model.complex_stiffness(f)
    # Diagonal a: one division per branch, exact to a few ulps.
    assert np.max(np.abs(model.rational().complex_stiffness(f) - K) / np.abs(K)) <= 1e-12
    assert np.min(K.imag) >= 0.0
    assert passivity_violation(model.rational()) is None
