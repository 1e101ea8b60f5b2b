"""Exact derivatives over the tolerance box (mountopt/robust/derivatives.py) against central
finite differences, the worst cases of the TRA metrics and of the KED purity per label
(mountopt/robust/worstcase.py), and the KED / TRA sensitivities against the full analysis."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mountopt.analysis.run import analyze
from robust_helpers import drawn_layout, point_and_direction
from mountopt.io.problem_file import load_problem
from mountopt.robust.batch import batched_modes, grounded_stiffness, nominal, whitening
from mountopt.robust.certificate import perturbed_vehicle, unpack
from mountopt.robust.derivatives import (modal_derivatives, stiffness_derivatives,
                                         tra_derivatives)
from mountopt.robust.sensitivity import sensitivities
from mountopt.robust.tolerances import Tolerances
from mountopt.robust.worstcase import label_worst_case, track_modes, tra_worst_case

from mountopt.analysis.tra import tra_direction

PROBLEMS = __import__("pathlib").Path(__file__).resolve().parents[1] / "problems"


def _simple(lam, gap=1e-2):
    """Modes more than ``gap`` (relative to λ_max) from their neighbours: the shape derivative
    of a (near-)double eigenvalue is ill-conditioned, finite differences then mix the pair."""
    g = np.diff(lam) / lam.max()
    ok = np.ones(lam.size, bool)
    ok[:-1] &= g > gap
    ok[1:] &= g > gap
    return ok


@settings(max_examples=15)
@given(data=st.data())
def test_box_derivatives_match_central_differences(data, random_layout):
    vehicle, n, rng = drawn_layout(data, random_layout)
    u, v = point_and_direction(rng, n)
    nom = nominal(vehicle)
    W = whitening(nom.M)
    K, dK = stiffness_derivatives(nom, u)
    r, p, a = unpack(u[None], n)
    np.testing.assert_allclose(K, grounded_stiffness(nom, r, p, a)[0], rtol=0,
                               atol=1e-13 * np.abs(K).max())  # same sums, reordered
    q = tra_direction(nom.M, vehicle.conventions.torque_axis)
    axis, torque = q[3:], np.asarray(vehicle.conventions.torque_axis)
    M_inv = np.linalg.inv(nom.M)

    def at(t):
        Kt, _ = stiffness_derivatives(nom, u + t * v)
        md = modal_derivatives(Kt, dK, nom.M, W)
        tr = tra_derivatives(Kt, dK, nom.M, q, M_inv, axis, torque)
        return Kt, md, tr

    # h = 1e-5 of the box: truncation h²·(third derivative) ~ 1e-10 of the scale, rounding
    # ε/h ~ 1e-11; the floors below are 1e-7 of each quantity's scale
    h = 1e-5
    (Kp, mp, tp), (Km, mm, tm) = at(h), at(-h)
    md = modal_derivatives(K, dK, nom.M, W)
    tr = tra_derivatives(K, dK, nom.M, q, M_inv, axis, torque)
    np.testing.assert_allclose((Kp - Km) / (2 * h), np.tensordot(v, dK, 1), rtol=0,
                               atol=1e-7 * np.abs(K).max())
    lam = md.eigenvalues
    np.testing.assert_allclose((mp.eigenvalues - mm.eigenvalues) / (2 * h),
                               v @ md.d_eigenvalues, rtol=0, atol=1e-7 * lam.max())
    ok = _simple(lam)
    fd_e = (mp.energy - mm.energy) / (2 * h)
    np.testing.assert_allclose(fd_e[:, ok], np.tensordot(v, md.d_energy, 1)[:, ok], rtol=0,
                               atol=1e-6)  # shares in [0, 1]; ~1/gap amplification of 1e-8
    np.testing.assert_allclose((tp.residual_sq - tm.residual_sq) / (2 * h),
                               v @ tr.d_residual_sq, rtol=0, atol=1e-7)  # ρ² ∈ [0, 1]
    np.testing.assert_allclose((tp.cos_misalignment - tm.cos_misalignment) / (2 * h),
                               v @ tr.d_cos_misalignment, rtol=0, atol=1e-7)  # cos ∈ [-1, 1]


@settings(max_examples=8)
@given(data=st.data())
def test_shape_sensitivities_match_finite_differences_of_the_analysis(data, random_layout):
    vehicle = data.draw(random_layout())
    n = len(vehicle.mounts)
    s = sensitivities(vehicle)
    base = analyze(vehicle)
    g = base.systems["grounded"]
    dof = g.energy_percent.argmax(axis=0)
    np.testing.assert_allclose(s.purity_percent, g.energy_percent[dof, range(6)], atol=1e-9)
    np.testing.assert_allclose(s.tra_residual, base.tra.residual, rtol=1e-10)
    np.testing.assert_allclose(s.misalignment_deg, base.decoupling.misalignment_deg, atol=1e-8)
    ok = _simple(g.frequencies_hz**2)
    i, j = data.draw(st.integers(0, n - 1)), data.draw(st.integers(0, 8))
    # one step in the table's own unit: 1e-5 % of a rate, 1e-5 mm, 1e-5 deg; truncation
    # ~1e-10, rounding of the analysis (1e-13 of a share) / step ~ 1e-8
    steps = np.array([1e-7] * 3 + [1e-8] * 3 + [np.radians(1e-5)] * 3)
    per = np.array([1e-2] * 3 + [1e-3] * 3 + [np.radians(1.0)] * 3)
    step = np.zeros((n, 9))
    step[i, j] = steps[j]

    def metrics(x):
        a = analyze(perturbed_vehicle(vehicle, x[:, 0:3], x[:, 3:6], x[:, 6:9]))
        e = a.systems["grounded"].energy_percent
        return e[dof, range(6)], a.tra.residual, a.decoupling.misalignment_deg

    (ep, rp, mp), (em, rm, mm) = metrics(step), metrics(-step)
    scale = per[j] / (2 * steps[j])
    # the 1e-6, in the table's own units (points, -, deg per %, mm, deg)
    np.testing.assert_allclose(s.purity_per_unit[i, j][ok], ((ep - em) * scale)[ok], atol=1e-6)
    np.testing.assert_allclose(s.residual_per_unit[i, j], (rp - rm) * scale, atol=1e-6)
    np.testing.assert_allclose(s.misalignment_per_unit[i, j], (mp - mm) * scale, atol=1e-6)


def _one_parameter_box(n, mount, j, half):
    lo, hi = np.zeros((n, 9)), np.zeros((n, 9))
    lo[mount, j], hi[mount, j] = -half, half
    tol = Tolerances(lo[:, 0:3], hi[:, 0:3], hi[:, 3:6], hi[:, 6:9])
    return tol, lo.ravel(), hi.ravel()


def test_worst_cases_reach_a_dense_grid_on_a_one_parameter_box():
    """On a box of one parameter the worst case can be found by brute force: a 2001-point grid.
    The refined worst (from 400 samples) must reach the grid's worst, and its value must be the
    full analysis' value at the point it reports."""
    vehicle = load_problem(PROBLEMS / "paper-6cyl.toml").vehicle
    n = len(vehicle.mounts)
    tol, lo, hi = _one_parameter_box(n, 0, 7, np.radians(10.0))  # mount 1 angle v, ±10°
    grid = lo + np.linspace(0.0, 1.0, 2001)[:, None] * (hi - lo)
    nom = nominal(vehicle)
    q = tra_direction(nom.M, vehicle.conventions.torque_axis)

    def analysed(p):
        r, d, a = unpack(p[None], n)
        return analyze(perturbed_vehicle(vehicle, r[0], d[0], a[0]))

    w = tra_worst_case(vehicle, tol, samples=400, starts=2)
    rho_grid = np.array([tra_derivatives(*stiffness_derivatives(nom, p), nom.M, q,
                                         np.linalg.inv(nom.M), q[3:],
                                         np.asarray(vehicle.conventions.torque_axis)).residual
                         for p in grid])
    # grid spacing 0.01° around a smooth maximum: the grid misses it by O(spacing²) ~ 1e-8
    assert w.attained_residual >= rho_grid.max() - 1e-7
    assert w.attained_residual >= w.sampled_residual >= w.nominal_residual
    a = analysed(w.residual_point)
    np.testing.assert_allclose(a.tra.residual, w.attained_residual, rtol=1e-10)
    np.testing.assert_allclose(analysed(w.misalignment_point).decoupling.misalignment_deg,
                               w.attained_misalignment_deg, rtol=1e-10)
    labels = label_worst_case(vehicle, tol, samples=400, starts=2)
    W = whitening(nom.M)
    r, d, a = unpack(grid, n)
    modes = batched_modes(grounded_stiffness(nom, r, d, a), nom.M, W)
    base = batched_modes(grounded_stiffness(nom, np.zeros((1, n, 3))), nom.M, W)
    index, _ = track_modes(base.shapes[0], nom.M, modes.shapes)
    dof = base.energy[0].argmax(axis=0)
    for k, lw in enumerate(labels):
        share = modes.energy[np.arange(len(grid)), dof[k], index[:, k]]
        assert lw.attained_percent <= 100 * share.min() + 1e-5  # as above, in %
        assert lw.attained_percent <= lw.sampled_percent <= lw.nominal_percent + 1e-9
        assert lw.label == analyze(vehicle).systems["grounded"].labels[k]
        g = analysed(lw.point).systems["grounded"]  # the full analysis at the reported point
        j = track_modes(base.shapes[0], nom.M, g.shapes[None])[0][0, k]
        # the same quantity by scipy's eigh instead of the batched one: round-off only
        np.testing.assert_allclose(g.energy_percent[dof[k], j], lw.attained_percent, atol=1e-8)


