"""The rate certificate (docs/robust.md): over a box of mount rates, the i-th sorted frequency
ranges exactly over [f_i(k_lo), f_i(k_hi)] — checked against full vertex enumeration and 10⁴
interior samples on random layouts, and against nvh-calc's method (2⁹ corners + 600 random
points) on a shipped problem."""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mountopt.analysis.run import analyze
from mountopt.io.problem_file import load_problem
from mountopt.robust.batch import batched_modes, grounded_stiffness, nominal, whitening
from mountopt.robust.certificate import (box_samples, certified_ranges, geometry_worst_case,
                                         ked_worst_case, perturbed_vehicle, unpack)
from mountopt.robust.tolerances import Tolerances

EPS = np.finfo(float).eps
# Round-off floor on λ: every λ below comes from numpy.linalg.eigh of W K W with ONE fixed
# W = M^{-1/2}, so monotonicity in k holds exactly for the computed W; what remains is eigh's
# backward error (≤ p(n)·ε·‖K̃‖₂, p(6) ≤ a few dozen) and the assembly's rounding (a sum of
# 3n ≤ 18 rank-one terms); 1000·ε·λ_max covers both with a wide margin.
FLOOR = 1000.0 * EPS


def _box(data, n):
    lo = -np.array(data.draw(st.lists(st.floats(0.0, 0.3), min_size=3 * n, max_size=3 * n)))
    hi = np.array(data.draw(st.lists(st.floats(0.0, 0.3), min_size=3 * n, max_size=3 * n)))
    z = np.zeros((n, 3))
    return Tolerances(lo.reshape(n, 3), hi.reshape(n, 3), z, z.copy())


@given(data=st.data())
def test_certificate_against_every_vertex_and_interior_samples(data, random_layout):
    vehicle = data.draw(random_layout(n_mounts=(3, 4)))
    n = len(vehicle.mounts)
    tol = _box(data, n)
    nom = nominal(vehicle)
    W = whitening(nom.M)

    def lam(rates):
        return batched_modes(grounded_stiffness(nom, rates), nom.M, W).eigenvalues

    lo_hi = lam(np.stack([tol.rate_lo, tol.rate_hi]))
    corners = np.array(list(itertools.product((0, 1), repeat=3 * n)), dtype=float)
    vertex_rates = (tol.rate_lo.ravel() + corners * (tol.rate_hi - tol.rate_lo).ravel())
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    interior = tol.rate_lo.ravel() + rng.random((10_000, 3 * n)) * \
        (tol.rate_hi - tol.rate_lo).ravel()
    samples = lam(np.concatenate([vertex_rates, interior]).reshape(-1, n, 3))
    floor = FLOOR * lo_hi[1].max()
    assert np.all(samples >= lo_hi[0] - floor)
    assert np.all(samples <= lo_hi[1] + floor)
    # attained: the extremes over every vertex and sample are the two vertices' values
    np.testing.assert_allclose(samples.min(axis=0), lo_hi[0], rtol=0, atol=floor)
    np.testing.assert_allclose(samples.max(axis=0), lo_hi[1], rtol=0, atol=floor)
    # and the API's two evaluations (scipy's generalised eigh via analyze) agree with them
    cert = certified_ranges(vehicle, tol)["grounded"]
    f = np.sqrt(lo_hi) / (2 * np.pi)
    # two algorithms (scipy's Cholesky-based eigh vs whitening): 1e-9 relative on f covers
    # κ(M)·ε for the strategy's bodies (κ(M) ≲ 1e3).
    np.testing.assert_allclose(cert.lower_hz, f[0], rtol=1e-9)
    np.testing.assert_allclose(cert.upper_hz, f[1], rtol=1e-9)


