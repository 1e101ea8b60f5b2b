"""Problem files: reading into SI, and every validation error of issue 2 (item 2).

Each error test checks that the one-line message names the file, the key path, the value
received and what is allowed, in that order (``FILE: key 'KEY': got VALUE; ALLOWED``).
"""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from mountopt.errors import ProblemFileError
from mountopt.io.problem_file import load_problem, parse_problem


@pytest.fixture(scope="module")
def base(paper_tables_data) -> dict:
    """The 6-cylinder Tables 1–2 as a dict, with a chassis on two suspensions added."""
    data = paper_tables_data("6cyl")
    data["chassis"] = {
        "mass_kg": 1200.0,
        "cg_mm": [500.0, 0.0, -100.0],
        "inertia_kg_m2": {"xx": 500.0, "yy": 1800.0, "zz": 2000.0},
        "suspensions": [
            {"name": "front", "position_mm": [1500.0, 0.0, -300.0],
             "stiffness_N_per_mm": [20.0, 30.0, 80.0], "damping_N_s_per_mm": [0.0, 0.0, 1.5]},
            {"name": "rear", "position_mm": [-1000.0, 0.0, -300.0],
             "stiffness_N_per_mm": [20.0, 30.0, 70.0], "loss_factor": 0.1},
        ],
    }
    return data


def _error(path, key, received, allowed) -> ProblemFileError:
    """Load ``path`` and check the message: file, key, value received and what is allowed."""
    with pytest.raises(ProblemFileError) as info:
        load_problem(path)
    error = info.value
    message = str(error)
    assert "\n" not in message
    assert message.startswith(f"{path}: key '{key}': got {received}; "), message
    assert allowed in message, message
    assert (error.file, error.key) == (str(path), key)
    return error


def _mutated(base, change):
    data = copy.deepcopy(base)
    change(data)
    return data


# --- reading --------------------------------------------------------------------------------

def test_reads_the_paper_file_in_si(paper_problem_path):
    problem = load_problem(paper_problem_path("6cyl"))
    vehicle = problem.vehicle
    assert problem.name == "paper-6cyl" and problem.source == str(paper_problem_path("6cyl"))
    assert vehicle.powerplant.mass == 342.0
    np.testing.assert_allclose(vehicle.powerplant.cg, [-0.194, 0.016, 0.200], rtol=1e-15)
    # Table 2 gives ∫xy dm = −1.66 kg·m² ("integral" convention): the tensor holds +1.66.
    assert vehicle.powerplant.inertia[0, 1] == 1.66
    assert vehicle.powerplant.inertia[1, 2] == -3.97
    m1 = vehicle.mount("1")
    np.testing.assert_allclose(m1.position, [-0.485, 0.011, 0.133], rtol=1e-15)
    np.testing.assert_allclose(m1.stiffness, [2e5, 7e4, 7e4], rtol=1e-15)
    np.testing.assert_allclose(m1.euler_angles, np.radians([0.0, -90.0, -67.0]), rtol=1e-15)
    assert m1.euler_sequence == "ZYZ" and m1.loss_factor == 0.0
    assert vehicle.metadata["source"].startswith("Courteille")


def test_a_file_without_chassis_has_no_chassis(paper_tables_data, write_problem):
    problem = load_problem(write_problem(paper_tables_data("6cyl")))
    assert not problem.vehicle.has_chassis and problem.sections == {}


def test_reads_chassis_damping_and_extension_sections(base, write_problem):
    data = _mutated(base, lambda d: d["mounts"][0].update(damping_N_s_per_mm=[0.2, 0.1, 0.1]))
    data["mounts"][1]["loss_factor"] = 0.15
    data["optimize"] = {"anything": [1, 2], "nested": {"x": 1}}
    problem = load_problem(write_problem(data, "my-car.toml"))
    vehicle = problem.vehicle
    np.testing.assert_allclose(vehicle.mount("1").damping, [200.0, 100.0, 100.0], rtol=1e-15)
    assert vehicle.mount("2").loss_factor == 0.15
    chassis = vehicle.chassis
    assert chassis.body.mass == 1200.0 and chassis.body.inertia[0, 1] == 0.0
    front, rear = chassis.suspensions
    np.testing.assert_allclose(front.stiffness, np.diag([2e4, 3e4, 8e4]), rtol=1e-15)
    np.testing.assert_allclose(front.damping, np.diag([0.0, 0.0, 1500.0]), rtol=1e-15)
    assert rear.loss_factor == 0.1 and front.name == "front"
    # Extension sections are kept raw, for the layer that validates them.
    assert problem.sections == {"optimize": {"anything": [1, 2], "nested": {"x": 1}}}


