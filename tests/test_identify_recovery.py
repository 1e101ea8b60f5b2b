"""Model updating recovers a known chassis from its own frequencies (issue 4).

A synthetic vehicle (the paper's 6-cylinder powerplant and mounts on a known chassis) gives its
blocked-chassis and coupled frequencies as targets; ``identify`` starts from a perturbed chassis.
"""

import numpy as np
import pytest

import mountopt
from identify_helpers import TRUE_CHASSIS, identify_data, true_frequencies
from mountopt.identify import identify
from mountopt.identify.nlp import build_model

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


def test_determined_parameters_are_recovered_within_1_percent(recovered):
    assert recovered.success
    values = {p.name: v / p.scale for p, v in zip(recovered.settings.parameters,
                                                   recovered.best.values)}
    determined = [p.name for p in recovered.identifiability.parameters
                  if p.verdict == "determined"]
    # All six are visible in 18 frequencies (rank 6, condition ≈ 6): the test is not vacuous.
    assert sorted(determined) == sorted(TRUE)
    for name in determined:
        # Issue 4 asks for 1 %; exact targets make the true chassis a zero-residual point.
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
    data = identify_data(free=free, targets=targets)
    data["mounts"][2]["stiffness_N_per_mm"][0] = 300.0
    result = identify(mountopt.parse_problem(data))
    assert result.success
    ident = {p.name: p for p in result.identifiability.parameters}
    # The grounded powerplant never sees the chassis: zero column, unbounded uncertainty.
    assert ident["chassis.mass"].verdict == "not determined"
    assert ident["chassis.mass"].std == np.inf
    assert ident["chassis.mass"].weak_share == pytest.approx(1.0)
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
