"""``[analysis]`` and ``[excitation]``: values, defaults, overrides and every error message."""

from __future__ import annotations

import numpy as np
import pytest

from mountopt.coupling import read_excitation, read_settings
from mountopt.coupling.settings import DEFAULTS
from mountopt.errors import ProblemFileError
from mountopt.io.problem_file import load_problem
from mountopt.io.toml_writer import problem_document
from test_coupling_vehicles import passenger_car


@pytest.fixture
def problem_with(write_problem):
    """``problem_with(sections)`` → the passenger car with these extension sections, loaded."""

    def make(sections: dict):
        path = write_problem(problem_document(passenger_car("mixed"), sections))
        return load_problem(path), str(path)

    return make


def test_defaults_without_sections(problem_with):
    problem, _ = problem_with({})
    settings = read_settings(problem)
    assert settings.to_dict() == DEFAULTS
    f = settings.frequencies_hz()
    assert f.size == 500 and f[0] == 1.0 and f[-1] == 50.0
    excitation = read_excitation(problem)
    assert "unit torque" in excitation.description and excitation.frequency_hz is None
    np.testing.assert_array_equal(excitation.static[3:6], [0.0, 1.0, 0.0])


def test_values_and_overrides(problem_with):
    problem, _ = problem_with({
        "analysis": {"fmin_hz": 5.0, "fmax_hz": 30.0, "points": 11, "spacing": "log",
                     "tolerance": 0.02, "max_order": 8, "norm": "2", "vector_norm": "euclidean"},
        "excitation": {"idle_torque": {"cylinders": 4, "rpm": 750.0, "torque_N_m": 60.0}},
    })
    settings = read_settings(problem)
    np.testing.assert_allclose(settings.frequencies_hz(), np.geomspace(5.0, 30.0, 11))
    assert (settings.tolerance, settings.max_order, settings.norm, settings.vector_norm) == \
        (0.02, 8, "2", "euclidean")
    assert read_settings(problem, {"points": 3, "fmin_hz": None}).points == 3
    excitation = read_excitation(problem)
    assert excitation.frequency_hz == 25.0 and excitation.static[4] == 60.0
    # Command-line values replace the file's: 3 cylinders at 700 rpm fire at 17.5 Hz.
    excitation = read_excitation(problem, {"cylinders": 3, "rpm": 700.0, "torque_N_m": 80.0})
    assert excitation.frequency_hz == pytest.approx(17.5) and excitation.static[4] == 80.0


def test_all_sources_add_up(problem_with):
    problem, _ = problem_with({"excitation": {
        "idle_torque": {"torque_N_m": 10.0},
        "point_loads": [{"body": "chassis", "point_mm": [1150.0, 0.0, 250.0],
                         "force_N": [0.0, 0.0, 5.0], "phase_deg": 90.0}],
        "ground_displacements": [{"suspension": "front left", "displacement_mm": [0.0, 0.0, 1.0]}],
    }})
    excitation = read_excitation(problem)
    assert excitation.static[4] == 10.0
    assert [p["kind"] for p in excitation.parts] == ["idle_torque", "point_load",
                                                     "ground_displacement"]
    # The chassis load at G(c) with a 90° phase is 5j N along Z, plus the suspension's 25 N
    # (25 N/mm × 1 mm, front left, vertical) and its viscous part 1.5 N·s/mm × 1 mm.
    assert excitation.static[8] == pytest.approx(25.0 + 5.0j)
    assert excitation.viscous[8] == pytest.approx(1.5)