def test_defaults_name_and_mount_names(base, write_problem):
    data = _mutated(base, lambda d: (d.pop("meta"), d.pop("conventions"),
                                     [m.pop("name") for m in d["mounts"]]))
    vehicle = load_problem(write_problem(data, "stem-name.toml")).vehicle
    assert vehicle.name == "stem-name"
    assert [m.name for m in vehicle.mounts] == ["1", "2", "3", "4"]
    assert vehicle.conventions.euler_sequence == "ZYZ"
    assert vehicle.conventions.product_of_inertia == "integral"
    np.testing.assert_array_equal(vehicle.conventions.torque_axis, [0.0, 1.0, 0.0])


def test_parse_problem_names_dict_source(base):
    with pytest.raises(ProblemFileError, match=r"^<dict>: key 'powerplant.mass_kg'"):
        parse_problem(_mutated(base, lambda d: d["powerplant"].__setitem__("mass_kg", -1)))


# --- validation errors -----------------------------------------------------------------------

def _set(*path_and_value):
    *path, value = path_and_value

    def change(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        node[path[-1]] = value

    return change


def _drop(*path):
    def change(data):
        node = data
        for key in path[:-1]:
            node = node[key]
        del node[path[-1]]

    return change


CASES = {
    # unknown keys, with the close match suggested (and the allowed keys listed)
    "unknown key": (
        _set("powerplant", "mas_kg", 342), "powerplant.mas_kg", "342",
        "unknown key; did you mean 'mass_kg'? allowed keys here are "
        "['cg_mm', 'inertia_kg_m2', 'mass_kg']"),
    "unknown mount key": (
        _set("mounts", 2, "stifness_N_per_mm", [1, 2, 3]), "mounts[2].stifness_N_per_mm",
        "[1, 2, 3]", "did you mean 'stiffness_N_per_mm'?"),
    "unknown section": (
        _set("mount", {"a": 1}), "mount", "{'a': 1}", "did you mean 'mounts'?"),
    "unknown key without close match": (
        _set("conventions", "mode_names", {"pitch": "p"}), "conventions.mode_names.pitch",
        "'p'", "unknown key; allowed keys here are ['rx', 'ry', 'rz', 'x', 'y', 'z']"),
    # missing keys
    "missing mass": (
        _drop("powerplant", "mass_kg"), "powerplant.mass_kg",
        "nothing (the key is missing)", "this key is required"),
    "missing stiffness": (
        _drop("mounts", 1, "stiffness_N_per_mm"), "mounts[1].stiffness_N_per_mm",
        "nothing (the key is missing)", "this key is required"),
    "missing mounts": (
        _drop("mounts"), "mounts", "nothing (the key is missing)", "this key is required"),
    "missing orientation": (
        _drop("mounts", 0, "euler_deg"), "mounts[0].euler_deg", "nothing (the key is missing)",
        "give exactly one orientation: euler_deg = [Φ, Θ, Ψ] or direction_cosines"),
    "missing principal moment": (
        _drop("powerplant", "inertia_kg_m2", "zz"), "powerplant.inertia_kg_m2.zz",
        "nothing (the key is missing)", "this key is required"),
    # wrong types or shapes
    "string for number": (
        _set("powerplant", "mass_kg", "heavy"), "powerplant.mass_kg", "'heavy'",
        "expected a number"),
    "boolean for number": (
        _set("powerplant", "mass_kg", True), "powerplant.mass_kg", "True", "expected a number"),
    "short vector": (
        _set("mounts", 1, "position_mm", [1.0, 2.0]), "mounts[1].position_mm", "[1.0, 2.0]",
        "expected a list of 3 numbers"),
    "ragged vector": (
        _set("mounts", 1, "position_mm", [[1.0], 2.0, 3.0]), "mounts[1].position_mm",
        "[[1.0], 2.0, 3.0]", "expected a list of 3 numbers"),
    "matrix shape": (
        lambda d: (d["mounts"][0].pop("euler_deg"),
                   d["mounts"][0].__setitem__("direction_cosines", [[1, 0, 0], [0, 1, 0]])),
        "mounts[0].direction_cosines", "[[1, 0, 0], [0, 1, 0]]",
        "expected a list of 3 × 3 numbers"),
    "table for array of tables": (
        _set("mounts", {"a": 1}), "mounts", "{'a': 1}", "expected an array of tables ([[mounts]])"),
    "number for table": (
        _set("powerplant", 3), "powerplant", "3", "expected a table"),
    "number for name": (
        _set("mounts", 0, "name", 7), "mounts[0].name", "7", "expected a string"),
    # NaN or inf
    "nan mass": (
        _set("powerplant", "mass_kg", math.nan), "powerplant.mass_kg", "nan",
        "expected a finite number (not NaN or inf)"),
    "inf stiffness": (
        _set("mounts", 0, "stiffness_N_per_mm", [math.inf, 70.0, 70.0]),
        "mounts[0].stiffness_N_per_mm", "[inf, 70.0, 70.0]", "all finite (not NaN or inf)"),
    "nan inertia": (
        _set("powerplant", "inertia_kg_m2", "xy", math.nan), "powerplant.inertia_kg_m2.xy",
        "nan", "expected a finite number"),
    # mass ≤ 0
    "zero mass": (
        _set("powerplant", "mass_kg", 0), "powerplant.mass_kg", "0", "expected a number ≥ 0.001"),
    "negative chassis mass": (
        _set("chassis", "mass_kg", -5.0), "chassis.mass_kg", "-5.0", "expected a number ≥ 0.001"),
    # inertia tensor: positive definite, triangle inequality
    "inertia not positive definite": (
        _set("powerplant", "inertia_kg_m2", {"xx": 1.0, "yy": 1.0, "zz": 1.0, "xy": 2.0}),
        "powerplant.inertia_kg_m2", "{'xx': 1.0, 'yy': 1.0, 'zz': 1.0, 'xy': 2.0}",
        "the inertia tensor must be positive definite; its principal moments are "
        "[-1.0, 1.0, 3.0] kg·m²"),
    "triangle inequality": (
        _set("powerplant", "inertia_kg_m2", {"xx": 1.0, "yy": 1.5, "zz": 5.0}),
        "powerplant.inertia_kg_m2", "{'xx': 1.0, 'yy': 1.5, 'zz': 5.0}",
        "the principal moments must satisfy the triangle inequality I1 + I2 ≥ I3; got "
        "[1.0, 1.5, 5.0] kg·m²"),
    # negative stiffness (mounts and suspensions), negative damping
    "negative stiffness": (
        _set("mounts", 2, "stiffness_N_per_mm", [400.0, -1.0, 135.0]),
        "mounts[2].stiffness_N_per_mm", "[400.0, -1.0, 135.0]",
        "expected a list of 3 numbers, each ≥ 0.0"),
    "negative suspension stiffness": (
        _set("chassis", "suspensions", 0, "stiffness_N_per_mm", [20.0, -30.0, 80.0]),
        "chassis.suspensions[0].stiffness_N_per_mm", "[20.0, -30.0, 80.0]", "each ≥ 0.0"),
    "negative damping": (
        _set("mounts", 0, "damping_N_s_per_mm", [0.1, -0.1, 0.1]),
        "mounts[0].damping_N_s_per_mm", "[0.1, -0.1, 0.1]", "each ≥ 0.0"),
    "loss factor out of range": (
        _set("mounts", 0, "loss_factor", 3.0), "mounts[0].loss_factor", "3.0",
        "expected a number ≤ 2.0"),
    # singular K(e): the mounts cannot hold the powerplant
    "mounts only vertical": (
        lambda d: [m.__setitem__("stiffness_N_per_mm", [m["stiffness_N_per_mm"][0], 0.0, 0.0])
                   for m in d["mounts"]],
        "mounts", "['1', '2', '3', '4']",
        "the mounts cannot hold the powerplant: K(e) is singular (the motion u_y is "
        "unrestrained); add a mount or stiffness in that direction"),
    "a single mount": (
        lambda d: d.__setitem__("mounts", d["mounts"][:1]), "mounts", "['1']",
        "the mounts cannot hold the powerplant: K(e) is singular"),
    # both damping forms
    "both damping forms": (
        lambda d: d["mounts"][0].update(damping_N_s_per_mm=[0.1, 0.1, 0.1], loss_factor=0.1),
        "mounts[0].loss_factor", "0.1",
        "give either damping_N_s_per_mm (viscous) or loss_factor (hysteretic), not both"),
    "both suspension damping forms": (
        _set("chassis", "suspensions", 1, "damping_N_s_per_mm", [1.0, 1.0, 1.0]),
        "chassis.suspensions[1].loss_factor", "0.1", "not both"),
    # bad Euler sequence
    "bad euler sequence": (
        _set("conventions", "euler_sequence", "XYZ"), "conventions.euler_sequence", "'XYZ'",
        "expected one of ['ZYZ', 'ZYX']"),
    "bad mount euler sequence": (
        _set("mounts", 3, "euler_sequence", "ZXZ"), "mounts[3].euler_sequence", "'ZXZ'",
        "expected one of ['ZYZ', 'ZYX'] (did you mean 'ZYZ'?)"),
    "euler sequence with direction cosines": (
        lambda d: (d["mounts"][0].pop("euler_deg"),
                   d["mounts"][0].update(direction_cosines=np.eye(3).tolist(),
                                         euler_sequence="ZYZ")),
        "mounts[0].euler_sequence", "'ZYZ'", "euler_sequence only applies with euler_deg"),
    "both orientations": (
        _set("mounts", 0, "direction_cosines", np.eye(3).tolist()), "mounts[0].euler_deg",
        "[0.0, -90.0, -67.0]", "give exactly one orientation"),
    # direction cosines: orthogonal, proper
    "non-orthogonal direction cosines": (
        lambda d: (d["mounts"][0].pop("euler_deg"), d["mounts"][0].__setitem__(
            "direction_cosines", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.5, 1.0]])),
        "mounts[0].direction_cosines", "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.5, 1.0]]",
        "the direction-cosine matrix must be orthogonal (Π Πᵀ = I to 1e-6)"),
    "reflection": (
        lambda d: (d["mounts"][0].pop("euler_deg"), d["mounts"][0].__setitem__(
            "direction_cosines", [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])),
        "mounts[0].direction_cosines", "[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]]",
        "must be a proper rotation (det = +1), not a reflection"),
    # other conventions
    "bad product of inertia convention": (
        _set("conventions", "product_of_inertia", "tensr"), "conventions.product_of_inertia",
        "'tensr'", "expected one of ['integral', 'tensor'] (did you mean 'tensor'?)"),
    "zero torque axis": (
        _set("conventions", "torque_axis", [0.0, 0.0, 0.0]), "conventions.torque_axis",
        "[0.0, 0.0, 0.0]", "expected a non-zero direction vector"),
    "duplicate mount names": (
        _set("mounts", 1, "name", "1"), "mounts[1].name", "'1'", "mount names must be unique"),
    "extension section not a table": (
        _set("optimize", 3), "optimize", "3", "expected a table"),
}


