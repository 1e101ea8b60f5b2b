"""Load cases in the layout NLP (nlp/loads.py, design/kinds/load_*.py) and their verification.

Parity tier: at a design x with the equilibrium states from the verifier's Newton solves, every
NLP row equals the verifier's value and the equilibrium equations hold (1e-10). Exactness: the
CasADi Jacobian of the equilibrium residual is the tangent stiffness (a finite difference checks
the design derivatives; the product never uses one). The shipped problem optimises to a layout
the verifier accepts, and the SDP refuses the non-linear problem by name.
"""

from __future__ import annotations

import numpy as np
import pytest

import mountopt
from mountopt.design import design_problem
from mountopt.loads.cases import generalized_load, preset_case
from mountopt.loads.equilibrium import solve_case, tangent_stiffness
from mountopt.loads.expressions import restoring_terms
from mountopt.verify import verify

ca = pytest.importorskip("casadi")
from mountopt.nlp import build_layout_nlp  # noqa: E402

PARITY = 1e-10  # the same laws in CasADi and NumPy: round-off only
SHIPPED = "loads-4cyl-tra.toml"


@pytest.fixture(scope="module")
def shipped(repo_root):
    problem = mountopt.load_problem(repo_root / "problems" / SHIPPED)
    design = design_problem(problem)
    return problem, design, build_layout_nlp(design)


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_every_load_row_matches_the_verifier(shipped, seed):
    from nlp_cases import nlp_and_verifier_at_random_point

    _, design, nlp = shipped
    at = nlp_and_verifier_at_random_point(design, nlp, seed)
    values, terms, check, table, rows = (at[k] for k in ("values", "terms", "check", "table",
                                                         "rows"))
    assert {r.kind for r in rows} >= {"load_margin", "load_force", "load_deflection",
                                      "frequency_band", "tra_residual"}
    for row, value in zip(rows, values):
        c = table[row.name]
        scale = max(1.0, abs(c.value))
        assert abs(value - c.value) <= PARITY * scale, row.name
        assert (row.lower, row.unit) == (c.lower, c.unit), row.name
    g = at["g"]
    for row in nlp.builder.rows:
        if row.kind == "equation":  # equilibria, eigenpairs: hold at the NumPy solution
            assert np.abs(g[row.start:row.start + row.size]).max() <= PARITY, row.name
    # The objective's epigraph variable starts at the verifier's largest travel.
    for key, value in zip(nlp.terms, terms):
        assert value == pytest.approx(check.terms[key], rel=PARITY), key


def test_the_residual_jacobian_is_the_tangent_stiffness(shipped):
    problem, _, _ = shipped
    v = problem.vehicle
    q = ca.SX.sym("q", 6)
    mounts = [(m.name, m.characteristic, ca.DM(m.rotation), ca.DM(m.position),
               ca.DM(v.powerplant.cg), ca.DM(m.stiffness)) for m in v.mounts]
    _, R = restoring_terms(mounts, q)
    f = ca.Function("R", [q], [R, ca.jacobian(R, q)])
    for case in ("curb", "bump_3g", "full_load_first"):
        found = solve_case(v, preset_case(case) if case != "full_load_first" else
                           mountopt.analyze_loads(problem).equilibrium(case).case)
        value, jacobian = (np.array(a) for a in f(found.displacement))
        F = generalized_load(v, found.case)
        # The CasADi residual is zero at the verifier's equilibrium ...
        assert np.abs(value.ravel() - F).max() <= 1e-10 * np.abs(F).max()
        # ... and its exact Jacobian is the NumPy tangent stiffness.
        K = tangent_stiffness(v, found.displacement)
        np.testing.assert_allclose(jacobian, K, rtol=0, atol=1e-10 * np.abs(K).max())


def test_design_derivatives_of_the_equilibrium_rows_are_exact(shipped):
    """d g / d w from CasADi against central differences of the same rows (test only)."""
    _, design, nlp = shipped
    x = 0.5 * (design.space.lower + design.space.upper)
    w0, p = nlp.start(x)
    g = nlp.constraints
    jac = ca.Function("J", [nlp.builder.w, nlp.builder.p],
                      [ca.jacobian(nlp.builder.g_expr(), nlp.builder.w)])
    J = np.array(jac(w0, p))
    w0 = np.array(w0).ravel()
    rows = [r for r in nlp.builder.rows if r.name.startswith("equilibrium under")]
    picked = np.concatenate([np.arange(r.start, r.start + r.size) for r in rows])
    h = 1e-7
    for j in range(design.space.size):
        e = np.zeros_like(w0)
        e[j] = h
        numeric = (np.array(g(w0 + e, p)).ravel() - np.array(g(w0 - e, p)).ravel()) / (2 * h)
        # Rows are O(1); central differences of piecewise cubics: O(h²) ~1e-12, or O(h) where a
        # deflection sits on a knot (u = 0 at curb): 1e-6 covers both.
        assert np.abs(numeric[picked] - J[picked, j]).max() <= 1e-6, j


