"""Robust optimisation over the rate tolerance box (``[optimize] robust``, docs/robust-design.md).

The vertex rows of the NLP and the vertex LMIs of the SDP against the rate certificate
(mountopt.robust.certificate), the exchange loop and its box verification, the shipped robust
problem's committed optimum at every corner of its box, and the one-line errors of the key.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

import mountopt
from robust_helpers import file_data, parsed, robust_key_error
from mountopt.design import design_problem
from mountopt.design.robust import RateBox, scenarios
from mountopt.errors import ProblemFileError
from mountopt.io.problem_file import load_problem, parse_problem
from mountopt.robust.certificate import certified_ranges
from mountopt.robust.optimize import solve_robust, with_box
from mountopt.robust.tolerances import read_tolerances
from mountopt.solve_api import robust_tolerances

REPO = Path(__file__).resolve().parents[1]
PROBLEM = REPO / "problems" / "robust-4cyl-tra.toml"
RESULT = REPO / "results" / "robust-4cyl-tra"

# A band the solver makes active holds to IPOPT's tol (1e-10 here) and Clarabel's (~1e-8) on
# λ; 1e-6 Hz on f is the verifier's relative tolerance (1e-6) times ~1 Hz of margin scale.
ACTIVE_HZ = 1e-6


def _data() -> dict:
    return file_data(PROBLEM)


def _problem(data=None):
    return parsed(PROBLEM, "robust.toml", data)


def _bands_only(design):
    """The design with only its rate-monotone constraints (the TRA and the mode bands)."""
    keep = tuple(c for c in design.constraints
                 if mountopt.design.kinds.kind_of(c).rate_sides(c) is not None)
    return dataclasses.replace(design, constraints=keep)


# --- the key ---------------------------------------------------------------------------------

def test_robust_key_forms():
    design = design_problem(_problem())
    assert design.robust.settings.tolerances == ("rates",)
    assert design.robust.box is None  # filled by the layer that reads [tolerances]
    data = _data()
    data["optimize"]["robust"] = {"tolerances": ["rates"], "max_exchanges": 2,
                                  "search_samples": 16, "reliability_samples": 0}
    s = design_problem(_problem(data)).robust.settings
    assert (s.max_exchanges, s.search_samples, s.reliability_samples) == (2, 16, 0)
    data["optimize"]["robust"] = "none"
    assert design_problem(_problem(data)).robust is None


@pytest.mark.parametrize("value, key, allowed", [
    ("positions", "optimize.robust", "expected one of ['rates', 'box', 'none']"),
    (3, "optimize.robust", 'expected "rates", "box", "none" or a table'),
    ({"tolerance": ["rates"]}, "optimize.robust.tolerance", ""),
    ({"tolerances": ["angle"]}, "optimize.robust.tolerances",
     "expected one of ['rates', 'positions', 'angles'] (did you mean 'angles'?)"),
    ({"tolerances": []}, "optimize.robust.tolerances", "name at least one"),
    ({"max_exchanges": -1}, "optimize.robust.max_exchanges", ""),
    ({"reliability_samples": 1.5}, "optimize.robust.reliability_samples", ""),
])
def test_bad_robust_values_are_one_line_errors(value, key, allowed):
    error = robust_key_error(PROBLEM, "robust.toml", value)
    assert error.key == key
    assert allowed in str(error) and "\n" not in str(error)


def test_robust_needs_rate_tolerances():
    data = _data()
    del data["tolerances"]
    with pytest.raises(ProblemFileError) as err:
        design_problem(_problem(data))
    assert err.value.key == "optimize.robust" and "[tolerances]" in str(err.value)
    data = _data()
    data["tolerances"] = {"position_mm": 1.0}  # scatters no rate
    problem = _problem(data)
    design_problem(problem)
    with pytest.raises(ProblemFileError) as err:
        robust_tolerances(problem, design_problem(problem).robust.settings.tolerances)
    assert err.value.key == "tolerances.rate_percent" and "rate tolerance > 0" in str(err.value)


def test_cli_bad_robust_is_exit_2_one_line(tmp_path):
    text = PROBLEM.read_text().replace('robust = "rates"', 'robust = "rate"')
    path = tmp_path / "bad.toml"
    path.write_text(text)
    run = subprocess.run([sys.executable, "-m", "mountopt", "solve", str(path), "--out",
                          str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "optimize.robust" in lines[0] and "'rate'" in lines[0]
    assert "did you mean 'rates'" in lines[0]


# --- scenarios ---------------------------------------------------------------------------------

def test_scenarios_split_monotone_sides_and_exchange_points():
    problem = _problem()
    design = with_box(design_problem(problem), read_tolerances(problem), points=[np.zeros((3, 3))])
    got = {s.name: s for s in scenarios(design)}
    assert set(got) == {"k_lo", "k_hi", "worst #1"}
    np.testing.assert_array_equal(got["k_lo"].factor, -0.1 * np.ones((3, 3)))
    np.testing.assert_array_equal(got["k_hi"].factor, 0.1 * np.ones((3, 3)))
    # tra_frequency (#2) and frequency_band (#3): their lower side at k_lo, upper at k_hi
    assert [(i, c.min_hz, c.max_hz) for i, c in got["k_lo"].constraints] == \
        [(1, 8.0, np.inf), (2, 5.0, np.inf)]
    assert [(i, c.min_hz, c.max_hz) for i, c in got["k_hi"].constraints] == \
        [(1, 0.0, 12.0), (2, 0.0, 17.0)]
    # tra_residual (#1) and static_deflection (#4) are not monotone: at the exchange point
    assert [i for i, _ in got["worst #1"].constraints] == [0, 3]
    assert scenarios(dataclasses.replace(design, robust=None)) == []


def test_rate_box_corners_skip_zero_rates():
    vehicle = _problem().vehicle  # LTR has k_v = k_w = 0: 7 rates scatter
    box = RateBox(-0.1 * np.ones((3, 3)), 0.2 * np.ones((3, 3)))
    corners = box.corners(vehicle, 1024)
    assert corners.shape == (2 ** 7, 3, 3)
    assert np.all(corners[:, 2, 1:] == 0.0)
    assert len({c.tobytes() for c in corners}) == 128
    assert set(np.unique(corners[:, :2, :])) == {-0.1, 0.2}
    assert box.corners(vehicle, 100) is None


# --- vertex rows against the certificate -----------------------------------------------------

def test_nlp_vertex_rows_equal_the_certificate_at_any_design():
    """The NLP's ``@ k_lo`` / ``@ k_hi`` rows are the certificate's vertex frequencies (parity
    of the scaled symbolic assembly with the NumPy one, 1e-9 Hz: round-off of 6×6 eigenpairs)."""
    from mountopt.nlp.formulation import build_layout_nlp

    problem = _problem()
    tol = read_tolerances(problem)
    design = with_box(_bands_only(design_problem(problem)), tol)
    nlp = build_layout_nlp(design)
    rng = np.random.default_rng(3)
    space = design.space
    for x in (space.baseline, space.lower + rng.random(space.size) * (space.upper - space.lower)):
        values, _ = nlp.quantities(*nlp.start(x))
        values = np.array(values).ravel()
        rows = {r.name: v for r, v in zip(nlp.inequality_rows, values)}
        cert = certified_ranges(space.vehicle(x), tol)["grounded"]
        for i in range(6):
            assert abs(rows[f"grounded mode #{i + 1} in band @ k_lo"] - cert.lower_hz[i]) < 1e-9
            assert abs(rows[f"grounded mode #{i + 1} in band @ k_hi"] - cert.upper_hz[i]) < 1e-9


@pytest.mark.parametrize("stage", ["layout", "stiffness"])
def test_robust_bands_hold_exactly_over_the_box(stage):
    """IPOPT (vertex rows) and Clarabel (vertex LMIs): the certified range of every sorted
    grounded frequency lies in its band, one vertex is active, and the nominal optimum of the
    same problem is outside the band at a vertex (so the robust rows did the work)."""
    problem = _problem()
    tol = read_tolerances(problem)
    design = _bands_only(design_problem(problem))
    nominal = mountopt.solve(dataclasses.replace(design, robust=None), stage=stage, starts=1)
    robust = mountopt.solve(with_box(design, tol), stage=stage, starts=1)
    assert nominal.status == robust.status == "optimal"
    cert = certified_ranges(robust.vehicle, tol)["grounded"]
    assert cert.lower_hz.min() >= 5.0 - ACTIVE_HZ and cert.upper_hz.max() <= 17.0 + ACTIVE_HZ
    assert abs(cert.lower_hz[0] - 5.0) < ACTIVE_HZ or abs(cert.upper_hz[-1] - 17.0) < ACTIVE_HZ
    # the TRA frequency is linear in the rates: at k_lo it is f_TRA(nominal) √0.9
    f_tra = mountopt.analyze(robust.vehicle).tra.rayleigh_frequency_hz
    assert f_tra * np.sqrt(0.9) >= 8.0 - ACTIVE_HZ and f_tra * np.sqrt(1.1) <= 12.0 + ACTIVE_HZ
    base = certified_ranges(nominal.vehicle, tol)["grounded"]
    assert base.lower_hz[0] < 5.0 - 0.1  # ±10 % rates move f by about ±5 %: 0.25 Hz at 5 Hz
    assert robust.objective >= nominal.objective - 1e-9  # robustness costs (the same box)


# --- the exchange loop -----------------------------------------------------------------------

def test_exchange_terminates_and_its_result_verifies_over_the_box():
    problem = _problem()
    design = design_problem(problem)
    settings = dataclasses.replace(design.robust.settings, search_samples=64)
    design = dataclasses.replace(design, robust=dataclasses.replace(design.robust,
                                                                    settings=settings))
    out = solve_robust(design, read_tolerances(problem), starts=1, reliability_samples=400)
    assert out.robust.status == "optimal", out.robust.message
    assert 1 <= len(out.exchanges) <= settings.max_exchanges  # ρ fails at a corner at first
    assert out.robust_box.feasible and out.robust_box.corners
    assert out.robust_box.points == 2 + 128 + len(out.exchanges) + 64
    assert not out.nominal_box.feasible  # the nominal optimum sits on its bands
    assert out.robust_reliability.successes == out.robust_reliability.samples
    assert out.nominal_reliability.probability < 1.0
    doc = out.robust.stats["robust"]
    assert doc["robust_optimum"]["box"]["feasible"] and not doc["nominal_optimum"]["box"][
        "feasible"]
    json.dumps(doc)  # JSON-ready


# --- the shipped problem's committed result ---------------------------------------------------

def test_committed_robust_optimum_holds_at_every_corner():
    """Every one of the 2⁷ corners of the ±10 % box (the 7 non-zero rates; enumerated here
    independently of RateBox.corners) of the committed robust optimum satisfies every
    constraint, checked by the verifier's rows."""
    from mountopt.design.robust import with_rates
    from mountopt.verify.context import NumericContext
    from mountopt.verify.verifier import constraint_checks

    optimum = load_problem(RESULT / "robust-4cyl-tra.toml")
    design = dataclasses.replace(design_problem(optimum), robust=None)
    x = design.space.baseline  # the optimised file's own layout
    vehicle = design.space.vehicle(x)
    rates = [(i, a) for i, m in enumerate(vehicle.mounts) for a in range(3) if m.stiffness[a]]
    assert len(rates) == 7
    worst = np.inf
    for signs in itertools.product((-0.1, 0.1), repeat=len(rates)):
        factor = np.zeros((3, 3))
        for (i, a), s in zip(rates, signs):
            factor[i, a] = s
        v = with_rates(vehicle, factor)
        checks = constraint_checks(design, NumericContext(design, x, v, mountopt.analyze(v)))
        assert all(c.satisfied for c in checks), [c.name for c in checks if not c.satisfied]
        worst = min(worst, min(c.margin for c in checks))
    assert worst > -1e-6  # the verifier's relative tolerance on bounds of order 1


