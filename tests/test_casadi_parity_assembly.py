"""One model, numbers or symbols: the real entry points agree.

``symbolic_matrices`` (CasADi, what IPOPT and ``identify`` optimise) and ``vehicle_matrices``
(NumPy, what the verifier checks) are called on random vehicles that carry every form the
numeric model accepts: full, rotated and non-symmetric suspension stiffness and damping
matrices, viscous damping and loss factors on mounts and suspensions, mounts oriented by Euler
angles of each supported sequence and by direction cosines. Every field is a symbol at once;
every block of eq. (10), both damping kinds and the mass matrices must agree at a random point,
and so must the mount terms the NLP reads (mount positions and Π).

Warnings are errors here: CasADi 3.8 warns when NumPy functions are applied to its types (its
numpy bridge changed), and the assembly must never go through that bridge (style.md).
"""

from __future__ import annotations

import dataclasses
import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mountopt import load_problem
from mountopt.conventions import EULER_SEQUENCES
from mountopt.design import design_problem
from mountopt.model.bodies import Chassis, Suspension, Vehicle
from mountopt.model.fields import FieldError, field_value, with_field_values
from mountopt.model.kinematics import euler_rotation
from mountopt.model.systems import vehicle_matrices

ca = pytest.importorskip("casadi")
from mountopt.nlp import build_layout_nlp  # noqa: E402
from mountopt.symbolic import symbolic_matrices  # noqa: E402
from mountopt.verify import verify  # noqa: E402

pytestmark = pytest.mark.filterwarnings("error")

# Both paths run the same walk (model/blocks.py) with the same operations in the same order;
# they differ only in CasADi's vs NumPy's summation order in products and their sin/cos, each
# ~1e-16 relative, over chains ~10 products deep. 1e-10 relative to each block's largest entry
# (the parity) leaves ~5 orders of margin; the diagonal-only bug it guards was 7e-2.
PARITY = 1e-10

BLOCKS = ("M_e", "K_e", "C_e", "H_e", "M_c", "K_c", "C_c", "H_c", "K_ec", "C_ec", "H_ec")


def _floats(low, high, n=None):
    one = st.floats(low, high, allow_nan=False, allow_infinity=False)
    return one if n is None else st.lists(one, min_size=n, max_size=n).map(np.array)


@st.composite
def _full_suspension(draw, s: Suspension) -> Suspension:
    """The suspension with rotated (full) stiffness and damping, sometimes non-symmetric.

    ``R diag(k) Rᵀ + S`` with ``S`` skew: its symmetric part is ``R diag(k) Rᵀ`` (positive
    definite), which is all :class:`Suspension` requires.
    """
    R = euler_rotation("ZYX", draw(_floats(-np.pi, np.pi, 3)))
    k = np.diag(s.stiffness)
    skew = draw(_floats(-0.3, 0.3, 3)) * k.min()
    S = np.array([[0.0, skew[0], skew[1]], [-skew[0], 0.0, skew[2]], [-skew[1], -skew[2], 0.0]])
    stiffness = R @ np.diag(k) @ R.T + (S if draw(st.booleans()) else 0.0)
    damping = R @ np.diag(draw(_floats(10.0, 2e3, 3))) @ R.T
    return dataclasses.replace(s, stiffness=stiffness, damping=damping,
                               loss_factor=draw(_floats(0.0, 0.3)))


@st.composite
def full_vehicles(draw, random_layout) -> Vehicle:
    """A random vehicle with every orientation form, both damping kinds, full suspensions."""
    vehicle = draw(random_layout(chassis=True))
    # Orientation: one mount per Euler sequence, one by direction cosines, the rest at random.
    forms = list(EULER_SEQUENCES) + ["dcm"]
    forms += [draw(st.sampled_from(forms)) for _ in range(len(vehicle.mounts) - len(forms))]
    # Damping: one viscous mount and one with a loss factor at least, the rest at random.
    kinds = ["viscous", "loss"] + [draw(st.sampled_from(("viscous", "loss", "both")))
                                   for _ in range(len(vehicle.mounts) - 2)]
    mounts = []
    for m, form, kind in zip(vehicle.mounts, draw(st.permutations(forms)),
                             draw(st.permutations(kinds))):
        damping = draw(_floats(1.0, 500.0, 3)) if kind != "loss" else np.zeros(3)
        loss = draw(_floats(0.01, 0.5)) if kind != "viscous" else 0.0
        m = dataclasses.replace(m, damping=damping, loss_factor=loss)
        if form == "dcm":
            m = dataclasses.replace(m, euler_angles=None, euler_sequence=None)
        else:
            m = m.with_euler(m.euler_angles, form)
        mounts.append(m)
    chassis = vehicle.chassis
    suspensions = tuple(draw(_full_suspension(s)) for s in chassis.suspensions)
    return dataclasses.replace(vehicle, mounts=tuple(mounts),
                               chassis=Chassis(chassis.body, suspensions))


