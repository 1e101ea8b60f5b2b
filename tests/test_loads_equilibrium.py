"""Static equilibrium on the mounts (mountopt.loads.equilibrium), and modes at the operating point.

What issue 11 asks the equilibrium to show: linear curves reproduce today's static deflections
(1e-12), the mount forces balance the load (1e-10 relative), the tangent stiffness is the
derivative of the equilibrium forces (checked here by finite differences; the product never
uses them), a one-axis hand solution, and the behaviour of a progressive curve: sub-linear
deflection, curb modes that differ from zero-preload modes by the tangent, snubber contact.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.interpolate import PchipInterpolator
from scipy.optimize import brentq

from loads_helpers import monotone_curves

import mountopt
from mountopt.loads.cases import PRESETS, LoadCase, PointLoad, generalized_load, preset_case
from mountopt.loads.equilibrium import (
    characteristic_of,
    restoring_force,
    solve_case,
    solve_cases,
    solve_equilibrium,
    tangent_stiffness,
)
from mountopt.loads.operating import operating_vehicle
from mountopt.loads.settings import read_load_settings
from mountopt.model.bodies import Mount, RigidBody, Vehicle
from mountopt.model.curves import AxisLaw, MountCharacteristic
from mountopt.model.systems import vehicle_matrices
from mountopt.units import G0
from mountopt.verify.quantities import static_deflection, static_load


MM = 1e-3
SHIPPED = "loads-4cyl-tra.toml"


@pytest.fixture(scope="module")
def shipped(repo_root):
    return mountopt.load_problem(repo_root / "problems" / SHIPPED)


@pytest.mark.parametrize("vehicle", ["3cyl", "4cyl", "6cyl"])
@pytest.mark.parametrize("load", ["weight", "torque"])
def test_linear_mounts_reproduce_todays_static_deflection(paper_problem_path, vehicle, load):
    v = mountopt.load_problem(paper_problem_path(vehicle)).vehicle
    F = static_load(v, load, 1500.0)
    reference = static_deflection(vehicle_matrices(v), F)
    found = solve_equilibrium(v, F)
    assert found.ok and found.iterations == 1  # a linear problem is one Newton step
    # Same K(e) (to round-off) and one solve: 1e-12 of the largest component.
    np.testing.assert_allclose(found.displacement, reference, rtol=0,
                               atol=1e-12 * np.abs(reference).max())


def test_linear_tangent_stiffness_is_k_e(paper_problem_path):
    v = mountopt.load_problem(paper_problem_path("6cyl")).vehicle
    K_e = vehicle_matrices(v).K_e
    # (Π T)ᵀ diag(k) (Π T) against Tᵀ Πᵀ diag(k) Π T: the same sum, other rounding.
    np.testing.assert_allclose(tangent_stiffness(v, np.full(6, 1e-3)), K_e, rtol=0,
                               atol=1e-12 * np.abs(K_e).max())


def test_the_curb_preset_is_todays_weight_load(paper_problem_path):
    v = mountopt.load_problem(paper_problem_path("4cyl")).vehicle
    np.testing.assert_array_equal(generalized_load(v, preset_case("curb")),
                                  static_load(v, "weight"))


def test_every_case_of_the_shipped_problem_balances_the_load(shipped):
    settings = read_load_settings(shipped)
    assert len(settings.cases) == 8
    for found in solve_cases(shipped.vehicle, settings.cases):
        assert found.ok, found.failure
        R = restoring_force(shipped.vehicle, found.displacement)
        # The solve stops at 1e-12 of the force scale; 1e-10 of |F| is what the issue asks.
        assert np.max(np.abs(R - found.load)) <= 1e-10 * np.max(np.abs(found.load))
        assert found.iterations <= 12


def test_tangent_stiffness_is_the_derivative_of_the_restoring_force(shipped):
    settings = read_load_settings(shipped)
    v = shipped.vehicle
    for case in settings.cases:
        q = solve_case(v, case).displacement
        K = tangent_stiffness(v, q)
        h = 1e-9  # m and rad: mount deflections change by ~1e-9 m
        numeric = np.column_stack([
            (restoring_force(v, q + h * e) - restoring_force(v, q - h * e)) / (2 * h)
            for e in np.eye(6)])
        # Central differences: truncation O(h²) on a cubic piece, but O(h × jump of f'') where
        # δ sits on a knot (u = 0 at curb: ~1e-7 relative at this h), round-off ε|R|/h ~ 1e-3
        # N/m; each entry against its geometric-mean diagonal scale.
        scale = np.sqrt(np.outer(np.diag(K), np.diag(K)))
        assert np.all(np.abs(numeric - K) <= 1e-6 * scale + 1e-3), case.name


def _four_mount_vehicle(w_law: AxisLaw, mass=200.0):
    """Four identical mounts at the corners of a square around G, in G's plane, axes = R."""
    lateral = AxisLaw.linear(100e3)
    mounts = [Mount(name=f"m{i}", position=np.array([x, y, 0.0]), rotation=np.eye(3),
                    stiffness=np.array([100e3, 100e3, float(w_law.dynamic_rate_at(0.0))]),
                    characteristic=MountCharacteristic((lateral, lateral, w_law)))
              for i, (x, y) in enumerate([(0.3, 0.3), (-0.3, 0.3), (0.3, -0.3), (-0.3, -0.3)])]
    body = RigidBody(mass=mass, cg=np.zeros(3), inertia=np.diag([8.0, 6.0, 7.0]))
    return Vehicle(name="square", powerplant=body, mounts=mounts)


