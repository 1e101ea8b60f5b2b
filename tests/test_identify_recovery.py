"""Model updating recovers a known chassis from its own frequencies (issue 4).

A synthetic vehicle (the paper's 6-cylinder powerplant and mounts on a known chassis) gives its
blocked-chassis and coupled frequencies as targets; ``identify`` starts from a perturbed chassis.
"""

import numpy as np
import pytest

import mountopt
from identify_helpers import TRUE_CHASSIS, identify_data, perturbed_paper_case, true_frequencies
from mountopt.identify import format_identification, identify
from mountopt.identify.identifiability import identifiability
from mountopt.identify.nlp import build_model, parameter_values
from mountopt.identify.run import settings_of
from mountopt.identify.settings import Parameter
from mountopt.model.fields import with_field_values

TRUE = {
    "chassis.mass": TRUE_CHASSIS["mass_kg"],
    "chassis.inertia.xx": 550.0,
    "chassis.inertia.yy": 1800.0,
    "chassis.inertia.zz": 2300.0,
    "front vertical": 110.0,
    "rear vertical": 180.0,
}


@pytest.fixture(scope="module")
def recovered():
    return identify(mountopt.parse_problem(identify_data()))


def test_determined_parameters_are_recovered_within_their_uncertainty(recovered):
    assert recovered.success
    values = {p.name: v / p.scale for p, v in zip(recovered.settings.parameters,
                                                   recovered.best.values)}
    ident = {p.name: p for p in recovered.identifiability.parameters}
    determined = recovered.identifiability.names("determined")
    # At the default accuracy (0.5 % per frequency) 18 frequencies fix the mass to 0.8 % but
    # no moment of inertia or rate to 1 %: the verdict says so (code's own output, pinned).
    assert determined == ["chassis.mass"]
    assert recovered.identifiability.names("not determined") == [
        n for n in TRUE if n != "chassis.mass"]
    for name in TRUE:
        # Exact targets and a unique fit (rank 6): every value is the truth to IPOPT's
        # tolerance, far inside its stated uncertainty and within issue 4's 1 %.
        assert abs(values[name] - TRUE[name]) <= ident[name].std, name
        assert values[name] == pytest.approx(TRUE[name], rel=1e-2), name


def test_residuals_come_from_the_numpy_analysis(recovered):
    vehicle = recovered.vehicle
    freqs = mountopt.analyze(vehicle).systems
    target = true_frequencies()
    model = np.concatenate([freqs["blocked_chassis"].frequencies_hz,
                            freqs["coupled"].frequencies_hz])
    wanted = np.concatenate([target["blocked_chassis"], target["coupled"]])
    # The report and this check run the same NumPy analysis on the same numbers: equal to
    # round-off (frequencies of a few Hz, so 1e-12 Hz is ~1e-13 relative).
    np.testing.assert_allclose(recovered.best.frequencies_hz, model, rtol=0, atol=1e-12)
    # IPOPT tol 1e-10 on ½‖r‖²: the verified residual is far below the 1 % tolerance.
    assert np.max(np.abs(100 * (model - wanted) / wanted)) < 1e-3


def test_casadi_frequencies_match_numpy(recovered):
    model = build_model(recovered.problem.vehicle, recovered.settings)
    casadi_hz = np.array(model.frequencies(recovered.best.start.scaled)).ravel()
    # Same matrices, two eigen-solvers (eigh inside the callback vs the analysis): round-off.
    np.testing.assert_allclose(casadi_hz, recovered.best.frequencies_hz, rtol=1e-10)


