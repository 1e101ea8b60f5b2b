"""Outputs never destroy what they did not write, and names cannot escape the results folder."""

from __future__ import annotations

import json
import tomllib

import pytest

from mountopt import ProblemFileError, parse_problem
from mountopt.cli import main
from mountopt.io.atomic import RESULTS_MARKER, write_folder_atomic


def test_a_folder_mountopt_did_not_write_is_never_replaced(tmp_path, repo_root, capsys):
    victim = tmp_path / "victim"
    (victim / "sub").mkdir(parents=True)
    (victim / "notes.txt").write_text("precious")
    status = main(["solve", str(repo_root / "problems/paper-4cyl-tra.toml"), "--quiet",
                   "--out", str(victim)])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "mountopt did not write" in err[0]
    assert (victim / "notes.txt").read_text() == "precious" and (victim / "sub").is_dir()


def test_a_file_is_never_replaced_by_a_results_folder(tmp_path, repo_root, capsys):
    target = tmp_path / "afile"
    target.write_text("keep")
    assert main(["reproduce", "--quiet", "--out", str(target),
                 "--problems", str(repo_root / "problems")]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert target.read_text() == "keep"


def test_a_folder_mountopt_wrote_is_replaced_whole(tmp_path):
    out = tmp_path / "out"
    write_folder_atomic(out, {"a.txt": b"1", "b.txt": b"2"})
    assert (out / RESULTS_MARKER).is_file()
    write_folder_atomic(out, {"c.txt": b"3"})
    assert sorted(p.name for p in out.iterdir()) == sorted([RESULTS_MARKER, "c.txt"])


@pytest.mark.parametrize("name", ["../../escape", "a/b", ".hidden", "", "x\\y"])
def test_meta_name_must_be_a_plain_name(paper_tables_data, name):
    data = paper_tables_data("6cyl")
    data["meta"]["name"] = name
    with pytest.raises(ProblemFileError, match="key 'meta.name'.*plain name"):
        parse_problem(data, "f.toml")


def test_suspension_names_must_be_unique(repo_root):
    data = tomllib.loads((repo_root / "problems/paper-4cyl.toml").read_text("utf-8"))
    suspensions = data["chassis"]["suspensions"]
    suspensions[1]["name"] = suspensions[0]["name"]
    with pytest.raises(ProblemFileError, match=r"chassis.suspensions\[1\].name.*unique"):
        parse_problem(data, "f.toml")


def test_mode_names_must_differ(paper_tables_data):
    data = paper_tables_data("6cyl")
    data.setdefault("conventions", {})["mode_names"] = {"x": "bounce"}
    with pytest.raises(ProblemFileError, match="mode names must differ"):
        parse_problem(data, "f.toml")


def test_warm_start_report_with_a_non_number_is_one_line(tmp_path, repo_root, capsys):
    out = tmp_path / "first"
    problem = str(repo_root / "problems/paper-4cyl-tra.toml")
    assert main(["solve", problem, "--quiet", "--starts", "1", "--out", str(out)]) == 0
    report = json.loads((out / "report.json").read_text())
    report["variables"][0]["optimum"] = None
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(report))
    capsys.readouterr()
    assert main(["solve", problem, "--quiet", "--warm-start", str(bad),
                 "--out", str(tmp_path / "second")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.json" in err[0] and "optimum" in err[0]


# --- input checks found by review: each bad value is one clear error, never a solver crash ----
def _with_optimize(repo_root, constraint):
    data = tomllib.loads((repo_root / "problems/paper-4cyl-tra.toml").read_text("utf-8"))
    data.pop("chassis")
    data["optimize"]["constraints"] = [constraint]
    return data


def test_coupled_mode_separation_needs_a_chassis(repo_root):
    from mountopt.design import design_problem

    data = _with_optimize(repo_root, {"kind": "mode_separation", "system": "coupled",
                                      "min_hz": 0.5})
    with pytest.raises(ProblemFileError, match="optimize.constraints.0..system.*needs a .chassis"):
        design_problem(parse_problem(data, "f.toml"))


@pytest.mark.parametrize("kind", ["static_deflection", "mount_deflection"])
def test_zero_deflection_limit_is_refused(repo_root, kind):
    from mountopt.design import design_problem

    data = _with_optimize(repo_root, {"kind": kind, "load": "weight", "max_mm": [0.0, 5.0, 5.0]})
    with pytest.raises(ProblemFileError, match="max_mm.*expected limits > 0"):
        design_problem(parse_problem(data, "f.toml"))


@pytest.mark.parametrize("parameter", [
    {"field": "chassis.mass", "bounds_kg": [-1000.0, 10.0]},
    {"field": "chassis.inertia", "components": ["xx"], "bounds_kg_m2": [0.0, 900.0]},
    {"field": "suspensions[FL].stiffness", "components": ["z"], "bounds_N_per_mm": [-5.0, 30.0]},
])
def test_identify_bounds_must_stay_physical(parameter):
    from identify_helpers import identify_data

    from mountopt.identify import settings_of

    data = identify_data(free=[parameter])
    with pytest.raises(ProblemFileError, match="bounds must keep"):
        settings_of(parse_problem(data, "f.toml"))