def test_committed_report_states_both_reliabilities():
    doc = json.loads((RESULT / "report.json").read_text())
    robust = doc["robust"]
    nom, rob = robust["nominal_optimum"]["reliability"], robust["robust_optimum"]["reliability"]
    for rel in (nom, rob):
        assert rel["samples"] == 100_000 and rel["interval_method"] == "Wilson score"
        lo, hi = rel["interval_95"]
        assert lo <= rel["probability"] <= hi
    assert rob["probability"] > nom["interval_95"][1]  # the robust optimum is more reliable
    assert robust["robust_optimum"]["box"]["feasible"]
    assert robust["robust_optimum"]["box"]["every_corner"]
    summary = (RESULT / "summary.md").read_text()
    assert "## Robust design: nominal and robust optima" in summary


def test_cli_robust_solve_reports_both_optima(tmp_path):
    text = PROBLEM.read_text().replace(
        'robust = "rates"', 'robust = { tolerances = ["rates"], search_samples = 32, '
        'reliability_samples = 300 }').replace("starts = 4", "starts = 1")
    path = tmp_path / "robust.toml"
    path.write_text(text)
    out = tmp_path / "out"
    run = subprocess.run([sys.executable, "-m", "mountopt", "solve", str(path), "--out",
                          str(out), "--quiet", "--no-plots"], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "robust: every constraint holds at all" in run.stdout
    doc = json.loads((out / "report.json").read_text())
    robust = doc["robust"]
    assert "robust" not in doc["stats"]
    assert robust["rate_box"]["lower_factor"] == [[-0.1] * 3] * 3
    assert robust["settings"]["reliability_samples"] == 300
    nom, rob = robust["nominal_optimum"], robust["robust_optimum"]
    assert rob["box"]["feasible"] and not nom["box"]["feasible"]
    assert rob["objective"] == pytest.approx(doc["optimum"]["objective"], rel=1e-12)
    assert nom["reliability"]["samples"] == rob["reliability"]["samples"] == 300
    summary = (out / "summary.md").read_text()
    assert "| every constraint over the box | no | yes |" in summary
    assert "(300 samples)" in summary


def test_the_python_example_of_the_page_prints_what_it_shows(monkeypatch):
    import contextlib
    import io
    import re

    monkeypatch.chdir(REPO)  # the example's path is relative to the repository root
    text = (REPO / "docs" / "robust-design.md").read_text(encoding="utf-8")
    source, expected = re.search(r"```python\n(.*?)```\s*```text\n(.*?)```", text, re.S).groups()
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(source, "docs/robust-design.md", "exec"), {"__name__": "docs_robust"})
    assert out.getvalue().strip() == expected.strip()


