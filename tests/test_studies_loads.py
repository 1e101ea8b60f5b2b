"""Studies of vehicles with rate curves and load cases: curve-scale and load-case factors, the
load-case columns (mountopt/studies/factors.py, studies/run.py; docs/studies.md)."""

from __future__ import annotations

import copy
import dataclasses
import tomllib
from pathlib import Path

import numpy as np
import pytest

import mountopt
from mountopt.executor import ExecutorSettings
from mountopt.studies import read_study, run_study
from mountopt.studies.run import analysis_row, load_columns, output_columns

REPO = Path(__file__).resolve().parents[1]
LOADS = REPO / "problems" / "study-4cyl-loads.toml"
MOUNTS = REPO / "problems" / "study-4cyl-mounts.toml"
SERIAL = ExecutorSettings("serial")

# The reference of each row is built another way: the curve's force table multiplied by the
# scale in the file (not the mount's stiffness), the load cases written out in the file with the
# factor's value. Both then go through the same Newton solve to a relative residual of 1e-12
# (loads/equilibrium.py TOLERANCE), whose quadratic convergence ends at round-off; deflections,
# forces and frequencies agree to ~1e-14 relative (1.5e-14 measured over all 12 rows), 1e-12
# leaves almost two decades.
ROW_TOLERANCE = 1e-12


@pytest.fixture(scope="module")
def problem():
    return mountopt.load_problem(LOADS)


@pytest.fixture(scope="module")
def small(problem):
    """The shipped load study cut to 12 variants (same factors, design and seed)."""
    spec = dataclasses.replace(read_study(problem), count=12)
    return spec, run_study(problem, spec, executor=SERIAL)


def _reference_problem(data: dict, spec, values):
    """The variant written out as a problem file: scaled force tables, explicit load cases."""
    data = copy.deepcopy(data)
    data.pop("study")
    cases = data["load_cases"]
    presets = {c.get("preset"): i for i, c in enumerate(cases)}
    loads = mountopt.load_problem(LOADS)
    from mountopt.loads.settings import read_load_settings

    settings = read_load_settings(loads)
    for p, v in zip(spec.factors, values):
        if p.fields:  # a curve scale: multiply that axis's force table
            mount = next(m for m in data["mounts"] if f"mounts[{m['name']}]" in p.fields[0])
            curve = mount["curves"]["uvw"[p.index]]
            curve["force_N"] = [f * v for f in curve["force_N"]]
            continue
        case = settings.case(p.case)
        i = presets.get(p.case)
        if i is not None:  # write the preset out as a case of its own
            cases[i] = {"name": case.name, "acceleration_g": list(case.acceleration_g),
                        "drive_torque_N_m": case.drive_torque}
            presets.pop(p.case)
        entry = next(c for c in cases if c.get("name") == p.case)
        if p.quantity == "acceleration_g":
            entry["acceleration_g"][p.index] = float(v)
        else:
            entry["drive_torque_N_m"] = float(v)
    return mountopt.parse_problem(data, source="reference.toml")


def _close(x, y, name):
    if isinstance(y, str):
        assert x == y, name
        return
    assert abs(x - y) <= ROW_TOLERANCE * max(1.0, abs(y)), (name, x, y)


def test_the_shipped_load_study_reads_its_factors(problem):
    spec = read_study(problem)
    assert (spec.design, spec.variants, spec.rates_only) == ("latin-hypercube", 200, False)
    assert [p.name for p in spec.factors] == [
        "mounts[RHM].curve_scale.w", "mounts[LHM].curve_scale.w", "mounts[LTR].curve_scale.u",
        "load_cases[bump_3g].acceleration.z", "load_cases[full_load_first].drive_torque"]


def test_rows_equal_single_analyze_loads_runs(problem, small):
    spec, result = small
    assert not result.batched and result.rows == 12
    data = tomllib.loads(LOADS.read_text(encoding="utf-8"))
    names = output_columns(problem.vehicle, None)
    load_names = load_columns(problem.vehicle, mountopt.studies.run.study_loads(problem))
    # 8 cases: a status, a worst travel margin, 9 axes × (deflection, force), 7 axes with
    # both limits × 2 margins
    assert len(load_names) == 8 * (2 + 9 * 2 + 7 * 2)
    for row in (0, 5, 11):
        reference = mountopt.analyze_loads(_reference_problem(data, spec, result.values[row]))
        assert reference.ok
        for name, value in zip(names, analysis_row(reference.modal)):
            _close(result.columns[name][row], value, name)
        table = {f"loads.{r['case']}.{r['mount']}.{r['axis']}_{q}": r[q]
                 for r in reference.table_rows() for q in r}
        table.update({f"loads.{c['case']}.worst_travel_margin_mm": c["worst_travel_margin_mm"]
                      for c in reference.case_rows()})
        for name in load_names:
            if name.endswith(".status"):
                assert result.columns[name][row] == "ok", name
            else:
                _close(result.columns[name][row], table[name], name)


def test_factor_values_reach_the_cases_and_the_columns(small):
    spec, result = small
    columns = result.columns
    bump = columns["load_cases[bump_3g].acceleration.z_g"]
    torque = columns["load_cases[full_load_first].drive_torque_N_m"]
    assert np.all((1.5 <= bump) & (bump <= 2.5)) and np.all((1500 <= torque) & (torque <= 2500))
    # A harder bump compresses the vertical axes further: the force the two hanging mounts
    # exert along w balances (1 + a_z) m g0 with the rod's u force, whose w share is 0.
    w = columns["loads.bump_3g.RHM.w_force_N"] + columns["loads.bump_3g.LHM.w_force_N"]
    assert np.allclose(-w, 173.0 * 9.80665 * (1.0 + bump), rtol=1e-9)  # Newton residual ≤1e-12


