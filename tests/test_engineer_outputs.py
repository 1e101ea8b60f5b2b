"""The engineer's outputs: tables (CSV with units), [report] settings, figures, responses,
``mountopt compare`` and ``analyze --report`` (docs/figures.md, docs/compare.md)."""

from __future__ import annotations

import csv
import io
import sys

import numpy as np
import pytest

import mountopt
from mountopt.cli import main
from mountopt.errors import MountoptError, ProblemFileError
from mountopt.report.engineer_figures import equivalent_box, mode_map_png, mode_shape_pngs
from mountopt.report.engineer_outputs import analysis_tables, idle_responses
from mountopt.report.settings import read_report_settings
from mountopt.report.tables import Table

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def tra_problem(repo_root):
    return mountopt.load_problem(repo_root / "problems" / "paper-4cyl-tra.toml")


def test_table_csv_has_units_in_the_header_and_full_precision():
    t = Table("t", (("mode", ""), ("frequency", "Hz")), ((1, 1.0 / 3.0), (2, None)))
    rows = list(csv.reader(io.StringIO(t.to_csv())))
    assert rows[0] == ["mode", "frequency [Hz]"]
    assert float(rows[1][1]) == 1.0 / 3.0  # repr round-trips the double exactly
    assert rows[2] == ["2", ""]
    assert t.to_markdown().count("\n| ") == 3 and "| 2 | n/a |" in t.to_markdown()
    assert "frequency [Hz]" in t.to_text()


def test_report_settings(tra_problem, write_problem, paper_tables_data):
    s = read_report_settings(tra_problem)
    assert s.firing_hz == pytest.approx(25.0, rel=1e-15)  # 4 cylinders, 750 rpm, 4-stroke
    assert s.isolation_limit_hz == pytest.approx(25.0 / np.sqrt(2.0), rel=1e-15)
    assert s.wheel_hop_hz == (10.0, 15.0)
    data = paper_tables_data("4cyl")
    plain = read_report_settings(mountopt.load_problem(write_problem(data)))
    assert plain.firing_hz is None and plain.wheel_hop_hz == (10.0, 15.0)
    data["excitation"] = {"idle_torque": {"torque_N_m": 60.0, "cylinders": 6, "rpm": 600}}
    assert read_report_settings(mountopt.load_problem(write_problem(data))).firing_hz == \
        pytest.approx(30.0, rel=1e-15)
    for table, key in (({"wheel_hop_hz": [15.0, 10.0]}, "report.wheel_hop_hz"),
                       ({"idle_rpm": 750}, "report.cylinders"),
                       ({"idle_rpm": 750, "cylinders": 4, "strokes": 3}, "report.strokes"),
                       ({"wheel_hop": [1, 2]}, "report.wheel_hop")):
        data["report"] = table
        with pytest.raises(ProblemFileError, match=key.replace(".", r"\.")):
            read_report_settings(mountopt.load_problem(write_problem(data)))


def test_analysis_tables_are_the_analysis(tra_problem):
    a = mountopt.analyze(tra_problem)
    tables = dict(analysis_tables(a))
    modes = tables["modes-grounded.csv"]
    assert [r[1] for r in modes.rows] == list(a.grounded.frequencies_hz)
    assert [r[3] for r in modes.rows] == list(a.grounded.labels)
    energy = np.array([r[1:] for r in tables["energy-coupled.csv"].rows])
    np.testing.assert_allclose(energy.sum(axis=0), 100.0, rtol=1e-12)
    rows = {r[0]: r[1] for r in tables["decoupling.csv"].rows}
    assert rows["TRA-eTRA misalignment"] == a.decoupling.misalignment_deg
    assert rows["TRA residual ρ (eq. 27)"] == a.tra.residual


def test_grounded_mount_forces_balance_the_powerplant(tra_problem):
    # Without a chassis: Σ T_iᵀ f_i = K̄(e) q = F + ω² M(e) q (dynamic equilibrium at G).
    from mountopt.model.bodies import Vehicle
    from mountopt.model.kinematics import transfer_matrix
    from mountopt.model.systems import vehicle_matrices

    v = tra_problem.vehicle
    grounded = Vehicle(name="g", powerplant=v.powerplant, mounts=v.mounts,
                       conventions=v.conventions)
    f_hz = np.array([3.0, 8.0, 25.0])
    r = idle_responses(grounded, f_hz)
    assert r["chassis_acceleration"] is None
    M = vehicle_matrices(grounded).M_e
    F = np.concatenate([np.zeros(3), v.conventions.torque_axis])
    for k, f in enumerate(f_hz):
        total = sum(transfer_matrix(m.position - v.powerplant.cg).T @ r["forces"][k, i]
                    for i, m in enumerate(v.mounts))
        expected = F + (2 * np.pi * f) ** 2 * (M @ r["grounded"][k])
        np.testing.assert_allclose(total, expected, atol=1e-9 * np.abs(expected).max())


