"""Writing a vehicle as a problem file and reading it back gives the same model.

The writer prints 12 significant digits in the engineer's units. A vehicle whose data are short
decimals in those units (every problem file, the paper's vehicles) therefore comes back with
*bit-identical* matrices; an arbitrary SI float comes back within 12 digits.
"""

from __future__ import annotations

import dataclasses
import tomllib

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mountopt.io import dumps_problem, load_problem, parse_problem
from mountopt.model.systems import vehicle_matrices

BLOCKS = ("M_e", "K_e", "C_e", "H_e", "M_c", "K_c", "C_c", "H_c", "K_ec", "C_ec", "H_ec")

FEATURED = """
[meta]
name = "featured"
description = "every feature of the format"
provenance = { identified_by = "hand", iteration = 3 }

[conventions]
euler_sequence = "ZYX"
product_of_inertia = "tensor"
torque_axis = [1.0, 0.0, 0.0]
mode_names = { x = "fore-aft", y = "side", z = "vertical", rx = "roll", ry = "pitch", rz = "yaw" }

[powerplant]
mass_kg = 180.5
cg_mm = [-20.0, 15.5, 230.0]
inertia_kg_m2 = { xx = 6.2, yy = 9.1, zz = 8.4, xy = 0.3, xz = -0.25, yz = 0.4 }

[[mounts]]
name = "right"
position_mm = [10.0, 420.0, 380.0]
euler_deg = [12.0, -5.0, 30.0]
stiffness_N_per_mm = [180.0, 120.0, 60.0]
damping_N_s_per_mm = [0.3, 0.2, 0.1]

[[mounts]]
name = "left"
position_mm = [-30.0, -400.0, 350.0]
euler_deg = [0.0, -90.0, -90.0]
euler_sequence = "ZYZ"
stiffness_N_per_mm = [150.0, 100.0, 40.0]
loss_factor = 0.12

[[mounts]]
name = "rod"
position_mm = [210.0, 30.0, 40.0]
direction_cosines = [[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
stiffness_N_per_mm = [130.0, 5.0, 5.0]

[chassis]
mass_kg = 1250.0
cg_mm = [600.0, 0.0, -50.0]
inertia_kg_m2 = { xx = 480.0, yy = 1900.0, zz = 2100.0, xz = 35.0 }

[[chassis.suspensions]]
name = "FL"
position_mm = [1500.0, 750.0, -300.0]
stiffness_N_per_mm = [60.0, 40.0, 25.0]
damping_N_s_per_mm = [0.5, 0.5, 1.8]

[[chassis.suspensions]]
name = "FR"
position_mm = [1500.0, -750.0, -300.0]
stiffness_N_per_mm = [60.0, 40.0, 25.0]
loss_factor = 0.05

[[chassis.suspensions]]
name = "RL"
position_mm = [-1100.0, 740.0, -280.0]
stiffness_N_per_mm = [55.0, 35.0, 22.0]

[[chassis.suspensions]]
name = "RR"
position_mm = [-1100.0, -740.0, -280.0]
stiffness_N_per_mm = [55.0, 35.0, 22.0]

[optimize]
variables = ["mounts[rod].stiffness"]
settings = { tolerance = 1e-8 }
"""


def _assert_same_matrices(a, b, rtol=0.0):
    ma, mb = vehicle_matrices(a), vehicle_matrices(b)
    for name in BLOCKS:
        x, y = getattr(ma, name), getattr(mb, name)
        assert (x is None) == (y is None), name
        if x is None:
            continue
        if rtol == 0.0:
            np.testing.assert_array_equal(x, y, err_msg=name)
        else:
            np.testing.assert_allclose(x, y, rtol=0.0, atol=rtol * max(np.abs(x).max(), 1e-300),
                                       err_msg=name)


def _round_trip(problem, tmp_path):
    path = tmp_path / "written.toml"
    path.write_text(dumps_problem(problem.vehicle, problem.sections, header="round trip\ntest"),
                    encoding="utf-8")
    return load_problem(path), path


@pytest.mark.parametrize("vehicle", ["3cyl", "4cyl", "6cyl"])
def test_paper_files_round_trip_bit_identical(vehicle, paper_problem_path, tmp_path):
    original = load_problem(paper_problem_path(vehicle))
    again, _ = _round_trip(original, tmp_path)
    _assert_same_matrices(original.vehicle, again.vehicle)
    assert again.vehicle.name == original.vehicle.name
    assert again.vehicle.metadata == original.vehicle.metadata


def test_every_feature_round_trips_bit_identical(tmp_path):
    source = tmp_path / "featured.toml"
    source.write_text(FEATURED, encoding="utf-8")
    original = load_problem(source)
    again, written = _round_trip(original, tmp_path)
    _assert_same_matrices(original.vehicle, again.vehicle)
    a, b = original.vehicle, again.vehicle
    assert dataclasses.asdict(a.conventions).keys() == dataclasses.asdict(b.conventions).keys()
    assert (b.conventions.euler_sequence, b.conventions.product_of_inertia) == ("ZYX", "tensor")
    np.testing.assert_array_equal(b.conventions.torque_axis, a.conventions.torque_axis)
    assert b.conventions.mode_names == a.conventions.mode_names
    assert [m.euler_sequence for m in b.mounts] == ["ZYX", "ZYZ", None]
    assert b.mount("left").loss_factor == 0.12 and b.mount("rod").euler_angles is None
    assert [s.name for s in b.chassis.suspensions] == ["FL", "FR", "RL", "RR"]
    assert b.metadata == a.metadata
    assert again.sections == original.sections
    text = written.read_text(encoding="utf-8")
    assert text.startswith("# round trip\n# test\n")
    # The written text is valid TOML that tomllib reads back to the same document.
    assert tomllib.loads(text)["mounts"][2]["direction_cosines"][2] == [-1.0, 0.0, 0.0]


@given(data=st.data())
def test_random_vehicles_round_trip_to_12_digits(data, random_layout):
    vehicle = data.draw(random_layout(chassis=True))
    again = parse_problem(tomllib.loads(dumps_problem(vehicle))).vehicle
    # 12 significant digits written: each entry comes back within ~5e-12 relative; sums of a
    # few such terms keep the matrices within 1e-10 of their largest entry.
    _assert_same_matrices(vehicle, again, rtol=1e-10)
    assert [m.name for m in again.mounts] == [m.name for m in vehicle.mounts]


def test_non_diagonal_suspension_cannot_be_written(tmp_path):
    source = tmp_path / "featured.toml"
    source.write_text(FEATURED, encoding="utf-8")
    vehicle = load_problem(source).vehicle
    s = vehicle.chassis.suspensions[0]
    tilted = dataclasses.replace(s, stiffness=np.array([[1.0, 0.5, 0.0], [0.5, 1.0, 0.0],
                                                        [0.0, 0.0, 1.0]]))
    chassis = dataclasses.replace(vehicle.chassis,
                                  suspensions=(tilted,) + vehicle.chassis.suspensions[1:])
    with pytest.raises(ValueError, match="suspension 'FL': a non-diagonal stiffness matrix"):
        dumps_problem(dataclasses.replace(vehicle, chassis=chassis))
