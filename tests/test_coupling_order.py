"""Coupling order N (eq. 24) per body and frequency, and the excitation-free bound."""

from __future__ import annotations

import numpy as np
import pytest

from mountopt.coupling import (
    NOT_REACHED,
    blocked_response,
    bound_order,
    coupling_blocks,
    coupling_model,
    coupling_order,
    coupling_spectrum,
    exact_response,
    idle_torque,
    neumann_tail_bound,
    partial_sums,
)
from mountopt.units import rad_s_from_hz
from test_coupling_vehicles import passenger_car


def _case(f_hz, vector_norm="kinetic", tolerance=0.01, max_order=30):
    model = coupling_model(passenger_car("mixed"))
    omegas = rad_s_from_hz(np.asarray(f_hz, dtype=float))
    A, B = coupling_blocks(model, omegas)
    excitation = idle_torque(model, 60.0)
    q0 = blocked_response(model, omegas, excitation)
    q = exact_response(model, omegas, excitation)
    found = coupling_order(A, B, q0, q, model.powerplant.M, model.chassis.M, tolerance,
                           max_order, vector_norm)
    return model, A, B, q0, q, found


def _error(q_n, q, W):
    def norm(x):
        return np.sqrt(np.real(np.einsum("fi,ij,fj->f", np.conj(x), W, x)))
    return norm(q_n - q) / norm(q)


@pytest.mark.parametrize("vector_norm", ("kinetic", "euclidean"))
def test_order_is_the_smallest_n_within_tolerance(vector_norm):
    f = np.linspace(5.0, 40.0, 36)
    model, A, B, q0, q, found = _case(f, vector_norm)
    sums = partial_sums(A, B, q0, range(1, 31))
    for body, part, M in (("powerplant", slice(0, 6), model.powerplant.M),
                          ("chassis", slice(6, 12), model.chassis.M)):
        W = M if vector_norm == "kinetic" else np.eye(6)
        orders = getattr(found, body)
        for i in range(len(f)):
            errors = [_error(sums[n][i:i + 1, part], q[i:i + 1, part], W)[0] for n in sums]
            np.testing.assert_allclose(found.errors[:, i, 0 if body == "powerplant" else 1],
                                       errors, rtol=1e-12)
            n = orders[i]
            if n == NOT_REACHED:
                assert min(errors) > 0.01
            else:
                assert errors[n - 1] <= 0.01 and all(e > 0.01 for e in errors[:n - 1])


def test_orders_reproduce_the_structure_of_D():
    """With q0(c) = 0: the powerplant at N = 1 is q0(e), the chassis changes only at odd N."""
    f = np.linspace(20.0, 40.0, 21)
    model, A, B, q0, q, found = _case(f)
    sums = partial_sums(A, B, q0, range(0, 7))
    np.testing.assert_array_equal(sums[1][:, :6], q0[:, :6])
    for n in (2, 4, 6):
        np.testing.assert_array_equal(sums[n][:, 6:], sums[n - 1][:, 6:])
        np.testing.assert_array_equal(sums[n + 1 if n < 6 else n][:, :6],
                                      sums[n][:, :6])
    assert set(found.chassis) <= {1, 3, 5, 7, 9}
    assert set(found.powerplant) <= {1, 2, 4, 6, 8}


def test_demo_vehicle_at_idle():
    """The demo chassis (not the paper's) at 25 Hz: N = 1 for both bodies at 1 %.

    The paper finds N = 2 (powerplant) and N = 1 (chassis) for its 4-cylinder between 20 and
    30 Hz; on this chassis the powerplant's N = 1 error is 0.11 % at 25 Hz. Both pinned.
    """
    model, A, B, q0, q, found = _case([25.0])
    assert found.powerplant[0] == 1 and found.chassis[0] == 1
    # Pinned to the printed digits; a change in the model or the solver shows here.
    assert found.error(1, "powerplant")[0] == pytest.approx(1.0756e-3, rel=1e-4)
    assert found.error(1, "chassis")[0] == pytest.approx(4.9252e-3, rel=1e-4)
    with pytest.raises(ValueError, match="order must lie"):
        found.error(0, "chassis")


def test_tail_bound_and_bound_order():
    d = np.array([0.0, 0.5, 0.9, 1.0, 2.0])
    np.testing.assert_allclose(neumann_tail_bound(d, 2), [0.0, 0.25, 7.29, np.inf, np.inf])
    # 0.5^(N+1)/0.5 ≤ 0.01 ⇔ 0.5^N ≤ 0.01 ⇔ N ≥ 6.64 → 7.
    np.testing.assert_array_equal(bound_order(d, 0.01, 30), [1, 7, NOT_REACHED, NOT_REACHED,
                                                            NOT_REACHED])
    # 0.9^(N+1)/0.1 ≤ 0.01 ⇔ N + 1 ≥ ln(1e-3)/ln(0.9) = 65.6 → N = 65.
    np.testing.assert_array_equal(bound_order(d, 0.01, 80)[2], 65)


def test_bound_order_guarantees_the_tolerance():
    f = np.linspace(30.0, 40.0, 11)
    model, A, B, q0, q, found = _case(f, "euclidean")
    spectrum = coupling_spectrum(model, rad_s_from_hz(f), (A, B))
    n_bound = bound_order(spectrum.norm_2, 0.01, 60)
    assert np.all(n_bound > 0)
    sums = partial_sums(A, B, q0, range(1, 61))
    for i, n in enumerate(n_bound):
        error = np.linalg.norm(sums[n][i] - q[i]) / np.linalg.norm(q0[i])
        assert error <= 0.01
