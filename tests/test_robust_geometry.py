"""Robust optimisation over the whole tolerance box: rates, positions and angles
(``[optimize.robust] tolerances``, docs/robust-design.md).

The NLP's scenario context at a box point against an independent analysis of the perturbed
vehicle (:func:`mountopt.robust.certificate.perturbed_vehicle`), its CasADi derivatives against
central differences, the SDP's fixed geometry at a box point, the scenario split, the shipped
problem's committed optimum re-checked at box points, and the one-line errors of the keys.
"""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import mountopt
from robust_helpers import file_data, parsed, robust_key_error
from mountopt.design import design_problem
from mountopt.design.robust import Perturbation, perturbed, scenarios
from mountopt.errors import MountoptError, ProblemFileError
from mountopt.io.problem_file import load_problem
from mountopt.model.systems import vehicle_matrices
from mountopt.robust.certificate import perturbed_vehicle
from mountopt.robust.optimize import tolerance_box, with_box
from mountopt.robust.tolerances import Tolerances, read_tolerances
from mountopt.solve_api import robust_tolerances
from mountopt.verify.context import NumericContext
from mountopt.verify.verifier import constraint_checks

REPO = Path(__file__).resolve().parents[1]
PROBLEM = REPO / "problems" / "robust-4cyl-geometry.toml"
RESULT = REPO / "results" / "robust-4cyl-geometry"


def _data() -> dict:
    return file_data(PROBLEM)


def _problem(data=None):
    return parsed(PROBLEM, "geometry.toml", data)


def _with_ked_and_free_euler(data):
    """The shipped problem plus a KED row by label and RHM's Euler angles as design variables
    (so that a scenario turns an orientation that is itself a function of x)."""
    data["optimize"]["variables"][0]["euler_deg"] = {"delta": [5.0, 5.0, 5.0]}
    data["optimize"]["constraints"].append({"kind": "energy_decoupling", "mode": "bounce",
                                            "min_percent": 50.0})
    return data


def _random_point(box, rng) -> Perturbation:
    lo, hi = box.bounds()
    return Perturbation.from_flat(lo + (hi - lo) * rng.random(lo.size))


def _independent(vehicle, point):
    """The perturbed vehicle built here, not by mountopt's perturbation: rates × (1 + ρ),
    positions + δ, Π ← exp([α]×) Π with SciPy's rotation vector for exp([α]×)."""
    import dataclasses

    from scipy.spatial.transform import Rotation

    mounts = []
    for i, m in enumerate(vehicle.mounts):
        changes = {"stiffness": m.stiffness * (1.0 + point.rate[i]),
                   "position": m.position + point.position[i]}
        if np.any(point.angle[i] != 0.0):
            changes.update(rotation=Rotation.from_rotvec(point.angle[i]).as_matrix() @ m.rotation,
                           euler_angles=None, euler_sequence=None)
        mounts.append(dataclasses.replace(m, **changes))
    return dataclasses.replace(vehicle, mounts=tuple(mounts))


# --- the scenario context --------------------------------------------------------------------

def test_scenario_context_equals_the_analysis_of_the_perturbed_vehicle():
    """At random designs (free Euler angles on RHM) and random points of the whole box, the
    NLP's rows ``@ worst #1`` (every sorted frequency, the TRA residual and frequency, a KED
    share by label, the static deflection) equal the verifier's rows on the perturbed vehicle
    to 1e-9 in their units (round-off of 6×6 eigenpairs and of eq. 27 on O(1)–O(10) values), its
    symbolic K(e) equals the NumPy assembly to 1e-12 relative, and its eigen-equations hold at
    the start (so the eigenpairs are those of the symbolic K, not copied numbers)."""
    from mountopt.nlp.formulation import build_layout_nlp

    problem = _problem(_with_ked_and_free_euler(_data()))
    tol = read_tolerances(problem)
    base = design_problem(problem)
    rng = np.random.default_rng(11)
    box = tolerance_box(tol, base.robust.settings.tolerances)
    space = base.space
    for _ in range(2):
        point = _random_point(box, rng)
        design = with_box(base, tol, points=[point])
        nlp = build_layout_nlp(design)
        x = space.lower + rng.random(space.size) * (space.upper - space.lower)
        w0, p = nlp.start(x)
        values = np.array(nlp.quantities(w0, p)[0]).ravel()
        rows = {r.name: v for r, v in zip(nlp.inequality_rows, values)}
        vehicle = _independent(space.vehicle(x), point)
        nominal = dataclasses.replace(design, robust=None)
        checks = constraint_checks(nominal, NumericContext(nominal, x, vehicle,
                                                           mountopt.analyze(vehicle)))
        assert len(checks) == 10  # ρ, f_TRA, 6 bands, the deflection, the KED share
        for c in checks:
            assert abs(rows[f"{c.name} @ worst #1"] - c.value) <= 1e-9 * max(1.0, abs(c.value)), \
                c.name
        g = np.array(nlp.constraints(w0, p)).ravel()
        for r in nlp.builder.rows:
            if r.kind == "equation" and r.name.endswith("@ worst #1"):
                assert np.abs(g[r.start:r.start + r.size]).max() < 1e-9, r.name


