"""Conventions are data (``docs/conventions.md``): Euler sequences, direction cosines, products
of inertia, mode names and the torque axis, each checked against an independent statement."""

from __future__ import annotations

import copy

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from mountopt import analyze, load_problem
from mountopt.analysis.tra import tra_direction
from mountopt.conventions import DEFAULT_CHASSIS_MODE_NAMES, DEFAULT_MODE_NAMES
from mountopt.errors import ProblemFileError
from mountopt.model.kinematics import euler_rotation
from mountopt.model.systems import vehicle_matrices
from mountopt.report.text import format_analysis

# Different but equivalent descriptions of the same mounts: the rotation matrices agree to
# round-off (~1e-16), so K(e) (entries up to ~1e5 N·m) agrees to 1e-12 of its largest entry.
RTOL = 1e-12

CHASSIS = {
    "mass_kg": 1200.0,
    "cg_mm": [500.0, 0.0, -100.0],
    "inertia_kg_m2": {"xx": 500.0, "yy": 1800.0, "zz": 2000.0},
    "suspensions": [
        {"position_mm": [x, y, -300.0], "stiffness_N_per_mm": [30.0, 30.0, 25.0]}
        for x in (1400.0, -1100.0) for y in (750.0, -750.0)
    ],
}


@pytest.fixture(scope="module")
def six(paper_tables_data) -> dict:
    return paper_tables_data("6cyl")


def _load(write_problem, data, name="problem.toml"):
    return load_problem(write_problem(data, name))


def _assert_same(a, b):
    np.testing.assert_allclose(a, b, rtol=0.0, atol=RTOL * np.abs(a).max())


# --- Euler sequences and direction cosines ------------------------------------------------------

@pytest.mark.parametrize("sequence", ["ZYZ", "ZYX"])
def test_euler_matrix_is_the_intrinsic_product_of_elementary_rotations(sequence):
    """Π = R_a(Φ) R_b(Θ) R_c(Ψ): what scipy calls the intrinsic (upper-case) sequence."""
    angles = np.radians([25.0, -70.0, 40.0])
    expected = Rotation.from_euler(sequence, angles).as_matrix()
    np.testing.assert_allclose(euler_rotation(sequence, angles), expected, atol=1e-15)


def test_default_zyz_reproduces_table3(six, write_problem):
    """No [conventions] section: the defaults are the paper's (6-cyl within 1.5 %, Table 3)."""
    data = copy.deepcopy(six)
    del data["conventions"]
    f = analyze(_load(write_problem, data)).grounded.frequencies_hz
    table3 = np.array([4.47, 5.25, 7.69, 9.06, 9.52, 12.90])
    assert np.abs(f / table3 - 1.0).max() < 0.015  # Table 3, 6-cyl row (tests/paper/test_table3.py)


def test_rows_of_pi_are_the_local_axes(paper_problem_path):
    """Table 1 mounts (0, −90, ψ) have u vertical; the 4-cyl torque rod (90, 10, −90) acts in X.

    That is how the paper describes them ("the torque rod mainly acts in X"), and it is what
    selects z-y-z with rows of Π as local axes (equations.md).
    """
    vertical = [m for vehicle in ("3cyl", "4cyl", "6cyl")
                for m in load_problem(paper_problem_path(vehicle)).vehicle.mounts
                if np.allclose(m.euler_angles[:2], np.radians([0.0, -90.0]))]
    assert len(vertical) == 9  # every Table 1 mount but the torque rod
    for m in vertical:
        np.testing.assert_allclose(np.abs(m.rotation[0]), [0.0, 0.0, 1.0], atol=1e-15)
    rod = load_problem(paper_problem_path("4cyl")).vehicle.mount("3 (torque rod)")
    # Rz(90°) Ry(10°) Rz(−90°) is a 10° turn about X: u stays on X, v and w tilt in YZ.
    np.testing.assert_allclose(rod.rotation[0], [1.0, 0.0, 0.0], atol=1e-15)
    ten = np.radians(10.0)
    np.testing.assert_allclose(rod.rotation[1], [0.0, np.cos(ten), np.sin(ten)], atol=1e-15)


