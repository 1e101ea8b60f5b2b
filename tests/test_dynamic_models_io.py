"""The frequency-dependent keys of a problem file (io/dynamic.py, docs/problem-format.md)."""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import numpy as np
import pytest

from mountopt.errors import ModelError, ProblemFileError
from mountopt.io import dumps_problem, load_problem, parse_problem
from mountopt.model.dynamic import (
    ConstantStiffness,
    FittedStiffness,
    HydraulicMount,
    PronyElastomer,
    TabulatedStiffness,
)
from mountopt.model.systems import vehicle_matrices

FIXTURE = Path(__file__).parent / "data" / "dynamic-mounts.toml"
GRID = np.linspace(0.0, 100.0, 501)


def raw() -> dict:
    return tomllib.loads(FIXTURE.read_text(encoding="utf-8"))


def test_fixture_reads_every_model_in_si():
    vehicle = load_problem(FIXTURE).vehicle
    m1, m2, m3 = vehicle.mounts
    assert m1.dynamic[0] is None
    assert isinstance(m1.dynamic[1], ConstantStiffness)
    assert m1.dynamic[1].rate == pytest.approx(180e3, rel=1e-15)
    assert m1.dynamic[1].loss_factor == 0.1
    assert isinstance(m1.dynamic[2], PronyElastomer)
    assert m1.dynamic[2].relaxation_times.tolist() == [0.005, 0.0005]
    hydro = m2.dynamic[0]
    assert isinstance(hydro, HydraulicMount)
    # Engineer's units → SI: 22 500 mm⁵/N = 2.25e-11 m⁵/N; 1470 mm² = 1.47e-3 m²; 0.1 N·s/mm.
    assert hydro.upper_compliance == pytest.approx(2.25e-11, rel=1e-15)
    assert hydro.piston_area == pytest.approx(1.47e-3, rel=1e-15)
    assert hydro.main_damping == pytest.approx(100.0, rel=1e-15)
    assert isinstance(m3.dynamic[0], FittedStiffness)
    assert m3.dynamic[0].magnitude_error <= 0.02
    assert np.degrees(m3.dynamic[0].loss_angle_error) <= 1.0
    # The mount's rate on a dynamic axis is Re K*(f_ref) (here 15 Hz), not the file's number.
    assert m2.stiffness[0] == pytest.approx(hydro.complex_stiffness(15.0)[0].real, rel=1e-15)
    assert m2.stiffness[1] == pytest.approx(132e3, rel=1e-15)


def test_fixture_round_trips_through_the_writer():
    vehicle = load_problem(FIXTURE).vehicle
    back = parse_problem(tomllib.loads(dumps_problem(vehicle))).vehicle
    for a, b in zip(vehicle.mounts, back.mounts):
        assert b.reference_frequency_hz == a.reference_frequency_hz
        assert [type(d) for d in a.dynamic] == [type(d) for d in b.dynamic]
        # 12 significant digits in the file: the models come back to ~1e-12 relative. The
        # fitted table refuses frequencies outside its 1–50 Hz band (extrapolation = "refuse").
        f = GRID[(GRID >= 1.0) & (GRID <= 50.0)] if a.name.startswith("3") else GRID
        Ka, Kb = a.local_complex_stiffness(f), b.local_complex_stiffness(f)
        assert np.max(np.abs(Ka - Kb)) <= 1e-11 * np.max(np.abs(Ka))
    ma, mb = vehicle_matrices(vehicle), vehicle_matrices(back)
    assert np.max(np.abs(ma.K_e - mb.K_e)) <= 1e-11 * np.max(np.abs(ma.K_e))


def _broken(change) -> dict:
    data = copy.deepcopy(raw())
    change(data)
    return data


