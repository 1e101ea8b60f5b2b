"""The [tolerances] section, the reliability Monte Carlo and `mountopt tolerance`."""

from __future__ import annotations

import csv
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from mountopt.errors import ProblemFileError
from mountopt.io.problem_file import parse_problem
from mountopt.robust.montecarlo import reliability, wilson_interval
from mountopt.robust.tolerances import read_tolerances


def _problem(paper_tables_data, tolerances, optimize=None):
    data = paper_tables_data("4cyl")
    data["tolerances"] = tolerances
    if optimize is not None:
        data["optimize"] = optimize
    return parse_problem(data, source="p.toml")


def test_global_and_per_mount_tolerances_in_si(paper_tables_data):
    p = _problem(paper_tables_data, {
        "rate_percent": 10, "position_mm": 2.0, "angle_deg": 1.0,
        "mounts": {"1": {"rate_percent": [15, 15, 5]},
                   "2": {"rate_range_percent": [[-5, 20], [0, 0], [-10, 10]],
                         "position_mm": [1, 2, 3]}}})
    t = read_tolerances(p)
    np.testing.assert_array_equal(t.rate_hi[0], [0.15, 0.15, 0.05])
    np.testing.assert_array_equal(t.rate_lo[1], [-0.05, 0.0, -0.10])
    np.testing.assert_array_equal(t.rate_hi[1], [0.20, 0.0, 0.10])
    np.testing.assert_array_equal(t.rate_hi[2], [0.10] * 3)
    np.testing.assert_allclose(t.position[1], [1e-3, 2e-3, 3e-3])
    np.testing.assert_allclose(t.angle[2], np.radians([1.0] * 3))
    assert read_tolerances(parse_problem(paper_tables_data("4cyl"))) is None


@pytest.mark.parametrize("section, key", [
    ({"rate_percent": 100}, "tolerances.rate_percent"),
    ({"rate_percent": -1}, "tolerances.rate_percent"),
    ({"position_mm": "1"}, "tolerances.position_mm"),
    ({"angle_deg": [1, 2]}, "tolerances.angle_deg"),
    ({"distribution": "cauchy"}, "tolerances.distribution"),
    ({"rate_pct": 5}, "tolerances.rate_pct"),
    ({"mounts": {"9": {}}}, "tolerances.mounts.9"),
    ({"mounts": {"1": {"rate_range_percent": [[5, 10], [0, 0], [0, 0]]}}},
     "tolerances.mounts.1.rate_range_percent"),
    ({"mounts": {"1": {"rate_percent": 5, "rate_range_percent": [[0, 0]] * 3}}},
     "tolerances.mounts.1.rate_range_percent"),
    ({"samples": 0}, "tolerances.samples"),
])
def test_bad_tolerances_are_one_line_errors(paper_tables_data, section, key):
    with pytest.raises(ProblemFileError) as err:
        read_tolerances(_problem(paper_tables_data, section))
    assert err.value.key == key
    assert "\n" not in str(err.value) and str(err.value).startswith("p.toml: key")


def test_wilson_interval_known_values():
    # Wilson (1927) for 0/50 at 95 %: upper = z²/(n + z²) = 3.8415/53.8415
    lo, hi = wilson_interval(0, 50)
    assert lo == 0.0 and wilson_interval(50, 50)[1] == 1.0
    assert hi == pytest.approx(3.841458820694124 / 53.841458820694124, rel=1e-12)
    lo, hi = wilson_interval(81, 263)  # Newcombe (1998), case: 0.2553 … 0.3662
    assert (round(lo, 4), round(hi, 4)) == (0.2553, 0.3662)


def test_reliability_of_a_loose_and_of_a_tight_band(paper_tables_data):
    from mountopt.design.parse import design_problem

    def design(lo, hi):
        return design_problem(_problem(paper_tables_data, {"rate_percent": 10}, optimize={
            "variables": [{"mount": "1", "position_mm": {"lower": [-300, -500, 200],
                                                            "upper": [0, 0, 400]}}],
            "constraints": [{"kind": "frequency_band", "min_hz": lo, "max_hz": hi}]}))

    loose = design(1.0, 50.0)  # ±10 % rates move the modes a few %: always inside
    r = reliability(loose, loose.space.baseline, read_tolerances(
        _problem(paper_tables_data, {"rate_percent": 10})), samples=40, seed=2)
    assert (r.successes, r.samples) == (40, 40) and r.failures_by_constraint == {}
    # a band just around the nominal lowest mode: the certificate says it fails at the low
    # vertex, so some samples fail; the interval brackets the estimate
    tight = design(3.6, 50.0)
    r = reliability(tight, tight.space.baseline, read_tolerances(
        _problem(paper_tables_data, {"rate_percent": 10})), samples=60, seed=2)
    assert 0 < r.successes < 60
    assert r.interval[0] <= r.probability <= r.interval[1]
    assert list(r.failures_by_constraint.values()) == [60 - r.successes]


