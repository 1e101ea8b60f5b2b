"""The affine stiffness model of the SDP against the analysis assembly (eqs. 2, 10)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st
from scipy.linalg import eigh

from mountopt.convex.basis import stiffness_basis
from mountopt.convex.scaling import system_scaling
from mountopt.design import DesignSpaceBuilder
from mountopt.model.systems import vehicle_matrices


def _space(vehicle, tie):
    """Free every stiffness component within [0.5, 2] × baseline; optionally tie mount 2 to 1."""
    builder = DesignSpaceBuilder(vehicle)
    for m in vehicle.mounts:
        for a in range(3):
            k = m.stiffness[a]
            builder.free(f"mounts[{m.name}].stiffness", a, 0.5 * k, 2.0 * k)
    if tie:
        first, second = vehicle.mounts[0].name, vehicle.mounts[1].name
        builder.tie(f"mounts[{second}].stiffness", 0, f"mounts[{first}].stiffness", 0, 0.7)
    return builder.build()


@given(data=st.data(), tie=st.booleans())
def test_affine_blocks_equal_the_assembly_at_any_design(data, tie, random_layout):
    vehicle = data.draw(random_layout(chassis=True))
    space = _space(vehicle, tie)
    fraction = np.array(data.draw(st.lists(st.floats(0.0, 1.0), min_size=space.size,
                                           max_size=space.size)))
    x = space.lower + fraction * (space.upper - space.lower)
    basis = stiffness_basis(space, x)
    x_s = x[list(basis.variables)]
    expected = vehicle_matrices(space.vehicle(x))
    for got, want in ((basis.K_e, expected.K_e), (basis.K_ec, expected.K_ec),
                      (basis.K_c, expected.K_c)):
        # Same arithmetic in another order: agreement to round-off of the largest entry.
        np.testing.assert_allclose(got(x_s), want, rtol=0, atol=1e-12 * np.abs(want).max())
    coupled, M = basis.system("coupled")
    system = expected.system("coupled")
    np.testing.assert_allclose(coupled(x_s), system.K, rtol=0, atol=1e-12 * np.abs(system.K).max())
    np.testing.assert_array_equal(M, system.M)


@given(data=st.data())
def test_scaling_is_a_congruence_that_keeps_the_eigenvalues(data, random_layout):
    vehicle = data.draw(random_layout())
    space = _space(vehicle, tie=False)
    basis = stiffness_basis(space, space.baseline)
    k_ref = float(np.mean(space.upper))
    scaled = system_scaling(basis.K_e, basis.M_e, k_ref, space.upper / k_ref)
    s = space.baseline / k_ref
    want = eigh(basis.K_e(space.baseline), basis.M_e, eigvals_only=True)
    got = np.linalg.eigvalsh(scaled.K(s)) * scaled.lam_ref
    # Two eigen-solvers on the same spectrum: round-off relative to the largest eigenvalue.
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * want[-1])
    # λ_ref is the largest eigenvalue of the stiffest design of the box, so K̃ ⪯ I there.
    stiffest = np.linalg.eigvalsh(scaled.K(space.upper / k_ref))[-1]
    assert abs(stiffest - 1.0) < 1e-9  # round-off of the congruence