def test_zyx_cardan_and_direction_cosines_give_the_zyz_matrices(six, write_problem):
    reference = vehicle_matrices(_load(write_problem, six, "zyz.toml").vehicle)
    cardan, per_mount, cosines = (copy.deepcopy(six) for _ in range(3))
    cardan["conventions"]["euler_sequence"] = "ZYX"
    for i, mount in enumerate(six["mounts"]):
        pi = euler_rotation("ZYZ", np.radians(mount["euler_deg"]))
        zyx_deg = Rotation.from_matrix(pi).as_euler("ZYX", degrees=True).tolist()
        cardan["mounts"][i]["euler_deg"] = zyx_deg
        if i % 2:  # the sequence can also be chosen mount by mount
            per_mount["mounts"][i].update(euler_deg=zyx_deg, euler_sequence="ZYX")
        del cosines["mounts"][i]["euler_deg"]
        cosines["mounts"][i]["direction_cosines"] = pi.tolist()
    for data, name in ((cardan, "zyx.toml"), (per_mount, "mixed.toml"), (cosines, "dcm.toml")):
        other = vehicle_matrices(_load(write_problem, data, name).vehicle)
        _assert_same(reference.K_e, other.K_e)
    assert _load(write_problem, per_mount, "m.toml").vehicle.mount("2").euler_sequence == "ZYX"


def test_zyx_angles_are_not_zyz_angles(six, write_problem):
    """The sequence matters: the same numbers read as Cardan angles give another vehicle."""
    data = copy.deepcopy(six)
    data["conventions"]["euler_sequence"] = "ZYX"
    f_zyx = analyze(_load(write_problem, data)).grounded.frequencies_hz
    f_zyz = analyze(_load(write_problem, six, "zyz.toml")).grounded.frequencies_hz
    assert np.abs(f_zyx / f_zyz - 1.0).max() > 0.05


# --- products of inertia -------------------------------------------------------------------

def test_product_of_inertia_tensor_vs_integral(six, write_problem):
    tensor = copy.deepcopy(six)
    tensor["conventions"]["product_of_inertia"] = "tensor"
    for key in ("xy", "xz", "yz"):
        tensor["powerplant"]["inertia_kg_m2"][key] = -six["powerplant"]["inertia_kg_m2"][key]
    J_integral = _load(write_problem, six, "a.toml").vehicle.powerplant.inertia
    J_tensor = _load(write_problem, tensor, "b.toml").vehicle.powerplant.inertia
    np.testing.assert_array_equal(J_integral, J_tensor)
    # Table 2: Ixy = ∫xy dm = −1.66, so J_xy = −Ixy = +1.66 (eq. 13).
    assert J_integral[0, 1] == 1.66 and J_integral[0, 2] == 0.03 and J_integral[1, 2] == -3.97
    # Reading Table 2 as tensor entries is another (non-reproducing) vehicle.
    as_tensor = copy.deepcopy(six)
    as_tensor["conventions"]["product_of_inertia"] = "tensor"
    flipped = _load(write_problem, as_tensor, "c.toml").vehicle.powerplant.inertia
    assert flipped[0, 1] == -1.66


# --- mode names ----------------------------------------------------------------------------

def test_custom_mode_names_appear_in_labels_and_reports(six, write_problem):
    data = copy.deepcopy(six)
    names = {"x": "fore-aft", "y": "side", "z": "heave", "rx": "roll", "ry": "pitch", "rz": "yaw"}
    data["conventions"]["mode_names"] = names
    data["chassis"] = CHASSIS
    result = analyze(_load(write_problem, data))
    assert set(result.grounded.labels) <= set(names.values())
    assert result.grounded.labels[0] == "fore-aft"  # mode 1 of the 6-cyl is 82 % u_x
    assert result.grounded.index_of("side") == 1
    coupled = set(result.coupled.labels)
    # The chassis keeps its own names (vehicle language) unless chassis_mode_names is given.
    allowed = ({f"powerplant {n}" for n in names.values()}
               | {f"chassis {n}" for n in DEFAULT_CHASSIS_MODE_NAMES.values()})
    assert coupled <= allowed
    assert any(label.startswith("chassis ") for label in coupled)
    assert "heave" in format_analysis(result)
    assert result.to_dict()["systems"]["grounded"]["labels"] == list(result.grounded.labels)
    assert result.to_dict()["conventions"]["mode_names"] == names
    with pytest.raises(KeyError, match="no mode labelled 'bounce'"):
        result.grounded.index_of("bounce")


