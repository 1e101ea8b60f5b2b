"""``mountopt solve``: outputs, exit statuses, progress, warm start, atomic results."""

from __future__ import annotations

import json

import pytest

from mountopt import load_problem
from mountopt.cli import main
from mountopt.design import design_problem

from nlp_cases import crossing_problem, k_for

pytest.importorskip("casadi")

FILES = {"crossing.toml", "report.json", "summary.md", "frequencies.png", "frf.png",
         ".mountopt-results",  # the marker that lets the next run replace the folder
         # the engineer's tables and figures (docs/figures.md); 6 grounded modes
         "variables.csv", "constraints.csv", "objective.csv", "modes-grounded.csv",
         "modes-bands.png", "mode-map.png", "frf-split.png", "transmitted.png"}
MODE_SHAPES = {f"mode-shape-{i}.png" for i in range(1, 7)}  # with --mode-shapes


def test_feasible_solve_writes_every_output_and_exits_0(write_problem, tmp_path, capsys):
    path = write_problem(crossing_problem(band=(10.0, 20.0)))
    out = tmp_path / "out"
    assert main(["solve", str(path), "--out", str(out)]) == 0
    captured = capsys.readouterr()
    assert "start 1/1 (baseline): IPOPT Solve_Succeeded" in captured.err
    assert "feasible yes" in captured.err
    assert captured.out.startswith("optimal:")
    assert {p.name for p in out.iterdir()} == FILES
    report = json.loads((out / "report.json").read_text())
    assert report["schema"] == "mountopt.solve/1"
    assert (report["status"], report["feasible"]) == ("optimal", True)
    assert report["starts"][0]["ipopt_return_status"] == "Solve_Succeeded"
    (kw,) = [v for v in report["variables"] if v["name"] == "mounts[m1].stiffness.w"]
    assert kw["optimum"] == pytest.approx(k_for(10.0) / 1e3, rel=1e-7)  # N/mm, closed form
    # the variables table holds plain numbers (NumPy 2 once wrote np.float64(...) here)
    import csv

    with open(out / "variables.csv", newline="", encoding="utf-8") as handle:
        (row,) = [r for r in csv.DictReader(handle) if r["variable"] == "mounts[m1].stiffness.w"]
    assert float(row["optimum [unit]"]) == pytest.approx(kw["optimum"], rel=1e-12)  # as the JSON
    summary = (out / "summary.md").read_text()
    assert "**Status: optimal**" in summary and "| grounded mode 'bounce' in band | 10 |" in summary
    for png in ("frequencies.png", "frf.png"):
        assert (out / png).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # The optimised file is an ordinary problem file: re-analysable, with its provenance.
    optimised = load_problem(out / "crossing.toml")
    assert optimised.vehicle.metadata["provenance"]["status"] == "optimal"
    assert optimised.vehicle.mount("m3").stiffness[2] == pytest.approx(k_for(10.0), rel=1e-7)
    assert main(["analyze", str(out / "crossing.toml")]) == 0
    assert "10.000" in capsys.readouterr().out


def test_infeasible_problem_exits_1_with_a_clear_report(write_problem, tmp_path, capsys):
    path = write_problem(crossing_problem(band=(30.0, 40.0)))
    out = tmp_path / "out"
    assert main(["solve", str(path), "--out", str(out), "--quiet"]) == 1
    captured = capsys.readouterr()
    assert captured.err == ""  # --quiet
    assert captured.out.startswith("infeasible:")
    assert "grounded mode 'bounce' in band: 14.2" in captured.out  # k_w at its bound, Hz
    report = json.loads((out / "report.json").read_text())
    assert (report["status"], report["feasible"]) == ("infeasible", False)
    (row,) = [c for c in report["optimum"]["constraints"] if not c["satisfied"]]
    assert row["name"] == "grounded mode 'bounce' in band" and row["margin"] < -15.0
    assert "Traceback" not in captured.out + captured.err


def test_bad_input_is_one_line_and_exit_2(write_problem, tmp_path, capsys):
    data = crossing_problem()
    del data["optimize"]
    out = tmp_path / "out"
    assert main(["solve", str(write_problem(data)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "key 'optimize'" in err and "[optimize] section" in err
    assert not out.exists()
    data = crossing_problem()
    data["optimize"]["constraints"][0]["mode"] = "bounse"
    assert main(["solve", str(write_problem(data)), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "optimize.constraints[0].mode" in err and "'bounse'" in err


def test_unwritable_output_is_exit_2_and_leaves_nothing(write_problem, tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    path = write_problem(crossing_problem())
    assert main(["solve", str(path), "--out", str(blocker / "out"), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("mountopt solve: error:") and len(err.strip().splitlines()) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file", "problem.toml"]


def test_rerun_replaces_the_folder_whole_and_warm_start_resumes(write_problem, tmp_path,
                                                                capsys):
    path = write_problem(crossing_problem(band=(10.0, 20.0)))
    out = tmp_path / "out"
    out.mkdir()
    (out / "stale.txt").write_text("from an older run")
    (out / ".mountopt-results").write_text("")  # an older run's folder carries the marker
    assert main(["solve", str(path), "--out", str(out), "--quiet"]) == 0
    assert {p.name for p in out.iterdir()} == FILES  # no stale file, no staging folder left
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "problem.toml"]
    first = json.loads((out / "report.json").read_text())
    again = tmp_path / "again"
    for source in (out / "report.json", out / "crossing.toml"):
        assert main(["solve", str(path), "--out", str(again), "--warm-start", str(source),
                     "--starts", "1"]) == 0
        err = capsys.readouterr().err
        assert "start 1/1 (warm)" in err
        report = json.loads((again / "report.json").read_text())
        # Started at the optimum (without multipliers, IPOPT first pushes it off the active
        # bound): fewer iterations than from the baseline, same point.
        assert report["starts"][0]["iterations"] < first["starts"][0]["iterations"]
        assert report["variables"][0]["optimum"] == pytest.approx(
            first["variables"][0]["optimum"], rel=1e-9)


def test_delta_bounds_survive_into_the_optimised_file(repo_root, tmp_path, capsys):
    source = repo_root / "problems" / "paper-4cyl-tra.toml"
    out = tmp_path / "tra"
    assert main(["solve", str(source), "--out", str(out), "--starts", "1", "--quiet"]) == 0
    text = (out / "paper-4cyl-tra.toml").read_text()
    assert "delta" not in text
    before = design_problem(load_problem(source)).space
    after = design_problem(load_problem(out / "paper-4cyl-tra.toml")).space
    assert [v.name for v in after.variables] == [v.name for v in before.variables]
    for a, b in zip(after.variables, before.variables):
        assert (a.lower, a.upper) == pytest.approx((b.lower, b.upper), rel=1e-12)


def test_mode_shapes_are_asked_for(write_problem, tmp_path, capsys):
    """--mode-shapes adds one 3-D picture per grounded mode (docs/figures.md); without it the
    folder is FILES (the six pictures cost more CPU than the rest of a small solve)."""
    path = write_problem(crossing_problem(band=(10.0, 20.0)))
    out = tmp_path / "out"
    assert main(["solve", str(path), "--out", str(out), "--mode-shapes"]) == 0
    assert "mode-shape-*.png" in capsys.readouterr().out
    assert {p.name for p in out.iterdir()} == FILES | MODE_SHAPES
    assert all((out / name).read_bytes().startswith(b"\x89PNG") for name in MODE_SHAPES)
