"""Shared test fixtures: the paper's problem files, a problem-file writer and random layouts.

Hypothesis runs derandomized (the same examples on every run, no example database), as the
project standards require; ``pytest --hypothesis-profile=NAME`` selects another profile.

Random layouts are built by the session fixture ``random_layout``, which returns a function
building a hypothesis strategy of :class:`~mountopt.model.bodies.Vehicle`; draw from it with
``st.data()``::

    @given(data=st.data())
    def test_something(data, random_layout):
        vehicle = data.draw(random_layout(chassis=True))
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import settings
from hypothesis import strategies as st

from mountopt.model.bodies import Chassis, Mount, RigidBody, Suspension, Vehicle
from mountopt.model.kinematics import euler_rotation

REPO = Path(__file__).resolve().parents[1]
PROBLEMS = REPO / "problems"
PAPER_VEHICLES = ("3cyl", "4cyl", "6cyl")

settings.register_profile(
    "mountopt", derandomize=True, database=None, deadline=None, max_examples=25, print_blob=True
)
# ``pytest --hypothesis-profile=thorough``: fresh random examples on every run (seed printed by
# ``--hypothesis-seed=N`` to replay), 20× as many; the check that every property holds for every
# example its strategy can draw, not only for the derandomized 25 (docs/testing.md).
settings.register_profile(
    "thorough", derandomize=False, database=None, deadline=None, max_examples=500, print_blob=True
)
settings.load_profile("mountopt")


def pytest_addoption(parser):
    parser.addoption("--reverse", action="store_true", default=False,
                     help="run the test files in reverse order (a check that no test depends "
                          "on another file having run first; docs/testing.md)")


def pytest_collection_modifyitems(config, items):
    if not config.getoption("--reverse"):
        return
    files = list(dict.fromkeys(item.path for item in items))  # collection order, no repeats
    rank = {path: i for i, path in enumerate(reversed(files))}
    items.sort(key=lambda item: rank[item.path])  # stable: order within a file is kept


@pytest.fixture(scope="session")
def repo_root() -> Path:
    """The repository root (where ``problems/`` and ``docs/`` live)."""
    return REPO


@pytest.fixture(scope="session")
def pareto_design():
    """The design problem of ``problems/pareto-4cyl.toml`` (the shipped Pareto front)."""
    pytest.importorskip("casadi")
    from mountopt.design import design_problem
    from mountopt.io.problem_file import load_problem

    return design_problem(load_problem(PROBLEMS / "pareto-4cyl.toml"))


@pytest.fixture(scope="session")
def paper_problem_path():
    """``paper_problem_path("6cyl")`` → path of ``problems/paper-6cyl.toml``."""

    def path(vehicle: str) -> Path:
        if vehicle not in PAPER_VEHICLES:
            raise ValueError(f"Bad paper vehicle {vehicle!r}. Valid options are {PAPER_VEHICLES}.")
        return PROBLEMS / f"paper-{vehicle}.toml"

    return path


@pytest.fixture(scope="session")
def paper_tables_data(paper_problem_path):
    """``paper_tables_data("6cyl")`` → the paper file as a dict, Tables 1–2 only.

    Only ``meta``, ``conventions``, ``powerplant`` and ``mounts`` are kept (no chassis, no
    extension sections), so tests of the powerplant alone do not depend on what later stages
    add to the shipped files. A fresh copy on every call.
    """
    import tomllib

    def data(vehicle: str) -> dict:
        full = tomllib.loads(paper_problem_path(vehicle).read_text(encoding="utf-8"))
        return {k: full[k] for k in ("meta", "conventions", "powerplant", "mounts") if k in full}

    return data


@pytest.fixture
def write_problem(tmp_path):
    """``write_problem(data, name="problem.toml")`` writes a dict as TOML; returns the path."""
    from mountopt.io.toml_writer import dumps_toml

    def write(data: dict, name: str = "problem.toml") -> Path:
        path = tmp_path / name
        path.write_text(dumps_toml(data), encoding="utf-8")
        return path

    return write


# --- random layouts -----------------------------------------------------------------------

def _floats(low: float, high: float, n: int | None = None):
    # No subnormals: a value below 2.2e-308 is no physical input, and products of such values
    # underflow, so no relative comparison (and no floor tied to the problem's scale) holds.
    one = st.floats(low, high, allow_nan=False, allow_infinity=False, allow_subnormal=False)
    return one if n is None else st.lists(one, min_size=n, max_size=n)


def _zero_or(low: float, high: float, n: int | None = None):
    """0 exactly, or a value in the physical range [low, high] (``n`` of them, each either).

    For damping and loss factors: absent (0) is a case of its own, and a value far below the
    physical range (1e-300 N·s/m) makes the C or H block a sum of underflowing products whose
    scale no relative comparison survives.
    """
    one = st.one_of(st.just(0.0), _floats(low, high))
    return one if n is None else st.lists(one, min_size=n, max_size=n)


def _angles():
    return _floats(-np.pi, np.pi, 3)


@st.composite
def rotations(draw) -> np.ndarray:
    """A proper rotation matrix (ZYZ Euler angles drawn uniformly in [-π, π])."""
    return euler_rotation("ZYZ", np.array(draw(_angles())))


@st.composite
def rigid_bodies(draw, mass=(20.0, 500.0), second_moments=(0.3, 10.0), cg=0.5) -> RigidBody:
    """A rigid body with a physical inertia tensor in arbitrary principal axes.

    The principal moments are built from second moments ``s_i = ∫ x_i² dm ≥ 0``
    (``I_xx = s_y + s_z`` …), so they satisfy the triangle inequality by construction.
    """
    s = np.array(draw(_floats(*second_moments, 3)))
    principal = np.array([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    R = draw(rotations())
    return RigidBody(
        mass=draw(_floats(*mass)),
        cg=np.array(draw(_floats(-cg, cg, 3))),
        inertia=R @ np.diag(principal) @ R.T,
    )


# Mount sites around the powerplant's G [m]; the first three span a triangle far wider than the
# random perturbation, so the mounts (each with k_u, k_v, k_w > 0) always hold the powerplant.
_MOUNT_SITES = np.array([[0.4, 0.4, 0.1], [-0.4, 0.3, 0.2], [0.0, -0.45, -0.1],
                         [0.3, -0.2, 0.3], [-0.3, -0.3, -0.2], [0.1, 0.5, -0.3]])


@st.composite
def random_mounts(draw, cg, n_mounts=(3, 6), jitter=0.15, stiffness=(1e4, 1e6)) -> tuple:
    """3–6 mounts near fixed sites around ``cg`` [m], random orientation, stiffness, damping."""
    n = draw(st.integers(*n_mounts))
    if not 1 <= n <= len(_MOUNT_SITES):
        raise ValueError(f"n_mounts must lie in [1, {len(_MOUNT_SITES)}], got {n}.")
    mounts = []
    for i in range(n):
        damping_kind = draw(st.sampled_from(("none", "viscous", "loss")))
        extra = {}
        if damping_kind == "viscous":
            extra["damping"] = np.array(draw(_zero_or(1.0, 500.0, 3)))  # [N·s/m]
        elif damping_kind == "loss":
            extra["loss_factor"] = draw(_zero_or(1e-3, 0.5))
        mounts.append(Mount.from_euler(
            name=f"m{i + 1}",
            position=np.asarray(cg) + _MOUNT_SITES[i] + np.array(draw(_floats(-jitter, jitter, 3))),
            sequence=draw(st.sampled_from(("ZYZ", "ZYX"))),
            angles=np.array(draw(_angles())),
            stiffness=np.array(draw(_floats(*stiffness, 3))),
            **extra,
        ))
    return tuple(mounts)


@st.composite
def random_chassis(draw) -> Chassis:
    """A car body on four suspensions near its corners, stiffness per global axis."""
    body = draw(rigid_bodies(mass=(800.0, 2000.0), second_moments=(50.0, 1500.0), cg=0.3))
    suspensions = []
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        corner = np.array([1.3 * sx, 0.75 * sy, -0.3]) + np.array(draw(_floats(-0.2, 0.2, 3)))
        suspensions.append(Suspension(
            name=f"s{i + 1}",
            position=body.cg + corner,
            stiffness=np.array(draw(_floats(1e4, 1e5, 3))),
            damping=np.array(draw(_zero_or(1.0, 2e3, 3))),  # [N·s/m]
        ))
    return Chassis(body=body, suspensions=tuple(suspensions))


@st.composite
def random_vehicles(draw, chassis: bool = False, n_mounts=(3, 6)) -> Vehicle:
    """A powerplant on 3–6 randomly placed and oriented mounts, optionally on a chassis."""
    powerplant = draw(rigid_bodies())
    return Vehicle(
        name="random",
        powerplant=powerplant,
        mounts=draw(random_mounts(powerplant.cg, n_mounts=n_mounts)),
        chassis=draw(random_chassis()) if chassis else None,
    )


@pytest.fixture(scope="session")
def random_layout():
    """``random_layout(chassis=False, n_mounts=(3, 6))`` → a strategy of random vehicles."""
    return random_vehicles


@pytest.fixture(scope="session")
def random_rotation():
    """``random_rotation()`` → a strategy of proper 3×3 rotation matrices."""
    return rotations