def _scenario_formulation(design, scenario):
    from mountopt.nlp.formulation import _Formulation

    parent = _Formulation(design, None)
    return parent, _Formulation(design, parent.scales, parent=parent, scenario=scenario)


def test_scenario_stiffness_and_tra_derivatives_match_central_differences():
    """The scenario's K(e)(z) equals the NumPy assembly of the perturbed vehicle (1e-12
    relative) and CasADi's exact gradient of its TRA residual ρ (eq. 27, explicit in K) equals
    central differences of the analysis' ρ on the perturbed vehicle, to 1e-6 of the gradient's
    size (step 1e-6 in z ∈ [0, 1]: truncation ~1e-12, round-off ~1e-10 on ρ = O(1))."""
    problem = _problem(_with_ked_and_free_euler(_data()))
    tol = read_tolerances(problem)
    base = design_problem(problem)
    rng = np.random.default_rng(5)
    point = _random_point(tolerance_box(tol, base.robust.settings.tolerances), rng)
    design = with_box(base, tol, points=[point])
    scenario = [s for s in scenarios(design) if s.name == "worst #1"][0]
    parent, sub = _scenario_formulation(design, scenario)
    z = parent.b.blocks[0].symbol
    K = ca.Function("K", [z], [sub.sym.K_e])
    rho = sub.tra_residual()
    grad = ca.Function("g", [z], [rho, ca.gradient(rho, z)])
    space = design.space
    width = space.upper - space.lower
    z0 = rng.random(space.size)

    def x_of(zz):
        return space.lower + width * zz

    def rho_numeric(zz):
        vehicle = _independent(space.vehicle(x_of(zz)), point)
        return mountopt.analyze(vehicle).tra.residual

    K_num = vehicle_matrices(_independent(space.vehicle(x_of(z0)), point)).K_e
    K_sym = np.array(K(z0))
    assert np.abs(K_sym - K_num).max() <= 1e-12 * np.abs(K_num).max()
    value, g = (np.array(v).ravel() for v in grad(z0))
    assert value[0] == pytest.approx(rho_numeric(z0), rel=1e-10)
    h = 1e-6
    fd = np.array([(rho_numeric(z0 + h * e) - rho_numeric(z0 - h * e)) / (2 * h)
                   for e in np.eye(space.size)])
    assert np.abs(g - fd).max() <= 1e-6 * max(1.0, np.abs(g).max())


def test_numeric_perturbation_is_the_tolerance_analysis_convention():
    """mountopt's one perturbed vehicle (design.robust.perturbed: the NLP's start contexts, the
    box checks; robust.certificate.perturbed_vehicle delegates to it) is the convention built
    independently here: same positions, Π and rates to round-off."""
    problem = _problem()
    tol = read_tolerances(problem)
    box = tolerance_box(tol, ("rates", "positions", "angles"))
    point = _random_point(box, np.random.default_rng(2))
    b = _independent(problem.vehicle, point)
    for a in (perturbed(problem.vehicle, point),
              perturbed_vehicle(problem.vehicle, point.rate, point.position, point.angle)):
        for m, n in zip(a.mounts, b.mounts):
            # the same sum, and two evaluations of Rodrigues' formula on O(1) entries: a few ulp
            np.testing.assert_allclose(m.position, n.position, rtol=0, atol=1e-15)
            np.testing.assert_allclose(m.rotation, n.rotation, rtol=0, atol=4e-15)
            np.testing.assert_allclose(m.stiffness, n.stiffness, rtol=1e-15)