PROGRESSIVE = (np.array([-15.0, -10.0, -6.0, -3.0, 0.0, 3.0, 6.0, 10.0]) * MM,
               np.array([-9000.0, -3000.0, -1100.0, -450.0, 0.0, 450.0, 1100.0, 3000.0]))


def test_one_axis_hand_solution():
    """By symmetry each mount carries a quarter of the weight along w: f(δ) = −m g / 4."""
    law = AxisLaw.tabulated(*PROGRESSIVE)
    v = _four_mount_vehicle(law, mass=200.0)
    found = solve_case(v, preset_case("curb"))
    quarter = -200.0 * G0 / 4.0  # -490 N: on the interval [-6, -3] mm, an interior one
    reference = PchipInterpolator(*PROGRESSIVE)  # the same cubic there, SciPy's own
    delta = brentq(lambda d: reference(d) - quarter, -6 * MM, -3 * MM, xtol=1e-15)
    assert found.ok
    np.testing.assert_allclose(found.displacement[:2], 0.0, atol=1e-15)
    np.testing.assert_allclose(found.displacement[3:], 0.0, atol=1e-13)
    # brentq's xtol and the force balance (1e-12): a fraction of a nanometre.
    assert found.displacement[2] == pytest.approx(delta, abs=1e-12)
    for state in found.mounts:
        assert state.force[2] == pytest.approx(quarter, rel=1e-11)


def test_a_progressive_curve_deflects_sub_linearly():
    v = _four_mount_vehicle(AxisLaw.tabulated(*PROGRESSIVE))
    deflections = [solve_case(v, LoadCase(name=f"{g} g", acceleration_g=np.array([0, 0, g - 1.0]))
                              ).displacement[2] for g in (0.5, 1.0, 2.0, 3.0)]
    # Doubling the load less than doubles the deflection at every step: a hardening mount.
    assert abs(deflections[1]) < 2 * abs(deflections[0])
    assert abs(deflections[2]) < 2 * abs(deflections[1])
    assert abs(deflections[3]) < 1.5 * abs(deflections[2])


def test_a_snubber_contact_case(shipped):
    """The 3 g bump drives both weight-bearing mounts past the knee of their snubbers."""
    v = shipped.vehicle
    curb, bump = solve_cases(v, [preset_case("curb"), preset_case("bump_3g")])
    for name in ("RHM", "LHM"):
        at_rest = float(v.mount(name).characteristic.axes[2].rate_at(0.0))
        assert curb.mount(name).deflection[2] > -6 * MM  # before the knee at -6 mm
        assert bump.mount(name).deflection[2] < -6 * MM  # in the snubber
        assert bump.mount(name).rate[2] > 2.0 * at_rest
        assert bump.mount(name).rate[2] > 2.0 * curb.mount(name).rate[2]