def test_sdp_vertex_lmis_are_the_certificate():
    """The SDP's all-modes band pieces at ``k_lo`` / ``k_hi``, evaluated at random stiffnesses,
    give the certificate's lowest and highest vertex eigenvalues (1e-9 relative: round-off of
    the whitening and of 6×6 eigenvalues)."""
    from mountopt.convex.basis import stiffness_basis
    from mountopt.convex.formulation import _scalings, formulate
    from mountopt.verify import objective_scales

    problem = _problem()
    tol = read_tolerances(problem)
    design = with_box(_bands_only(design_problem(problem)), tol)
    space, x = design.space, design.space.baseline
    basis = stiffness_basis(space, x)
    f = formulate(design, basis, x, objective_scales(design))
    low = [p for p in f.pieces if p.cone == "psd" and p.label.endswith("≥ 5 Hz @ k_lo")]
    high = [p for p in f.pieces if p.cone == "psd" and p.label.endswith("≤ 17 Hz @ k_hi")]
    assert len(low) == len(high) == 1  # two LMIs for the two-sided all-modes band
    lam_ref = {name: _scalings(stiffness_basis(space, x, factor), f.k_ref, f.upper)[
        "grounded"].lam_ref for name, factor in (("lo", tol.rate_lo), ("hi", tol.rate_hi))}
    rng = np.random.default_rng(5)
    w_lo, w_hi = (2 * np.pi * 5.0) ** 2, (2 * np.pi * 17.0) ** 2
    for _ in range(5):
        s = f.lower + rng.random(f.lower.size) * (f.upper - f.lower)
        cert = certified_ranges(space.vehicle(basis.design_vector(x, s * f.k_ref)), tol)
        lam_lo = (2 * np.pi * cert["grounded"].lower_hz[0]) ** 2
        lam_hi = (2 * np.pi * cert["grounded"].upper_hz[-1]) ** 2
        m_lo = np.linalg.eigvalsh(low[0].residual(s).reshape(6, 6))[0]
        m_hi = np.linalg.eigvalsh(high[0].residual(s).reshape(6, 6))[0]
        assert lam_lo == pytest.approx(w_lo + lam_ref["lo"] * m_lo, rel=1e-9)
        assert lam_hi == pytest.approx(w_hi - lam_ref["hi"] * m_hi, rel=1e-9)


def test_robust_refuses_mounts_whose_rate_is_a_model():
    """A frequency-dependent mount's rate is derived from its model (scaling it scatters
    nothing): refused by name, one line."""
    with open(REPO / "tests" / "data" / "dynamic-mounts.toml", "rb") as f:
        data = tomllib.load(f)
    data.setdefault("optimize", {"variables": [{"mount": data["mounts"][0]["name"],
                                                "position_mm": {"delta": [0, 1, 1]}}]})
    data["optimize"]["robust"] = "rates"
    data["tolerances"] = {"rate_percent": 10}
    with pytest.raises(ProblemFileError) as err:
        design_problem(parse_problem(data, source="dyn.toml"))
    assert err.value.key == "optimize.robust" and "frequency-dependent model" in str(err.value)
