"""Parameter studies (mountopt/studies/, ``mountopt study``): designs, rows, files, errors."""

from __future__ import annotations

import csv
import dataclasses
import io
import json
from pathlib import Path

import numpy as np
import pytest

import mountopt
from mountopt.analysis.run import analyze_vehicle
from mountopt.executor import ExecutorSettings
from mountopt.studies import read_study, run_study
from mountopt.studies.run import analysis_row, output_columns, variant_vehicle
from mountopt.studies.sample import unit_samples

REPO = Path(__file__).resolve().parents[1]
RATES = REPO / "problems" / "study-4cyl-rates.toml"
MOUNTS = REPO / "problems" / "study-4cyl-mounts.toml"
SERIAL = ExecutorSettings("serial")

# Rows of the batched path against single analyses. Both are exact to round-off: frequencies
# from two eigen-solvers (whitened eigh vs scipy's generalized eigh) of matrices summed in two
# orders agree to ~1e-14 relative (eigenvalues spread ~20:1 here), and the energy shares [%]
# of modes at least ~1 % apart to ~1e-13; 1e-12 leaves a decade of margin.
ROW_TOLERANCE = 1e-12


@pytest.fixture(scope="module")
def rates_problem():
    return mountopt.load_problem(RATES)


@pytest.fixture(scope="module")
def small_rates(rates_problem):
    """The shipped rates study cut to 400 variants (same factors, design and seed)."""
    return dataclasses.replace(read_study(rates_problem), count=400)


def _assert_rows_close(a: dict, b: dict, names, rows):
    for name in names:
        x, y = np.asarray(a[name])[rows], np.asarray(b[name])[rows]
        if x.dtype.kind in "US":
            assert np.array_equal(x, y), name
        else:
            scale = np.maximum(1.0, np.abs(y))  # relative for Hz and %, absolute below 1
            assert np.all(np.abs(x - y) <= ROW_TOLERANCE * scale), (name, np.max(np.abs(x - y)))


def test_the_shipped_rate_study_takes_the_batched_path(rates_problem):
    spec = read_study(rates_problem)
    assert (spec.design, spec.variants, spec.rates_only) == ("latin-hypercube", 10000, True)
    assert [p.name for p in spec.factors] == [
        "mounts[1].stiffness.u", "mounts[1].stiffness.v", "mounts[1].stiffness.w",
        "mounts[2].stiffness.w", "mounts[3 (torque rod)].stiffness.u"]


def test_batched_rows_equal_single_analyses(rates_problem, small_rates):
    result = run_study(rates_problem, small_rates, executor=SERIAL)
    assert result.batched and result.rows == 400
    names = output_columns(rates_problem.vehicle)
    for i in range(0, 400, 7):  # 58 variants spread over the design, each analysed in full
        row = analysis_row(analyze_vehicle(variant_vehicle(rates_problem.vehicle,
                                                           small_rates.factors,
                                                           result.values[i])))
        single = {n: np.array([v]) for n, v in zip(names, row)}
        _assert_rows_close({n: result.columns[n][i:i + 1] for n in names}, single, names, [0])


def test_batched_table_equals_the_analysed_table(rates_problem, small_rates):
    batched = run_study(rates_problem, small_rates, executor=SERIAL)
    analysed = run_study(rates_problem, small_rates, executor=SERIAL, batched=False)
    assert not analysed.batched
    assert list(batched.columns) == list(analysed.columns)
    _assert_rows_close(batched.columns, analysed.columns, list(batched.columns), slice(None))


def test_factor_columns_are_in_engineers_units(rates_problem, small_rates):
    result = run_study(rates_problem, small_rates, executor=SERIAL)
    u = result.columns["mounts[1].stiffness.u_N_per_mm"]
    assert u.min() >= 151.2 and u.max() <= 280.8  # the file's bounds [N/mm]
    assert np.array_equal(result.columns["variant"], np.arange(1, 401))


def test_full_factorial_holds_every_combination_of_levels(tmp_path):
    problem = mountopt.load_problem(MOUNTS)
    spec = read_study(problem)
    assert spec.design == "full-factorial" and spec.variants == int(np.prod(spec.levels))
    unit = unit_samples(spec)
    assert len({tuple(r) for r in unit}) == spec.variants
    assert set(np.unique(unit[:, 0])) == set(np.linspace(0.0, 1.0, spec.levels[0]))


@pytest.mark.parametrize("design", ["latin-hypercube", "sobol"])
def test_sampled_designs_are_seeded_and_stratified(small_rates, design):
    spec = dataclasses.replace(small_rates, design=design, count=64)
    a, b = unit_samples(spec), unit_samples(spec)
    assert np.array_equal(a, b)  # the seed, not the global state, fixes the points
    assert not np.array_equal(a, unit_samples(dataclasses.replace(spec, seed=spec.seed + 1)))
    # Stratified: each of 8 equal bins of every factor holds exactly 8 of the 64 points (a
    # Latin hypercube by construction; a scrambled Sobol sequence of 2^6 points by its
    # (t, s)-net property with t = 0 on each one-dimensional projection).
    counts = np.array([np.bincount((a[:, j] * 8).astype(int), minlength=8) for j in
                       range(a.shape[1])])
    assert np.all(counts == 8)