def test_a_load_beyond_every_curve_is_reported_by_name():
    v = _four_mount_vehicle(AxisLaw.tabulated(*PROGRESSIVE))
    found = solve_case(v, LoadCase(name="crash", acceleration_g=np.array([0.0, 0.0, 30.0])))
    assert found.converged and not found.ok  # Newton solved the straight continuation ...
    # ... but the mount has no such deflection: the failure says which and where.
    assert found.failure.startswith("load beyond the curve of mount 'm0' axis w")
    assert "the curve covers -15 to 10 mm" in found.failure


def test_not_converging_is_reported():
    v = _four_mount_vehicle(AxisLaw.tabulated(*PROGRESSIVE))
    found = solve_case(v, preset_case("bump_3g"), max_iterations=1)
    assert not found.converged and "no equilibrium within 1 Newton iterations" in found.failure


@st.composite
def random_curve_vehicles(draw):
    """The shipped layout with every axis of every mount on a random monotone curve."""
    problem = mountopt.load_problem(
        __import__("pathlib").Path(__file__).resolve().parents[1] / "problems" / SHIPPED)
    mounts = []
    for m in problem.vehicle.mounts:
        axes = tuple(AxisLaw.tabulated(*draw(monotone_curves()),
                                       dynamic_to_static=1.2) for _ in range(3))
        laws = MountCharacteristic(axes)
        mounts.append(dataclasses.replace(m, characteristic=laws,
                                          stiffness=laws.reference_dynamic_rates()))
    g = draw(st.lists(st.floats(-2.0, 2.0), min_size=3, max_size=3))
    torque = draw(st.floats(-1500.0, 1500.0))
    return problem.vehicle.with_mounts(mounts), LoadCase(name="random",
                                                         acceleration_g=np.array(g),
                                                         drive_torque=torque)


@given(example=random_curve_vehicles())
def test_newton_converges_from_rest_for_any_monotone_curves(example):
    vehicle, case = example
    found = solve_case(vehicle, case)
    assert found.converged, found.failure
    R = restoring_force(vehicle, found.displacement)
    assert np.max(np.abs(R - found.load)) <= 1e-10 * np.max(np.abs(found.load))


# --- modes at the operating point ---------------------------------------------------------------

def test_linear_mounts_give_todays_modes_exactly(paper_problem_path):
    problem = mountopt.load_problem(paper_problem_path("6cyl"))
    today = mountopt.analyze(problem.vehicle)
    # The same mounts given as explicit linear characteristics with dynamic_to_static = 1.
    mounts = [dataclasses.replace(m, characteristic=MountCharacteristic.linear(m.stiffness))
              for m in problem.vehicle.mounts]
    as_curves = problem.vehicle.with_mounts(mounts)
    found = solve_case(as_curves, preset_case("curb"))
    at_curb = mountopt.analyze(operating_vehicle(as_curves, found))
    np.testing.assert_array_equal(at_curb.matrices.K_e, today.matrices.K_e)
    np.testing.assert_allclose(at_curb.grounded.frequencies_hz, today.grounded.frequencies_hz,
                               rtol=1e-12)
    assert mountopt.analyze(problem).operating_point is None


