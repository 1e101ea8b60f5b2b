"""Mount rate curves (mountopt.model.curves): the monotone cubic, NumPy = CasADi, bad curves.

Reference tier: SciPy's PchipInterpolator is an independent implementation of the same interior
slopes (Fritsch–Butland weighted harmonic means), so the two agree on every interval that does
not touch an end (the end slopes differ on purpose: the end secants here, a three-point formula
in SciPy). Parity tier: the CasADi expression and its automatic derivative against NumPy.
"""

from __future__ import annotations

import copy
import warnings

import casadi as ca
import numpy as np
import pytest
from hypothesis import given
from scipy.integrate import quad
from scipy.interpolate import PchipInterpolator

from mountopt.errors import ModelError, ProblemFileError
from mountopt.io.problem_file import parse_problem
from loads_helpers import monotone_curves

from mountopt.model.curves import AxisLaw, MountCharacteristic, curve_problem

MM = 1e-3
ENGINE_W = (np.array([-12.0, -9.0, -6.0, -3.0, 0.0, 3.0, 6.0, 8.0, 10.0]) * MM,
            np.array([-7500.0, -3200.0, -1450.0, -560.0, 0.0, 520.0, 1250.0, 2600.0, 6000.0]))


def _casadi_functions(law: AxisLaw):
    d = ca.SX.sym("d")
    force = law.force_at(d)
    return ca.Function("f", [d], [force, law.rate_at(d), ca.jacobian(force, d)])


def _grid(x):
    span = x[-1] - x[0]
    return np.concatenate([np.linspace(x[0] - 0.3 * span, x[-1] + 0.3 * span, 157), x])


@given(curve=monotone_curves())
def test_casadi_values_and_slopes_equal_numpy(curve):
    law = AxisLaw.tabulated(*curve, dynamic_to_static=1.4, preload_offset=0.5 * MM)
    f = _casadi_functions(law)
    z = _grid(curve[0])
    numeric_force, numeric_rate = law.force_at(z), law.rate_at(z)
    force_scale = np.abs(curve[1]).max()
    rate_scale = np.abs(law.slopes).max()
    for zi, fi, ki in zip(z, numeric_force, numeric_rate):
        force, rate, derivative = (float(v) for v in f(zi))
        # Same arithmetic in both backends: agreement to round-off, well inside 1e-10.
        assert abs(force - fi) <= 1e-10 * force_scale
        assert abs(rate - ki) <= 1e-10 * rate_scale
        # CasADi's own derivative of the force is the rate formula: the slope is exact.
        assert abs(derivative - rate) <= 1e-10 * rate_scale


@given(curve=monotone_curves())
def test_the_rate_is_positive_everywhere_and_the_knots_are_interpolated(curve):
    law = AxisLaw.tabulated(*curve)
    z = _grid(curve[0])
    z = np.concatenate([z, np.linspace(curve[0][0], curve[0][-1], 2000)])
    assert np.all(law.rate_at(z) > 0.0)
    # Monotone: the force never decreases along a fine grid.
    dense = np.sort(z)
    assert np.all(np.diff(law.force_at(dense)) >= 0.0)
    np.testing.assert_allclose(law.force_at(curve[0]), curve[1], rtol=0,
                               atol=1e-12 * np.abs(curve[1]).max())


@given(curve=monotone_curves())
def test_interior_intervals_equal_scipy_pchip(curve):
    x, y = curve
    if x.size < 4:
        return  # every interval touches an end, where the end slopes differ by design
    law = AxisLaw.tabulated(x, y)
    reference = PchipInterpolator(x, y)
    z = np.linspace(x[1], x[-2], 400)
    # Power form here, Bernstein form in SciPy: round-off of the force scale.
    np.testing.assert_allclose(law.force_at(z), reference(z), rtol=0,
                               atol=1e-12 * np.abs(y).max())
    np.testing.assert_allclose(law.rate_at(z), reference(z, 1), rtol=0,
                               atol=1e-10 * np.abs(law.slopes).max())