def test_identifiability_flags_what_the_targets_cannot_see():
    freqs = true_frequencies()
    free = [{"field": "chassis.mass", "bounds_kg": [700.0, 1600.0]},
            {"field": "mounts[3].stiffness", "components": ["u"],
             "bounds_N_per_mm": [100.0, 800.0]}]
    targets = [{"system": "grounded", "frequencies_hz": freqs["grounded"]}]
    # At 0.5 % per frequency six grounded modes fix one mount rate to 1.8 %; at 0.1 %, to 0.36 %.
    data = identify_data(free=free, targets=targets, frequency_accuracy_percent=0.1)
    data["mounts"][2]["stiffness_N_per_mm"][0] = 300.0
    result = identify(mountopt.parse_problem(data))
    assert result.success
    ident = {p.name: p for p in result.identifiability.parameters}
    # The grounded powerplant never sees the chassis: zero column, so the data alone leave it
    # unbounded and the bounds' uniform prior (std = span / √12) is all that is known.
    assert ident["chassis.mass"].verdict == "not determined"
    assert ident["chassis.mass"].std_data_percent == np.inf
    assert ident["chassis.mass"].std == pytest.approx(900.0 / np.sqrt(12.0), rel=1e-9)
    assert ident["mounts[3].stiffness.u"].verdict == "determined"
    k = result.best.values[1] / result.settings.parameters[1].scale
    assert k == pytest.approx(400.0, rel=1e-6)  # Table 1 value; exact targets → IPOPT tol
    assert result.identifiability.rank == 1


def test_tied_and_mirrored_fields_move_together():
    free = [{"name": "front half-track", "fields": ["suspensions[FL].position",
                                                    "suspensions[FR].position"],
             "factors": [1.0, -1.0], "components": ["y"], "bounds_mm": [650.0, 850.0]}]
    freqs = true_frequencies()
    targets = [{"system": "blocked_chassis", "frequencies_hz": freqs["blocked_chassis"]}]
    data = identify_data(free=free, targets=targets)
    data["chassis"] = TRUE_CHASSIS | {"suspensions": [dict(s) for s in TRUE_CHASSIS["suspensions"]]}
    data["chassis"]["suspensions"][0] = dict(data["chassis"]["suspensions"][0],
                                             position_mm=[150.0, 700.0, 20.0])
    data["chassis"]["suspensions"][1] = dict(data["chassis"]["suspensions"][1],
                                             position_mm=[150.0, -700.0, 20.0])
    result = identify(mountopt.parse_problem(data))
    assert result.success
    s = {x.name: x for x in result.vehicle.chassis.suspensions}
    # 1e-6 m: IPOPT's tolerance on a well-conditioned one-parameter fit.
    assert s["FL"].position[1] == pytest.approx(0.770, abs=1e-6)
    assert s["FR"].position[1] == pytest.approx(-0.770, abs=1e-6)


def test_starts_are_reproducible():
    data = identify_data(starts=3)
    a = identify(mountopt.parse_problem(data))
    b = identify(mountopt.parse_problem(data))
    for ca, cb in zip(a.checks, b.checks):
        np.testing.assert_array_equal(ca.start.scaled_start, cb.start.scaled_start)
    # Start 0 is the file's own chassis, scaled to the bounds.
    p0 = a.settings.parameters[0]
    assert a.checks[0].start.scaled_start[0] == pytest.approx((1000.0 - 700.0) / 900.0)
    assert p0.name == "chassis.mass"


# --- the 19 parameters of the shipped paper-6cyl identification (issues 10 §6 and 17) ------

# Synthetic targets are exact to round-off, so a stated accuracy far below the default 0.5 %
# is honest here; at 0.01 % the 18 frequencies fix some parameters to 1 % and not others.
ACCURACY_19 = 0.01
SUSPENSION = ("axle x", "half-track", "wheel centre z", "suspension.")


@pytest.fixture(scope="module")
def paper19():
    data, truth = perturbed_paper_case()
    data["identify"]["frequency_accuracy_percent"] = ACCURACY_19
    return data, truth, identify(mountopt.parse_problem(data), starts=1)


def test_19_parameters_fit_to_0_01_percent_from_the_nominal_start(paper19):
    _, _, result = paper19
    assert result.success and result.best.start.index == 0
    # Issue 17: the exact fit is reachable (zero residual at the truth) and must be reached
    # from the nominal chassis to 0.01 %.
    assert result.best.max_error_percent <= 0.01


