"""Exact local sensitivities (dλ/dp = φᵀ ∂K/∂p φ) against central finite differences of the
full analysis, and the Sobol indices (SALib) of the grounded frequencies."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mountopt.analysis.run import analyze
from mountopt.robust.certificate import perturbed_vehicle
from mountopt.robust.sensitivity import sensitivities
from mountopt.robust.tolerances import Tolerances


def _separated(f):
    """Modes whose frequency is > 1 % from its neighbours (a derivative of a double
    eigenvalue does not exist; finite differences then mix the two)."""
    gaps = np.diff(f) / f.max()
    ok = np.ones(f.size, bool)
    ok[:-1] &= gaps > 1e-2
    ok[1:] &= gaps > 1e-2
    return ok


@settings(max_examples=15)
@given(data=st.data())
def test_sensitivity_table_matches_finite_differences(data, random_layout):
    vehicle = data.draw(random_layout())
    n = len(vehicle.mounts)
    s = sensitivities(vehicle)
    ok = _separated(s.frequencies_hz)
    np.testing.assert_allclose(s.frequencies_hz,
                               analyze(vehicle).systems["grounded"].frequencies_hz, rtol=1e-10)
    i, a = data.draw(st.integers(0, n - 1)), data.draw(st.integers(0, 2))
    h = 1e-5  # relative rate step: truncation h²·f''' ~ 1e-10, rounding ε/h ~ 1e-11
    step = np.zeros((n, 3))
    step[i, a] = h
    f = lambda rates, pos=None: analyze(  # noqa: E731
        perturbed_vehicle(vehicle, rates, pos)).systems["grounded"].frequencies_hz
    fd_rate = (f(step) - f(-step)) / (2 * h) / s.frequencies_hz  # (k/f) df/dk
    # the 1e-6 in the table's own unit (% per %)
    np.testing.assert_allclose(s.rate_percent_per_percent[i, a][ok], fd_rate[ok], atol=1e-6)
    d = 1e-6  # [m] position step: rounding ε·|r|/d ~ 1e-10, truncation ~ d²
    pos = np.zeros((n, 3))
    pos[i, a] = d
    zero = np.zeros((n, 3))
    fd_pos = (f(zero, pos) - f(zero, -pos)) / (2 * d) * 1e-3  # Hz per mm
    np.testing.assert_allclose(s.position_hz_per_mm[i, a][ok], fd_pos[ok], atol=1e-6)
    da = 1e-6  # [rad] rotation about the mount's local axis a
    ang = np.zeros((n, 3))
    ang[i, a] = da
    g = lambda al: analyze(perturbed_vehicle(  # noqa: E731
        vehicle, zero, None, al)).systems["grounded"].frequencies_hz
    fd_ang = (g(ang) - g(-ang)) / (2 * da) * np.pi / 180.0  # Hz per deg
    np.testing.assert_allclose(s.angle_hz_per_deg[i, a][ok], fd_ang[ok], atol=1e-6)


@given(data=st.data())
def test_rate_sensitivities_sum_to_one_half(data, random_layout):
    # λ(c·k) = c·λ(k) for the grounded system (K₀ = 0): Euler's theorem gives Σ (k/λ) ∂λ/∂k = 1,
    # i.e. Σ (k/f) ∂f/∂k = 1/2 for every mode; round-off of a sum of 18 terms ≤ 1e-12
    s = sensitivities(data.draw(random_layout()))
    np.testing.assert_allclose(s.rate_percent_per_percent.sum(axis=(0, 1)), 0.5, atol=1e-12)
    assert np.all(s.rate_percent_per_percent >= 0.0)  # (bᵀφ)² ≥ 0: rates only raise f


def test_sobol_indices_sum_sensibly(repo_root):
    pytest.importorskip("SALib")
    from mountopt.io.problem_file import load_problem
    from mountopt.robust.sobol import sobol_indices

    vehicle = load_problem(repo_root / "problems" / "paper-6cyl.toml").vehicle
    n = len(vehicle.mounts)
    tol = Tolerances.uniform(n, rate_percent=10.0, position_mm=2.0, angle_deg=1.0)
    si = sobol_indices(vehicle, tol, base_samples=1024, seed=3)
    # The estimator's 95 % intervals (SALib's bootstrap) bound the sampling error of each index;
    # the sums carry at most the sum of those errors.
    conf = si.S1_conf.sum(axis=0)
    assert np.all(si.S1.sum(axis=0) <= 1.0 + conf)
    assert np.all(si.S1.sum(axis=0) >= 0.7)  # ±10 % rates act almost additively on f
    # ST ≥ S1 in exact terms; the estimates carry their intervals plus an absolute floor of
    # 1e-3 (Saltelli's estimator at N = 1024 does not resolve indices below it)
    assert np.all(si.ST >= si.S1 - si.S1_conf - si.ST_conf - 1e-3)
    assert np.all(si.ST.sum(axis=0) >= 1.0 - si.ST_conf.sum(axis=0))
    # which tolerance matters: the rate with the largest exact sensitivity is the largest S1
    sens = sensitivities(vehicle).rate_percent_per_percent.reshape(-1, 6)
    rate_rows = [j for j, name in enumerate(si.names) if " k_" in name]
    for r in range(6):
        assert rate_rows[int(np.argmax(si.S1[rate_rows, r]))] == rate_rows[int(np.argmax(
            sens[:, r]))]