def _fields(vehicle: Vehicle) -> list:
    """Every field of the vehicle that can be a symbol."""
    fields = [f"{owner}.{attr}" for owner in ("powerplant", "chassis")
              for attr in ("mass", "cg", "inertia")]
    for m in vehicle.mounts:
        fields += [f"mounts[{m.name}].position", f"mounts[{m.name}].stiffness"]
        if m.euler_angles is not None:
            fields.append(f"mounts[{m.name}].euler")
    for s in vehicle.chassis.suspensions:
        fields += [f"suspensions[{s.name}].position", f"suspensions[{s.name}].stiffness"]
    return fields


@st.composite
def _moved(draw, vehicle: Vehicle, fields: list) -> dict:
    """New values of every field, small enough to keep every body and spring physical."""
    relative = {"mass": 0.1, "inertia": 1e-3, "stiffness": 0.1}
    values = {}
    for field in fields:
        base = field_value(vehicle, field)
        attr = field.rsplit(".", 1)[1]
        if attr in ("cg", "position"):
            step = draw(_floats(-0.01, 0.01, base.size))  # [m]
        elif attr == "euler":
            step = draw(_floats(-0.1, 0.1, base.size))  # [rad]
        elif field.startswith("suspensions"):
            # Stiffening the diagonal keeps the (fixed) off-diagonal matrix positive definite.
            step = base * draw(_floats(0.0, 0.1, base.size))
        else:
            step = base * draw(_floats(-relative[attr], relative[attr], base.size))
        values[field] = base + step
    return values


def _assert_parity(symbolic, numeric, what):
    symbolic = np.array(symbolic, dtype=float)
    numeric = np.asarray(numeric, dtype=float)
    scale = np.abs(numeric).max()
    assert scale > 0.0, what  # every block is non-zero by construction of full_vehicles
    np.testing.assert_allclose(symbolic, numeric, rtol=0.0, atol=PARITY * scale, err_msg=what)


def _symbolic_at(vehicle, values, kind):
    """``symbolic_matrices`` with every field in ``values`` a symbol, evaluated at ``values``."""
    symbols = {f: getattr(ca, kind).sym(f, v.size) for f, v in values.items()}
    sym = symbolic_matrices(vehicle, symbols)
    outputs = [getattr(sym, n) for n in BLOCKS] + [sym.K, sym.M]
    for m in sym.mounts:
        outputs += [m.position, m.rotation, m.stiffness]
    if symbols:  # truly symbolic, not silently numeric
        assert isinstance(sym.K, (ca.SX, ca.MX)), type(sym.K)
    f = ca.Function("assembly", list(symbols.values()), outputs)
    return f.call([values[n] for n in symbols])


@settings(max_examples=20)  # each example builds and evaluates one SX or MX graph (~0.1 s)
@given(data=st.data())
def test_symbolic_matrices_equal_vehicle_matrices_with_every_field_a_symbol(data, random_layout):
    vehicle = data.draw(full_vehicles(random_layout))
    values = data.draw(_moved(vehicle, _fields(vehicle)))
    kind = data.draw(st.sampled_from(("SX", "MX")))  # the NLP builds SX, identify MX
    out = _symbolic_at(vehicle, values, kind)
    moved = with_field_values(vehicle, values)
    numeric = vehicle_matrices(moved)
    for name, value in zip(BLOCKS, out):
        _assert_parity(value, getattr(numeric, name), name)
    coupled = numeric.system("coupled")
    _assert_parity(out[len(BLOCKS)], coupled.K, "K (12×12)")
    _assert_parity(out[len(BLOCKS) + 1], coupled.M, "M (12×12)")
    terms = out[len(BLOCKS) + 2:]
    for i, m in enumerate(moved.mounts):
        position, rotation, stiffness = terms[3 * i:3 * i + 3]
        _assert_parity(np.array(position).ravel(), m.position, f"mount {m.name} position")
        _assert_parity(rotation, m.rotation, f"mount {m.name} Π")
        _assert_parity(np.array(stiffness).ravel(), m.stiffness, f"mount {m.name} stiffness")