def test_19_parameters_every_determined_one_is_within_its_uncertainty(paper19):
    _, truth, result = paper19
    ident = result.identifiability
    determined = ident.names("determined")
    undetermined = ident.names("not determined")
    # Not vacuous: the data fix some parameters and not others (18 targets, 19 unknowns).
    assert determined and undetermined
    for p, value in zip(result.settings.parameters, result.best.values, strict=True):
        q = {x.name: x for x in ident.parameters}[p.name]
        if q.verdict == "determined":
            # One stated standard deviation (issue 17: "within its stated uncertainty").
            assert abs(value / p.scale - truth[p.name]) <= q.std, p.name
            assert q.std_percent <= ident.determined_percent
    print("determined:", determined, "not determined:", undetermined)


def test_19_parameters_null_space_is_named_and_lies_in_the_suspension(paper19):
    _, _, result = paper19
    ident = result.identifiability
    null = [d for d in ident.directions if d.std_percent == np.inf]
    # 19 unknowns and 18 frequencies: at least one exact null direction.
    assert null
    for d in null:
        # The wheels act only through the chassis' 6×6 suspension stiffness, so the families
        # of exact fits move suspension geometry and rates, never the body's mass or inertia.
        assert all(any(key in name for key in SUSPENSION) for name in d.coefficients), d
    text = format_identification(result)
    assert "Combinations the targets do not fix" in text
    assert null[0].describe() in text


def test_19_parameters_a_start_at_the_truth_stays_there(paper19):
    data, truth, _ = paper19
    problem = mountopt.parse_problem(data)
    settings = settings_of(problem)
    values = np.array([truth[p.name] * p.scale for p in settings.parameters])
    vehicle = with_field_values(problem.vehicle,
                                parameter_values(problem.vehicle, settings, values))
    import dataclasses

    result = identify(dataclasses.replace(problem, vehicle=vehicle), starts=1)
    start = result.checks[0].start
    # Issue 17: IPOPT's default barrier (0.1) used to pull this start away to a 0.37 % fit.
    assert result.success and result.best.max_error_percent <= 0.01
    # It may slide along the null space, but the determined parameters stay at the truth.
    for p, v in zip(settings.parameters, result.best.values, strict=True):
        q = {x.name: x for x in result.identifiability.parameters}[p.name]
        if q.verdict == "determined":
            assert abs(v / p.scale - truth[p.name]) <= q.std, p.name
    assert start.status == "converged"


def _parameter(name):
    # Bounds [1, 3] kg at s = 0.5: value 2, reference 2 and span 2, so ∂r/∂q = ∂r/∂s.
    return Parameter(name=name, fields=(), index=0, factors=(1.0,), lower=1.0, upper=3.0,
                     start=2.0, unit="kg", scale=1.0)


def test_a_two_parameter_null_direction_names_the_fixed_sum():
    # Two parameters seen only through their sum (identical columns), one seen alone.
    J = np.array([[200.0, 200.0, 0.0], [0.0, 0.0, 1000.0]])
    params = [_parameter("front y"), _parameter("rear y"), _parameter("mass")]
    ident = identifiability(J, np.full(3, 0.5), params, accuracy_percent=0.5,
                            determined_percent=1.0)
    verdict = {p.name: p for p in ident.parameters}
    assert verdict["mass"].verdict == "determined"
    # 1 / √(1000² + 12) in relative units: the data's 0.1 % and the prior's precision
    # 12 ref² / span² = 12.
    assert verdict["mass"].std_percent == pytest.approx(100.0 / np.sqrt(1000.0**2 + 12.0),
                                                        rel=1e-9)
    assert verdict["front y"].verdict == verdict["rear y"].verdict == "not determined"
    assert verdict["front y"].std_data_percent == np.inf
    (direction,) = ident.directions
    assert direction.std_percent == np.inf
    assert direction.coefficients == pytest.approx({"front y": 1.0, "rear y": -1.0})
    assert direction.fixed == pytest.approx({"front y": 1.0, "rear y": 1.0})
    # Sum q1 + q2 = √2 u with u = (1, 1)/√2 seen with σ = 400/√2 (plus the prior): ≈ 0.5 %.
    assert direction.fixed_std_percent == pytest.approx(
        100.0 * np.sqrt(2.0) / np.sqrt(400.0**2 / 2.0 + 12.0), rel=1e-9)
    text = direction.describe()
    assert "1.00·front y + 1.00·rear y is fixed" in text
    assert "the difference of front y and rear y is not" in text