def test_curb_modes_differ_from_zero_preload_modes_by_the_tangent(shipped):
    v = shipped.vehicle
    at_curb = mountopt.analyze(shipped)
    assert at_curb.operating_point == "curb"
    curb = solve_case(v, preset_case("curb"))
    # K(e) of the analysis = Σ (Π T)ᵀ diag(dynamic_to_static × f'(δ_curb)) (Π T).
    for state, mount in zip(curb.mounts, at_curb.vehicle.mounts):
        law_set = v.mount(state.name).characteristic
        expected = [law.dynamic_to_static * float(law.rate_at(d)) if not law.is_linear
                    else law.dynamic_rate for law, d in zip(law_set.axes, state.deflection)]
        np.testing.assert_allclose(mount.stiffness, expected, rtol=1e-14)
    zero_preload = mountopt.analyze(v.with_mounts(
        [dataclasses.replace(m, characteristic=None) for m in v.mounts]))
    # The weight stiffens the vertical axes (258 and 288 N/mm static at curb against 187 and
    # 160 at rest): bounce goes up by more than 10 %.
    f_curb = dict(zip(at_curb.grounded.labels, at_curb.grounded.frequencies_hz))
    f_zero = dict(zip(zero_preload.grounded.labels, zero_preload.grounded.frequencies_hz))
    assert f_curb["bounce"] > 1.1 * f_zero["bounce"]


def test_modes_at_another_case(shipped):
    first = mountopt.analyze(shipped, operating_point="full_load_first")
    curb = mountopt.analyze(shipped)
    assert first.operating_point == "full_load_first"
    assert not np.allclose(first.grounded.frequencies_hz, curb.grounded.frequencies_hz)
    with pytest.raises(mountopt.ProblemFileError, match="expected a load case name"):
        mountopt.analyze(shipped, operating_point="nope")


def test_presets_are_the_documented_numbers(repo_root):
    text = (repo_root / "docs" / "loads.md").read_text(encoding="utf-8")
    for name, (acceleration, gear, _) in PRESETS.items():
        row = next(line for line in text.splitlines() if line.startswith(f"| `{name}` |"))
        numbers = ", ".join(f"{a:g}" for a in acceleration)
        assert f"({numbers})" in row, row
        if gear is not None:
            assert gear in row


def test_a_point_load_is_a_force_and_its_moment_about_g(paper_problem_path):
    v = mountopt.load_problem(paper_problem_path("4cyl")).vehicle
    point = v.powerplant.cg + np.array([0.1, 0.0, 0.0])
    case = LoadCase(name="kick", gravity=False,
                    point_loads=(PointLoad(point=point, force=np.array([0.0, 0.0, 100.0])),))
    # 100 N up at 0.1 m along X: M = r × F = (0, −10, 0) N·m.
    np.testing.assert_allclose(generalized_load(v, case), [0, 0, 100.0, 0, -10.0, 0],
                               atol=1e-12)


def test_drive_torque_from_the_engine(shipped):
    settings = read_load_settings(shipped)
    first = settings.case("full_load_first")
    assert first.drive_torque == pytest.approx(160.0 * 3.73 * 4.06 * 0.90, rel=1e-14)
    assert settings.case("full_load_reverse").drive_torque == pytest.approx(
        -160.0 * 3.55 * 4.06 * 0.90, rel=1e-14)


def test_a_rate_on_a_curve_axis_scales_the_whole_curve(shipped):
    """The optimiser's rate variable on a tabulated axis acts as a curve scale (rubber hardness)."""
    v = shipped.vehicle
    rhm = v.mount("RHM")
    assert characteristic_of(rhm) is rhm.characteristic  # the file's curves: scale 1 exactly
    harder = v.replace_mount("RHM", stiffness=rhm.stiffness * np.array([1.0, 1.0, 1.5]))
    law = characteristic_of(harder.mount("RHM")).axes[2]
    assert law.scale == pytest.approx(1.5, rel=1e-15)
    base = rhm.characteristic.axes[2]
    d = np.linspace(-0.011, 0.009, 30)
    np.testing.assert_allclose(law.force_at(d), 1.5 * base.force_at(d), rtol=1e-14, atol=1e-9)
    curb = solve_case(harder, preset_case("curb")).mount("RHM")
    assert curb.force[2] == pytest.approx(float(1.5 * base.force_at(curb.deflection[2])),
                                          rel=1e-12)
    assert curb.dynamic_rate[2] == pytest.approx(
        1.3 * 1.5 * float(base.rate_at(curb.deflection[2])), rel=1e-12)