def test_chassis_mode_names_are_separate_from_the_powerplant_names(six, write_problem):
    data = copy.deepcopy(six)
    data["chassis"] = CHASSIS
    result = analyze(_load(write_problem, data))
    # Defaults: the blocked chassis in vehicle language, the powerplant in the paper's names.
    assert set(result.blocked_chassis.labels) <= set(DEFAULT_CHASSIS_MODE_NAMES.values())
    assert {"bounce", "pitch", "roll"} <= set(DEFAULT_CHASSIS_MODE_NAMES.values())
    assert set(result.grounded.labels) <= set(DEFAULT_MODE_NAMES.values())
    body = {"x": "body fore-aft", "y": "body lateral", "z": "body bounce", "rx": "body roll",
            "ry": "body pitch", "rz": "body yaw"}
    data["conventions"]["chassis_mode_names"] = {"z": "body bounce", "rx": "body roll",
                                                 "ry": "body pitch", "x": "body fore-aft",
                                                 "y": "body lateral", "rz": "body yaw"}
    custom = analyze(_load(write_problem, data))
    assert set(custom.blocked_chassis.labels) <= set(body.values())
    assert custom.grounded.labels == result.grounded.labels
    chassis_labels = [x for x in custom.coupled.labels if x.startswith("chassis ")]
    assert chassis_labels and all(x[len("chassis "):] in body.values() for x in chassis_labels)
    assert custom.to_dict()["conventions"]["chassis_mode_names"] == body
    # Same checks as mode_names: a name must name one dof.
    data["conventions"]["chassis_mode_names"] = {"z": "roll"}  # the default name of rx
    with pytest.raises(ProblemFileError, match=r"conventions\.chassis_mode_names\.z.*must differ"):
        _load(write_problem, data)


def test_partial_mode_names_keep_the_paper_defaults(six, write_problem):
    data = copy.deepcopy(six)
    data["conventions"]["mode_names"] = {"ry": "roll (crankshaft)"}
    labels = analyze(_load(write_problem, data)).grounded.labels
    assert labels == ("longitudinal", "lateral", "yaw about Z", "roll (crankshaft)", "bounce",
                      "pitch about X")


# --- torque axis ---------------------------------------------------------------------------

def test_torque_axis_other_than_y(six, write_problem):
    """A longitudinal engine: crankshaft along X. q_TRA ∝ M(e)⁻¹ [0, 0, 0, a] (eq. 26)."""
    data = copy.deepcopy(six)
    data["conventions"]["torque_axis"] = [2.0, 0.0, 0.0]  # normalised on reading
    problem = _load(write_problem, data)
    np.testing.assert_array_equal(problem.vehicle.conventions.torque_axis, [1.0, 0.0, 0.0])
    result = analyze(problem)
    J = problem.vehicle.powerplant.inertia
    expected = np.linalg.solve(J, [1.0, 0.0, 0.0])
    np.testing.assert_allclose(result.tra.axis, expected / np.linalg.norm(expected), atol=1e-14)
    np.testing.assert_allclose(result.tra.direction[:3], 0.0, atol=1e-14)  # G is the centre
    y_axis = analyze(_load(write_problem, six, "y.toml")).tra
    assert abs(result.tra.axis @ y_axis.axis) < 0.2  # a different axis...
    assert result.tra.residual != pytest.approx(y_axis.residual, abs=1e-3)  # ...and residual


def test_tra_direction_does_not_depend_on_the_sign_or_scale_of_the_axis(paper_problem_path):
    M = vehicle_matrices(load_problem(paper_problem_path("6cyl")).vehicle).M_e
    q = tra_direction(M, [0.0, 1.0, 0.0])
    np.testing.assert_allclose(tra_direction(M, [0.0, -3.0, 0.0]), -q, atol=1e-15)
    assert np.linalg.norm(q[3:]) == pytest.approx(1.0, rel=1e-15)
