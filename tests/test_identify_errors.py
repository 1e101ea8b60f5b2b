"""Failure paths of model updating: bad [identify] sections and unreachable targets (issue 4)."""

import json
import tomllib

import pytest

import mountopt
from identify_helpers import identify_data
from mountopt.cli import main
from mountopt.errors import ProblemFileError
from mountopt.identify import identify, settings_of
from mountopt.identify.nlp import map_status
from mountopt.nlp.status import IPOPT_STATUS


def _settings_error(data) -> str:
    with pytest.raises(ProblemFileError) as info:
        settings_of(mountopt.parse_problem(data))
    return str(info.value)


def test_misspelt_key_names_file_key_and_close_match():
    data = identify_data()
    data["identify"]["paramters"] = data["identify"].pop("parameters")
    message = _settings_error(data)
    assert "key 'identify.paramters'" in message
    assert "did you mean 'parameters'?" in message


def test_bounds_key_must_carry_the_fields_unit():
    data = identify_data()
    data["identify"]["parameters"][0] = {"field": "chassis.mass", "bounds_mm": [700, 1600]}
    message = _settings_error(data)
    assert "identify.parameters[0].bounds_mm" in message
    assert "bounds_kg" in message


@pytest.mark.parametrize("entry, key, allowed", [
    ({"field": "chassis.wheelbase", "bounds_kg": [1, 2]}, "identify.parameters[0].field",
     "Valid forms are"),
    ({"field": "suspensions[XX].stiffness", "bounds_N_per_mm": [1, 2]},
     "identify.parameters[0].field", "no suspension named 'XX'"),
    ({"field": "chassis.mass", "bounds_kg": [1600, 700]}, "identify.parameters[0].bounds_kg",
     "lower < upper"),
    ({"field": "chassis.cg", "components": ["w"], "bounds_mm": [0, 1]},
     "identify.parameters[0].components", "expected one of ['x', 'y', 'z']"),
    ({"field": "chassis.inertia", "components": ["xx", "yy"], "bounds_kg_m2": [[1, 2]]},
     "identify.parameters[0].bounds_kg_m2", "one [lower, upper] per component (2)"),
    ({"fields": ["suspensions[FL].stiffness", "chassis.mass"], "bounds_N_per_mm": [1, 2]},
     "identify.parameters[0].fields", "must all be of one kind"),
])
def test_bad_parameter_entries(entry, key, allowed):
    data = identify_data()
    data["identify"]["parameters"] = [entry]
    message = _settings_error(data)
    assert f"key '{key}'" in message
    assert allowed in message


def test_a_component_cannot_be_freed_twice():
    data = identify_data()
    data["identify"]["parameters"].append({"field": "chassis.mass", "bounds_kg": [800, 900]})
    assert "already set by parameter 'chassis.mass'" in _settings_error(data)


@pytest.mark.parametrize("change, key, allowed", [
    ({"system": "blocked"}, "identify.targets[0].system", "did you mean 'blocked_chassis'?"),
    ({"frequencies_hz": [5.0, 4.0]}, "identify.targets[0].frequencies_hz", "ascending"),
    ({"frequencies_hz": [1.0] * 7}, "identify.targets[0].frequencies_hz", "1 to 6"),
    ({"frequencies_hz": [3.0, 4.0], "weights": [1.0]}, "identify.targets[0].weights",
     "list of 2 numbers"),
    ({"frequencies_hz": [3.0, 4.0], "modes": [2, 1]}, "identify.targets[0].modes",
     "strictly increasing"),
])
def test_bad_target_entries(change, key, allowed):
    data = identify_data()
    data["identify"]["targets"][0] |= change
    message = _settings_error(data)
    assert f"key '{key}'" in message
    assert allowed in message


def test_chassis_targets_need_a_chassis():
    data = identify_data(free=[{"field": "mounts[1].stiffness", "components": ["u"],
                                "bounds_N_per_mm": [100, 300]}])
    del data["chassis"]
    assert "needs a [chassis]" in _settings_error(data)


def test_missing_identify_section_is_one_clear_line():
    data = identify_data()
    del data["identify"]
    message = _settings_error(data)
    # Issue 10 §5: it said "got None".
    assert message == ("<dict>: key 'identify': got nothing (the key is missing); an "
                       "[identify] section is required by mountopt identify (the unknowns and "
                       "the target frequencies, see docs/identify.md)")