def test_sdp_basis_at_a_box_point_is_the_perturbed_geometry():
    """The stiffness SDP's affine K(e)(s) at a box point is the assembly of the perturbed
    vehicle at every stiffness (1e-12 relative): a geometry scenario is one more fixed
    geometry, its rows stay LMIs."""
    from mountopt.convex.basis import stiffness_basis

    problem = _problem()
    design = design_problem(problem)
    tol = read_tolerances(problem)
    rng = np.random.default_rng(8)
    point = _random_point(tolerance_box(tol, design.robust.settings.tolerances), rng)
    space, x = design.space, design.space.baseline
    basis = stiffness_basis(space, x, point)
    for _ in range(3):
        s = space.lower[list(basis.variables)] + rng.random(basis.size) * (
            space.upper[list(basis.variables)] - space.lower[list(basis.variables)])
        xs = basis.design_vector(x, s)
        K_num = vehicle_matrices(_independent(space.vehicle(xs), point)).K_e
        K_aff = basis.K_e.constant + np.tensordot(s, basis.K_e.coefficients, 1)
        assert np.abs(K_aff - K_num).max() <= 1e-12 * np.abs(K_num).max()


def test_sdp_solve_with_a_geometry_point_holds_there():
    """The stiffness SDP (Clarabel) of the bands with one exchange point of the whole box: its
    optimum, verified by the NumPy verifier on the perturbed vehicle, holds every band at that
    point (the point's LMIs did the work: the nominal SDP optimum violates one there)."""
    problem = _problem()
    tol = read_tolerances(problem)
    design = design_problem(problem)
    keep = tuple(c for c in design.constraints
                 if mountopt.design.kinds.kind_of(c).rate_sides(c) is not None)
    design = dataclasses.replace(design, constraints=keep)
    lo, hi = tolerance_box(tol, design.robust.settings.tolerances).bounds()
    point = Perturbation.from_flat(np.where(np.arange(lo.size) % 2 == 0, lo, hi))  # a corner
    robust = mountopt.solve(with_box(design, tol, points=[point]), stage="stiffness")
    nominal = mountopt.solve(dataclasses.replace(design, robust=None), stage="stiffness")
    assert robust.status == nominal.status == "optimal"
    plain = dataclasses.replace(design, robust=None)

    def checks_at(result):
        v = _independent(result.vehicle, point)
        return constraint_checks(plain, NumericContext(plain, result.x, v, mountopt.analyze(v)))

    assert all(c.satisfied for c in checks_at(robust))
    assert not all(c.satisfied for c in checks_at(nominal))


def test_scenarios_with_geometry_pose_every_constraint_at_the_exchange_points():
    problem = _problem()
    point = Perturbation(np.zeros((3, 3)), np.full((3, 3), 1e-3), np.zeros((3, 3)))
    design = with_box(design_problem(problem), read_tolerances(problem), points=[point])
    assert design.robust.box.has_geometry
    got = {s.name: s for s in scenarios(design)}
    assert set(got) == {"k_lo", "k_hi", "worst #1"}
    assert [i for i, _ in got["worst #1"].constraints] == [0, 1, 2, 3]  # every constraint
    assert [i for i, _ in got["k_lo"].constraints] == [1, 2]  # the monotone lower sides
    # positions only: no rate vertex (it would be the nominal point)
    data = _data()
    data["optimize"]["robust"] = {"tolerances": ["positions"]}
    problem = _problem(data)
    design = with_box(design_problem(problem), read_tolerances(problem), points=[point])
    assert [s.name for s in scenarios(design)] == ["worst #1"]
    assert not np.any(design.robust.box.lower) and not np.any(design.robust.box.angle)