@pytest.mark.parametrize("case", list(CASES))
def test_validation_error_message(case, base, write_problem):
    change, key, received, allowed = CASES[case]
    path = write_problem(_mutated(base, change))
    _error(path, key, received, allowed)


def test_toml_syntax_error_names_file_line_and_column(write_problem, tmp_path):
    path = tmp_path / "broken.toml"
    path.write_text("[powerplant]\nmass_kg = = 342\n", encoding="utf-8")
    _error(path, "<file>", "'invalid TOML'",
           "a valid TOML file (Invalid value (at line 2, column 11))")


def test_binary_file_is_a_toml_error(tmp_path):
    path = tmp_path / "binary.toml"
    path.write_bytes(b"\xff\xfe\x00garbage")
    _error(path, "<file>", "'invalid TOML'", "a valid TOML file (")


def test_missing_file(tmp_path):
    path = tmp_path / "nowhere.toml"
    _error(path, "<file>", repr(str(path)), "cannot read it (No such file or directory)")


def test_a_folder_is_not_a_problem_file(tmp_path):
    _error(tmp_path, "<file>", repr(str(tmp_path)), "cannot read it (Is a directory)")


def test_errors_are_value_errors(base):
    """Callers may catch ValueError without importing mountopt (errors.py)."""
    with pytest.raises(ValueError):
        parse_problem(_mutated(base, _set("powerplant", "mass_kg", 0)))