def test_cli_missing_identify_section_names_the_file(write_problem, capsys):
    data = identify_data()
    del data["identify"]
    path = write_problem(data, "no-identify.toml")
    assert main(["identify", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and str(path) in err and "None" not in err


@pytest.mark.parametrize("key, value, allowed", [
    ("frequency_accuracy_percent", 0.0, "expected a number > 0.0"),
    ("frequency_accuracy_percent", "half", "expected a number"),
    ("determined_percent", 150.0, "expected a number ≤ 100.0"),
])
def test_bad_accuracy_settings(key, value, allowed):
    data = identify_data()
    data["identify"][key] = value
    message = _settings_error(data)
    assert f"key 'identify.{key}'" in message and allowed in message


def test_iteration_limit_is_named_as_such(write_problem, capsys):
    # Issue 10 §5: hitting max_iter used to say "targets not reached within the bounds".
    data = identify_data(starts=1, max_iter=1)
    result = identify(mountopt.parse_problem(data))
    assert not result.success
    assert result.best.start.return_status == "Maximum_Iterations_Exceeded"
    message = result.failure_message()
    assert message.startswith("IPOPT reached the iteration limit (identify.max_iter = 1 per run)")
    assert "raise identify.max_iter" in message and "within the bounds" not in message
    assert main(["identify", str(write_problem(data, "short.toml"))]) == 2
    lines = [x for x in capsys.readouterr().err.splitlines() if x.startswith("mountopt identify:")]
    assert lines == [f"mountopt identify: error: {message}"]


def test_unknown_ipopt_status_is_a_failure():
    assert map_status("Solve_Succeeded") == "converged"
    assert map_status("Solved_To_Acceptable_Level") == "converged"
    assert map_status("Maximum_Iterations_Exceeded") == "failed"
    assert map_status("Search_Direction_Becomes_Too_Small") == "failed"
    assert map_status("Infeasible_Problem_Detected") == "infeasible"
    assert map_status("Some_New_Status") == "failed"
    # One table for every IPOPT call: identification only renames its successes.
    assert {map_status(s) for s in IPOPT_STATUS} == {"converged", "infeasible", "failed"}


def _unreachable():
    """Targets 3× the vehicle's: no chassis within the bounds reaches them."""
    data = identify_data()
    for target in data["identify"]["targets"]:
        target["frequencies_hz"] = [3.0 * f for f in target["frequencies_hz"]]
    return data


def test_unreachable_targets_give_a_report_not_an_exception():
    result = identify(mountopt.parse_problem(_unreachable()))
    assert not result.success
    message = result.failure_message()
    assert message.startswith("targets not reached within the bounds")
    assert f"{result.best.max_error_percent:.3g} %" in message
    # The best point is still reported, from the NumPy analysis (largest error ≫ 1 %).
    assert result.best.max_error_percent > 10.0
    assert result.vehicle is not None


def test_cli_unreachable_is_one_line_exit_2(tmp_path, write_problem, capsys):
    path = write_problem(_unreachable(), "unreachable.toml")
    out, report = tmp_path / "out.toml", tmp_path / "report.json"
    status = main(["identify", str(path), "--out", str(out), "--report", str(report)])
    captured = capsys.readouterr()
    assert status == 2
    error_lines = [line for line in captured.err.splitlines()
                   if line.startswith("mountopt identify: error")]
    assert len(error_lines) == 1
    assert "targets not reached within the bounds" in error_lines[0]
    assert "Traceback" not in captured.err
    assert not out.exists()  # nothing identified, nothing written as a vehicle
    document = json.loads(report.read_text(encoding="utf-8"))
    assert document["success"] is False
    assert document["max_abs_error_percent"] > 10.0
    assert (tmp_path / "report.txt").read_text(encoding="utf-8").count("NOT accepted") == 1


def test_cli_bad_key_is_one_line_exit_2(write_problem, capsys):
    data = identify_data()
    data["identify"]["starts_count"] = 3
    status = main(["identify", str(write_problem(data))])
    err = capsys.readouterr().err
    assert status == 2
    assert err.count("\n") == 1 and "identify.starts_count" in err


def test_cli_success_writes_an_analysable_file_with_provenance(tmp_path, write_problem, capsys):
    path = write_problem(identify_data(), "synthetic.toml")
    out = tmp_path / "identified.toml"
    assert main(["identify", str(path), "--out", str(out), "--starts", "1", "--seed", "5"]) == 0
    captured = capsys.readouterr()
    assert "start 1/1 (keep): IPOPT" in captured.err  # progress per start and strategy
    data = tomllib.loads(out.read_text(encoding="utf-8"))
    assert "identify" not in data
    provenance = data["meta"]["provenance"]
    assert provenance["command"].startswith("mountopt identify")
    assert provenance["seed"] == 5 and provenance["starts"] == 1
    assert provenance["max_abs_error_percent"] < 1e-3  # exact targets, IPOPT tol 1e-10
    assert "identified by mountopt identify" in data["meta"]["notes"].lower()
    assert main(["analyze", str(out)]) == 0
