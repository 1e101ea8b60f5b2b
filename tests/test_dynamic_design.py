"""Designing with frequency-dependent mounts: hydraulic parameters as design variables and the
kinds ``loss_peak_frequency`` and ``dynamic_stiffness`` (docs/dynamic-mounts.md)."""

from __future__ import annotations

import copy
import dataclasses
import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from mountopt.design import design_problem
from mountopt.design.kinds import kind_of
from mountopt.errors import ProblemFileError
from mountopt.io import load_problem, parse_problem
from mountopt.model.blocks import FieldSource, assemble_blocks
from mountopt.model.dynamic import TWO_PI, hydraulic_loss_peak_omega
from mountopt.model.fields import FieldError, field_value, with_field_values
from mountopt.model.systems import vehicle_matrices
from mountopt.verify import verify

FIXTURE = Path(__file__).parent / "data" / "dynamic-mounts.toml"
INERTIA = "mounts[2].dynamic.u.track_inertia"
RESISTANCE = "mounts[2].dynamic.u.track_resistance"
PARITY = 1e-10  # NLP row vs verifier: the same formulas in CasADi and NumPy, round-off only


def raw() -> dict:
    return tomllib.loads(FIXTURE.read_text(encoding="utf-8"))


@pytest.fixture(scope="module")
def design():
    return design_problem(load_problem(FIXTURE))


# --- fields -------------------------------------------------------------------------------------
def test_a_hydraulic_parameter_is_a_field_that_moves_the_axis_rate_at_f_ref():
    vehicle = load_problem(FIXTURE).vehicle
    assert field_value(vehicle, INERTIA).tolist() == [6.0e6]
    moved = with_field_values(vehicle, {INERTIA: [9.0e6]})
    mount = moved.mount("2")
    K = mount.dynamic[0].complex_stiffness(15.0)[0]
    assert mount.dynamic[0].track_inertia == 9.0e6
    assert mount.stiffness[0] == pytest.approx(K.real, rel=1e-15)
    assert mount.damping[0] == pytest.approx(K.imag / (TWO_PI * 15.0), rel=1e-14)
    # The walk with a numeric override gives the same blocks as the rebuilt vehicle, bit for bit
    # up to the order of two additions (1e-15 relative).
    walked = assemble_blocks(vehicle, FieldSource({INERTIA: [9.0e6]}))
    rebuilt = vehicle_matrices(moved)
    for name in ("K_e", "C_e", "H_e"):
        expected = getattr(rebuilt, name)
        assert np.max(np.abs(getattr(walked, name) - expected)) <= 1e-15 * np.max(np.abs(expected))


def test_casadi_assembly_of_a_free_hydraulic_parameter_matches_numpy_and_has_exact_derivatives():
    ca = pytest.importorskip("casadi")
    from mountopt.symbolic import symbolic_matrices

    vehicle = load_problem(FIXTURE).vehicle
    x = ca.MX.sym("x")
    sym = symbolic_matrices(vehicle, {INERTIA: x})
    peak = hydraulic_loss_peak_omega(sym.mount("2").hydraulic[0]) / TWO_PI
    F = ca.Function("F", [x], [sym.K_e, ca.jacobian(ca.vec(sym.K_e), x), peak,
                               ca.jacobian(peak, x)])
    K, dK, f_peak, df_peak = (np.array(v) for v in F(8.0e6))
    f_peak, df_peak = f_peak.item(), df_peak.item()

    def numeric(value):
        moved = with_field_values(vehicle, {INERTIA: [value]})
        return vehicle_matrices(moved).K_e, moved.mount("2").dynamic[0].loss_peak_frequency_hz

    K_num, f_num = numeric(8.0e6)
    assert np.max(np.abs(K - K_num)) <= 1e-12 * np.max(np.abs(K_num))
    assert float(f_peak) == pytest.approx(f_num, rel=1e-12)
    # Central differences with step h = 1e-4 relative: truncation O(h²) ≈ 1e-8 and round-off
    # 1e-16/h ≈ 1e-12, so the exact derivative agrees to 1e-6 of its size.
    h = 8.0e6 * 1e-4
    (K_plus, f_plus), (K_minus, f_minus) = numeric(8.0e6 + h), numeric(8.0e6 - h)
    fd_K = (K_plus - K_minus) / (2 * h)
    assert np.max(np.abs(dK.reshape(6, 6, order="F") - fd_K)) <= 1e-6 * np.max(np.abs(fd_K))
    assert float(df_peak) == pytest.approx((f_plus - f_minus) / (2 * h), rel=1e-6)
    # The peak falls as the track's fluid inertia grows (f ∝ 1/√I near the resonance).
    assert float(df_peak) < 0.0


def test_a_dynamic_field_of_an_axis_without_hydraulic_model_is_refused_by_name():
    vehicle = load_problem(FIXTURE).vehicle
    with pytest.raises(FieldError, match="axis w of mount '1' has a prony model"):
        field_value(vehicle, "mounts[1].dynamic.w.track_inertia")
    with pytest.raises(FieldError, match="has no hydraulic model"):
        assemble_blocks(vehicle, FieldSource({"mounts[1].dynamic.v.main_rate": [1e5]}))