def test_equivalent_box_by_hand():
    # A 2 × 1 × 0.5 m box of 120 kg: I_x = m (b² + c²)/12 …; the box comes back.
    m, a, b, c = 120.0, 2.0, 1.0, 0.5
    J = m / 12.0 * np.diag([b**2 + c**2, a**2 + c**2, a**2 + b**2])
    half, axes = equivalent_box(m, J)
    np.testing.assert_allclose(sorted(2 * half), sorted([a, b, c]), rtol=1e-12)
    np.testing.assert_allclose(np.abs(np.linalg.det(axes)), 1.0, rtol=1e-12)


def test_figures_are_pngs_one_shape_per_mode(tra_problem):
    a = mountopt.analyze(tra_problem)
    assert mode_map_png(a, read_report_settings(tra_problem)).startswith(PNG)
    shapes = mode_shape_pngs(a)
    assert sorted(shapes) == [f"mode-shape-{i}.png" for i in range(1, 7)]
    assert all(png.startswith(PNG) and len(png) > 20_000 for png in shapes.values())


def test_analyze_report_writes_tables_and_figures(tra_problem, repo_root, tmp_path, capsys):
    out = tmp_path / "report"
    assert main(["analyze", str(repo_root / "problems" / "paper-4cyl-tra.toml"),
                 "--report", str(out)]) == 0
    names = {p.name for p in out.iterdir()}
    assert {"modes-grounded.csv", "energy-coupled.csv", "decoupling.csv", "mode-map.png",
            "mode-shape-6.png", ".mountopt-results"} <= names
    header = (out / "modes-grounded.csv").read_text().splitlines()[0]
    assert header == "mode,frequency [Hz],dominant energy [%],label"
    # A folder mountopt did not write is refused before any work, in one line.
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    capsys.readouterr()
    assert main(["analyze", str(repo_root / "problems" / "paper-4cyl-tra.toml"),
                 "--report", str(foreign)]) == 2
    err = capsys.readouterr().err
    assert "mountopt did not write" in err and err.count("\n") == 1


def test_compare_baseline_and_optimum(repo_root, tmp_path, capsys):
    base = repo_root / "problems" / "paper-4cyl-tra.toml"
    best = repo_root / "results" / "paper-4cyl-tra" / "paper-4cyl-tra.toml"
    md, out_csv = tmp_path / "c.md", tmp_path / "c.csv"
    assert main(["compare", str(base), str(best), "--markdown", str(md), "--csv",
                 str(out_csv)]) == 0
    text = capsys.readouterr().out
    assert "TRA-eTRA misalignment" in text and "wrote" in text
    rows = {r[0]: r for r in csv.reader(io.StringIO(out_csv.read_text()))}
    assert rows["quantity"] == ["quantity", "unit", "paper-4cyl-tra.toml", "paper-4cyl-tra.toml"]
    # The optimum meets eq. (27) and every constraint of the baseline file's [optimize]; the
    # baseline violates some (its ρ is 0.65).
    assert float(rows["TRA residual ρ (eq. 27)"][3]) < 1e-9 < 0.5 < float(
        rows["TRA residual ρ (eq. 27)"][2])
    assert rows["constraints violated (first file's [optimize])"][3] == "0"
    assert int(rows["constraints violated (first file's [optimize])"][2]) > 0
    assert rows["TRA-eTRA misalignment"][1] == "deg"
    assert md.read_text().startswith("**variants side by side**")


def test_compare_needs_two_files(repo_root, capsys):
    assert main(["compare", str(repo_root / "problems" / "paper-4cyl-tra.toml")]) == 2
    err = capsys.readouterr().err
    assert "two or more problem files, got 1" in err and err.count("\n") == 1


def test_html_without_plotly_is_one_line(monkeypatch):
    from mountopt.report.html import require_plotly

    monkeypatch.setitem(sys.modules, "plotly", None)
    with pytest.raises(MountoptError, match=r"pip install 'mountopt\[report\]'"):
        require_plotly()


def test_identify_report_tables_as_csv(tmp_path, write_problem, capsys):
    from identify_helpers import identify_data

    path = write_problem(identify_data(), "synthetic.toml")
    report = tmp_path / "report.json"
    assert main(["identify", str(path), "--out", str(tmp_path / "identified.toml"),
                 "--starts", "1", "--seed", "5", "--report", str(report)]) == 0
    assert "the tables as CSV" in capsys.readouterr().out
    import json

    document = json.loads(report.read_text(encoding="utf-8"))
    residuals = list(csv.reader(io.StringIO((tmp_path / "report-residuals.csv").read_text())))
    assert residuals[0][:5] == ["system", "mode", "target_hz [Hz]", "identified_hz [Hz]",
                                "error_percent [%]"]
    assert len(residuals) == 1 + len(document["residuals"])
    assert float(residuals[1][3]) == document["residuals"][0]["identified_hz"]
    parameters = list(csv.reader(io.StringIO((tmp_path / "report-parameters.csv").read_text())))
    assert parameters[0][:3] == ["name", "fields", "unit"]
    assert [r[0] for r in parameters[1:]] == [p["name"] for p in document["parameters"]]