def test_box_samples_keep_the_rate_draws_of_a_rate_box():
    """A box without geometry draws the same rate samples as before geometry was added (the
    committed rates-only result does not move)."""
    tol = Tolerances.uniform(3, rate_percent=10.0, position_mm=1.0, angle_deg=0.5)
    rates_only = tolerance_box(tol, ("rates",))
    old = rates_only.samples(5, 7)
    new = rates_only.point_samples(5, 7)
    np.testing.assert_array_equal(np.array([p.rate for p in new]), old)
    whole = tolerance_box(tol, ("rates", "positions", "angles")).point_samples(200, 7)
    np.testing.assert_array_equal(np.array([p.rate for p in whole[:5]]), old)
    offsets = np.array([p.position for p in whole])
    angles = np.array([p.angle for p in whole])
    assert np.abs(offsets).max() <= 1e-3 and np.abs(offsets).max() > 0.9e-3
    assert np.abs(angles).max() <= np.radians(0.5) and np.abs(angles).max() > 0.45 * np.pi / 180


# --- bad input ---------------------------------------------------------------------------------

@pytest.mark.parametrize("value, key, allowed", [
    ({"tolerances": ["position"]}, "optimize.robust.tolerances",
     "expected one of ['rates', 'positions', 'angles'] (did you mean 'positions'?)"),
    ({"tolerances": []}, "optimize.robust.tolerances",
     "name at least one of ['rates', 'positions', 'angles']"),
    ("boxes", "optimize.robust", "expected one of ['rates', 'box', 'none'] (did you mean 'box'?)"),
])
def test_bad_tolerance_names_are_one_line_errors(value, key, allowed):
    error = robust_key_error(PROBLEM, "geometry.toml", value)
    assert error.key == key
    assert allowed in str(error) and "\n" not in str(error)


@pytest.mark.parametrize("drop, key", [("position_mm", "tolerances.position_mm"),
                                       ("angle_deg", "tolerances.angle_deg"),
                                       ("rate_percent", "tolerances.rate_percent")])
def test_a_named_tolerance_missing_from_the_section_is_refused(drop, key):
    data = _data()
    del data["tolerances"][drop]
    problem = _problem(data)
    design = design_problem(problem)
    with pytest.raises(ProblemFileError) as err:
        robust_tolerances(problem, design.robust.settings.tolerances)
    assert err.value.key == key and "\n" not in str(err.value)
    assert "[optimize.robust] tolerances names" in str(err.value)


def test_python_box_naming_no_scattered_tolerance_is_refused():
    problem = _problem()
    tol = Tolerances.uniform(3)  # nothing scatters
    with pytest.raises(MountoptError, match="every one is 0"):
        with_box(design_problem(problem), tol)


def test_python_box_naming_one_unscattered_tolerance_is_refused():
    # The problem names rates, positions and angles; [tolerances] here scatters no position.
    tol = Tolerances.uniform(3, rate_percent=10.0, angle_deg=0.5)
    with pytest.raises(MountoptError, match="positions do not scatter"):
        with_box(design_problem(_problem()), tol)


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.replace('tolerances = ["rates", "positions", "angles"]',
                         'tolerances = ["rates", "angle"]'),
     ["optimize.robust.tolerances", "'angle'", "did you mean 'angles'"]),
    (lambda t: t.replace("position_mm = 1.0\n", ""),
     ["tolerances.position_mm", "names 'positions'"]),
])
def test_cli_bad_geometry_keys_exit_2_one_line(tmp_path, edit, words):
    path = tmp_path / "bad.toml"
    path.write_text(edit(PROBLEM.read_text()))
    run = subprocess.run([sys.executable, "-m", "mountopt", "solve", str(path), "--out",
                          str(tmp_path / "out")], capture_output=True, text=True)
    assert run.returncode == 2
    lines = run.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in run.stderr
    for w in words:
        assert w in lines[0]


# --- the shipped problem's committed result ---------------------------------------------------

def _committed():
    optimum = load_problem(RESULT / "robust-4cyl-geometry.toml")
    design = dataclasses.replace(design_problem(optimum), robust=None)
    return optimum, design, design.space.baseline  # the optimised file's own layout