# --- rows: the verifier and the NLP agree -------------------------------------------------------
def test_verifier_rows_are_the_models_own_numbers(design):
    vehicle = design.space.vehicle(design.space.baseline)
    checks = {c.name: c for c in verify(design, design.space.baseline).checks}
    hydro = vehicle.mount("2").dynamic[0]
    from mountopt.analysis.run import analyze

    modal = analyze(vehicle).systems["grounded"]
    bounce = modal.frequencies_hz[modal.labels.index("bounce")]
    peak = checks["peak on bounce: loss peak of mount 2 u − grounded mode 'bounce'"]
    assert peak.value == pytest.approx(hydro.loss_peak_frequency_hz - bounce, rel=1e-12)
    assert (peak.lower, peak.upper, peak.unit) == (-1.0, 1.0, "Hz")
    idle = checks["idle isolation: dynamic stiffness of mount 2 u at 25 Hz"]
    assert idle.value == pytest.approx(abs(hydro.complex_stiffness(25.0)[0]) / 1e3, rel=1e-14)
    plain = checks["dynamic stiffness of mount 1 u at 25 Hz"]
    assert plain.value == pytest.approx(216.0, rel=1e-14)  # k (1 + j0) on a constant axis


def test_nlp_rows_equal_the_verifier_rows_at_a_random_design(design):
    pytest.importorskip("casadi")
    from mountopt.nlp import build_layout_nlp

    nlp = build_layout_nlp(design)
    space = design.space
    x = space.lower + np.random.default_rng(7).random(space.size) * (space.upper - space.lower)
    values = np.array(nlp.quantities(*nlp.start(x))[0]).ravel()
    checks = {c.name: c for c in verify(design, x).checks}
    rows = [r for r in nlp.inequality_rows
            if r.kind in ("loss_peak_frequency", "dynamic_stiffness")]
    assert len(rows) == 3
    for row in rows:
        expected = checks[row.name].value
        assert values[nlp.inequality_rows.index(row)] == pytest.approx(
            expected, rel=PARITY, abs=PARITY * 10.0)  # 10 Hz or N/mm: the rows' scale


def test_ipopt_tunes_the_inertia_track_onto_the_bounce_mode(design):
    pytest.importorskip("casadi")
    from mountopt.nlp import solve_layout

    baseline = {c.name: c for c in verify(design, design.space.baseline).checks}
    gap = "peak on bounce: loss peak of mount 2 u − grounded mode 'bounce'"
    assert not baseline[gap].satisfied  # the baseline peak is 2.2 Hz above the bounce mode
    result = solve_layout(design, progress=False)
    assert result.status == "optimal", result.message
    checks = {c.name: c for c in verify(design, result.x).checks}
    assert all(c.satisfied for c in checks.values())
    # The peak comes down to the band's edge (+1 Hz, the nearest feasible point to the
    # baseline), within the verifier's tolerance of 1e-6 × its bound.
    assert checks[gap].value == pytest.approx(1.0, abs=1e-5)
    tuned = design.space.vehicle(result.x).mount("2").dynamic[0]
    assert tuned.track_inertia > 6.0e6


# --- the stiffness SDP refuses them by name ------------------------------------------------------
def test_the_convex_stage_refuses_the_hydraulic_rows_by_name(design):
    # The peak and the hydraulic |K*| are refused; |K*| of the constant axis of mount 1 is a
    # cone the SDP takes (test below).
    refusals = [kind_of(c).convex_refusal(c, design) for c in design.constraints]
    assert refusals[0].startswith("loss_peak_frequency: ")
    assert refusals[1].startswith("dynamic_stiffness: |K*| of a hydraulic axis")
    assert refusals[2] is None


# --- file errors ---------------------------------------------------------------------------------
def _optimize(change) -> dict:
    data = copy.deepcopy(raw())
    change(data["optimize"], data)
    return data


