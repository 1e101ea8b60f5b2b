"""Shared pieces of the robust-design tests: the scatter box of the derivative checks and the
shipped robust problem files."""

from __future__ import annotations

import tomllib

import numpy as np
from hypothesis import strategies as st

from mountopt import parse_problem

WIDTH = np.array([0.15] * 3 + [5e-3] * 3 + [0.05] * 3)  # ±15 %, ±5 mm, ±0.05 rad per mount


def drawn_layout(data, random_layout, chassis: bool = False) -> tuple:
    """``(vehicle, mounts, rng)``: a random layout and a generator seeded by hypothesis."""
    vehicle = data.draw(random_layout(chassis=True) if chassis else random_layout())
    return vehicle, len(vehicle.mounts), np.random.default_rng(data.draw(st.integers(0, 2**31)))


def point_and_direction(rng, mounts: int) -> tuple:
    """``(u, v)``: an interior point of the box (angles not at zero) and a direction across it."""
    width = np.tile(WIDTH, mounts)
    return width * rng.uniform(-1.0, 1.0, 9 * mounts), width * rng.uniform(-1.0, 1.0, 9 * mounts)


def file_data(path) -> dict:
    """A problem file's TOML as a dict (to change before parsing)."""
    with open(path, "rb") as f:
        return tomllib.load(f)


def parsed(path, source: str, data=None):
    """The problem of ``data`` (default: the file at ``path``), named ``source`` in messages."""
    return parse_problem(data if data is not None else file_data(path), source=source)


def robust_key_error(path, source: str, value):
    """The ProblemFileError of the file at ``path`` with ``[optimize] robust = value``."""
    import pytest

    from mountopt.design import design_problem
    from mountopt.errors import ProblemFileError

    data = file_data(path)
    data["optimize"]["robust"] = value
    with pytest.raises(ProblemFileError) as err:
        design_problem(parsed(path, source, data))
    return err.value
