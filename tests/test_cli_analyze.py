"""``mountopt analyze FILE [--json PATH|-]``: the report, the JSON document and the error paths.

The JSON keys are a stable interface documented in ``docs/json-output.md``; the test of the
key set below parses that page, so code and documentation cannot drift apart.
"""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys

import numpy as np
import pytest

from mountopt import analyze, load_problem
from mountopt.cli import main

CHASSIS = """
[chassis]
mass_kg = 1200.0
cg_mm = [500.0, 0.0, -100.0]
inertia_kg_m2 = { xx = 500.0, yy = 1800.0, zz = 2000.0 }

[[chassis.suspensions]]
position_mm = [1400.0, 750.0, -300.0]
stiffness_N_per_mm = [30.0, 30.0, 25.0]

[[chassis.suspensions]]
position_mm = [1400.0, -750.0, -300.0]
stiffness_N_per_mm = [30.0, 30.0, 25.0]

[[chassis.suspensions]]
position_mm = [-1100.0, 750.0, -300.0]
stiffness_N_per_mm = [30.0, 30.0, 25.0]

[[chassis.suspensions]]
position_mm = [-1100.0, -750.0, -300.0]
stiffness_N_per_mm = [30.0, 30.0, 25.0]
"""


@pytest.fixture
def six(paper_tables_data, write_problem):
    """The paper's 6-cylinder powerplant on its mounts only (Tables 1–2, no chassis)."""
    return write_problem(paper_tables_data("6cyl"), "paper-6cyl.toml")


@pytest.fixture
def with_chassis(six, tmp_path):
    path = tmp_path / "six-chassis.toml"
    path.write_text(six.read_text(encoding="utf-8") + CHASSIS, encoding="utf-8")
    return path


@pytest.fixture
def bad_file(paper_tables_data, write_problem):
    """The 6-cylinder file with a negative powerplant mass."""
    data = paper_tables_data("6cyl")
    data["powerplant"]["mass_kg"] = -1.0
    return write_problem(data, "bad.toml")


def _run(capsys, *argv):
    status = main(list(argv))
    out, err = capsys.readouterr()
    return status, out, err


def _one_error_line(err: str) -> str:
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


# --- the terminal report ------------------------------------------------------------------

def test_report_has_frequencies_labels_energy_and_tra(capsys, six):
    status, out, err = _run(capsys, "analyze", str(six))
    assert status == 0 and err == ""
    assert out.startswith("mountopt analysis of 'paper-6cyl'\n")
    assert ("conventions: Euler ZYZ, products of inertia 'integral', "
            "torque axis [0.0, 1.0, 0.0]") in out
    assert "Grounded powerplant (chassis held fixed, 6 dof)" in out
    assert "Blocked chassis" not in out and "Coupled" not in out  # no chassis in this file
    # One row per mode: number, frequency [Hz], dominant energy [%], label (Table 3, 6-cyl).
    assert re.search(r"^\s+1\s+4\.530\s+82\.1\s+longitudinal$", out, re.M)
    assert re.search(r"^\s+6\s+12\.837\s+98\.3\s+pitch about X$", out, re.M)
    assert "Kinetic-energy distribution [%] (rows: dofs, columns: modes)" in out
    assert re.search(r"^\s+powerplant u_x\s+82\.1\s+0\.0\s+6\.4", out, re.M)
    assert "Torque roll axis (eqs. 26-27)" in out
    assert "direction (rotation part): θ_x=-0.059, θ_y=+0.987, θ_z=+0.147" in out
    assert "decoupling residual: 3.387e-01" in out
    assert "TRA mode: #4 at 9.088 Hz, 52.5 % of its energy along the TRA" in out


def test_report_with_a_chassis_has_the_three_systems(capsys, with_chassis):
    status, out, _ = _run(capsys, "analyze", str(with_chassis))
    assert status == 0
    for title in ("Grounded powerplant (chassis held fixed, 6 dof)",
                  "Blocked chassis (powerplant held fixed, 6 dof)",
                  "Coupled powerplant + chassis (12 dof)"):
        assert title in out
    assert re.search(r"^\s+12\s+\d+\.\d{3}\s+\d+\.\d\s+(powerplant|chassis) ", out, re.M)


# --- the JSON document --------------------------------------------------------------------

def test_json_to_a_file(capsys, six, tmp_path):
    target = tmp_path / "out" / "six.json"
    status, out, _ = _run(capsys, "analyze", str(six), "--json", str(target))
    assert status == 0
    assert out.endswith(f"wrote {target}\n") and "Torque roll axis" in out
    document = json.loads(target.read_text(encoding="utf-8"))
    expected = analyze(load_problem(six))
    assert document["schema"] == "mountopt.analysis/1"
    assert document["problem"] == "paper-6cyl"
    grounded = document["systems"]["grounded"]
    # Written with 10 significant digits.
    np.testing.assert_allclose(grounded["frequencies_hz"], expected.grounded.frequencies_hz,
                               rtol=1e-9)
    assert grounded["labels"] == list(expected.grounded.labels)
    assert np.array(grounded["energy_percent"]).shape == (6, 6)
    # Energy entries carry 8 significant digits in the JSON: column sums hold to ~1e-8 relative.
    np.testing.assert_allclose(np.sum(grounded["energy_percent"], axis=0), 100.0, rtol=1e-7)
    # The residual is written at full precision (a JSON float round-trips exactly).
    assert document["tra"]["residual"] == pytest.approx(expected.tra.residual, rel=1e-12)
    assert document["tra"]["mode_index"] == 3
    assert list(document["systems"]) == ["grounded"]  # absent systems are omitted