CASES = [
    (lambda o, d: o["variables"][0]["dynamic"].update(v={"main_rate_N_per_mm": {"delta": 1.0}}),
     "optimize.variables[0].dynamic.v", "has no dynamic model"),
    (lambda o, d: o["variables"].append({"mount": "1", "dynamic": {
        "w": {"main_rate_N_per_mm": {"delta": 1.0}}}}),
     "optimize.variables[1].dynamic.w", "has a prony model"),
    (lambda o, d: o["variables"][0]["dynamic"]["u"].update(
        track_inertia_kg_per_m4={"lower": -1.0, "upper": 1e7}),
     "optimize.variables[0].dynamic.u.track_inertia_kg_per_m4", "0 < lower ≤ upper"),
    (lambda o, d: o["variables"][0]["dynamic"]["u"].update(piston_areas_mm2={"delta": 1.0}),
     "optimize.variables[0].dynamic.u.piston_areas_mm2", "unknown key"),
    (lambda o, d: o["variables"][0].update(stiffness_N_per_mm={"delta": [10.0, 0.0, 0.0]}),
     "optimize.variables[0].stiffness_N_per_mm", "axis u of this mount has a dynamic model"),
    (lambda o, d: o["variables"][0]["dynamic"]["u"].update(
        piston_area_mm2={"lower": 1000.0, "upper": 1000.0}),
     "optimize.variables[0].dynamic.u.piston_area_mm2", "fixes it, but the model gives 1470"),
    (lambda o, d: o["variables"][0]["dynamic"]["u"].update(
        track_inertia_kg_per_m4={"lower": 2.0e6, "upper": 3.0e7},
        track_resistance_N_s_per_m5={"lower": 1.0e8, "upper": 1.0e9}),
     # -70.4 N/mm: the least rate on the parser's grid; an independent 60 × 60 log grid of the
     # same box gives -70.40 N/mm too.
     "optimize.variables[0].dynamic.u", "turns negative (-70.4 N/mm at track_inertia = 4e+06"),
    (lambda o, d: o.update(stage="alternate"),
     "optimize.variables[0].dynamic", "layout NLP only"),
    (lambda o, d: o["constraints"][0].update(mount="3 (torque rod)"),
     "optimize.constraints[0].axis", "has a fitted model"),
    (lambda o, d: o["constraints"][0].pop("within_hz"),
     "optimize.constraints[0].within_hz", "half-width"),
    (lambda o, d: o["constraints"][0].update(mode="bounse"),
     "optimize.constraints[0].mode", "did you mean 'bounce'"),
    (lambda o, d: o["constraints"][2].update(axis="w"),
     "optimize.constraints[2].axis", "has a prony model, which is fixed data"),
    (lambda o, d: o["constraints"][1].update(frequency_hz=25.0),
     "optimize.constraints[1].frequency_hz", "exactly one of frequency_hz and at_idle"),
    (lambda o, d: o.pop("idle"),
     "optimize.constraints[1].frequency_hz", "at_idle = true with an [optimize.idle]"),
    (lambda o, d: o["constraints"][1].pop("max_N_per_mm"),
     "optimize.constraints[1].max_N_per_mm", "give the limit"),
    (lambda o, d: o["constraints"][0].update(axis="x"),
     "optimize.constraints[0].axis", "expected one of ['u', 'v', 'w']"),
]


@pytest.mark.parametrize("change, key, message", CASES)
def test_bad_design_entries_are_one_line_errors(change, key, message):
    with pytest.raises(ProblemFileError) as caught:
        design_problem(parse_problem(_optimize(change), source="dyn.toml"))
    text = str(caught.value)
    assert "\n" not in text
    assert text.startswith(f"dyn.toml: key '{key}'"), text
    assert message in text, text


def test_a_decoupler_axis_is_refused_by_the_peak_constraint():
    def add_decoupler(o, d):
        d["mounts"][1]["dynamic"]["u"].update(decoupler_inertia_kg_per_m4=2e5,
                                               decoupler_resistance_N_s_per_m5=5e8)

    with pytest.raises(ProblemFileError, match="has a decoupler; loss_peak_frequency needs"):
        design_problem(parse_problem(_optimize(add_decoupler), source="dyn.toml"))


def test_the_idle_frequency_is_the_firing_frequency_of_optimize_idle(design):
    (idle,) = [c for c in design.constraints if c.name == "idle isolation"]
    assert idle.frequency_hz == pytest.approx(4 / 2 * 750 / 60, rel=1e-15)  # 25 Hz
    assert dataclasses.asdict(idle)["hydraulic"] is True
    assert math.isfinite(idle.max_N_per_m) and idle.max_N_per_m == pytest.approx(4e5, rel=1e-15)


def test_the_sdp_poses_dynamic_stiffness_of_a_constant_axis_as_a_cone_and_meets_it():
    pytest.importorskip("cvxpy")
    from mountopt.convex import solve_stiffness

    data = raw()
    mount = data["mounts"][0]
    for key in ("dynamic", "reference_frequency_hz"):
        mount.pop(key)
    mount["loss_factor"] = 0.2  # |K*| = k √(1 + η²) on every axis of mount 1
    data["optimize"] = {
        "stage": "stiffness",
        "variables": [{"mount": "1", "stiffness_N_per_mm": {"lower": [100.0, 180.0, 60.0],
                                                             "upper": [400.0, 180.0, 60.0]}}],
        "constraints": [{"kind": "dynamic_stiffness", "mount": "1", "axis": "u",
                         "frequency_hz": 25.0, "max_N_per_mm": 200.0}],
    }
    design = design_problem(parse_problem(data, source="dyn.toml"))
    (c,) = design.constraints
    assert kind_of(c).convex_refusal(c, design) is None
    result = solve_stiffness(design, design.space.baseline)
    assert result.status == "optimal", result.message
    # Nearest to the baseline 216 N/mm under |K*| ≤ 200: k = 200/√1.04 = 196.116 N/mm; the
    # verifier's check holds, and the SDP lands on the cone's edge to its 1e-6 tolerance.
    (check,) = [ch for ch in verify(design, result.x).checks if ch.kind == "dynamic_stiffness"]
    assert check.satisfied
    assert check.value == pytest.approx(200.0, rel=1e-5)
    assert result.x[0] / 1e3 == pytest.approx(200.0 / math.sqrt(1.04), rel=1e-5)
