"""The blocked-chassis and coupled (12-dof) systems under position/angle scatter
(docs/robust.md, "Position and angle scatter"): a mount's rows in each system reproduce
``vehicle_matrices`` of the perturbed vehicle, their exact ``∂K`` and ``∂λ`` equal central
differences, and the attained extremes lie inside the Weyl outer bound."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mountopt.io.problem_file import load_problem
from robust_helpers import WIDTH, drawn_layout, point_and_direction
from mountopt.model.systems import vehicle_matrices
from mountopt.robust.batch import (SYSTEMS, batched_modes, nominal, system_rows,
                                   system_stiffness, whitening)
from mountopt.robust.certificate import (box_samples, geometry_worst_case, perturbed_vehicle,
                                         unpack, weyl_bound)
from mountopt.robust.derivatives import modal_derivatives, stiffness_derivatives
from mountopt.robust.tolerances import Tolerances

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
CHASSIS_SYSTEMS = ("blocked_chassis", "coupled")


def _demo():
    return load_problem(PROBLEMS / "demo-4cyl-chassis.toml").vehicle


def _rows_match_vehicle_matrices(vehicle, u):
    n = len(vehicle.mounts)
    nom = nominal(vehicle)
    r, p, a = unpack(u, n)
    for s in range(u.shape[0]):
        ref = vehicle_matrices(perturbed_vehicle(vehicle, r[s], p[s], a[s]))
        for name in SYSTEMS:
            rows = system_rows(vehicle, name, nom)
            K_ref = ref.system(name).K
            # the same sums in another order (and K_fixed a difference of O(‖K‖) terms):
            # round-off a few ε·‖K‖, far below 1e-12 relative
            tol = 1e-12 * np.abs(K_ref).max()
            np.testing.assert_allclose(system_stiffness(nom, rows, r[s:s + 1], p[s:s + 1],
                                                        a[s:s + 1])[0], K_ref, rtol=0, atol=tol)
            np.testing.assert_allclose(stiffness_derivatives(nom, u[s], rows)[0], K_ref, rtol=0,
                                       atol=tol)
            np.testing.assert_array_equal(rows.M, ref.system(name).M)


def test_rows_reproduce_vehicle_matrices_on_the_chassis_demo():
    vehicle = _demo()
    tol = Tolerances.uniform(len(vehicle.mounts), rate_percent=15, position_mm=5, angle_deg=3)
    u = np.random.default_rng(3).uniform(tol.lower(), tol.upper(), (5, tol.lower().size))
    _rows_match_vehicle_matrices(vehicle, u)


@settings(max_examples=15)
@given(data=st.data())
def test_rows_reproduce_vehicle_matrices_on_random_layouts(data, random_layout):
    vehicle, n, rng = drawn_layout(data, random_layout, chassis=True)
    _rows_match_vehicle_matrices(vehicle, np.tile(WIDTH, n) * rng.uniform(-1, 1, (3, 9 * n)))


def test_grounded_rows_are_the_default_bit_for_bit():
    vehicle = _demo()
    nom = nominal(vehicle)
    u = np.tile(WIDTH, len(vehicle.mounts)) * np.random.default_rng(5).uniform(
        -1, 1, 9 * len(vehicle.mounts))
    K0, dK0 = stiffness_derivatives(nom, u)
    K1, dK1 = stiffness_derivatives(nom, u, system_rows(vehicle, "grounded", nom))
    np.testing.assert_array_equal(K0, K1)
    np.testing.assert_array_equal(dK0, dK1)


def test_chassis_systems_need_a_chassis():
    vehicle = load_problem(PROBLEMS / "robust-4cyl-geometry.toml").vehicle  # no chassis
    for name in CHASSIS_SYSTEMS:
        with pytest.raises(ValueError, match="needs a chassis"):
            system_rows(vehicle, name)


@settings(max_examples=12)
@given(data=st.data())
def test_chassis_derivatives_match_central_differences(data, random_layout):
    vehicle, n, rng = drawn_layout(data, random_layout, chassis=True)
    u, v = point_and_direction(rng, n)
    nom = nominal(vehicle)
    for name in CHASSIS_SYSTEMS:
        rows = system_rows(vehicle, name, nom)
        W = whitening(rows.M)
        K, dK = stiffness_derivatives(nom, u, rows)
        (Kp, _), (Km, _) = (stiffness_derivatives(nom, u + t * v, rows) for t in (1e-5, -1e-5))
        # h = 1e-5 of the box: truncation h²·(third derivative) ~ 1e-10 of the scale, rounding
        # ε‖K‖/h ~ 1e-11 of it: 1e-6 relative to the scale holds with a wide margin
        np.testing.assert_allclose((Kp - Km) / 2e-5, np.tensordot(v, dK, 1), rtol=0,
                                   atol=1e-6 * np.abs(K).max())
        md = modal_derivatives(K, dK, rows.M, W)
        lam_p = np.linalg.eigvalsh(W @ Kp @ W)
        lam_m = np.linalg.eigvalsh(W @ Km @ W)
        np.testing.assert_allclose((lam_p - lam_m) / 2e-5, v @ md.d_eigenvalues, rtol=0,
                                   atol=1e-6 * md.eigenvalues.max())


def _inside(wc):
    # the bound is certified, the attained values are attained: bound ⊇ attained, up to the
    # round-off floor of f (√ of 1000·ε·λ_max; 1e-9 relative on f is far above it)
    slack = 1e-9 * wc.bound_upper_hz.max()
    assert np.all(wc.bound_lower_hz <= wc.found_lower_hz + slack)
    assert np.all(wc.found_upper_hz <= wc.bound_upper_hz + slack)
    assert np.all(wc.found_lower_hz <= wc.found_upper_hz)
    assert np.all(wc.gap_hz >= -slack)


@pytest.mark.parametrize("name", CHASSIS_SYSTEMS)
def test_demo_extremes_inside_the_weyl_bound_at_1mm_half_degree(name):
    vehicle = _demo()
    n = len(vehicle.mounts)
    tol = Tolerances.uniform(n, rate_percent=10, position_mm=1, angle_deg=0.5)
    wc = geometry_worst_case(vehicle, tol, samples=400, starts=1, seed=2, system=name)
    assert wc.system == name and wc.found_lower_hz.size == vehicle_matrices(
        vehicle).system(name).size
    assert wc.epsilon == weyl_bound(vehicle, tol, name) > 0.0
    _inside(wc)
    # and 2·10³ further box points of the full analysis' matrices stay inside the bound
    nom = nominal(vehicle)
    rows = system_rows(vehicle, name, nom)
    rates, pos, ang = unpack(box_samples(tol, 2000, 11), n)
    f = batched_modes(system_stiffness(nom, rows, rates, pos, ang), rows.M).frequencies_hz
    slack = 1e-9 * wc.bound_upper_hz.max()
    assert np.all(f >= wc.bound_lower_hz - slack) and np.all(f <= wc.bound_upper_hz + slack)
    # the refined extremes are at least as extreme as the samples they start from (attained)
    assert np.all(wc.found_lower_hz <= f.min(axis=0) + slack)


@settings(max_examples=6)  # each example runs 2 × 2 × 12 + 2 × 2 × 6 bounded local searches
@given(data=st.data())
def test_random_chassis_extremes_inside_the_weyl_bound(data, random_layout):
    vehicle = data.draw(random_layout(chassis=True, n_mounts=(3, 4)))
    n = len(vehicle.mounts)
    tol = Tolerances.uniform(n, rate_percent=data.draw(st.floats(0.0, 15.0)),
                             position_mm=data.draw(st.floats(0.0, 5.0)),
                             angle_deg=data.draw(st.floats(0.0, 2.0)))
    for name in CHASSIS_SYSTEMS:
        _inside(geometry_worst_case(vehicle, tol, samples=100, starts=1, system=name))


def test_weyl_bound_is_zero_without_geometry_scatter():
    vehicle = _demo()
    tol = Tolerances.uniform(len(vehicle.mounts), rate_percent=10)
    for name in SYSTEMS:
        assert weyl_bound(vehicle, tol, name) == 0.0


def test_cli_reports_every_system_of_a_chassis_problem(tmp_path, write_problem):
    import csv
    import json
    import subprocess
    import sys
    import tomllib

    data = tomllib.loads((PROBLEMS / "demo-4cyl-chassis.toml").read_text(encoding="utf-8"))
    data["tolerances"] = {"rate_percent": 10, "position_mm": 1.0, "angle_deg": 0.5}
    path = write_problem(data)
    out = tmp_path / "tol.json"
    run = subprocess.run([sys.executable, "-m", "mountopt", "tolerance", str(path), "--json",
                          str(out), "--mc-samples", "1000", "--no-sobol"], cwd=tmp_path,
                         capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    report = json.loads(out.read_text())
    for name, key in (("grounded", "geometry-worst-case"),
                      ("blocked_chassis", "geometry-worst-case-blocked-chassis"),
                      ("coupled", "geometry-worst-case-coupled")):
        w = report[f"geometry_worst_case_{name}"]
        assert w["system"] == name
        assert len(w["found_lower_hz"]) == len(report["certified_rate_ranges"][name]["lower_hz"])
        assert all(bl <= fl <= fu <= bu for bl, fl, fu, bu in zip(
            w["bound_lower_hz"], w["found_lower_hz"], w["found_upper_hz"], w["bound_upper_hz"]))
        rows = list(csv.reader((tmp_path / f"tol-{key}.csv").read_text().splitlines()))
        assert [float(r[1]) for r in rows[1:]] == w["found_lower_hz"]  # repr: full precision
        assert f"{name} modes over the whole box" in run.stdout