def test_tracking_follows_permuted_modes_and_flags_a_lost_label():
    vehicle = load_problem(PROBLEMS / "paper-6cyl.toml").vehicle
    nom = nominal(vehicle)
    modes = batched_modes(grounded_stiffness(nom, np.zeros((1, len(vehicle.mounts), 3))),
                          nom.M)
    perm = np.array([2, 0, 1, 5, 3, 4])
    index, mac = track_modes(modes.shapes[0], nom.M, -modes.shapes[:, :, perm])
    assert index[0].tolist() == np.argsort(perm).tolist()
    np.testing.assert_allclose(mac, 1.0, atol=1e-12)  # the same shapes, sign flipped
    # ±10 %, ±1 mm, ±0.5°: paper-6cyl's roll (47 % pure) and bounce modes, 0.7 Hz apart, mix
    # inside the box. A pin of this code's own result: roll is lost to bounce in some samples.
    tol = Tolerances.uniform(len(vehicle.mounts), rate_percent=10, position_mm=1, angle_deg=0.5)
    by_label = {w.label: w for w in label_worst_case(vehicle, tol, samples=1000)}
    roll = by_label["roll about Y"]
    assert roll.lost and "bounce" in roll.lost_to and roll.indices == (3, 4)
    assert 0.0 < roll.lost_along <= 1.0  # lost on the way to its worst point, not at nominal
    lateral = by_label["lateral"]
    assert not lateral.lost and lateral.indices == (1,) and lateral.lost_along is None
