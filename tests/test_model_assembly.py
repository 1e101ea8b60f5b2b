"""The mechanical model: kinematics, mount matrices and the assembly of eqs. (1)–(13).

Each assembled matrix is checked against an independent computation from the physics (the
deflection of eq. 7 written with cross products, the strain energy of the mounts), not against
the same formula re-typed.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mountopt.errors import ModelError
from mountopt.model.assembly import mass_matrix, mount_global_matrix
from mountopt.model.bodies import Chassis, Conventions, Mount, RigidBody, Suspension, Vehicle
from mountopt.model.kinematics import elementary_rotation, euler_rotation, lever_matrix
from mountopt.model.systems import vehicle_matrices

# Assembly is a handful of 6×6 products of O(1e6 N/m) terms: round-off is ~1e-16 relative to
# the largest entry, so 1e-12 relative catches any formula error with a wide margin.
RTOL = 1e-12
# The energy sums cancel (K(ec) terms against K(e) and K(c)), so allow ~1e6 × round-off.
ENERGY_RTOL = 1e-10


def _close(a, b, rtol=RTOL):
    scale = max(np.abs(a).max(), np.abs(b).max(), 1e-300)
    np.testing.assert_allclose(a, b, rtol=0.0, atol=rtol * scale)


def _deflection(q_e, q_c, point, G_e, G_c):
    """Eq. (7) from first principles: translation of each body at ``point``, v = u + θ × r."""
    u_e = q_e[:3] + np.cross(q_e[3:], point - G_e)
    u_c = np.zeros(3) if q_c is None else q_c[:3] + np.cross(q_c[3:], point - G_c)
    return u_e - u_c


def _strain_energy(vehicle, q, matrix_of):
    """``Σ δᵢᵀ Kᵢ δᵢ`` over mounts (and suspensions, chassis to ground): twice the energy."""
    pp = vehicle.powerplant
    q_e, q_c = q[:6], (q[6:] if q.size == 12 else None)
    G_c = vehicle.chassis.body.cg if q_c is not None else None
    total = 0.0
    for m in vehicle.mounts:
        d = _deflection(q_e, q_c, m.position, pp.cg, G_c)
        total += d @ mount_global_matrix(m.rotation, matrix_of(m)) @ d
    if q_c is not None:
        for s in vehicle.chassis.suspensions:
            d = q_c[:3] + np.cross(q_c[3:], s.position - G_c)
            total += d @ (s.stiffness if matrix_of is _stiffness else s.damping) @ d
    return total


def _stiffness(m):
    return m.stiffness


def _damping(m):
    return m.damping


# --- kinematics ---------------------------------------------------------------------------

@given(r=st.lists(st.floats(-2, 2), min_size=3, max_size=3),
       theta=st.lists(st.floats(-1, 1), min_size=3, max_size=3))
def test_lever_matrix_is_the_cross_product_of_eq5(r, theta):
    r, theta = np.array(r), np.array(theta)
    # Entries are sums of two products ≤ 2 in size: a few ulps of 4 (8.9e-16 each), with or
    # without fused multiply-adds in the matrix product.
    np.testing.assert_allclose(lever_matrix(r) @ theta, np.cross(theta, r), atol=1e-14)


def test_elementary_rotations_are_right_handed():
    quarter = np.pi / 2
    # A right-handed quarter turn about Z takes X to Y, about X takes Y to Z, about Y Z to X.
    np.testing.assert_allclose(elementary_rotation("Z", quarter) @ [1, 0, 0], [0, 1, 0], atol=1e-15)
    np.testing.assert_allclose(elementary_rotation("X", quarter) @ [0, 1, 0], [0, 0, 1], atol=1e-15)
    np.testing.assert_allclose(elementary_rotation("Y", quarter) @ [0, 0, 1], [1, 0, 0], atol=1e-15)
    with pytest.raises(ValueError, match="Valid options are 'X', 'Y', 'Z'"):
        elementary_rotation("W", 0.0)
    with pytest.raises(ValueError, match="three axis letters"):
        euler_rotation("ZY", [0.0, 0.0])


def test_mount_global_matrix_has_the_local_stiffnesses_along_the_rows_of_pi():
    rotation = euler_rotation("ZYZ", np.radians([20.0, -70.0, 35.0]))
    k = np.array([3e5, 1e5, 2e4])
    K = mount_global_matrix(rotation, k)
    _close(K, K.T)
    for row, k_i in zip(rotation, k):  # eq. (2): the rows of Π are u, v, w in R
        _close(K @ row, k_i * row)
    _close(np.linalg.eigvalsh(K), np.sort(k))


# --- assembly -----------------------------------------------------------------------------

@given(data=st.data())
def test_stiffness_and_damping_match_the_strain_energy_of_the_mounts(data, random_layout):
    """``qᵀ K q = Σ δᵢᵀ Kᵢ δᵢ`` for the 12-dof system (eqs. 7, 10, 11): sign of K(ec) included."""
    vehicle = data.draw(random_layout(chassis=True))
    q = np.array(data.draw(st.lists(st.floats(-1e-2, 1e-2), min_size=12, max_size=12)))
    coupled = vehicle_matrices(vehicle).system("coupled")
    grounded = vehicle_matrices(vehicle).system("grounded")

    def floor(A, x):
        # qᵀAq cancels (signed entries) where Σ δᵀKᵢδ does not: its round-off is relative to
        # |q|ᵀ|A||q|, not to the energy, which is 0 for q in a null space of C (no damping on
        # the mounts q deflects); 1e-300 J covers the underflow of q drawn near 1e-160 m.
        return ENERGY_RTOL * float(np.abs(x) @ np.abs(A) @ np.abs(x)) + 1e-300

    energy = _strain_energy(vehicle, q, _stiffness)
    assert q @ coupled.K @ q == pytest.approx(energy, rel=ENERGY_RTOL, abs=floor(coupled.K, q))
    dissipation = _strain_energy(vehicle, q, _damping)
    assert q @ coupled.C @ q == pytest.approx(dissipation, rel=ENERGY_RTOL,
                                              abs=floor(coupled.C, q))
    assert q[:6] @ grounded.K @ q[:6] == pytest.approx(
        _strain_energy(vehicle, q[:6], _stiffness), rel=ENERGY_RTOL, abs=floor(grounded.K, q[:6]))


@given(data=st.data())
def test_a_rigid_motion_of_both_bodies_does_not_deflect_the_mounts(data, random_layout):
    """Without suspensions, moving powerplant and chassis together is a zero-stiffness mode."""
    vehicle = data.draw(random_layout(chassis=True))
    vehicle = dataclasses.replace(vehicle, chassis=Chassis(vehicle.chassis.body, ()))
    u = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3)))
    theta = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=3, max_size=3)))
    G_e, G_c = vehicle.powerplant.cg, vehicle.chassis.body.cg
    q = np.concatenate([u, theta, u + np.cross(theta, G_c - G_e), theta])
    K = vehicle_matrices(vehicle).system("coupled").K
    # Exact zero up to the round-off of |K|·|q| products.
    assert np.abs(K @ q).max() <= 1e-10 * np.abs(K).max() * np.abs(q).max()


@given(data=st.data())
def test_roll_stiffness_is_eq28(data, random_layout):
    """K(e)₅₅ = Σ (k_xx z² − 2 k_xz x z + k_zz x²) for any mount orientation (eq. 28)."""
    vehicle = data.draw(random_layout())
    K_e = vehicle_matrices(vehicle).K_e
    expected = 0.0
    for m in vehicle.mounts:
        x, _, z = m.position - vehicle.powerplant.cg
        k = mount_global_matrix(m.rotation, m.stiffness)
        expected += k[0, 0] * z**2 - 2 * k[0, 2] * x * z + k[2, 2] * x**2
    assert K_e[4, 4] == pytest.approx(expected, rel=RTOL)


def _fixed_vehicle(chassis: bool = True) -> Vehicle:
    """A small hand-written vehicle: 3 rotated mounts, a chassis on 2 suspensions."""
    mounts = [
        Mount.from_euler("a", [0.3, 0.4, 0.2], "ZYZ", np.radians([10, -80, 30]), [3e5, 1e5, 1e5]),
        Mount.from_euler("b", [-0.2, 0.35, 0.25], "ZYX", np.radians([-40, 15, 60]), [2e5, 2e5, 5e4],
                         damping=[100.0, 50.0, 20.0]),
        Mount.from_euler("c", [0.05, -0.4, -0.1], "ZYZ", np.radians([90, 10, -90]), [1.2e5, 0, 0],
                         loss_factor=0.2),
    ]
    powerplant = RigidBody(150.0, [0.02, 0.05, 0.1],
                           [[5.0, 0.4, -0.3], [0.4, 3.0, 0.2], [-0.3, 0.2, 4.5]])
    body = Chassis(
        RigidBody(1200.0, [0.5, 0.0, -0.2], np.diag([500.0, 1800.0, 2000.0])),
        (Suspension("front", [1.5, 0.0, -0.4], [2e4, 3e4, 8e4], damping=[0, 0, 1e3]),
         Suspension("rear", [-1.0, 0.2, -0.4], [2e4, 3e4, 7e4], loss_factor=0.1)),
    ) if chassis else None
    return Vehicle("fixed", powerplant, tuple(mounts), body)


def test_mass_matrix_is_eq13():
    J = np.array([[5.0, 0.4, -0.3], [0.4, 3.0, 0.2], [-0.3, 0.2, 4.5]])
    M = mass_matrix(150.0, J)
    expected = np.zeros((6, 6))
    expected[:3, :3] = 150.0 * np.eye(3)
    expected[3:, 3:] = J
    np.testing.assert_array_equal(M, expected)


def test_blocks_of_eq10_and_their_systems():
    vehicle = _fixed_vehicle()
    mats = vehicle_matrices(vehicle)
    coupled = mats.system("coupled")
    # The 12×12 matrix is [[K(e), −K(ec)], [−K(ce), K(c)]] with K(ce) = K(ec)ᵀ.
    np.testing.assert_array_equal(coupled.K[:6, :6], mats.K_e)
    np.testing.assert_array_equal(coupled.K[:6, 6:], -mats.K_ec)
    np.testing.assert_array_equal(coupled.K[6:, :6], -mats.K_ec.T)
    np.testing.assert_array_equal(coupled.K[6:, 6:], mats.K_c)
    np.testing.assert_array_equal(mats.system("blocked_chassis").K, mats.K_c)
    np.testing.assert_array_equal(mats.system("grounded").M, mats.M_e)
    assert coupled.size == 12
    assert coupled.dof_labels[0] == "powerplant u_x" and coupled.dof_labels[-1] == "chassis θ_z"
    # K(c) = mounts seen from G(c) + suspensions; the mounts' part alone equals K(ec) when the
    # chassis is put at the powerplant's G (both bodies then see the same lever arms).
    same_g = dataclasses.replace(vehicle, chassis=Chassis(
        dataclasses.replace(vehicle.chassis.body, cg=vehicle.powerplant.cg), ()))
    m2 = vehicle_matrices(same_g)
    _close(m2.K_ec, m2.K_e)
    _close(m2.K_c, m2.K_e)


def test_hysteretic_and_viscous_damping():
    vehicle = _fixed_vehicle()
    mats = vehicle_matrices(vehicle)
    # Only mount "c" has a loss factor (0.2), only "b" viscous damping: H(e) = 0.2 × K(e) of "c".
    only_c = vehicle_matrices(dataclasses.replace(vehicle, mounts=(vehicle.mount("c"),),
                                                  chassis=None))
    _close(mats.H_e, 0.2 * only_c.K_e)
    only_b = vehicle_matrices(dataclasses.replace(vehicle, mounts=(vehicle.mount("b"),),
                                                  chassis=None))
    _close(mats.C_e, only_b.C_e)
    assert np.abs(mats.C_e).max() > 0.0
    # Suspension "rear" (η = 0.1) adds 0.1 × its stiffness to H(c); "front" adds viscous C(c).
    T = np.hstack([np.eye(3), lever_matrix(np.array([-1.0, 0.2, -0.4]) - [0.5, 0.0, -0.2])])
    rear = T.T @ np.diag([2e4, 3e4, 7e4]) @ T
    mounts_only = vehicle_matrices(dataclasses.replace(
        vehicle, chassis=Chassis(vehicle.chassis.body, ())))
    _close(mats.H_c - mounts_only.H_c, 0.1 * rear)


def test_dynamic_stiffness_is_vectorised_over_frequency():
    system = vehicle_matrices(_fixed_vehicle()).system("coupled")
    omegas = np.array([0.0, 10.0, 150.0])
    stacked = system.dynamic_stiffness(omegas)
    assert stacked.shape == (3, 12, 12)
    for w, Z in zip(omegas, stacked):
        expected = system.K + 1j * system.H + 1j * w * system.C - w**2 * system.M
        np.testing.assert_array_equal(Z, expected)


def test_system_names_are_validated():
    mats = vehicle_matrices(_fixed_vehicle())
    with pytest.raises(ValueError, match="Valid options are 'grounded', 'blocked_chassis'"):
        mats.system("chassis")
    grounded_only = vehicle_matrices(_fixed_vehicle(chassis=False))
    assert grounded_only.K_ec is None and grounded_only.M_c is None
    with pytest.raises(ValueError, match="needs a chassis"):
        grounded_only.system("coupled")


# --- immutability and validation of the model objects -------------------------------------

def test_model_objects_are_immutable():
    vehicle = _fixed_vehicle()
    with pytest.raises(dataclasses.FrozenInstanceError):
        vehicle.name = "other"
    with pytest.raises(ValueError, match="read-only"):
        vehicle.mounts[0].stiffness[0] = 1.0
    with pytest.raises(ValueError, match="read-only"):
        vehicle.powerplant.inertia[0, 0] = 1.0
    softer = vehicle.replace_mount("a", stiffness=np.array([1e5, 1e5, 1e5]))
    assert softer.mount("a").stiffness.tolist() == [1e5, 1e5, 1e5]
    assert vehicle.mount("a").stiffness.tolist() == [3e5, 1e5, 1e5]
    assert softer.mount("b") is vehicle.mount("b")
    with pytest.raises(KeyError, match=r"no mount named 'z'; mounts are \['a', 'b', 'c'\]"):
        vehicle.replace_mount("z", stiffness=[1, 1, 1])


def test_mount_helpers_rebuild_the_rotation():
    m = _fixed_vehicle().mount("a")
    turned = m.with_euler(np.radians([0.0, -90.0, 0.0]))
    np.testing.assert_allclose(turned.rotation, euler_rotation("ZYZ", np.radians([0, -90, 0])))
    assert turned.euler_sequence == "ZYZ"
    assert m.with_position([1.0, 2.0, 3.0]).position.tolist() == [1.0, 2.0, 3.0]
    assert m.with_stiffness([1.0, 2.0, 3.0]).stiffness.tolist() == [1.0, 2.0, 3.0]


@pytest.mark.parametrize("build, message", [
    (lambda: RigidBody(0.0, [0, 0, 0], np.eye(3)), "mass must be a positive finite number"),
    (lambda: RigidBody(1.0, [0, 0, np.nan], np.eye(3)), "cg must be finite"),
    (lambda: RigidBody(1.0, [0, 0], np.eye(3)), r"cg must have shape \(3,\)"),
    (lambda: RigidBody(1.0, [0, 0, 0], np.diag([1.0, 1.0, 3.0])), "triangle inequality"),
    (lambda: RigidBody(1.0, [0, 0, 0], np.diag([1.0, -1.0, 1.0])), "positive definite"),
    (lambda: Mount("m", [0, 0, 0], np.eye(3), [1.0, -1.0, 1.0]), "stiffness must be ≥ 0"),
    (lambda: Mount("m", [0, 0, 0], 2 * np.eye(3), [1.0, 1.0, 1.0]), "must be orthogonal"),
    (lambda: Mount("m", [0, 0, 0], -np.eye(3), [1.0, 1.0, 1.0]), "proper rotation"),
    (lambda: Mount("m", [0, 0, 0], np.eye(3), [1, 1, 1], loss_factor=-0.1), "loss_factor"),
    (lambda: Suspension("s", [0, 0, 0], [1.0, -2.0, 1.0]), "positive semi-definite"),
    (lambda: Conventions(torque_axis=[0.0, 0.0, 0.0]), "non-zero"),
    (lambda: Conventions(mode_names={"x": "a"}), "mode_names lacks names"),
    (lambda: Vehicle("v", RigidBody(1.0, [0, 0, 0], np.eye(3)), ()), "at least one mount"),
])
def test_invalid_model_objects_raise_model_error(build, message):
    with pytest.raises(ModelError, match=message):
        build()


def test_duplicate_mount_names_are_rejected():
    m = _fixed_vehicle().mount("a")
    with pytest.raises(ModelError, match=r"mount names must be unique, got \['a', 'a'\]"):
        Vehicle("v", RigidBody(1.0, [0, 0, 0], np.eye(3)), (m, m))


def test_replace_mount_keeps_rotation_and_euler_angles_consistent():
    vehicle = _fixed_vehicle()
    turned = vehicle.replace_mount("a", euler_angles=np.radians([0.0, -90.0, 0.0]))
    np.testing.assert_array_equal(turned.mount("a").rotation,
                                  euler_rotation("ZYZ", np.radians([0.0, -90.0, 0.0])))
    as_cardan = vehicle.replace_mount("b", euler_sequence="ZYZ")  # same numbers, other sequence
    np.testing.assert_array_equal(as_cardan.mount("b").rotation,
                                  euler_rotation("ZYZ", vehicle.mount("b").euler_angles))
    given = vehicle.replace_mount("c", rotation=np.eye(3))
    assert given.mount("c").euler_angles is None and given.mount("c").euler_sequence is None
    with pytest.raises(ModelError, match="has direction cosines, no Euler angles"):
        given.replace_mount("c", euler_sequence="ZYX")