@pytest.mark.parametrize("sections, key, allowed", [
    ({"analysis": {"fmin": 1.0}}, "analysis.fmin", "did you mean 'fmin_hz'"),
    ({"analysis": {"fmin_hz": 0.0}}, "analysis.fmin_hz", "expected a number > 0"),
    ({"analysis": {"fmin_hz": 30.0, "fmax_hz": 20.0}}, "analysis.fmax_hz",
     "expected a number > fmin_hz = 30 Hz"),
    ({"analysis": {"points": 1}}, "analysis.points", "expected an integer ≥ 2"),
    ({"analysis": {"points": 2.5}}, "analysis.points", "expected an integer"),
    ({"analysis": {"spacing": "logarithmic"}}, "analysis.spacing", "expected one of"),
    ({"analysis": {"tolerance": 1.5}}, "analysis.tolerance", "relative tolerance < 1"),
    ({"analysis": {"norm": "fro"}}, "analysis.norm", "expected one of ['frobenius', '2']"),
    ({"analysis": {"max_order": 0}}, "analysis.max_order", "expected an integer ≥ 1"),
    ({"excitation": {}}, "excitation", "give at least one source"),
    ({"excitation": {"idle_torqe": {}}}, "excitation.idle_torqe", "did you mean 'idle_torque'"),
    ({"excitation": {"idle_torque": {"rpm": 750.0}}}, "excitation.idle_torque.torque_N_m",
     "this key is required"),
    ({"excitation": {"idle_torque": {"torque_N_m": 50.0, "rpm": 750.0}}},
     "excitation.idle_torque.cylinders", "this key is required with rpm"),
    ({"excitation": {"idle_torque": {"torque_N_m": -5.0}}}, "excitation.idle_torque.torque_N_m",
     "expected a number > 0"),
    ({"excitation": {"idle_torque": {"torque_N_m": 5.0, "strokes": 3}}},
     "excitation.idle_torque.strokes", "expected 4 (four-stroke) or 2"),
    ({"excitation": {"idle_torque": {"torque_N_m": 5.0, "axis": [0.0, 0.0, 0.0]}}},
     "excitation.idle_torque.axis", "non-zero direction"),
    ({"excitation": {"point_loads": [{"body": "engine", "point_mm": [0.0, 0.0, 0.0]}]}},
     "excitation.point_loads[0].body", "expected one of ['powerplant', 'chassis']"),
    ({"excitation": {"point_loads": [{"body": "chassis", "point_mm": [0.0, 0.0, 0.0]}]}},
     "excitation.point_loads[0].force_N", "non-zero force_N or moment_N_m"),
    ({"excitation": {"ground_displacements": [{"suspension": "front lft",
                                              "displacement_mm": [0.0, 0.0, 1.0]}]}},
     "excitation.ground_displacements[0].suspension", "did you mean 'front left'"),
])
def test_errors_name_file_key_value_and_allowed(problem_with, sections, key, allowed):
    problem, path = problem_with(sections)
    with pytest.raises(ProblemFileError) as info:
        read_settings(problem)
        read_excitation(problem)
    message = str(info.value)
    assert message.startswith(f"{path}: key '{key}': got ")
    assert allowed in message


@pytest.mark.parametrize("overrides, key, allowed", [
    ({"fmin_hz": -1.0}, "--fmin", "expected a number > 0"),
    ({"points": 0}, "--points", "expected an integer ≥ 2"),
    ({"tolerance": 2.0}, "--tolerance", "relative tolerance < 1"),
])
def test_override_errors_name_the_flag(problem_with, overrides, key, allowed):
    problem, _ = problem_with({})
    with pytest.raises(ProblemFileError, match=rf"^command line: key '{key}': got .*{allowed}"):
        read_settings(problem, overrides)


def test_excitation_override_errors_name_the_flag(problem_with):
    problem, path = problem_with({})
    with pytest.raises(ProblemFileError, match="^command line: key '--cylinders'.*got 0"):
        read_excitation(problem, {"cylinders": 0, "rpm": 750.0, "torque_N_m": 1.0})
    with pytest.raises(ProblemFileError, match=r"key 'excitation.idle_torque.rpm'.*with "
                                               r"--cylinders"):
        read_excitation(problem, {"cylinders": 4, "torque_N_m": 1.0})