def test_generic_path_rows_equal_single_analyses():
    problem = mountopt.load_problem(MOUNTS)
    spec = read_study(problem)
    assert not spec.rates_only
    result = run_study(problem, spec, executor=SERIAL)
    names = output_columns(problem.vehicle)
    for i in (0, result.rows // 2, result.rows - 1):
        row = analysis_row(analyze_vehicle(variant_vehicle(problem.vehicle, spec.factors,
                                                           result.values[i])))
        for name, value in zip(names, row):
            assert result.columns[name][i] == value, name  # the same computation: exact


def test_the_cli_writes_the_table_the_figures_and_the_summary(tmp_path, capsys):
    from mountopt.cli import main

    out = tmp_path / "study"
    assert main(["study", str(MOUNTS), "-o", str(out), "--executor", "serial", "--quiet"]) == 0
    assert "variants (full-factorial, 4 factors) by one analysis per variant" in \
        capsys.readouterr().out
    names = {p.name for p in out.iterdir()}
    assert {"study.csv", "study.json", "scatter.png", "parallel.png"} <= names
    problem = mountopt.load_problem(MOUNTS)
    expected = run_study(problem, executor=SERIAL)
    rows = list(csv.reader(io.StringIO((out / "study.csv").read_text(encoding="utf-8"))))
    assert rows[0] == list(expected.columns) and len(rows) == expected.rows + 1
    for j, name in enumerate(rows[0]):  # repr round-trips: the file holds the numbers exactly
        column = expected.columns[name]
        read = [r[j] for r in rows[1:]]
        if column.dtype.kind in "US":
            assert read == column.tolist(), name
        else:
            assert np.array_equal(np.array(read, dtype=float), column.astype(float)), name
    summary = json.loads((out / "study.json").read_text(encoding="utf-8"))
    assert summary["variants"] == expected.rows and summary["columns"] == rows[0]


def test_parquet_holds_the_same_table(tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    from mountopt.cli import main

    out = tmp_path / "study"
    assert main(["study", str(MOUNTS), "-o", str(out), "--executor", "serial", "--quiet",
                 "--no-plots"]) == 0
    assert not (out / "scatter.png").exists()
    table = pq.read_table(out / "study.parquet").to_pydict()
    expected = run_study(mountopt.load_problem(MOUNTS), executor=SERIAL)
    assert list(table) == list(expected.columns)
    for name, column in expected.columns.items():
        assert table[name] == column.tolist(), name


def test_a_bad_output_folder_is_refused_before_the_work(tmp_path, capsys):
    from mountopt.cli import main

    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("not mountopt's")
    assert main(["study", str(MOUNTS), "-o", str(foreign)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and str(foreign) in err
    assert (foreign / "notes.txt").read_text() == "not mountopt's"


def _with_study(study: dict) -> dict:
    import tomllib

    data = tomllib.loads(MOUNTS.read_text(encoding="utf-8"))
    data["study"] = study
    return data


FACTOR = {"field": "mounts[1].stiffness", "components": ["w"], "bounds_N_per_mm": [40.0, 80.0]}


@pytest.mark.parametrize("study, message", [
    ({"design": "random", "count": 4, "factors": [FACTOR]},
     "key 'study.design': got 'random'; expected one of"),
    ({"design": "sobol", "factors": [FACTOR]},
     "key 'study.count': got nothing (the key is missing); a sobol design needs count"),
    ({"design": "latin-hypercube", "count": 8, "levels": 3, "factors": [FACTOR]},
     "key 'study.levels': got 3; a latin-hypercube design has no levels: give count"),
    ({"design": "full-factorial", "factors": [FACTOR]},
     "key 'study.levels': got nothing (the key is missing); a full-factorial design needs"),
    ({"design": "full-factorial", "levels": [3, 3], "factors": [FACTOR]},
     "key 'study.levels': got [3, 3]; expected one level count per scalar factor (1)"),
    ({"design": "sobol", "count": 8, "factors": [{**FACTOR, "field": "mounts[9].stiffness"}]},
     "key 'study.factors[0].field': got 'mounts[9].stiffness'"),
    ({"design": "sobol", "count": 8, "factors": [FACTOR, FACTOR]},
     "key 'study.factors': got 'mounts[1].stiffness.w'; this component of "
     "'mounts[1].stiffness' is already varied by factor 'mounts[1].stiffness.w'"),
    ({"design": "sobol", "count": 8, "factor": [FACTOR]},
     "key 'study.factor': got"),
])
def test_bad_study_sections_are_one_line(study, message):
    from mountopt.errors import ProblemFileError

    problem = mountopt.parse_problem(_with_study(study), source="bad.toml")
    with pytest.raises(ProblemFileError) as info:
        read_study(problem)
    assert str(info.value).startswith("bad.toml: ") and message in str(info.value), info.value