def test_a_failed_modes_case_gives_nan_not_a_crash(problem):
    data = tomllib.loads(LOADS.read_text(encoding="utf-8"))
    # The curb weight far beyond the hanging mounts' snubbers: no equilibrium within the curves.
    data["study"]["factors"] = [{"field": "mounts[RHM].curve_scale", "components": ["w"],
                                 "bounds": [0.01, 0.02]},
                                {"field": "mounts[LHM].curve_scale", "components": ["w"],
                                 "bounds": [0.01, 0.02]}]
    data["study"]["count"] = 2
    result = run_study(mountopt.parse_problem(data, source="soft.toml"), executor=SERIAL)
    assert list(result.columns["loads.curb.status"]) == ["failed", "failed"]
    assert np.all(np.isnan(result.columns["grounded_f1_Hz"]))
    assert np.all(np.isnan(result.columns["loads.curb.RHM.w_deflection_mm"]))
    assert list(result.columns["grounded_label1"]) == ["", ""]


def test_a_linear_vehicle_with_load_cases_is_analysed_in_full():
    data = tomllib.loads(MOUNTS.read_text(encoding="utf-8"))
    data["load_cases"] = [{"preset": "curb"}, {"preset": "bump_3g"}]
    data["study"] = {"design": "sobol", "count": 4, "factors": [
        {"field": "mounts[1].curve_scale", "components": ["w"], "bounds": [0.5, 1.5]},
        {"field": "load_cases[bump_3g].acceleration", "components": ["z"], "bounds_g": [1, 3]}]}
    problem = mountopt.parse_problem(data, source="linear.toml")
    result = run_study(problem, executor=SERIAL)
    assert not result.batched
    nominal = problem.vehicle.mounts[0].stiffness[2]
    for row in range(4):
        scale = result.columns["mounts[1].curve_scale.w"][row]
        vehicle = problem.vehicle.with_mounts(
            [dataclasses.replace(problem.vehicle.mounts[0],
                                 stiffness=np.array([*problem.vehicle.mounts[0].stiffness[:2],
                                                     scale * nominal]))]
            + list(problem.vehicle.mounts[1:]))
        single = mountopt.analyze(vehicle)
        assert result.columns["grounded_f1_Hz"][row] == single.grounded.frequencies_hz[0]
    assert "loads.bump_3g.1.w_deflection_mm" in result.columns


def _with(study_factors, base=LOADS) -> dict:
    data = tomllib.loads(base.read_text(encoding="utf-8"))
    data["study"] = {"design": "sobol", "count": 4, "factors": study_factors}
    return data


@pytest.mark.parametrize("factors, base, message", [
    ([{"field": "mounts[LTR].curve_scale", "components": ["v"], "bounds": [0.8, 1.2]}], LOADS,
     "key 'study.factors[0].components': got 'v'; axis v of 'mounts[LTR].stiffness' has no "
     "rate (0 N/mm)"),
    ([{"field": "mounts[RHM].curve_scale", "bounds": [0.0, 1.2]}], LOADS,
     "key 'study.factors[0].bounds': got [0.0, 1.2]; a curve scale must stay > 0"),
    ([{"field": "mounts[XYZ].curve_scale", "bounds": [0.8, 1.2]}], LOADS,
     "key 'study.factors[0].field': got 'mounts[XYZ].curve_scale'"),
    ([{"field": "mounts[RHM].curve_scale", "bounds_N_per_mm": [0.8, 1.2]}], LOADS,
     "key 'study.factors[0].bounds_N_per_mm'"),
    ([{"field": "mounts[RHM].curve_scale", "components": ["w"], "bounds": [0.8, 1.2]},
      {"field": "mounts[RHM].stiffness", "components": ["w"], "bounds_N_per_mm": [100, 200]}],
     LOADS, "this component of 'mounts[RHM].stiffness' is already varied by factor "
            "'mounts[RHM].curve_scale.w'"),
    ([{"field": "load_cases[bumpy].acceleration", "bounds_g": [1, 2]}], LOADS,
     "key 'study.factors[0].field': got 'load_cases[bumpy].acceleration'; no load case named "
     "'bumpy'; the cases are ['curb', 'bump_3g'"),
    ([{"field": "load_cases[bump_3g].speed", "bounds_g": [1, 2]}], LOADS,
     "got 'load_cases[bump_3g].speed'; expected 'load_cases[NAME].<quantity>' with a quantity "
     "of ['acceleration', 'drive_torque']"),
    ([{"field": "load_cases[bump_3g].acceleration", "bounds_N_m": [1, 2]}], LOADS,
     "key 'study.factors[0].bounds_N_m'"),
    ([{"field": "load_cases[bump_3g].acceleration", "components": ["q"], "bounds_g": [1, 2]}],
     LOADS, "key 'study.factors[0].components': got 'q'"),
    ([{"field": "load_cases[bump_3g].drive_torque", "bounds_N_m": [1, 2]}] * 2, LOADS,
     "is already varied by factor 'load_cases[bump_3g].drive_torque'"),
    ([{"field": "load_cases[curb].acceleration", "bounds_g": [1, 2]}], MOUNTS,
     "a load-case factor needs the file's [[load_cases]]"),
])
def test_bad_factors_are_one_line(factors, base, message):
    from mountopt.errors import ProblemFileError

    problem = mountopt.parse_problem(_with(factors, base), source="bad.toml")
    with pytest.raises(ProblemFileError) as info:
        read_study(problem)
    text = str(info.value)
    assert text.startswith("bad.toml: ") and message in text and "\n" not in text, text