def test_committed_geometry_optimum_holds_at_box_points():
    """The committed robust optimum, re-checked here with the tolerance analysis' own
    perturbation and the verifier's rows: every constraint holds at every rate corner (2⁷, at
    nominal geometry), at 2⁶ sign corners of the position and angle box (one sign per mount
    for its offsets and one for its angles; rates at both vertices and nominal), at every
    exchange point of its report and at 300 fresh uniform points of the whole box (a seed the
    solve did not use)."""
    import itertools

    optimum, design, x = _committed()
    tol = read_tolerances(optimum)
    vehicle = design.space.vehicle(x)
    n = len(vehicle.mounts)
    points = []
    rates = [(i, a) for i, m in enumerate(vehicle.mounts) for a in range(3) if m.stiffness[a]]
    for sides in itertools.product((tol.rate_lo, tol.rate_hi), repeat=len(rates)):
        r = np.zeros((n, 3))
        for (i, a), side in zip(rates, sides):
            r[i, a] = side[i, a]
        points.append(Perturbation(r))
    for signs in itertools.product((-1.0, 1.0), repeat=2 * n):  # per mount: offset, angle
        s = np.array(signs).reshape(n, 2)
        for rate in (tol.rate_lo, np.zeros((n, 3)), tol.rate_hi):
            points.append(Perturbation(rate, s[:, :1] * tol.position, s[:, 1:] * tol.angle))
    doc = json.loads((RESULT / "report.json").read_text())
    for e in doc["robust"]["exchanges"]:
        points.append(Perturbation(e["rate_factor"], e["position_offset_m"], e["angle_rad"]))
    rng = np.random.default_rng(20261215)
    lo, hi = tol.lower(), tol.upper()
    points += [Perturbation.from_flat(lo + (hi - lo) * rng.random(lo.size)) for _ in range(300)]
    worst = np.inf
    for p in points:
        v = _independent(vehicle, p)
        checks = constraint_checks(design, NumericContext(design, x, v, mountopt.analyze(v)))
        assert all(c.satisfied for c in checks), [c.name for c in checks if not c.satisfied]
        worst = min(worst, min(c.margin / (c.scale or 1.0) for c in checks))
    assert worst > -1e-6  # the verifier's relative tolerance


def test_committed_geometry_report_states_both_reliabilities():
    doc = json.loads((RESULT / "report.json").read_text())
    robust = doc["robust"]
    assert robust["settings"]["tolerances"] == ["rates", "positions", "angles"]
    assert robust["geometry_box"]["position_m"] == [[0.001] * 3] * 3
    nom, rob = robust["nominal_optimum"]["reliability"], robust["robust_optimum"]["reliability"]
    for rel in (nom, rob):
        assert rel["samples"] == robust["settings"]["reliability_samples"]
        assert rel["interval_method"] == "Wilson score"
        lo, hi = rel["interval_95"]
        assert lo <= rel["probability"] <= hi
    assert rob["interval_95"][0] > nom["interval_95"][1]  # the robust optimum is more reliable
    assert robust["robust_optimum"]["box"]["feasible"]
    assert not robust["nominal_optimum"]["box"]["feasible"]
    assert robust["robust_optimum"]["status"] == "optimal"
    summary = (RESULT / "summary.md").read_text()
    assert "## Robust design: nominal and robust optima" in summary


def test_the_checked_points_name_only_what_scatters():
    from mountopt.design.robust import RateBox

    zero, some = np.zeros((3, 3)), np.full((3, 3), 0.1)
    rates = RateBox(-some, some)
    positions = RateBox(zero, zero, position=np.full((3, 3), 1e-3))
    assert rates.scattered_names == ("rates",)
    assert positions.scattered_names == ("positions",)
    assert rates.checked_points(True) == ("both vertex rate vectors, every corner of the rate "
                                          "box, the exchange points and random samples of the "
                                          "box (rates)")
    text = positions.checked_points(True)  # no rate scatters: no vertices, no corners
    assert "vertex" not in text and "corner" not in text and "(positions)" in text
    assert "angles" not in text and "exact-gradient inner search" in text