@settings(max_examples=10)
@given(data=st.data())
def test_symbolic_matrices_without_symbols_equal_vehicle_matrices(data, random_layout):
    """The fixed values (full suspension matrices, direction cosines, damping) enter as is."""
    vehicle = data.draw(full_vehicles(random_layout))
    out = _symbolic_at(vehicle, {}, "SX")
    numeric = vehicle_matrices(vehicle)
    for name, value in zip(BLOCKS, out):
        _assert_parity(value, getattr(numeric, name), name)
    _assert_parity(out[len(BLOCKS)], numeric.system("coupled").K, "K (12×12)")


def _rotated_suspensions(vehicle: Vehicle, angle: float) -> Vehicle:
    R = euler_rotation("ZYZ", [angle, 0.0, 0.0])
    chassis = vehicle.chassis
    return dataclasses.replace(vehicle, chassis=Chassis(chassis.body, tuple(
        dataclasses.replace(s, stiffness=R @ s.stiffness @ R.T) for s in chassis.suspensions)))


def test_paper_6cyl_with_suspensions_rotated_keeps_the_full_matrix(paper_problem_path):
    """The issue's case: rotated 0.3 rad about Z, K(c) differed by 7.4 % (diagonal only)."""
    vehicle = _rotated_suspensions(load_problem(paper_problem_path("6cyl")).vehicle, 0.3)
    fields = [f"suspensions[{s.name}].stiffness" for s in vehicle.chassis.suspensions]
    values = {f: field_value(vehicle, f) for f in fields}
    out = _symbolic_at(vehicle, values, "SX")
    numeric = vehicle_matrices(vehicle)
    K_c = np.array(out[BLOCKS.index("K_c")])
    gap = np.linalg.norm(K_c - numeric.K_c) / np.linalg.norm(numeric.K_c)
    assert gap <= PARITY
    # The off-diagonal entries are there to keep: the diagonal alone is far off (3.4 % on the
    # chassis identified in issue 17, whose x and y rates differ less than the earlier one's).
    diagonal_only = dataclasses.replace(vehicle, chassis=Chassis(vehicle.chassis.body, tuple(
        dataclasses.replace(s, stiffness=np.diag(np.diag(s.stiffness)))
        for s in vehicle.chassis.suspensions)))
    lost = vehicle_matrices(diagonal_only).K_c
    assert np.linalg.norm(lost - numeric.K_c) / np.linalg.norm(numeric.K_c) > 0.02


def test_a_free_suspension_diagonal_keeps_the_off_diagonal_entries(paper_problem_path):
    vehicle = _rotated_suspensions(load_problem(paper_problem_path("6cyl")).vehicle, 0.3)
    s = vehicle.chassis.suspensions[0]
    field = f"suspensions[{s.name}].stiffness"
    new = field_value(vehicle, field) * 1.5
    moved = with_field_values(vehicle, {field: new}).chassis.suspensions[0]
    np.testing.assert_array_equal(np.diag(moved.stiffness), new)
    off = ~np.eye(3, dtype=bool)
    np.testing.assert_array_equal(moved.stiffness[off], s.stiffness[off])


def _dcm_vehicle(paper_problem_path) -> Vehicle:
    vehicle = load_problem(paper_problem_path("4cyl")).vehicle
    m = vehicle.mounts[0]
    return vehicle.replace_mount(m.name, rotation=m.rotation)  # drops the Euler angles