def test_shipped_problem_matches_nvh_calc_corners_and_samples(repo_root):
    """paper-4cyl at ±10 %: 9 rates, nvh-calc's 2⁹ corners + 600 random points (1,112 full
    analyses, every system) never leave the certified ranges (2 evaluations) and reach them."""
    vehicle = load_problem(repo_root / "problems" / "paper-4cyl.toml").vehicle
    n = len(vehicle.mounts)
    assert 3 * n == 9
    tol = Tolerances.uniform(n, rate_percent=10.0)
    cert = certified_ranges(vehicle, tol)
    corners = [np.array(c, dtype=float).reshape(n, 3)
               for c in itertools.product((-0.1, 0.1), repeat=9)]
    rng = np.random.default_rng(7)
    points = corners + [rng.uniform(-0.1, 0.1, (n, 3)) for _ in range(600)]
    assert len(points) == 1112
    found = {s: [] for s in cert}
    for rates in points:
        for s, modal in analyze(perturbed_vehicle(vehicle, rates)).systems.items():
            found[s].append(modal.frequencies_hz)
    for s, c in cert.items():
        f = np.array(found[s])
        # round-off of scipy's eigh on f (f ∝ √λ halves λ's relative error): 1e-12 relative
        tol_hz = 1e-12 * c.upper_hz.max()
        assert np.all(f >= c.lower_hz - tol_hz) and np.all(f <= c.upper_hz + tol_hz), s
        # the sampling method finds the same range (the two vertices are among its corners)
        np.testing.assert_allclose(f.min(axis=0), c.lower_hz, rtol=0, atol=tol_hz)
        np.testing.assert_allclose(f.max(axis=0), c.upper_hz, rtol=0, atol=tol_hz)


@settings(max_examples=10)  # each example runs 12 bounded local searches
@given(data=st.data())
def test_geometry_samples_stay_inside_the_weyl_outer_bound(data, random_layout):
    vehicle = data.draw(random_layout(n_mounts=(3, 4)))
    n = len(vehicle.mounts)
    tol = Tolerances.uniform(n, rate_percent=data.draw(st.floats(0.0, 15.0)),
                             position_mm=data.draw(st.floats(0.0, 5.0)),
                             angle_deg=data.draw(st.floats(0.0, 2.0)))
    wc = geometry_worst_case(vehicle, tol, samples=200, starts=1)
    # the bound is certified, the attained values are attained: bound ⊇ attained, up to the
    # round-off floor of f (√ of 1000·ε·λ_max, relative 1e-9 on f is far above it)
    slack = 1e-9 * wc.bound_upper_hz.max()
    assert np.all(wc.bound_lower_hz <= wc.found_lower_hz + slack)
    assert np.all(wc.found_upper_hz <= wc.bound_upper_hz + slack)
    assert np.all(wc.found_lower_hz <= wc.found_upper_hz)
    assert np.all(wc.gap_hz >= -slack)


@settings(max_examples=10)  # each example runs 6 bounded local searches
@given(data=st.data())
def test_ked_worst_case_improves_on_its_samples_and_is_a_share(data, random_layout):
    vehicle = data.draw(random_layout(n_mounts=(3, 4)))
    n = len(vehicle.mounts)
    tol = Tolerances.uniform(n, rate_percent=data.draw(st.floats(0.0, 15.0)),
                             position_mm=data.draw(st.floats(0.0, 5.0)))
    worst = ked_worst_case(vehicle, tol, samples=200, starts=1, seed=4)
    nom = nominal(vehicle)
    rates, pos, ang = unpack(box_samples(tol, 200, 4), n)
    sampled = 100 * batched_modes(grounded_stiffness(nom, rates, pos, ang), nom.M).dominant_share
    # the local search starts from these samples and only keeps improvements (a share in %:
    # round-off 1e-9 of 100 % covers two whitening orders)
    assert np.all(worst <= sampled.min(axis=0) + 1e-9)
    # the shares of a mode sum to 100 %, so the largest is ≥ 100/6 %
    assert np.all(worst >= 100.0 / 6.0 - 1e-9)