@given(curve=monotone_curves())
def test_energy_is_the_integral_of_the_force(curve):
    law = AxisLaw.tabulated(*curve, preload_offset=-0.3 * MM)
    z = _grid(curve[0])
    knots = curve[0] - law.preload_offset
    for z1, z2 in zip(z[:-1:7], z[1::7]):
        integral, error = quad(lambda d: float(law.force_at(d)), z1, z2,
                               points=[k for k in knots if z1 < k < z2] or None,
                               epsabs=0.0, epsrel=1e-13, limit=200)
        work = float(law.energy_at(z2) - law.energy_at(z1))
        # quad is exact for cubics between knots (to its own round-off); the energy is a
        # quartic evaluated in power form: 1e-10 of the work scale.
        scale = (abs(z2 - z1) * np.abs(law.force_at(np.array([z1, z2]))).max()) + 1e-30
        assert abs(work - integral) <= 1e-10 * scale + 10 * error


def test_a_linear_axis_is_its_rate_with_the_dynamic_factor():
    law = AxisLaw.linear(200e3, dynamic_to_static=1.25, preload_offset=2 * MM)
    assert law.static_rate == 200e3 / 1.25
    assert law.force_at(-1 * MM) == pytest.approx(160e3 * 1 * MM, rel=1e-15)
    assert law.dynamic_rate_at(0.3) == 200e3  # the file's rate, bit for bit
    d = ca.SX.sym("d")
    assert float(ca.Function("k", [d], [law.dynamic_rate_at(d)])(0.1)) == 200e3


def test_dynamic_rate_is_the_factor_times_the_tangent():
    law = AxisLaw.tabulated(*ENGINE_W, dynamic_to_static=1.3)
    z = np.linspace(-0.011, 0.009, 50)
    np.testing.assert_array_equal(law.dynamic_rate_at(z), 1.3 * law.rate_at(z))


def test_curve_scale_multiplies_force_and_rate():
    law = AxisLaw.tabulated(*ENGINE_W)
    z = np.linspace(-0.011, 0.009, 50)
    np.testing.assert_allclose(law.force_at(z, scale=1.7), 1.7 * law.force_at(z), rtol=1e-15)
    np.testing.assert_allclose(law.rate_at(z, scale=1.7), 1.7 * law.rate_at(z), rtol=1e-15)


@pytest.mark.parametrize("x, y, index, which, words", [
    ([0.0, 1.0], [0.0, 10.0], None, "deflection", "at least 3 points"),
    ([0.0, 1.0, 1.0, 2.0], [0.0, 1.0, 2.0, 3.0], 2, "deflection", "repeated"),
    ([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], 2, "deflection", "must increase"),
    ([0.0, 1.0, 2.0, 3.0], [0.0, 5.0, 4.0, 9.0], 2, "force", "monotone"),
    ([0.0, 1.0, 2.0], [0.0, 1.0], None, "force", "same length"),
    # found by the fuzz test: a spacing of 1e-300 overflowed the interpolant's division
    ([-4.0, -1e-300, 0.0, 2.0], [-4.0, -1.0, 0.0, 2.0], 2, "deflection", "closer than 1e-09"),
])
def test_curve_problem_names_the_offending_point(x, y, index, which, words):
    problem = curve_problem(x, y)
    assert problem is not None and problem[0] == index and problem[1] == which
    assert words in problem[2]
    with pytest.raises(ModelError, match="bad curve"):
        AxisLaw.tabulated(x, y)


def test_characteristic_needs_three_axes_and_positive_limits():
    axis = AxisLaw.linear(1e5)
    with pytest.raises(ModelError, match="three AxisLaw"):
        MountCharacteristic((axis, axis))
    with pytest.raises(ModelError, match="positive"):
        MountCharacteristic((axis, axis, axis), travel_limit=[1.0, 0.0, 1.0])


def test_the_backend_never_goes_through_numpys_casadi_bridge():
    law = AxisLaw.tabulated(*ENGINE_W)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = ca.MX.sym("d")
        f = ca.Function("f", [d], [law.force_at(d), law.rate_at(d)])
        assert float(f(-0.004)[0]) == pytest.approx(float(law.force_at(-0.004)), rel=1e-14)


# --- problem-file errors: one line naming the mount, the axis and the point ------------------

BASE = {
    "powerplant": {"mass_kg": 150.0, "cg_mm": [0.0, 0.0, 0.0],
                   "inertia_kg_m2": {"xx": 8.0, "yy": 6.0, "zz": 7.0}},
    "mounts": [
        {"name": name, "position_mm": pos, "euler_deg": [0.0, 0.0, 0.0],
         "stiffness_N_per_mm": [150.0, 100.0, 200.0]}
        for name, pos in (("front", [300.0, -300.0, 100.0]), ("rear", [-300.0, -300.0, 100.0]),
                          ("left", [0.0, 400.0, 100.0]))
    ],
}
CURVE = {"deflection_mm": [-10.0, -5.0, 0.0, 5.0, 10.0],
         "force_N": [-3000.0, -800.0, 0.0, 800.0, 3000.0]}


