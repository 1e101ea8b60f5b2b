"""CasADi vs NumPy parity: the symbolic model and every NLP constraint and objective function.

The NLP's rows are evaluated at a design x with its auxiliary unknowns (eigenpairs, static
deflections, responses) taken from the NumPy analysis; they must equal the verifier's values,
and the auxiliary equations must hold, to 1e-10.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mountopt import load_problem
from mountopt.design import DesignSpaceBuilder, design_problem
from mountopt.model.systems import vehicle_matrices
from mountopt.verify import verify

ca = pytest.importorskip("casadi")
from mountopt.nlp import build_layout_nlp  # noqa: E402
from mountopt.symbolic import symbolic_matrices  # noqa: E402

pytestmark = pytest.mark.filterwarnings("error")

# The same arithmetic in another order (CasADi graph vs NumPy/LAPACK): round-off ~1e-15
# relative; eigenvalues of well-separated modes keep it. 1e-10 is the parity the issue asks.
PARITY = 1e-10


def _space_of_everything(vehicle):
    """Every mount position, Euler angle and stiffness a design variable (±10 % boxes)."""
    builder = DesignSpaceBuilder(vehicle)
    for m in vehicle.mounts:
        for attr, value in (("position", m.position), ("euler", m.euler_angles),
                            ("stiffness", m.stiffness)):
            for i in range(3):
                span = 0.1 * abs(value[i]) + (0.01 if attr != "stiffness" else 1.0)
                builder.free(f"mounts[{m.name}].{attr}", i, value[i] - span, value[i] + span)
    return builder.build()


@given(data=st.data())
def test_symbolic_blocks_match_numpy_on_random_layouts(data, random_layout):
    vehicle = data.draw(random_layout(chassis=True))
    space = _space_of_everything(vehicle)
    x = ca.SX.sym("x", space.size)
    sym = symbolic_matrices(vehicle, space.field_values(x))
    names = ("K_e", "K_ec", "K_c", "C_e", "C_ec", "C_c", "H_e", "H_ec", "H_c")
    f = ca.Function("blocks", [x], [getattr(sym, n) for n in names])
    draw = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=space.size,
                                       max_size=space.size)))
    point = space.lower + draw * (space.upper - space.lower)
    numeric = vehicle_matrices(space.vehicle(point))
    for name, value in zip(names, f(point)):
        expected = getattr(numeric, name)
        scale = max(np.abs(expected).max(), 1e-300)
        assert np.abs(np.array(value) - expected).max() <= PARITY * scale, name


@pytest.fixture(scope="module")
def all_constraints(repo_root):
    design = design_problem(load_problem(repo_root / "problems" / "all-constraints.toml"))
    return design, build_layout_nlp(design)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_constraint_and_objective_matches_the_verifier(all_constraints, seed):
    from nlp_cases import nlp_and_verifier_at_random_point

    design, nlp = all_constraints
    at = nlp_and_verifier_at_random_point(design, nlp, seed)
    values, terms, check, table, rows = (at[k] for k in ("values", "terms", "check", "table",
                                                         "rows"))
    kinds = {r.kind for r in rows}
    assert kinds >= {"frequency_band", "mode_separation", "energy_decoupling", "tra_residual",
                     "tra_frequency", "static_deflection", "mount_deflection"}
    for row, value in zip(rows, values):
        c = table[row.name]
        assert value == pytest.approx(c.value, rel=PARITY, abs=PARITY), row.name
        assert (row.lower, row.unit) == (c.lower, c.unit), row.name
    assert set(nlp.terms) == set(check.terms)
    for key, value in zip(nlp.terms, terms):
        assert value == pytest.approx(check.terms[key], rel=PARITY), key
    # The auxiliary equations hold at the NumPy solution (rows are scaled to O(1)).
    g = at["g"]
    for row in nlp.builder.rows:
        if row.kind == "equation":
            assert np.abs(g[row.start:row.start + row.size]).max() <= PARITY, row.name


def test_exact_tra_rows_vanish_on_a_decoupled_layout(repo_root):
    """Eq. (27) as equations: zero at a layout the verifier finds decoupled, not elsewhere."""
    from nlp_cases import tra_optimum, tra_problem

    from mountopt import parse_problem

    design = design_problem(parse_problem(tra_problem(9.0)))
    nlp = build_layout_nlp(design)
    (row,) = [r for r in nlp.builder.rows if r.kind == "tra_residual"]
    assert row.size == 2  # eq. (35): Σ k z = 0 and Σ k y z = 0; the rest of (28) is constant 0
    for x, expected in ((tra_optimum(9.0), 0.0), (design.space.baseline, None)):
        w0, p = nlp.start(x)
        g = np.array(nlp.constraints(w0, p)).ravel()[row.start:row.start + row.size]
        residual = verify(design, x).analysis.tra.residual
        if expected is None:
            assert residual > 0.1 and np.abs(g).max() > 0.01
        else:
            assert residual < 1e-12 and np.abs(g).max() < 1e-12