CASES = [
    (lambda d: d["mounts"][1].pop("reference_frequency_hz"),
     "mounts[1].reference_frequency_hz", "needs reference_frequency_hz > 0"),
    (lambda d: d["mounts"][1].update(reference_frequency_hz=0.0),
     "mounts[1].reference_frequency_hz", "expected a number > 0"),
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(model="hydraulik"),
     "mounts[1].dynamic.u.model", "did you mean 'hydraulic'"),
    (lambda d: d["mounts"][1]["dynamic"]["u"].pop("track_inertia_kg_per_m4"),
     "mounts[1].dynamic.u.track_inertia_kg_per_m4", "a hydraulic mount needs"),
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(track_resistance_N_s_per_m5=0.0),
     "mounts[1].dynamic.u.track_resistance_N_s_per_m5", "expected a number > 0"),
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(decoupler_inertia_kg_per_m4=1e5),
     "mounts[1].dynamic.u.decoupler_resistance_N_s_per_m5", "a decoupler needs both"),
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(piston_area_mm2=1e9),
     "mounts[1].dynamic.u.piston_area_mm2", "an area"),
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(frequency_hz=[1.0, 2.0]),
     "mounts[1].dynamic.u.frequency_hz", "unknown key; allowed keys here are"),
    (lambda d: d["mounts"][1].update(loss_factor=0.1),
     "mounts[1].loss_factor", "no mount-wide loss_factor"),
    (lambda d: d["mounts"][0].pop("dynamic"),
     "mounts[0].reference_frequency_hz", "only applies with"),
    (lambda d: d["mounts"][0]["dynamic"].update(x={"model": "constant"}),
     "mounts[0].dynamic.x", "allowed keys here are ['u', 'v', 'w']"),
    (lambda d: d["mounts"][2]["dynamic"]["u"].update(loss_angle_deg=[1.0, 2.0]),
     "mounts[2].dynamic.u.loss_angle_deg", "expected 7 loss angles"),
    (lambda d: d["mounts"][2]["dynamic"]["u"].update(
        loss_angle_deg=[1.8, 2.2, -2.3, 2.7, 2.9, 2.8, 2.7]),
     "mounts[2].dynamic.u.loss_angle_deg", "a passive mount has a loss angle ≥ 0"),
    (lambda d: d["mounts"][2]["dynamic"]["u"].update(
        frequency_hz=[1.0, 2.0, 5.0, 5.0, 20.0, 30.0, 50.0]),
     "mounts[2].dynamic.u.frequency_hz", "strictly increasing"),
    (lambda d: d["mounts"][2]["dynamic"]["u"].update(fit_order=6),
     "mounts[2].dynamic.u.fit_order", "needs at least 8 table points"),
    (lambda d: (d["mounts"][2]["dynamic"]["u"].pop("fit_order"),
                d["mounts"][2].update(reference_frequency_hz=80.0)),
     "mounts[2].reference_frequency_hz", "got 80.0; axis u (table): table: frequency 80 Hz is "
     "outside the measured band [1, 50] Hz"),
    # The fitted table keeps the table's policy (it used to evaluate the fit at 200 Hz).
    (lambda d: d["mounts"][2].update(reference_frequency_hz=200.0),
     "mounts[2].reference_frequency_hz", "got 200.0; axis u (table): table: frequency 200 Hz is "
     "outside the measured band [1, 50] Hz; extrapolation is refused"),
    # An unknown key is reported against its model's keys only.
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(fit_order=2),
     "mounts[1].dynamic.u.fit_order", "allowed keys here are ['decoupler_inertia_kg_per_m4', "
     "'decoupler_resistance_N_s_per_m5', 'lower_compliance_mm5_per_N', 'main_damping_N_s_per_mm', "
     "'main_rate_N_per_mm', 'model', 'piston_area_mm2', 'track_inertia_kg_per_m4', "
     "'track_resistance_N_s_per_m5', 'upper_compliance_mm5_per_N']"),
    (lambda d: d["mounts"][1]["dynamic"]["u"].pop("model"),
     "mounts[1].dynamic.u.model", "this key is required"),
    (lambda d: d["mounts"][0]["dynamic"]["w"].update(relaxation_times_s=[0.005]),
     "mounts[0].dynamic.w.relaxation_times_s", "expected 2 relaxation times"),
    (lambda d: d["mounts"][0]["dynamic"]["v"].update(damping_N_s_per_mm=0.2),
     "mounts[0].dynamic.v.loss_factor", "not both"),
    # A positive but tiny compliance: A²/C1² (not only 1/C1) overflows from about 1e-150 mm⁵/N.
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(upper_compliance_mm5_per_N=1e-150),
     "mounts[1].dynamic.u.upper_compliance_mm5_per_N", "got 1e-150; expected a compliance large "
     "enough that K* and its chamber terms (1/C, A²/C², A²/(C1·C2)) are finite doubles"),
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(lower_compliance_mm5_per_N=1e-300),
     "mounts[1].dynamic.u.lower_compliance_mm5_per_N", "got 1e-300; expected a compliance"),
    # ... and sooner K*'s own denominator and β·κ (review: these gave NaN or -inf K*)
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(upper_compliance_mm5_per_N=1e-141),
     "mounts[1].dynamic.u.upper_compliance_mm5_per_N", "got 1e-141; expected a compliance"),
    (lambda d: d["mounts"][1]["dynamic"]["u"].update(upper_compliance_mm5_per_N=1e-100),
     "mounts[1].dynamic.u.upper_compliance_mm5_per_N", "got 1e-100; expected a compliance"),
]


@pytest.mark.parametrize("change, key, message", CASES)
def test_bad_dynamic_keys_give_one_line_naming_file_key_and_allowed(change, key, message):
    with pytest.raises(ProblemFileError) as caught:
        parse_problem(_broken(change), source="dyn.toml")
    text = str(caught.value)
    assert "\n" not in text
    assert text.startswith(f"dyn.toml: key '{key}'"), text
    assert message in text, text


def test_fitted_table_with_held_extrapolation_uses_the_fit_and_says_so():
    data = _broken(lambda d: (d["mounts"][2].update(reference_frequency_hz=80.0),
                              d["mounts"][2]["dynamic"]["u"].update(extrapolation="hold")))
    model = parse_problem(data).vehicle.mounts[2].dynamic[0]
    assert "the fit extrapolated outside the band" in model.describe()
    assert model.complex_stiffness(80.0)[0] == model.fit.complex_stiffness(80.0)[0]
    refusing = load_problem(FIXTURE).vehicle.mounts[2].dynamic[0]
    with pytest.raises(ModelError, match="outside the measured band"):
        refusing.complex_stiffness([10.0, 80.0])


def test_table_with_held_extrapolation_is_stated_and_accepted():
    data = _broken(lambda d: (d["mounts"][2]["dynamic"]["u"].pop("fit_order"),
                              d["mounts"][2].update(reference_frequency_hz=80.0),
                              d["mounts"][2]["dynamic"]["u"].update(extrapolation="hold")))
    mount = parse_problem(data).vehicle.mounts[2]
    assert isinstance(mount.dynamic[0], TabulatedStiffness)
    assert "held outside the band" in mount.dynamic[0].describe()
    assert mount.stiffness[0] == pytest.approx(114e3 * np.cos(np.radians(2.7)), rel=1e-14)
