"""``mountopt loads FILE`` and ``mountopt.analyze_loads``: the table in every format, errors."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

import mountopt
from mountopt.cli import main
from mountopt.units import MM

SHIPPED = "loads-4cyl-tra.toml"


@pytest.fixture(scope="module")
def shipped_path(repo_root):
    return repo_root / "problems" / SHIPPED


def _run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def test_the_api_solves_every_case_and_the_modes_at_curb(shipped_path):
    loads = mountopt.analyze_loads(mountopt.load_problem(shipped_path))
    assert loads.ok and loads.modes_at == "curb"
    assert [eq.case.name for eq in loads.equilibria][:2] == ["curb", "bump_3g"]
    rows = loads.table_rows()
    assert len(rows) == 8 * 3 * 3  # cases × mounts × axes
    first = loads.equilibrium("full_load_first")
    row = next(r for r in rows if (r["case"], r["mount"], r["axis"]) ==
               ("full_load_first", "LTR", "u"))
    assert row["deflection_mm"] == pytest.approx(first.mount("LTR").deflection[0] / MM, rel=1e-15)
    assert row["force_N"] == pytest.approx(first.mount("LTR").force[0], rel=1e-15)
    # The modal part is the analysis at curb, the same as mountopt.analyze.
    np.testing.assert_array_equal(
        loads.modal.grounded.frequencies_hz,
        mountopt.analyze(mountopt.load_problem(shipped_path)).grounded.frequencies_hz)


def test_the_terminal_table_names_every_case_and_the_exceeded_limits(capsys, shipped_path):
    status, out, _ = _run(capsys, "loads", str(shipped_path))
    assert status == 0
    for case in ("curb", "bump_3g", "full_load_first", "full_load_reverse", "pothole_rh"):
        assert f"load case '{case}'" in out
    # The RHM shears past its 8 mm travel in first gear: stated, with the amount.
    assert "LIMITS EXCEEDED: RHM u travel by 0.57 mm" in out
    assert "Grounded modes at the equilibrium of 'curb'" in out


def test_json_csv_and_markdown_hold_the_same_numbers(capsys, shipped_path, tmp_path):
    paths = {k: tmp_path / f"loads.{k}" for k in ("json", "csv", "md")}
    status, _, _ = _run(capsys, "loads", str(shipped_path), "--cases", "curb,full_load_first",
                        "--json", str(paths["json"]), "--csv", str(paths["csv"]),
                        "--markdown", str(paths["md"]))
    assert status == 0
    document = json.loads(paths["json"].read_text(encoding="utf-8"))
    assert document["schema"] == "mountopt.loads/1"
    assert [c["case"] for c in document["cases"]] == ["curb", "full_load_first"]
    table = list(csv.DictReader(io.StringIO(paths["csv"].read_text(encoding="utf-8"))))
    assert len(table) == len(document["rows"]) == 2 * 9
    for row, entry in zip(table, document["rows"]):
        assert row["mount"] == entry["mount"] and row["axis"] == entry["axis"]
        assert float(row["deflection_mm"]) == pytest.approx(entry["deflection_mm"], rel=1e-9)
        if entry["travel_margin_mm"] is None:  # inf: no limit, null in JSON, empty in CSV
            assert row["travel_margin_mm"] == ""
    markdown = paths["md"].read_text(encoding="utf-8")
    assert "| `full_load_first` | 6 |" in markdown
    assert "RHM u travel by 0.57 mm" in markdown


def test_json_on_stdout_is_only_json(capsys, shipped_path):
    status, out, err = _run(capsys, "loads", str(shipped_path), "--json", "-")
    assert status == 0
    assert json.loads(out)["modes_at"] == "curb"
    assert "load case 'curb'" in err


def test_out_writes_a_folder_with_a_figure_per_mount(capsys, shipped_path, tmp_path):
    out_dir = tmp_path / "loads"
    status, out, _ = _run(capsys, "loads", str(shipped_path), "--out", str(out_dir))
    assert status == 0
    names = sorted(p.name for p in out_dir.iterdir())
    assert names == [".mountopt-results", "loads-LHM.png", "loads-LTR.png", "loads-RHM.png",
                     "loads.csv", "loads.json", "loads.md"]
    assert (out_dir / "loads-RHM.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_out_never_replaces_a_folder_mountopt_did_not_write(capsys, shipped_path, tmp_path):
    (tmp_path / "mine.txt").write_text("keep", encoding="utf-8")
    status, _, err = _run(capsys, "loads", str(shipped_path), "--out", str(tmp_path))
    assert status == 2 and "mountopt did not write" in err
    assert (tmp_path / "mine.txt").read_text(encoding="utf-8") == "keep"


def test_modes_at_another_case(capsys, shipped_path):
    status, out, _ = _run(capsys, "loads", str(shipped_path), "--cases", "curb",
                          "--modes-at", "full_load_first")
    assert status == 0
    assert "Grounded modes at the equilibrium of 'full_load_first'" in out


@pytest.mark.parametrize("argv, words", [
    (["--cases", "curb,nope"], "key '--cases': got 'nope'; expected load case names"),
    (["--modes-at", "nope"], "key '--modes-at': got 'nope'; expected a load case name"),
])
def test_bad_case_names_are_one_line(capsys, shipped_path, argv, words):
    status, out, err = _run(capsys, "loads", str(shipped_path), *argv)
    assert status == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and words in err


def test_a_bad_curve_is_exit_2_and_one_line(capsys, shipped_path, tmp_path):
    text = shipped_path.read_text(encoding="utf-8").replace(
        "force_N = [-6000.0, -2300.0, -800.0, -300.0, 0.0, 300.0, 800.0, 2300.0, 6000.0]",
        "force_N = [-6000.0, -2300.0, -800.0, -300.0, 0.0, 300.0, 200.0, 2300.0, 6000.0]", 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text, encoding="utf-8")
    status, out, err = _run(capsys, "loads", str(bad))
    assert status == 2 and out == ""
    assert len(err.strip().splitlines()) == 1
    assert "key 'mounts[0].curves.u.force_N'" in err and "mount 'RHM', axis u: point 6" in err


def test_a_case_beyond_the_curves_exits_1_and_says_why(capsys, shipped_path, tmp_path):
    text = shipped_path.read_text(encoding="utf-8") + (
        '\n[[load_cases]]\nname = "crash"\nacceleration_g = [-12.0, 0.0, 0.0]\n')
    path = tmp_path / "crash.toml"
    path.write_text(text, encoding="utf-8")
    status, out, err = _run(capsys, "loads", str(path), "--cases", "crash")
    assert status == 1
    assert "FAILED: load beyond the curve of mount" in out
    assert "load case 'crash' failed: load beyond the curve" in err


@pytest.mark.parametrize("entry, words", [
    ('preset = "bump_4g"', "did you mean 'bump_3g'"),
    ('preset = "curb"\nacceleration_g = [0.0, 0.0, 1.0]', "a preset case takes only name"),
    ('name = "x"\ndrive_torque_N_m = 10.0\ngear_ratio = 3.0', "not both"),
    ('name = "x"\nengine_torque_N_m = 10.0', "needs engine_torque_N_m, gear_ratio"),
    ('name = "x"\nacceleration_g = [0.0, 1.0]', "key 'load_cases[0].acceleration_g'"),
    ('name = "x"\ngravity = "yes"', "expected true or false"),
    ('description = "no name"', "a load case needs a name"),
])
def test_bad_load_cases_are_one_line(capsys, paper_problem_path, tmp_path, entry, words):
    path = tmp_path / "case.toml"
    path.write_text(paper_problem_path("4cyl").read_text(encoding="utf-8")
                    + f"\n[[load_cases]]\n{entry}\n", encoding="utf-8")
    status, _, err = _run(capsys, "loads", str(path))
    assert status == 2 and len(err.strip().splitlines()) == 1 and words in err, err


def test_full_load_presets_need_a_drivetrain(capsys, paper_problem_path, tmp_path):
    path = tmp_path / "case.toml"
    path.write_text(paper_problem_path("4cyl").read_text(encoding="utf-8")
                    + '\n[[load_cases]]\npreset = "full_load_first"\n', encoding="utf-8")
    status, _, err = _run(capsys, "loads", str(path))
    assert status == 2 and "this preset needs [loads.drivetrain]" in err


def test_a_linear_file_runs_the_presets_it_has_data_for(capsys, paper_problem_path):
    status, out, _ = _run(capsys, "loads", str(paper_problem_path("6cyl")))
    assert status == 0
    assert "load case 'cornering_minus_y_1g'" in out and "full_load_first" not in out


def test_analyze_reports_the_operating_point(capsys, shipped_path):
    status, out, _ = _run(capsys, "analyze", str(shipped_path), "--json", "-")
    assert status == 0 and json.loads(out)["operating_point"] == "curb"
    status, out, _ = _run(capsys, "analyze", str(shipped_path))
    assert "dynamic rates at the equilibrium of load case 'curb'" in out


def test_a_problem_with_curves_round_trips_through_the_writer(shipped_path):
    import tomllib

    from mountopt.io.toml_writer import dumps_problem

    problem = mountopt.load_problem(shipped_path)
    again = mountopt.parse_problem(tomllib.loads(dumps_problem(problem.vehicle, problem.sections)))
    # Every number of the shipped file has fewer than 12 significant digits: bit-identical.
    assert mountopt.analyze_loads(again).to_dict()["rows"] == \
        mountopt.analyze_loads(problem).to_dict()["rows"]
    for a, b in zip(problem.vehicle.mounts, again.vehicle.mounts):
        for la, lb in zip(a.characteristic.axes, b.characteristic.axes):
            assert la.is_linear == lb.is_linear
            assert la.dynamic_to_static == lb.dynamic_to_static
        np.testing.assert_array_equal(a.characteristic.travel_limit, b.characteristic.travel_limit)


def test_a_linear_axis_follows_the_mounts_stiffness(shipped_path):
    """The optimiser's rate variables change Mount.stiffness; a linear axis must follow it."""
    import dataclasses

    from mountopt.loads.cases import preset_case
    from mountopt.loads.equilibrium import solve_case

    v = mountopt.load_problem(shipped_path).vehicle
    ltr = v.mount("LTR")
    stiffer = v.replace_mount("LTR", stiffness=np.array([ltr.stiffness[0], 50e3, 50e3]))
    lateral = solve_case(stiffer, preset_case("cornering_plus_y_1g")).mount("LTR")
    # The file's rate is dynamic: static = 50 N/mm / dynamic_to_static (1.2 for the LTR).
    assert lateral.force[1] == pytest.approx(50e3 / 1.2 * lateral.deflection[1], rel=1e-14)
    assert lateral.dynamic_rate[1] == 50e3
    assert dataclasses.replace(ltr).characteristic.axes[1].dynamic_rate == 0.0


