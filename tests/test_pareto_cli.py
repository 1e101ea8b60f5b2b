"""``mountopt pareto``: outputs, the point files, exit statuses, progress, refusals before work."""

from __future__ import annotations

import csv
import io
import json
import tomllib

import numpy as np
import pytest

from mountopt import load_problem
from mountopt.cli import main
from mountopt.design import design_problem
from mountopt.io.toml_writer import dumps_toml
from mountopt.verify import objective_terms

pytest.importorskip("casadi")

# Terms re-computed from a point file: its values are written with 12 significant digits
# (io/toml_writer.py), so the terms agree to ~1e-11 of their size, not bit for bit; relative to
# the term's range on the front (ideal to nadir), as a term can be ~0 at a point (the TRA
# misalignment at its own optimum, 1.5e-7 deg, moves by 2e-11 deg with the rounding).
FILE_ROUND_TRIP = 1e-8


@pytest.fixture(scope="module")
def swept(repo_root, tmp_path_factory):
    """The shipped 3-term problem, 2 limits per term: 3 payoff rows and a 2 × 2 grid."""
    out = tmp_path_factory.mktemp("pareto") / "front"
    status = main(["pareto", str(repo_root / "problems" / "pareto-4cyl.toml"), "--out",
                   str(out), "--method", "grid", "--points", "2", "--predict", "0", "--quiet"])
    return status, out