def test_the_shipped_problem_optimises_to_a_verified_layout(shipped):
    problem, design, _ = shipped
    result = mountopt.solve(design, starts=2)
    assert result.status == "optimal"
    assert result.verification.feasible
    # The objective (largest shear travel in first gear, normalised by the baseline's 9.08 mm)
    # goes down by more than 10 % (0.836 in results/loads-4cyl-tra/).
    assert result.verification.objective < 0.9
    # The verifier's rows are its own Newton solutions at the optimum: re-solve independently.
    loads = mountopt.analyze_loads(result.vehicle)
    first = solve_case(result.vehicle, design.objectives[0].case)
    largest = max(abs(first.mount(n).deflection[0]) for n in ("RHM", "LHM", "LTR"))
    baseline = solve_case(design.space.base, design.objectives[0].case)
    before = max(abs(baseline.mount(n).deflection[0]) for n in ("RHM", "LHM", "LTR"))
    assert largest / before == pytest.approx(result.verification.objective, rel=1e-9)
    assert loads.ok


def test_the_sdp_refuses_rate_curves_and_load_kinds_by_name(shipped):
    from mountopt.convex.convexity import ConvexityError, check_convex

    _, design, _ = shipped
    with pytest.raises(ConvexityError) as error:
        check_convex(design)
    message = str(error.value)
    assert "the rate curves of mounts ['RHM', 'LHM', 'LTR']" in message
    assert "load_margin: margins at a load case's equilibrium" in message
    assert "load_travel: the travel at a load case's equilibrium" in message


def test_linear_static_limits_stay_convex(repo_root):
    """A linear problem's static limits are still posed by the SDP (nothing refused)."""
    from mountopt.convex.convexity import convexity_problems

    design = design_problem(mountopt.load_problem(repo_root / "problems" / "paper-4cyl-tra.toml"))
    assert convexity_problems(design) == []


@pytest.mark.parametrize("entry, words", [
    ('kind = "load_deflection"\nmax_mm = [1.0, 1.0, 1.0]', "key 'optimize.constraints[7].case'"),
    ('kind = "load_deflection"\ncase = "nope"\nmax_mm = [1.0, 1.0, 1.0]',
     "expected a load case name"),
    ('kind = "load_force"\ncase = "curb"\nmax_N = [inf, inf, inf]', "at least one finite limit"),
    ('kind = "load_margin"\ncase = "curb"\nmin_travel_mm = 20.0', "expected a margin below"),
])
def test_bad_load_constraints_are_one_line(repo_root, tmp_path, entry, words):
    text = (repo_root / "problems" / SHIPPED).read_text(encoding="utf-8")
    path = tmp_path / "bad.toml"
    path.write_text(text + f"\n[[optimize.constraints]]\n{entry}\n", encoding="utf-8")
    with pytest.raises(mountopt.ProblemFileError) as error:
        design_problem(mountopt.load_problem(path))
    assert "\n" not in str(error.value) and words in str(error.value)


def test_linear_kinds_on_rate_curves_match_the_verifier(shipped):
    """With rate curves, every stage sees the vehicle linearised at curb: a linear static limit
    and a stiffness objective agree between the NLP and the verifier too."""
    import dataclasses

    from mountopt.design import Objective
    from mountopt.design.kinds import MountDeflectionLimit, StaticDeflectionLimit

    _, design, _ = shipped
    extra = (StaticDeflectionLimit(load="weight", limits=(np.inf, np.inf, 0.01, np.inf,
                                                          np.inf, np.inf)),
             MountDeflectionLimit(load="torque", mounts=("LTR",), limits=(0.02, np.inf, np.inf),
                                  torque_N_m=500.0))
    problem = dataclasses.replace(design, constraints=design.constraints + extra,
                                  objectives=(Objective(kind="total_stiffness"),))
    nlp = build_layout_nlp(problem)
    x = 0.3 * design.space.lower + 0.7 * design.space.upper
    w0, p = nlp.start(x)
    values, terms = (np.array(v).ravel() for v in nlp.quantities(w0, p))
    check = verify(problem, x)
    table = {c.name: c for c in check.checks}
    for row, value in zip(nlp.inequality_rows, values):
        assert abs(value - table[row.name].value) <= PARITY * max(1.0, abs(value)), row.name
    for key, value in zip(nlp.terms, terms):
        assert value == pytest.approx(check.terms[key], rel=PARITY), key