def test_the_documented_mount_and_case_examples_are_valid(repo_root, paper_problem_path):
    """The toml blocks of docs/loads.md and the mount example of docs/problem-format.md."""
    import re
    import tomllib

    fence = re.compile(r"```(\w+)\n(.*?)```", re.S)
    base = tomllib.loads(paper_problem_path("4cyl").read_text(encoding="utf-8"))
    loads_md = (repo_root / "docs" / "loads.md").read_text(encoding="utf-8")
    blocks = [body for lang, body in fence.findall(loads_md) if lang == "toml"]
    mount = tomllib.loads(blocks[0])["mounts"][0]
    problem_md = (repo_root / "docs" / "problem-format.md").read_text(encoding="utf-8")
    format_mount = tomllib.loads(next(body for lang, body in fence.findall(problem_md)
                                      if lang == "text" and "[mounts.curves.u]" in body))
    cases = tomllib.loads(blocks[2])
    for extra in (mount, format_mount["mounts"][0]):
        data = {**base, "mounts": base["mounts"][:2] + [extra], **cases}
        loads = mountopt.analyze_loads(mountopt.parse_problem(data, source="docs"))
        assert [eq.case.name for eq in loads.equilibria] == ["curb", "bump_3g", "pothole_rh"]


def test_a_scaled_curve_is_written_scaled(shipped_path):
    import tomllib

    from mountopt.io.toml_writer import dumps_problem

    problem = mountopt.load_problem(shipped_path)
    rhm = problem.vehicle.mount("RHM")
    harder = problem.vehicle.replace_mount("RHM", stiffness=rhm.stiffness * [1.0, 1.0, 1.25])
    again = mountopt.parse_problem(tomllib.loads(dumps_problem(harder, problem.sections)))
    # The written curve carries the scale: the same forces, and the rate at rest is the mount's.
    np.testing.assert_allclose(again.vehicle.mount("RHM").characteristic.axes[2].force,
                               1.25 * rhm.characteristic.axes[2].force, rtol=1e-11)
    np.testing.assert_allclose(again.vehicle.mount("RHM").stiffness, harder.mount("RHM").stiffness,
                               rtol=1e-11)


