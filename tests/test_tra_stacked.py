"""eq. (27) on a stack of stiffness matrices (the study's batched path) is the single-matrix
formula row by row (mountopt/analysis/tra.py)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

import mountopt
from mountopt.analysis.tra import tra_direction, tra_parts, tra_rayleigh_omega, tra_residual
from mountopt.model.systems import vehicle_matrices

PROBLEM = Path(__file__).resolve().parents[1] / "problems" / "paper-4cyl.toml"


def _stack():
    vehicle = mountopt.load_problem(PROBLEM).vehicle
    matrices = vehicle_matrices(vehicle)
    M_e, K_e = matrices.M_e, matrices.system("grounded").K
    q = tra_direction(M_e, vehicle.conventions.torque_axis)
    rng = np.random.default_rng(4)
    scales = rng.uniform(0.5, 1.5, size=(5, 6))
    # congruent variants D K D (still symmetric positive definite), and K = 0: K q = 0
    stack = np.array([K_e * np.outer(d, d) for d in scales] + [np.zeros((6, 6))])
    return stack, M_e, q


def test_the_stacked_residual_is_the_single_one_row_by_row():
    stack, M_e, q = _stack()
    residual = tra_residual(stack, M_e, q)
    omega = tra_rayleigh_omega(stack, M_e, q)
    for s, K in enumerate(stack[:-1]):
        # the same formula summed by einsum instead of np.dot: a few ulps of a number ≤ 1
        assert abs(residual[s] - float(tra_residual(K, M_e, q))) <= 1e-15
        assert np.isclose(omega[s], float(tra_rayleigh_omega(K, M_e, q)), rtol=1e-15, atol=0.0)
        Kq, lam, r = tra_parts(K, M_e, q)
        Kq_s, lam_s, r_s = (part[s] for part in tra_parts(stack, M_e, q))
        # products summed in another order: ulps of the largest entry
        ulps = 4e-16 * np.abs(Kq).max()
        assert np.allclose(Kq, Kq_s, rtol=0.0, atol=ulps)
        assert np.isclose(lam, lam_s, rtol=1e-15, atol=0.0)
        assert np.allclose(r, r_s, rtol=0.0, atol=ulps)  # a difference of numbers of size |Kq|


def test_the_stacked_residual_is_nan_where_k_q_vanishes():
    # a single K with K q = 0 raises ZeroDivisionError (tra_analysis reports NaN); a stack says NaN
    stack, M_e, q = _stack()
    residual = tra_residual(stack, M_e, q)
    assert np.isnan(residual[-1]) and np.all(np.isfinite(residual[:-1]))
    assert np.all((residual[:-1] >= 0.0) & (residual[:-1] <= 1.0))