def test_reliability_is_the_same_on_every_executor(paper_tables_data):
    """Tasks of 250 samples with a seed each: 600 samples (3 tasks) give the same counts in
    this process and in 2 worker processes, and the tasks are the ones a direct loop runs."""
    from mountopt.design.parse import design_problem
    from mountopt.executor import ExecutorSettings
    from mountopt.robust.montecarlo import reliability_chunk, reliability_tasks

    problem = _problem(paper_tables_data, {"rate_percent": 10}, optimize={
        "variables": [{"mount": "1", "position_mm": {"lower": [-300, -500, 200],
                                                        "upper": [0, 0, 400]}}],
        "constraints": [{"kind": "frequency_band", "min_hz": 3.6, "max_hz": 50.0}]})
    design, tol = design_problem(problem), read_tolerances(problem)
    x = design.space.baseline
    serial = reliability(design, x, tol, samples=600, seed=3,
                         executor=ExecutorSettings("serial"))
    processes = reliability(design, x, tol, samples=600, seed=3,
                            executor=ExecutorSettings("processes", workers=2))
    assert serial == processes and 0 < serial.successes < 600
    tasks = reliability_tasks(design, x, tol, 600, 3)
    assert [t[3] for t in tasks] == [250, 250, 100]
    assert sum(reliability_chunk(t)[0] for t in tasks) == serial.successes


def _cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "mountopt", "tolerance", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


def test_cli_writes_the_report_and_refuses_bad_input(repo_root, tmp_path, write_problem,
                                                     paper_tables_data):
    data = paper_tables_data("4cyl")
    data["tolerances"] = {"rate_percent": 10, "position_mm": 1.0}
    path = write_problem(data)
    out = tmp_path / "tol.json"
    run = _cli(str(path), "--json", str(out), "--plot", str(tmp_path / "s.png"),
               "--mc-samples", "2000", "--no-sobol", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    report = json.loads(out.read_text())
    assert report["certificate_evaluations"] == 2
    g = report["certified_rate_ranges"]["grounded"]
    assert all(lo <= f <= hi for lo, f, hi in zip(g["lower_hz"], g["nominal_hz"], g["upper_hz"]))
    assert (tmp_path / "s.png").read_bytes()[:4] == b"\x89PNG"
    # every table as CSV beside the JSON, units in the headers, the same numbers as the JSON
    rows = list(csv.reader((tmp_path / "tol-certified.csv").read_text().splitlines()))
    assert rows[0][:6] == ["system", "mode", "label", "nominal [Hz]", "lower [Hz]", "upper [Hz]"]
    grounded = [r for r in rows[1:] if r[0] == "grounded"]
    assert [float(r[4]) for r in grounded] == g["lower_hz"]  # repr: full precision
    tra = list(csv.reader((tmp_path / "tol-tra-worst-case.csv").read_text().splitlines()))
    assert float(tra[1][4]) == report["tra_worst_case_grounded"]["residual"]["attained"]
    labels = list(csv.reader((tmp_path / "tol-ked-by-label.csv").read_text().splitlines()))
    assert [r[0] for r in labels[1:]] == [w["label"] for w in
                                          report["ked_worst_case_by_label_grounded"]]
    for key in ("geometry-worst-case", "ked-worst-case", "monte-carlo",
                "sensitivity-frequencies", "sensitivity-shapes"):
        assert (tmp_path / f"tol-{key}.csv").read_text().count("\n") > 1
    assert "certified frequency ranges" in run.stdout
    # bad input: exit 2, one line, no traceback
    data["tolerances"] = {"rate_percent": 150}
    bad = _cli(str(write_problem(data, "bad.toml")), "--no-sobol", cwd=tmp_path)
    assert bad.returncode == 2 and "Traceback" not in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1 and "tolerances.rate_percent" in bad.stderr
    # an output that cannot be written is refused before anything runs
    (tmp_path / "a-file").write_text("not a folder")
    nowhere = _cli(str(path), "--json", str(tmp_path / "a-file" / "x.json"), "--no-sobol",
                   cwd=tmp_path)
    assert nowhere.returncode == 2 and "certified" not in nowhere.stdout
    assert math.isfinite(report["monte_carlo_grounded"]["frequency_min_hz"][0])


def test_the_examples_of_docs_robust_md_run(repo_root, paper_tables_data, capsys,
                                            monkeypatch):
    import re
    import tomllib

    text = (repo_root / "docs" / "robust.md").read_text(encoding="utf-8")
    blocks = dict(re.findall(r"```(toml|python)\n(.*?)```", text, re.S))
    data = paper_tables_data("4cyl")
    data.update(tomllib.loads(blocks["toml"]))
    t = read_tolerances(parse_problem(data, source="robust.md"))
    np.testing.assert_allclose(t.rate_lo[0], [-0.10, -0.10, -0.05])
    np.testing.assert_allclose(t.rate_hi[1], [0.15, 0.15, 0.10])
    np.testing.assert_allclose(t.rate_hi[2], [0.10] * 3)
    np.testing.assert_allclose(t.position[0], [0.5e-3, 0.5e-3, 2e-3])
    monkeypatch.chdir(repo_root)
    exec(compile(blocks["python"], "docs/robust.md", "exec"), {})
    assert "certified frequency ranges under rate scatter" in capsys.readouterr().out