# --- physical ranges, numbers too large for a float (issue 10, section 5) ----------------------

BIG = 10**400  # an integer too large for a float: float(BIG) raises OverflowError


def _shipped(repo_root, name):
    import tomllib

    return tomllib.loads((repo_root / "problems" / name).read_text(encoding="utf-8"))


def _refused(data, key, allowed):
    """parse_problem + the stage readers of every extension section: one clean message."""
    from mountopt.design import design_problem
    from mountopt.identify.settings import read_settings

    with pytest.raises(ProblemFileError) as info:
        problem = parse_problem(data, source="f.toml")
        if "optimize" in problem.sections:
            design_problem(problem)
        if "identify" in problem.sections:
            read_settings(problem.sections["identify"], problem.vehicle, problem.reader())
    message = str(info.value)
    assert "\n" not in message
    assert message.startswith(f"f.toml: key '{key}': got "), message
    assert allowed in message, message
    return message


@pytest.mark.parametrize("where", [
    ("powerplant", "mass_kg"),
    ("powerplant", "cg_mm", 1),
    ("powerplant", "inertia_kg_m2", "xy"),
    ("mounts", 0, "position_mm", 0),
    ("mounts", 0, "stiffness_N_per_mm", 2),
    ("mounts", 0, "euler_deg", 1),
    ("chassis", "suspensions", 0, "stiffness_N_per_mm", 0),
    ("optimize", "variables", 0, "position_mm", "delta", 0),
])
def test_an_integer_too_large_for_a_float_is_refused_in_every_section(repo_root, where):
    data = _shipped(repo_root, "all-constraints.toml")
    _set(*where, BIG)(data)
    # The key of the message is that of the number, or of the array holding it.
    named = where[:-1] if isinstance(where[-1], int) else where
    key = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in named).lstrip(".")
    _refused(data, key, "|value| ≤ ")


