"""Why an NLP is infeasible (mountopt/nlp/elastic.py), on a problem infeasible for a known reason.

The reason, proved: for the grounded powerplant the highest natural frequency satisfies
ω_max² ≥ K_zz / m (Rayleigh quotient of a unit vertical translation) and the static sag under
the weight is δ = m g (K⁻¹)_zz ≥ m g / K_zz (K symmetric positive definite). Hence
f_max ≥ √(g / δ) / 2π: a sag of at most 2.4 mm forces a mode at or above 10.17 Hz, so "every
mode ≤ 10 Hz" with "sag ≤ 2.4 mm" has no solution, whatever the layout. Each of the two alone is
feasible in the paper-4cyl-tra box (softest mounts: highest mode 9.74 Hz; the two vertical
mounts reach 800 N/mm > m g / 2.4 mm = 707 N/mm), so relaxing either alone makes the problem
feasible; relaxing a third, satisfied constraint does not.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import mountopt
from mountopt.design import FrequencyBand, StaticDeflectionLimit, TRAResidualLimit
from mountopt.design.spec import GRAVITY

pytest.importorskip("casadi")

SAG = 0.0024  # [m]
F_MAX = 10.0  # [Hz]


@pytest.fixture(scope="module")
def result(repo_root):
    base = mountopt.design_problem(mountopt.load_problem(repo_root / "problems"
                                                         / "paper-4cyl-tra.toml"))
    design = dataclasses.replace(base, constraints=(
        TRAResidualLimit(0.99, name="loose rho"),
        FrequencyBand(None, 0.0, F_MAX, name="band"),
        StaticDeflectionLimit("weight", (math.inf, math.inf, SAG, math.inf, math.inf, math.inf),
                              name="sag")))
    return mountopt.solve(design, starts=2)


def test_the_reason_holds():
    bound = math.sqrt(GRAVITY / SAG) / (2 * math.pi)
    assert bound == pytest.approx(10.1736, abs=1e-4) and bound > F_MAX


def test_every_start_infeasible_and_the_diagnosis_names_the_two_constraints(result):
    assert result.status == "infeasible"
    d = result.diagnosis
    assert d is not None and result.stats["infeasibility"]["relaxations"]
    by_name = {r.constraint: r for r in d.relaxations}
    assert by_name["band"].makes_feasible and by_name["sag"].makes_feasible
    assert not by_name["loose rho"].makes_feasible  # it is satisfied: relaxing it changes nothing
    assert "relaxing any one of band, sag alone makes it feasible" in result.message


def test_closest_point_violates_what_the_reason_says(result):
    d = result.diagnosis
    violated = {c.constraint for c in d.violated}
    assert violated and violated <= {"band", "sag"}
    # The theorem holds at the closest point: f_max ≥ √(g/δ)/2π.
    analysis = d.verification.analysis
    sag = -next(c.value for c in d.verification.checks if c.constraint == "sag") * 1e-3
    assert analysis.grounded.frequencies_hz.max() >= math.sqrt(GRAVITY / sag) / (2 * math.pi) \
        * (1 - 1e-9)


def test_relaxations_report_the_values_needed(result):
    by_name = {r.constraint: r for r in result.diagnosis.relaxations}
    # Relaxing the band: the highest mode needed is at least the theorem's 10.17 Hz (the
    # elastic phase reaches it to IPOPT's tolerance; 1e-6 relative).
    band = [c for c in by_name["band"].checks if not c.satisfied]
    bound = math.sqrt(GRAVITY / SAG) / (2 * math.pi)
    assert band and max(c.value for c in band) >= bound * (1 - 1e-6)
    # Relaxing the sag: every mode ≤ 10 Hz needs δ ≥ g / (2π · 10)² = 2.48 mm.
    sag = [c for c in by_name["sag"].checks if not c.satisfied]
    assert sag and abs(sag[0].value) >= 1e3 * GRAVITY / (2 * math.pi * F_MAX) ** 2 - 1e-6
    lines = result.diagnosis.lines()
    assert lines[0].startswith("closest point (elastic phase, IPOPT ")
    assert any(line.startswith("relaxing sag alone makes the problem feasible: sag: static z")
               for line in lines)
    assert np.all(np.isfinite(result.diagnosis.x))


def test_the_issue_case_least_residual_is_a_feasible_bound(repo_root):
    # paper-4cyl-tra with eq. (27) exactly and positions in ±30 mm boxes: infeasible on every
    # start. The relaxation of eq. (27) reports the least ρ reached with every other constraint
    # satisfied; posing ρ ≤ that value (+1 %) must then solve, verified.
    base = mountopt.design_problem(mountopt.load_problem(repo_root / "problems"
                                                         / "paper-4cyl-tra.toml"))
    space = base.space
    variables = tuple(
        dataclasses.replace(v, lower=v.baseline - 0.03, upper=v.baseline + 0.03)
        if v.field.endswith(".position") else v for v in space.variables)
    boxed = dataclasses.replace(base, space=dataclasses.replace(space, variables=variables))
    result = mountopt.solve(boxed, starts=6)
    assert result.status == "infeasible"
    rho = next(r for r in result.diagnosis.relaxations if r.constraint == "constraint #1")
    assert rho.makes_feasible
    least = rho.checks[0].value
    assert 0.0 < least < 1.0
    relaxed = dataclasses.replace(boxed, constraints=tuple(
        TRAResidualLimit(least * 1.01) if isinstance(c, TRAResidualLimit) else c
        for c in boxed.constraints))
    assert mountopt.solve(relaxed, x0=result.diagnosis.x, starts=1).status == "optimal"