def test_identify_refuses_rate_curves_by_name(shipped_path, tmp_path):
    from mountopt.identify.settings import read_settings

    problem = mountopt.load_problem(shipped_path)
    section = {"parameters": [{"field": "powerplant.mass", "bounds_kg": [100.0, 200.0]}],
               "targets": [{"system": "grounded", "frequencies_hz": [5.0]}]}
    with pytest.raises(mountopt.ProblemFileError, match="rate curves on mounts"):
        read_settings(section, problem.vehicle, problem.reader())


def test_every_key_of_the_loads_document_is_documented(repo_root, shipped_path):
    document = mountopt.analyze_loads(mountopt.load_problem(shipped_path)).to_dict()
    text = (repo_root / "docs" / "loads.md").read_text(encoding="utf-8")
    for keys in (document, document["cases"][0], document["rows"][0], document["modal"]):
        for key in keys:
            assert f"`{key}`" in text, key


def test_no_plots_writes_the_tables_only(shipped_path, tmp_path):
    from mountopt.cli import main

    out = tmp_path / "loads"
    assert main(["loads", str(shipped_path), "--out", str(out), "--no-plots"]) == 0
    assert sorted(p.name for p in out.iterdir()) == [".mountopt-results", "loads.csv",
                                                      "loads.json", "loads.md"]


def test_an_unwritable_output_is_refused_before_the_work(shipped_path, tmp_path, capsys):
    from mountopt.cli import main

    assert main(["loads", str(shipped_path), "--csv", str(tmp_path)]) == 2
    captured = capsys.readouterr()
    assert captured.out == ""  # nothing was computed
    assert captured.err.strip() == (f"mountopt loads: error: {tmp_path}: --csv: Is a directory; "
                                    "--csv takes the path of a file in a folder that can be "
                                    "written")