def _with_curves(**changes):
    data = copy.deepcopy(BASE)
    mount = data["mounts"][1]
    del mount["stiffness_N_per_mm"]
    mount["curves"] = {"u": {"stiffness_N_per_mm": 150.0}, "v": {"stiffness_N_per_mm": 100.0},
                       "w": {**copy.deepcopy(CURVE), **changes}}
    return data


def test_a_file_with_curves_reads_into_the_mount():
    problem = parse_problem(_with_curves(), source="car.toml")
    mount = problem.vehicle.mount("rear")
    assert mount.characteristic is not None and not mount.characteristic.is_linear
    w = mount.characteristic.axes[2]
    np.testing.assert_array_equal(w.deflection, np.array(CURVE["deflection_mm"]) * MM)
    # The Mount holds the dynamic rates at δ = 0: the curve's slope there (160 N/mm).
    assert mount.stiffness[2] == pytest.approx(float(w.rate_at(0.0)))
    assert mount.stiffness[0] == 150e3
    assert problem.vehicle.mount("front").characteristic is None


@pytest.mark.parametrize("changes, key, words", [
    ({"force_N": [-3000.0, -800.0, 0.0, -100.0, 3000.0]}, "force_N",
     "point 3 (deflection 5, force -100) is not above point 2"),
    ({"deflection_mm": [-10.0, -5.0, 0.0, 0.0, 10.0]}, "deflection_mm",
     "point 3: deflection 0 is repeated"),
    ({"deflection_mm": [-10.0, -5.0, -1e-300, 0.0, 10.0],
      "force_N": [-3000.0, -800.0, -1e-6, 0.0, 3000.0]}, "deflection_mm",
     "point 3: points 2 and 3 (-1e-300 and 0) are closer than 1e-09 of the table's span (20)"),
    ({"deflection_mm": [-5.0, 0.0], "force_N": [-800.0, 0.0]}, "deflection_mm",
     "at least 3 points"),
    ({"force_N": [-3000.0, -800.0, 0.0, 800.0]}, "force_N", "expected 5 forces"),
    ({"force_N": [-3000.0, -800.0, 10.0, 800.0, 3000.0]}, "deflection_mm",
     "pass through the origin"),
])
def test_a_bad_curve_is_one_message_naming_mount_axis_and_point(changes, key, words):
    with pytest.raises(ProblemFileError) as error:
        parse_problem(_with_curves(**changes), source="car.toml")
    message = str(error.value)
    assert "\n" not in message
    assert message.startswith(f"car.toml: key 'mounts[1].curves.w.{key}'")
    assert "mount 'rear', axis w" in message
    assert words in message


def test_wrong_units_in_a_curve_key_are_refused_with_a_close_match():
    data = _with_curves()
    data["mounts"][1]["curves"]["w"]["deflection_m"] = data["mounts"][1]["curves"]["w"].pop(
        "deflection_mm")
    with pytest.raises(ProblemFileError, match="did you mean 'deflection_mm'"):
        parse_problem(data, source="car.toml")


def test_curves_and_stiffness_together_are_refused():
    data = _with_curves()
    data["mounts"][1]["stiffness_N_per_mm"] = [1.0, 1.0, 1.0]
    with pytest.raises(ProblemFileError, match="with curves, give every axis in curves"):
        parse_problem(data, source="car.toml")


def test_every_axis_is_needed_with_curves():
    data = _with_curves()
    del data["mounts"][1]["curves"]["v"]
    with pytest.raises(ProblemFileError, match=r"mounts\[1\]\.curves\.v.*required"):
        parse_problem(data, source="car.toml")


def test_a_preload_offset_frees_the_origin():
    data = _with_curves(force_N=[-3000.0, -800.0, 10.0, 800.0, 3000.0])
    data["mounts"][1]["preload_offset_mm"] = [0.0, 0.0, 1.0]
    mount = parse_problem(data).vehicle.mount("rear")
    assert mount.characteristic.axes[2].preload_offset == pytest.approx(1e-3)