def test_json_to_stdout_is_only_json(capsys, with_chassis):
    status, out, err = _run(capsys, "analyze", str(with_chassis), "--json", "-")
    assert status == 0 and err == ""
    document = json.loads(out)  # nothing else on stdout
    assert list(document["systems"]) == ["grounded", "blocked_chassis", "coupled"]
    for name, size in (("grounded", 6), ("blocked_chassis", 6), ("coupled", 12)):
        system = document["systems"][name]
        assert len(system["frequencies_hz"]) == size
        assert system["frequencies_hz"] == sorted(system["frequencies_hz"])  # ascending
        assert np.array(system["energy_percent"]).shape == (size, size)
    assert document["systems"]["coupled"]["dofs"][6] == "chassis u_x"


def _key_paths(value, prefix="") -> set:
    """Every key path of a JSON document; system names become ``<system>``."""
    paths = set()
    if isinstance(value, dict):
        for key, item in value.items():
            name = "<system>" if prefix == "systems" else key
            path = f"{prefix}.{name}" if prefix else name
            paths.add(path)
            if path not in ("conventions.mode_names", "conventions.chassis_mode_names"):  # dof keys
                paths |= _key_paths(item, path)
    return paths


def _documented_paths(repo_root) -> set:
    text = (repo_root / "docs" / "json-output.md").read_text(encoding="utf-8")
    return set(re.findall(r"^\| `([^`]+)` \|", text, re.M))


def test_json_keys_are_stable_and_documented(capsys, with_chassis, repo_root):
    _, out, _ = _run(capsys, "analyze", str(with_chassis), "--json", "-")
    found = _key_paths(json.loads(out))
    # operating_point is written only for mounts with rate curves (tests/test_loads_cli.py).
    assert found == _documented_paths(repo_root) - {"operating_point"}
    # The stable top level, verbatim: adding is allowed, renaming or removing is not.
    assert {"schema", "mountopt_version", "problem", "conventions", "systems", "tra",
            "systems.<system>.frequencies_hz", "systems.<system>.labels",
            "systems.<system>.energy_percent", "tra.direction", "tra.residual",
            "tra.rayleigh_frequency_hz"} <= found


def test_json_is_strict(capsys, six):
    """No NaN or Infinity tokens: standard parsers must read it."""
    _, out, _ = _run(capsys, "analyze", str(six), "--json", "-")
    json.loads(out, parse_constant=lambda token: pytest.fail(f"non-standard token {token}"))


# --- errors: one line, exit 2, never a traceback -------------------------------------------

@pytest.mark.parametrize("kind", ["invalid", "missing", "syntax"])
def test_bad_files_exit_2_with_one_line(kind, capsys, bad_file, tmp_path):
    path = {"invalid": bad_file, "missing": tmp_path / "nowhere.toml",
            "syntax": tmp_path / "syntax.toml"}[kind]
    if kind == "syntax":
        path.write_text("[powerplant\n", encoding="utf-8")
    status, out, err = _run(capsys, "analyze", str(path))
    assert status == 2 and out == ""
    line = _one_error_line(err)
    assert line.startswith(f"mountopt analyze: error: {path}: key ")
    expected = {"invalid": "'powerplant.mass_kg': got -1.0; expected a number ≥ 0.001",
                "missing": "'<file>'", "syntax": "a valid TOML file"}[kind]
    assert expected in line


def test_bad_file_in_a_real_process_has_no_traceback(bad_file, repo_root):
    run = subprocess.run([sys.executable, "-m", "mountopt", "analyze", str(bad_file)],
                         capture_output=True, text=True, cwd=repo_root, timeout=120)
    assert run.returncode == 2 and run.stdout == ""
    line = _one_error_line(run.stderr)
    assert line == (f"mountopt analyze: error: {bad_file}: key 'powerplant.mass_kg': "
                    "got -1.0; expected a number ≥ 0.001")


def test_usage_errors_exit_2_with_one_line(capsys):
    with pytest.raises(SystemExit) as info:
        main(["analyze"])
    assert info.value.code == 2
    line = _one_error_line(capsys.readouterr().err)
    assert line == ("mountopt analyze: error: the following arguments are required: file "
                    "(see 'mountopt analyze --help')")
    with pytest.raises(SystemExit) as info:
        main(["analyse", "x.toml"])
    assert info.value.code == 2
    assert "invalid choice: 'analyse'" in _one_error_line(capsys.readouterr().err)


def test_unwritable_output_is_one_line(capsys, six, tmp_path):
    status, _, err = _run(capsys, "analyze", str(six), "--json", str(tmp_path))
    assert status == 2
    assert _one_error_line(err) == (f"mountopt analyze: error: {tmp_path}: --json: Is a "
                                    "directory; --json takes the path of a file in a folder "
                                    "that can be written")


# --- atomic writes ------------------------------------------------------------------------

def test_existing_output_is_untouched_when_the_problem_is_bad(capsys, bad_file, tmp_path):
    target = tmp_path / "result.json"
    target.write_text("previous result\n", encoding="utf-8")
    status, _, _ = _run(capsys, "analyze", str(bad_file), "--json", str(target))
    assert status == 2
    assert target.read_text(encoding="utf-8") == "previous result\n"


def test_existing_output_is_untouched_when_the_write_fails(capsys, six, tmp_path, monkeypatch):
    (tmp_path / "out").mkdir()
    target = tmp_path / "out" / "result.json"
    target.write_text("previous result\n", encoding="utf-8")

    def failing_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(os, "replace", failing_replace)
    status, _, err = _run(capsys, "analyze", str(six), "--json", str(target))
    assert status == 2
    assert _one_error_line(err) == f"mountopt analyze: error: {target}: No space left on device"
    assert target.read_text(encoding="utf-8") == "previous result\n"
    assert [p.name for p in target.parent.iterdir()] == ["result.json"]  # no temporary left
