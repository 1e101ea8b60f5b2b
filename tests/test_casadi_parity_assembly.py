"""One model, numbers or symbols: the assembly of ``model/assembly.py`` on CasADi SX symbols
(positions, Euler angles and stiffnesses of every mount, suspension points and stiffnesses)
evaluates to the NumPy matrices, to 1e-12, on random layouts.

Warnings are errors here: CasADi 3.8 warns when NumPy functions are applied to its types (its
numpy bridge changed), and the assembly must never go through that bridge (style.md).
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mountopt.analysis.tra import tra_direction, tra_residual
from mountopt.model.assembly import (
    coupled_matrix,
    mass_matrix,
    mount_blocks,
    mount_global_matrix,
    suspension_block,
)
from mountopt.model.kinematics import euler_rotation
from mountopt.model.systems import vehicle_matrices

ca = pytest.importorskip("casadi")

pytestmark = pytest.mark.filterwarnings("error")

# Same operations, possibly in another order (CasADi's expression graph vs NumPy's matmul):
# round-off is ~1e-16 relative to the largest entry; 1e-12 is the parity the style guide asks.
PARITY = 1e-12


def _symbolic_assembly(vehicle):
    """Build the blocks of eq. (10) with every mount and suspension parameter a symbol.

    Returns the CasADi function of the stacked parameters and their numeric values.
    """
    params, values = [], []

    def symbol(name, value):
        s = ca.SX.sym(name, 3)
        params.append(s)
        values.append(np.asarray(value, dtype=float))
        return s

    positions, globals_ = [], []
    for i, m in enumerate(vehicle.mounts):
        p = symbol(f"p{i}", m.position)
        a = symbol(f"a{i}", m.euler_angles)
        k = symbol(f"k{i}", m.stiffness)
        positions.append(p)
        rotation = euler_rotation(m.euler_sequence, [a[0], a[1], a[2]])
        globals_.append(mount_global_matrix(rotation, k))
    chassis = vehicle.chassis
    K_e, K_ec, K_c = mount_blocks(vehicle.powerplant.cg, chassis.body.cg, positions, globals_)
    s_pos, s_k = [], []
    for i, s in enumerate(chassis.suspensions):
        s_pos.append(symbol(f"s{i}", s.position))
        s_k.append(ca.diag(symbol(f"ks{i}", np.diag(s.stiffness))))
    K_c = K_c + suspension_block(chassis.body.cg, s_pos, s_k)
    M_e = mass_matrix(vehicle.powerplant.mass, vehicle.powerplant.inertia)
    q = tra_direction(M_e, vehicle.conventions.torque_axis)
    outputs = [K_e, K_ec, K_c, coupled_matrix(K_e, K_ec, K_c), tra_residual(K_e, M_e, q)]
    for out in outputs:
        assert isinstance(out, ca.SX), type(out)  # truly symbolic, not silently numeric
    f = ca.Function("assembly", [ca.vertcat(*params)], outputs)
    return f, np.concatenate(values)


def _assert_parity(symbolic, numeric, what):
    symbolic = np.array(symbolic, dtype=float)
    scale = max(np.abs(numeric).max(), 1e-300)
    np.testing.assert_allclose(symbolic, numeric, rtol=0.0, atol=PARITY * scale, err_msg=what)


@settings(max_examples=15)  # each example builds and evaluates an SX graph (~20 ms)
@given(data=st.data())
def test_symbolic_assembly_equals_numpy(data, random_layout):
    vehicle = data.draw(random_layout(chassis=True))
    f, x = _symbolic_assembly(vehicle)
    K_e, K_ec, K_c, K, residual = f(x)
    matrices = vehicle_matrices(vehicle)
    _assert_parity(K_e, matrices.K_e, "K(e)")
    _assert_parity(K_ec, matrices.K_ec, "K(ec)")
    _assert_parity(K_c, matrices.K_c, "K(c)")
    _assert_parity(K, matrices.system("coupled").K, "K (12×12)")
    numeric_residual = tra_residual(matrices.K_e, matrices.M_e,
                                    tra_direction(matrices.M_e, vehicle.conventions.torque_axis))
    # The residual is O(0.1–1) and a ratio of square roots of such sums: 1e-12 absolute.
    assert float(residual) == pytest.approx(float(numeric_residual), abs=PARITY)


def test_symbolic_powerplant_cg_also_works():
    """G(e) may be a symbol too (the optimiser can move the powerplant)."""
    g = ca.SX.sym("g", 3)
    positions = [np.array(p) for p in ([0.3, 0.4, 0.2], [-0.3, 0.35, 0.25], [0.0, -0.4, -0.1])]
    globals_ = [mount_global_matrix(euler_rotation("ZYZ", np.radians([10.0 * i, -80.0, 30.0])),
                                    np.array([3e5, 1e5, 5e4])) for i in range(3)]
    K_e, _, _ = mount_blocks(g, None, positions, globals_)
    value = np.array([0.02, -0.01, 0.05])
    expected, _, _ = mount_blocks(value, None, positions, globals_)
    _assert_parity(ca.Function("k", [g], [K_e])(value), expected, "K(e) with symbolic G")


def test_the_warning_guard_is_live():
    """Under this module's filter a NumPy call on a CasADi value fails (CasADi ≥ 3.8 warns)."""
    version = tuple(int(v) for v in ca.__version__.split(".")[:2])
    if version < (3, 8):
        pytest.skip(f"casadi {ca.__version__} predates the numpy-bridge warning")
    with pytest.raises(Warning, match="numpy function was called on a casadi value"):
        np.cos(ca.SX.sym("x"))