def test_the_folder_has_every_output(swept):
    status, out = swept
    assert status == 0
    document = json.loads((out / "front.json").read_text(encoding="utf-8"))
    assert document["schema"] == "mountopt.pareto/1"
    on_front = [p for p in document["points"] if p["on_front"]]
    expected = {"front.csv", "points.csv", "front.json", "summary.md", "front.png",
                ".mountopt-results", "points"}
    assert {p.name for p in out.iterdir()} == expected
    assert sorted(p.name for p in (out / "points").iterdir()) == sorted(
        p["file"].split("/")[1] for p in on_front)
    assert document["counts"]["points"] == 3 + 4 and len(document["points"]) == 7
    assert (out / "front.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    rows = list(csv.reader(io.StringIO((out / "front.csv").read_text(encoding="utf-8"))))
    assert rows[0][:5] == ["point", "role", "status", "on_front", "chassis_response [m/s²]"]
    assert len(rows) == 1 + len(on_front)
    hv = document["hypervolume"]
    assert hv["unit"] == "m/s² · deg · m" and hv["normalised_reference"] == 1.1
    assert "against the reference point" in (out / "summary.md").read_text(encoding="utf-8")


def test_every_point_file_is_an_ordinary_problem_with_the_fronts_terms(swept, repo_root):
    _, out = swept
    document = json.loads((out / "front.json").read_text(encoding="utf-8"))
    design = design_problem(load_problem(repo_root / "problems" / "pareto-4cyl.toml"))
    for point in (p for p in document["points"] if p["on_front"]):
        problem = load_problem(out / point["file"])
        provenance = problem.vehicle.metadata["provenance"]
        assert provenance["point"] == point["index"] and provenance["status"] == "optimal"
        again = design_problem(problem)  # the same design space, explicit bounds
        assert np.allclose(again.space.lower, design.space.lower, rtol=1e-11)
        terms = objective_terms(again, again.space.baseline)  # its own values are the optimum
        for key, value in point["terms"].items():
            size = max(abs(value), document["nadir"][key] - document["ideal"][key])
            assert abs(terms[key] - value) <= FILE_ROUND_TRIP * size, key


def test_progress_lines_and_no_plots(repo_root, tmp_path, capsys):
    out = tmp_path / "front"
    data = tomllib.loads((repo_root / "problems" / "pareto-4cyl.toml").read_text("utf-8"))
    data["optimize"]["pareto"] = {"objectives": ["chassis_response", 3], "points": 2}
    data["optimize"]["starts"] = 1
    path = tmp_path / "two.toml"
    path.write_text(dumps_toml(data), encoding="utf-8")
    assert main(["pareto", str(path), "--out", str(out), "--no-plots"]) == 0
    captured = capsys.readouterr()
    assert "payoff 1/2: minimise chassis_response alone" in captured.err
    assert "chain 1/1: chain 1" in captured.err
    assert captured.out.startswith("Pareto front of chassis_response, load_travel")
    assert not (out / "front.png").exists() and (out / "front.csv").exists()
    assert "front.png" not in (out / "summary.md").read_text(encoding="utf-8")


@pytest.mark.parametrize("argv, words", [
    (["--points", "1"], "--points"),
    (["--points", "51"], "≤ 50"),
])
def test_bad_points_are_refused_in_one_line(repo_root, argv, words, capsys):
    status = main(["pareto", str(repo_root / "problems" / "pareto-4cyl.toml"), *argv])
    err = capsys.readouterr().err
    assert status == 2 and words in err and err.count("\n") == 1


def test_a_folder_mountopt_did_not_write_is_refused_before_the_sweep(repo_root, tmp_path,
                                                                      capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("keep me")
    status = main(["pareto", str(repo_root / "problems" / "pareto-4cyl.toml"), "--out",
                   str(out)])
    captured = capsys.readouterr()
    assert status == 2 and captured.err.count("\n") == 1 and "payoff" not in captured.err
    assert (out / "notes.txt").read_text() == "keep me"


def test_a_file_without_a_pareto_table_is_refused(repo_root, capsys):
    status = main(["pareto", str(repo_root / "problems" / "paper-4cyl-tra.toml")])
    err = capsys.readouterr().err
    assert status == 2 and "optimize.pareto" in err and err.count("\n") == 1


def test_a_term_without_a_verified_optimum_exits_1_and_writes_nothing(repo_root, tmp_path,
                                                                       capsys):
    data = tomllib.loads((repo_root / "problems" / "pareto-4cyl.toml").read_text("utf-8"))
    data["optimize"]["starts"] = 1
    data["optimize"]["max_iter"] = 30
    # No layout of this box has every grounded mode above 40 Hz (the rates are at most
    # 360 N/mm): every term's payoff row is infeasible.
    data["optimize"]["constraints"][0].update(min_hz=40.0, max_hz=60.0)
    data["optimize"]["pareto"] = {"objectives": [1, 3], "points": 2}
    path = tmp_path / "impossible.toml"
    path.write_text(dumps_toml(data), encoding="utf-8")
    out = tmp_path / "front"
    assert main(["pareto", str(path), "--out", str(out), "--quiet", "--executor", "serial"]) == 1
    captured = capsys.readouterr()
    assert captured.out.startswith("mountopt pareto: chassis_response minimised alone has no "
                                   "verified optimum (infeasible: ")
    assert not out.exists()


def test_a_robust_design_is_refused_before_the_sweep_and_writes_nothing(repo_root, tmp_path,
                                                                        capsys):
    # A Pareto sweep poses and verifies the nominal constraints only: a robust file's front
    # would call optima verified that no scenario of its tolerance box checked.
    data = tomllib.loads((repo_root / "problems" / "pareto-4cyl.toml").read_text("utf-8"))
    data["optimize"]["robust"] = "rates"
    data["tolerances"] = {"rate_percent": 10, "seed": 1}
    path, out = tmp_path / "robust-front.toml", tmp_path / "out"
    path.write_text(dumps_toml(data), encoding="utf-8")
    status = main(["pareto", str(path), "--out", str(out)])
    err = capsys.readouterr().err
    assert status == 2 and not out.exists()
    assert err.count("\n") == 1 and "Traceback" not in err
    assert (f"{path}: key 'optimize.robust': got 'rates'; no [optimize] robust with a Pareto "
            "front") in err
    # and the API refuses the design itself, whichever settings it is given
    from mountopt.design.pareto import ParetoSettings
    from mountopt.pareto import pareto_front

    with pytest.raises(ValueError, match=r"^pareto_front: no \[optimize\] robust"):
        pareto_front(design_problem(load_problem(path)), ParetoSettings((0, 1), 3))