@pytest.mark.parametrize("key, bounds", [
    ("identify.parameters[0].bounds_kg", [700, BIG]),
    ("identify.parameters[9].bounds_N_per_mm[0]", [BIG, 2]),
])
def test_identify_bounds_too_large_for_a_float_are_refused(repo_root, key, bounds):
    data = _shipped(repo_root, "identify/paper-6cyl-chassis.toml")
    index = int(key.split("[")[1].split("]")[0])
    entry = data["identify"]["parameters"][index]
    name = next(k for k in entry if k.startswith("bounds_"))
    if key.endswith("]"):
        entry[name][0] = bounds
    else:
        entry[name] = bounds
    _refused(data, key, "|value| ≤ ")


def test_a_huge_finite_position_is_refused_at_load(base):
    data = _mutated(base, _set("mounts", 1, "position_mm", [1e300, 0.0, 0.0]))
    message = _refused(data, "mounts[1].position_mm",
                       "expected a list of 3 numbers with |value| ≤ 100000 mm (a length or "
                       "position), see docs/problem-format.md (Ranges)")
    assert "got [1e+300, 0.0, 0.0]" in message


def test_a_huge_stiffness_is_a_problem_file_error_in_file_units_without_warnings(base):
    import warnings

    data = _mutated(base, _set("mounts", 0, "stiffness_N_per_mm", [1e306, 70.0, 70.0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warning either
        message = _refused(data, "mounts[0].stiffness_N_per_mm",
                           "|value| ≤ 1e+06 N/mm (a stiffness)")
    assert "got [1e+306, 70.0, 70.0]" in message


def test_a_huge_torque_axis_is_refused_and_a_tiny_one_is_normalised(base):
    _refused(_mutated(base, _set("conventions", "torque_axis", [1e306, 0.0, 0.0])),
             "conventions.torque_axis", "|value| ≤ 1e+06 (a direction component)")
    # 1e-200 squared underflows to 0: the axis is scaled before it is normalised.
    problem = parse_problem(_mutated(base, _set("conventions", "torque_axis",
                                                [1e-200, 0.0, 0.0])))
    assert problem.vehicle.conventions.torque_axis.tolist() == [1.0, 0.0, 0.0]


def test_a_body_lighter_than_a_gram_or_with_a_tiny_principal_moment_is_refused(base):
    _refused(_mutated(base, _set("powerplant", "mass_kg", 1e-300)), "powerplant.mass_kg",
             "expected a number ≥ 0.001")
    _refused(_mutated(base, _set("powerplant", "inertia_kg_m2",
                                 {"xx": 1e-300, "yy": 1e-300, "zz": 1e-300})),
             "powerplant.inertia_kg_m2", "expected principal moments ≥ 1e-06 kg·m²")


def test_every_range_is_documented(repo_root):
    from mountopt.io.ranges import FALLBACK, RANGES

    text = (repo_root / "docs" / "problem-format.md").read_text(encoding="utf-8")
    for pattern, found in RANGES + (("(any other)", FALLBACK),):
        assert f"| `{pattern}` | {found.what} | {found.limit:g} |" in text, pattern


def test_two_variable_entries_for_one_mount_field_are_one_line(repo_root):
    data = _shipped(repo_root, "all-constraints.toml")
    first = data["optimize"]["variables"][0]
    data["optimize"]["variables"].append(copy.deepcopy(first))
    n = len(data["optimize"]["variables"]) - 1
    field = next(k for k in first if k != "mount")
    _refused(data, f"optimize.variables[{n}].{field}",
             f"mount '{first['mount']}' {field} is already given by optimize.variables[0]")



def test_lower_equal_upper_away_from_the_mount_value_is_refused(repo_root):
    data = _shipped(repo_root, "paper-4cyl-tra.toml")
    # LTR's entry fixes k_v and k_w with lower = upper = 0, its mount's own value: accepted.
    # Fixing them at 5 N/mm while the mount says 0 would silently keep 0.
    ltr = next(i for i, v in enumerate(data["optimize"]["variables"]) if v["mount"] == "LTR")
    data["optimize"]["variables"][ltr]["stiffness_N_per_mm"] = {"lower": [40, 5, 0],
                                                                "upper": [400, 5, 0]}
    _refused(data, f"optimize.variables[{ltr}].stiffness_N_per_mm",
             "component 1 has lower = upper = 5, which fixes it, but the mount gives 0")

# --- plausibility warnings (issue 10, section 5) ----------------------------------------------

def _warnings(data):
    from mountopt.design.plausibility import plausibility_warnings

    return [str(w) for w in plausibility_warnings(parse_problem(data, source="f.toml"))]


def test_no_shipped_problem_draws_a_warning(repo_root):
    from mountopt.design.plausibility import plausibility_warnings

    for path in sorted((repo_root / "problems").rglob("*.toml")):
        assert plausibility_warnings(load_problem(path)) == [], path


def test_stiffness_in_n_per_m_is_warned(base):
    data = copy.deepcopy(base)
    for mount in data["mounts"]:
        mount["stiffness_N_per_mm"] = [1000.0 * k for k in mount["stiffness_N_per_mm"]]
    [warning] = _warnings(data)
    # √1000 ≈ 31.6 times the paper's 4.5–12.8 Hz: 143–406 Hz.
    assert warning.startswith("f.toml: key 'mounts[2].stiffness_N_per_mm': got "
                              "[400000.0, 135000.0, 135000.0]; the grounded modes are 143–406 Hz")
    assert "entered in N/m?" in warning


def test_positions_in_metres_are_warned(base):
    data = copy.deepcopy(base)
    data["powerplant"]["cg_mm"] = [v / 1000.0 for v in data["powerplant"]["cg_mm"]]
    for mount in data["mounts"]:
        mount["position_mm"] = [v / 1000.0 for v in mount["position_mm"]]
    [warning] = _warnings(data)
    assert warning.startswith("f.toml: key 'mounts[0].position_mm': got [-0.485, 0.011, 0.133];")
    assert "the mounts lie within 0.9" in warning and "entered in metres?" in warning


def test_radians_under_euler_deg_are_warned_and_small_whole_degrees_are_not(base):
    data = copy.deepcopy(base)
    for mount in data["mounts"]:
        mount["euler_deg"] = [math.radians(v) for v in mount["euler_deg"]]
    [warning] = _warnings(data)
    assert warning.startswith("f.toml: key 'mounts[0].euler_deg': got [0.0, -1.5708, -1.16937]")
    assert "as angles in radians would be" in warning
    for mount in data["mounts"]:  # small tilts in whole degrees: plausible degrees
        mount["euler_deg"] = [0.0, 2.0, -5.0]
    assert _warnings(data) == []


def test_min_percent_as_a_fraction_is_warned(repo_root):
    data = _shipped(repo_root, "all-constraints.toml")
    index = next(i for i, c in enumerate(data["optimize"]["constraints"])
                 if c["kind"] == "energy_decoupling")
    data["optimize"]["constraints"][index]["min_percent"] = 0.85
    [warning] = _warnings(data)
    assert warning.startswith(f"f.toml: key 'optimize.constraints[{index}].min_percent': got 0.85;")
    assert "for 85 % write 85" in warning


def test_a_deflection_limit_on_an_axis_without_stiffness_is_warned(base):
    data = copy.deepcopy(base)
    data["mounts"][1]["stiffness_N_per_mm"] = [200.0, 70.0, 0.0]
    data["optimize"] = {"variables": [{"mount": "1", "position_mm": {"delta": [5, 5, 5]}}],
                        "constraints": [{"kind": "mount_deflection", "mounts": ["2"],
                                         "max_mm": [8.0, 8.0, 8.0]}]}
    [warning] = _warnings(data)
    assert warning.startswith("f.toml: key 'optimize.constraints[0].max_mm': got [8.0, 8.0, 8.0];")
    assert "the w axis of mount '2', whose stiffness there is 0" in warning
    # inf leaves the axis free; stiffness bounds that can make it > 0 are plausible too.
    data["optimize"]["constraints"][0]["max_mm"] = [8.0, 8.0, math.inf]
    assert _warnings(data) == []
    data["optimize"]["constraints"][0]["max_mm"] = [8.0, 8.0, 8.0]
    data["optimize"]["variables"].append(
        {"mount": "2", "stiffness_N_per_mm": {"lower": [100, 50, 0], "upper": [300, 90, 50]}})
    assert _warnings(data) == []


def test_strict_makes_the_first_warning_an_error_that_counts_the_others(base):
    from mountopt.design.plausibility import check_plausibility
    from mountopt.io.plausibility import PlausibilityError

    data = copy.deepcopy(base)
    for mount in data["mounts"]:
        mount["stiffness_N_per_mm"] = [1000.0 * k for k in mount["stiffness_N_per_mm"]]
        mount["euler_deg"] = [math.radians(v) for v in mount["euler_deg"]]
    problem = parse_problem(data, source="f.toml")
    assert len(check_plausibility(problem)) == 2
    with pytest.raises(PlausibilityError) as info:
        check_plausibility(problem, strict=True)
    assert isinstance(info.value, ProblemFileError)
    assert str(info.value).startswith("f.toml: key 'mounts[2].stiffness_N_per_mm': got [")
    assert str(info.value).endswith("(--strict: plausibility warnings are errors) "
                                    "(1 more warning)")
