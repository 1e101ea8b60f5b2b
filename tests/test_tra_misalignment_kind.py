"""The ``tra_misalignment_deg`` kind (mountopt/design/kinds/tra_misalignment.py): verifier value,
NLP rows with exact CasADi derivatives, IPOPT, objective, convex refusal and parser errors."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import mountopt
from mountopt.design import TRAMisalignmentLimit, TRAResidualLimit
from mountopt.design.kinds import CONSTRAINT_KINDS, OBJECTIVE_KINDS
from mountopt.design.spec import Objective
from mountopt.errors import ProblemFileError
from mountopt.verify import verify

pytest.importorskip("casadi")


@pytest.fixture(scope="module")
def design(repo_root):
    """paper-4cyl-tra with eq. (27) replaced by a misalignment limit of 1°."""
    base = mountopt.design_problem(mountopt.load_problem(repo_root / "problems"
                                                         / "paper-4cyl-tra.toml"))
    return dataclasses.replace(base, constraints=tuple(
        TRAMisalignmentLimit(1.0, name="aligned") if isinstance(c, TRAResidualLimit) else c
        for c in base.constraints))


def test_verifier_value_is_the_decoupling_metric(design):
    x = design.space.baseline
    check = verify(design, x)
    row = next(c for c in check.checks if c.constraint == "aligned")
    assert row.name == "aligned: TRA-eTRA misalignment" and row.unit == "deg"
    expected = check.analysis.decoupling.misalignment_deg  # 13.28° at the paper's baseline
    assert row.value == pytest.approx(expected, rel=1e-12)
    assert row.value > 13.0 and not row.satisfied


def test_nlp_rows_have_exact_derivatives(design):
    import casadi as ca

    from mountopt.nlp import build_layout_nlp

    nlp = build_layout_nlp(design)
    b = nlp.builder
    row = next(r for r in b.rows if r.name == "aligned: TRA-eTRA misalignment")
    assert row.size == 2  # sin² ≤ sin² max and cos ≥ 0
    g = b.g_expr()[row.start:row.start + row.size]
    f = ca.Function("g", [b.w, b.p], [g, ca.jacobian(g, b.w)])
    w0, p0 = nlp.start(design.space.baseline)
    value, jac = (np.asarray(v, dtype=float) for v in f(w0, p0))
    # At a start every auxiliary block holds (K q = T_A by a direct solve): the row is the
    # verifier's angle, sin²(13.28°) − sin²(1°), and cos > 0.
    angle = np.radians(verify(design, design.space.baseline).analysis.decoupling.misalignment_deg)
    assert value[0, 0] == pytest.approx(np.sin(angle) ** 2 - np.sin(np.radians(1.0)) ** 2,
                                        rel=1e-9)
    assert value[1, 0] == pytest.approx(np.cos(angle), rel=1e-9)
    # CasADi's Jacobian against central differences (step 1e-6 on O(1) scaled variables:
    # truncation ~1e-12, round-off ~1e-10 relative to the entries).
    h = 1e-6
    fd = np.empty_like(jac)
    for k in range(w0.size):
        e = np.zeros_like(w0)
        e[k] = h
        fd[:, k] = (np.asarray(f(w0 + e, p0)[0]).ravel()
                    - np.asarray(f(w0 - e, p0)[0]).ravel()) / (2 * h)
    np.testing.assert_allclose(jac, fd, atol=1e-7 * np.abs(jac).max())
    assert np.abs(jac).max() > 0.0


def test_ipopt_meets_the_limit_and_the_verifier_agrees(design):
    result = mountopt.solve(design, starts=2)
    assert result.status == "optimal"
    d = result.verification.analysis.decoupling
    assert d.misalignment_deg <= 1.0 + 1e-6  # the verifier's tolerance (1e-6 relative)
    # Aligned axes do not mean eq. (27): the eTRA stays off G, so ρ is far from 0 here.
    assert d.cg_to_etra_m > 1e-3 and result.verification.analysis.tra.residual > 0.1


def test_objective_minimises_the_angle(design):
    loose = dataclasses.replace(design, constraints=tuple(
        c for c in design.constraints if not isinstance(c, TRAMisalignmentLimit)),
        objectives=(Objective("tra_misalignment_deg"),))
    result = mountopt.solve(loose, starts=1)
    assert result.status == "optimal"
    baseline = verify(loose, loose.space.baseline).terms["tra_misalignment_deg"]
    best = result.verification.terms["tra_misalignment_deg"]
    assert baseline > 13.0 and best < 1e-6  # aligned to IPOPT's tolerance (tol 1e-10 on sin²)


def test_convex_stage_refuses_with_the_reason(design):
    kind = CONSTRAINT_KINDS["tra_misalignment_deg"]
    why = kind.convex_refusal(design.constraints[0], design)
    assert why.startswith("tra_misalignment_deg: ") and "not convex in the stiffnesses" in why
    objective = OBJECTIVE_KINDS["tra_misalignment_deg"]
    assert "tra_residual" in objective.convex_refusal(Objective("tra_misalignment_deg"),
                                                      design, 1)


def test_cli_refuses_the_stiffness_stage_before_solving(write_problem, repo_root, tmp_path,
                                                        capsys):
    import tomllib

    from mountopt.cli import main

    data = tomllib.loads((repo_root / "problems" / "paper-4cyl-tra.toml").read_text())
    data["optimize"]["constraints"][0] = {"kind": "tra_misalignment_deg", "max": 2.0}
    path = write_problem(data)
    assert main(["solve", str(path), "--stage", "stiffness", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "tra_misalignment_deg" in err and "not convex" in err and err.count("\n") == 1
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("value", [0.0, 90.0, -1.0, "5"])
def test_parser_errors_name_the_key(write_problem, repo_root, value):
    import tomllib

    data = tomllib.loads((repo_root / "problems" / "paper-4cyl-tra.toml").read_text())
    data["optimize"]["constraints"][0] = {"kind": "tra_misalignment_deg", "max": value}
    with pytest.raises(ProblemFileError, match=r"optimize\.constraints\[0\]\.max"):
        mountopt.design_problem(mountopt.load_problem(write_problem(data)))