@pytest.mark.parametrize("field, message", [
    ("mounts[{m}].euler", r"'mounts\[{m}\]\.euler' cannot be free: mount '{m}' is oriented by "
                          r"direction cosines"),
    ("mounts[{m}].damping", r"'mounts\[{m}\]\.damping': damping is fixed data"),
    ("mounts[{m}].loss_factor", r"'mounts\[{m}\]\.loss_factor': loss_factor is fixed data"),
    ("suspensions[FL].damping", r"'suspensions\[FL\]\.damping': damping is fixed data"),
    ("mounts[{m}].rotation", r"'mounts\[{m}\]\.rotation': rotation is fixed data"),
    ("mounts[nowhere].position", r"\['mounts\[nowhere\]\.position'\] name nothing"),
    ("suspensions[FL].euler", r"'suspensions\[FL\]\.euler': suspensions have no Euler angles"),
])
def test_a_field_the_model_cannot_free_is_refused_by_name(paper_problem_path, field, message):
    vehicle = _dcm_vehicle(paper_problem_path)
    name = vehicle.mounts[0].name
    field, message = field.format(m=name), message.format(m=re.escape(name))
    with pytest.raises(FieldError, match=message):
        symbolic_matrices(vehicle, {field: ca.SX.sym("x", 3)})


def test_fields_of_an_absent_chassis_and_wrong_sizes_are_refused_by_name(paper_problem_path):
    vehicle = dataclasses.replace(load_problem(paper_problem_path("4cyl")).vehicle, chassis=None)
    with pytest.raises(FieldError, match=r"\['chassis\.mass'\] name nothing .* no chassis"):
        symbolic_matrices(vehicle, {"chassis.mass": ca.SX.sym("m")})
    name = vehicle.mounts[0].name
    with pytest.raises(FieldError, match=rf"'mounts\[{name}\]\.position' must have 3 entries"):
        symbolic_matrices(vehicle, {f"mounts[{name}].position": ca.SX.sym("p", 2)})
    with pytest.raises(FieldError, match="no mount named 'nowhere'"):
        with_field_values(vehicle, {"mounts[nowhere].position": np.zeros(3)})


@pytest.mark.parametrize("seed", [0, 1])
def test_nlp_quantities_match_the_verifier_with_full_suspensions_and_direction_cosines(
        repo_root, seed):
    """The NLP's own rows (mount deflections read Π and p from the assembly) on a vehicle the
    shipped files cannot write: rotated suspensions and a fixed-orientation mount by direction
    cosines (mount "1" of all-constraints.toml has no free Euler angles)."""
    design = design_problem(load_problem(repo_root / "problems" / "all-constraints.toml"))
    base = _rotated_suspensions(design.space.base, 0.3)
    base = base.replace_mount("1", rotation=base.mount("1").rotation)
    assert base.mount("1").euler_angles is None
    design = dataclasses.replace(design, space=dataclasses.replace(design.space, base=base))
    nlp = build_layout_nlp(design)
    rng = np.random.default_rng(seed)
    space = design.space
    x = space.lower + rng.random(space.size) * (space.upper - space.lower)
    w0, p = nlp.start(x)
    values, terms = (np.array(v).ravel() for v in nlp.quantities(w0, p))
    check = verify(design, x)
    table = {c.name: c for c in check.checks}
    kinds = {r.kind for r in nlp.inequality_rows}
    assert {"mount_deflection", "static_deflection", "frequency_band"} <= kinds
    for row, value in zip(nlp.inequality_rows, values):
        # Same 1e-10 parity as above; absolute for rows whose value is ~0.
        assert value == pytest.approx(table[row.name].value, rel=PARITY, abs=PARITY), row.name
    for key, value in zip(nlp.terms, terms):
        assert value == pytest.approx(check.terms[key], rel=PARITY), key


def test_the_warning_guard_is_live():
    """Under this module's filter a NumPy call on a CasADi value fails (CasADi ≥ 3.8 warns)."""
    version = tuple(int(v) for v in ca.__version__.split(".")[:2])
    if version < (3, 8):
        pytest.skip(f"casadi {ca.__version__} predates the numpy-bridge warning")
    with pytest.raises(Warning, match="numpy function was called on a casadi value"):
        np.cos(ca.SX.sym("x"))
