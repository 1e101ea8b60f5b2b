"""Properties of the model and its analysis, on random layouts (hypothesis; see docs/testing.md).

* K, C, H and M are symmetric, K positive semi-definite and M positive definite (eqs. 10–13);
* every kinetic-energy column sums to 100 % and equals ``φ ∘ (M φ)`` for mass-normalised φ;
* frequencies, TRA residual and TRA frequency do not change when the whole vehicle is rotated
  or the global origin moves;
* a layout built to be TRA-decoupled has a residual of zero to round-off (eqs. 27–28, 34–35).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mountopt.api import analyze
from mountopt.conventions import DEFAULT_CHASSIS_MODE_NAMES, DEFAULT_MODE_NAMES, DOF_KEYS
from mountopt.model.bodies import Chassis, Mount, RigidBody, Suspension, Vehicle
from mountopt.model.kinematics import euler_rotation
from mountopt.model.systems import vehicle_matrices

SYSTEMS = ("grounded", "blocked_chassis", "coupled")

# Eigenvalues of 6×6 / 12×12 pencils in double precision: absolute errors ~1e-15 × λ_max, and
# K(e) spans up to 1e3 in scale on these layouts, so 1e-9 of λ_max is a safe bound that still
# catches any physical error (which shifts frequencies by percents).
EIG_RTOL = 1e-9
# The TRA residual is a relative quantity, O(1) when coupled; round-off leaves ~1e-15.
RESIDUAL_ZERO = 1e-12
# The core properties get more examples than the profile's (60, still < 2 s); a profile that
# asks for more (``--hypothesis-profile=thorough``) gets its own number.
CORE_EXAMPLES = max(60, settings.default.max_examples)
# Modes closer than this relative frequency gap are one cluster: within a (near-)repeated
# eigenvalue the shapes are not unique (a round-off change of the input rotates them by
# ~eps / gap), only the cluster's subspace is, so energies are compared summed over a cluster.
# 1e-6 keeps that rotation below ~1e-9.
CLUSTER_GAP = 1e-6


def _vector(low, high):
    return st.lists(st.floats(low, high), min_size=3, max_size=3).map(np.array)


def transform(vehicle: Vehicle, Q: np.ndarray, t: np.ndarray) -> Vehicle:
    """The same vehicle rotated by Q and moved by t: x' = Q x + t for every point of R.

    Inertia J' = Q J Qᵀ, mount orientation Π' = Π Qᵀ (rows are local axes in R), suspension
    stiffness and damping Q K Qᵀ, torque axis Q a.
    """

    def body(b: RigidBody) -> RigidBody:
        return RigidBody(b.mass, Q @ b.cg + t, Q @ b.inertia @ Q.T)

    mounts = tuple(dataclasses.replace(m, position=Q @ m.position + t, rotation=m.rotation @ Q.T,
                                       euler_angles=None, euler_sequence=None)
                   for m in vehicle.mounts)
    chassis = None
    if vehicle.chassis is not None:
        chassis = Chassis(body(vehicle.chassis.body), tuple(
            Suspension(s.name, Q @ s.position + t, Q @ s.stiffness @ Q.T, Q @ s.damping @ Q.T,
                       s.loss_factor)
            for s in vehicle.chassis.suspensions))
    conventions = dataclasses.replace(vehicle.conventions,
                                      torque_axis=Q @ vehicle.conventions.torque_axis)
    return dataclasses.replace(vehicle, powerplant=body(vehicle.powerplant), mounts=mounts,
                               chassis=chassis, conventions=conventions)


def _assert_same_eigenvalues(a, b):
    wa, wb = a.omegas**2, b.omegas**2
    np.testing.assert_allclose(wa, wb, rtol=0.0, atol=EIG_RTOL * wa.max())


def _clusters(frequencies_hz: np.ndarray) -> list[np.ndarray]:
    """Indices of the sorted modes in groups whose neighbours lie within CLUSTER_GAP."""
    f = np.asarray(frequencies_hz)
    breaks = np.flatnonzero(np.diff(f) > CLUSTER_GAP * f[1:]) + 1
    return np.split(np.arange(len(f)), breaks)


def _cluster_energy(energy_percent: np.ndarray, clusters) -> np.ndarray:
    """Energy per dof summed over each cluster of modes [%]: (n_dof, n_clusters)."""
    return np.stack([energy_percent[:, c].sum(axis=1) for c in clusters], axis=1)


def _assert_symmetric(A, what):
    scale = np.abs(A).max()
    # Tᵀ K T is symmetric in exact arithmetic; float products leave ~1e-16 relative asymmetry.
    np.testing.assert_allclose(A, A.T, rtol=0.0, atol=1e-13 * max(scale, 1e-300), err_msg=what)


@settings(max_examples=CORE_EXAMPLES)
@given(data=st.data())
def test_matrices_are_symmetric_k_psd_m_pd(data, random_layout):
    matrices = vehicle_matrices(data.draw(random_layout(chassis=True)))
    for name in SYSTEMS:
        s = matrices.system(name)
        for label, A in (("K", s.K), ("C", s.C), ("H", s.H), ("M", s.M)):
            _assert_symmetric(A, f"{name} {label}")
        np.testing.assert_array_equal(s.M, s.M.T)
        for label, A in (("K", s.K), ("C", s.C), ("H", s.H)):
            eigenvalues = np.linalg.eigvalsh(0.5 * (A + A.T))
            # PSD up to round-off relative to the largest eigenvalue.
            assert eigenvalues[0] >= -1e-12 * max(eigenvalues[-1], 1e-300), (name, label)
        assert np.linalg.eigvalsh(s.M)[0] > 0.0


@given(data=st.data())
def test_energy_columns_sum_to_100_and_match_mass_normalised_shapes(data, random_layout):
    result = analyze(data.draw(random_layout(chassis=True)))
    for name, modal in result.systems.items():
        M = result.matrices.system(name).M
        phi = modal.shapes
        n = phi.shape[0]
        # eigh returns M-orthonormal shapes; round-off ~1e-15 on O(1) entries.
        np.testing.assert_allclose(phi.T @ M @ phi, np.eye(n), atol=1e-9)
        np.testing.assert_allclose(modal.energy_percent.sum(axis=0), 100.0, rtol=1e-12)
        np.testing.assert_allclose(modal.energy_percent, 100.0 * phi * (M @ phi), atol=1e-7)
        # Sign convention: the largest-magnitude entry of each shape is positive.
        assert np.all(phi[np.argmax(np.abs(phi), axis=0), np.arange(n)] > 0.0)
        assert np.all(np.diff(modal.frequencies_hz) >= 0.0)
        # Labels name the dof holding the largest energy share.
        dominant = np.argmax(modal.energy_percent, axis=0)
        powerplant = [DEFAULT_MODE_NAMES[k] for k in DOF_KEYS]
        chassis = [DEFAULT_CHASSIS_MODE_NAMES[k] for k in DOF_KEYS]
        names = {"grounded": powerplant, "blocked_chassis": chassis,
                 "coupled": [f"powerplant {s}" for s in powerplant]
                 + [f"chassis {s}" for s in chassis]}[name]
        assert list(modal.labels) == [names[i] for i in dominant]
        np.testing.assert_array_equal(modal.dominant_energy_percent,
                                      modal.energy_percent[dominant, np.arange(n)])


@settings(max_examples=CORE_EXAMPLES)
@given(data=st.data())
def test_rotation_and_change_of_origin_leave_the_analysis_unchanged(data, random_layout,
                                                                    random_rotation):
    vehicle = data.draw(random_layout(chassis=True))
    Q = data.draw(random_rotation())
    t = data.draw(_vector(-3.0, 3.0))
    before, after = analyze(vehicle), analyze(transform(vehicle, Q, t))
    for name in SYSTEMS:
        _assert_same_eigenvalues(before.systems[name], after.systems[name])
    # Stronger: the matrices transform as K' = P K Pᵀ with P = blockdiag(Q, Q, …).
    P6 = np.kron(np.eye(2), Q)
    K, K2 = before.matrices.K_e, after.matrices.K_e
    np.testing.assert_allclose(K2, P6 @ K @ P6.T, rtol=0.0, atol=1e-12 * np.abs(K).max())
    assert after.tra.residual == pytest.approx(before.tra.residual, abs=1e-9)
    assert after.tra.rayleigh_frequency_hz == pytest.approx(before.tra.rayleigh_frequency_hz,
                                                            rel=1e-9)
    np.testing.assert_allclose(after.tra.axis, Q @ before.tra.axis, atol=1e-9)


@given(data=st.data())
def test_moving_the_origin_changes_nothing(data, random_layout):
    vehicle = data.draw(random_layout(chassis=True))
    t = data.draw(_vector(-3.0, 3.0))
    before, after = analyze(vehicle), analyze(transform(vehicle, np.eye(3), t))
    for name in SYSTEMS:
        _assert_same_eigenvalues(before.systems[name], after.systems[name])
        # Lever arms p − G are unchanged up to the round-off of adding t (|t| ≤ 3 m); energies
        # of a cluster of (near-)repeated modes summed (CLUSTER_GAP).
        clusters = _clusters(before.systems[name].frequencies_hz)
        np.testing.assert_allclose(_cluster_energy(after.systems[name].energy_percent, clusters),
                                   _cluster_energy(before.systems[name].energy_percent, clusters),
                                   atol=1e-6)
    assert after.tra.residual == pytest.approx(before.tra.residual, abs=1e-9)


# --- TRA-decoupled layouts -----------------------------------------------------------------

_MIRRORS = [np.diag(d) for d in ((1, 1, 1), (-1, 1, 1), (1, -1, 1), (1, 1, -1),
                                 (-1, -1, 1), (-1, 1, -1), (1, -1, -1), (-1, -1, -1))]


def mirrored_layout(offset, rotation, stiffness, inertia_diagonal, mass=150.0) -> Vehicle:
    """Eight copies of one mount, mirrored through the three planes of principal inertia.

    A reflection S of R maps translations u → S u and rotations θ → det(S) S θ, so K(e) commutes
    with ``P = blockdiag(S, det(S) S)`` for all 8 reflections, and so does M(e) for a diagonal
    inertia. θ_y is the only dof with the sign pattern (−, +, −) under the mirrors in x, y and z,
    so e₅ (θ_y) is an eigenvector of (K(e), M(e)): the TRA about Y is decoupled (eq. 28).
    The mirrored mount has K' = S K S, i.e. Π' = F Π S with F = diag(1, 1, det S) (a row sign
    flip keeps Πᵀ D Π and makes Π' a proper rotation).
    """
    mounts = []
    for i, S in enumerate(_MIRRORS):
        F = np.diag([1.0, 1.0, np.linalg.det(S)])
        mounts.append(Mount(f"m{i + 1}", S @ offset, F @ rotation @ S, stiffness))
    powerplant = RigidBody(mass, np.zeros(3), np.diag(inertia_diagonal))
    return Vehicle("mirrored", powerplant, tuple(mounts))


@st.composite
def mirrored_vehicles(draw):
    offset = draw(_vector(0.05, 0.5))
    rotation = euler_rotation("ZYZ", draw(_vector(-np.pi, np.pi)))
    stiffness = draw(_vector(1e4, 1e6))
    s = draw(_vector(0.3, 10.0))  # second moments, so the principal moments are physical
    return mirrored_layout(offset, rotation, stiffness, [s[1] + s[2], s[0] + s[2], s[0] + s[1]])


@settings(max_examples=CORE_EXAMPLES)
@given(data=st.data())
def test_mirror_symmetric_layout_is_tra_decoupled_in_any_frame(data, random_rotation):
    vehicle = data.draw(mirrored_vehicles())
    Q = data.draw(random_rotation())
    moved = transform(vehicle, Q, data.draw(_vector(-2.0, 2.0)))
    for v in (vehicle, moved):
        result = analyze(v)
        tra = result.tra
        assert tra.residual < RESIDUAL_ZERO
        # The TRA is a mode: its Rayleigh frequency is one of the natural frequencies.
        gap = np.abs(result.grounded.frequencies_hz - tra.rayleigh_frequency_hz).min()
        assert gap <= 1e-9 * tra.rayleigh_frequency_hz
    # And the TRA is the crankshaft axis itself (diagonal inertia), here rotated by Q.
    np.testing.assert_allclose(analyze(moved).tra.axis, Q @ [0.0, 1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(analyze(moved).tra.direction[:3], 0.0, atol=1e-12)


def test_mirrored_layout_is_decoupled_with_separated_modes():
    vehicle = mirrored_layout(np.array([0.3, 0.4, 0.2]),
                              euler_rotation("ZYZ", np.radians([20.0, -60.0, 35.0])),
                              np.array([4e5, 1.5e5, 8e4]), [6.0, 3.5, 5.0])
    result = analyze(vehicle)
    tra = result.tra
    assert tra.residual < RESIDUAL_ZERO
    # A decoupled, non-degenerate TRA mode carries all its energy along the TRA.
    assert tra.energy_fraction == pytest.approx(1.0, abs=1e-12)
    assert tra.mode_frequency_hz == pytest.approx(tra.rayleigh_frequency_hz, rel=1e-12)
    assert result.grounded.labels[tra.mode_index] == "roll about Y"
    assert result.grounded.energy_percent[4, tra.mode_index] == pytest.approx(100.0, abs=1e-9)
    # The same layout with one mount moved is no longer decoupled.
    shifted = vehicle.replace_mount("m1", position=vehicle.mount("m1").position + [0.05, 0, 0])
    assert analyze(shifted).tra.residual > 1e-3


@st.composite
def fwd_three_mount_layouts(draw):
    """The paper's 3-mount FWD layout (eqs. 34–35) with stiffnesses solved for decoupling.

    RHM and LHM on the rails at x(e) = 0 above G, the torque rod (LTR) below G acting in X only,
    elastic axes parallel to R, diagonal inertia. Column 5 of K(e) then reduces to
    ``(Σ k_x z, 0, 0, 0, Σ k_x z², −Σ k_x y z)`` and decoupling asks Σ k_x z = 0 and
    Σ k_x y z = 0: two linear equations in three k_x, whose null vector
    ``(z2 z3 (y3 − y2), z1 z3 (y1 − y3), z1 z2 (y2 − y1))`` is positive for z1, z2 > 0 > z3 and
    y1 < y3 < y2. Then ω_TRA² = Σ k_x z² / I_yy (eq. 28).
    """
    y1, y2 = draw(st.floats(-0.6, -0.3)), draw(st.floats(0.3, 0.6))
    y3 = draw(st.floats(-0.2, 0.2))
    z1, z2, z3 = draw(st.floats(0.1, 0.4)), draw(st.floats(0.1, 0.4)), draw(st.floats(-0.3, -0.1))
    x3 = draw(st.floats(0.1, 0.4))
    kx = np.array([z2 * z3 * (y3 - y2), z1 * z3 * (y1 - y3), z1 * z2 * (y2 - y1)])
    kx *= draw(st.floats(1e4, 5e5)) / kx.max()
    k_rails = [draw(_vector(2e4, 3e5)) for _ in range(2)]
    G = draw(_vector(-0.5, 0.5))
    axes = np.eye(3)  # elastic axes parallel to R: Π = I
    mounts = (
        Mount("RHM", G + [0.0, y1, z1], axes, [kx[0], k_rails[0][1], k_rails[0][2]]),
        Mount("LHM", G + [0.0, y2, z2], axes, [kx[1], k_rails[1][1], k_rails[1][2]]),
        Mount("LTR", G + [x3, y3, z3], axes, [kx[2], 0.0, 0.0]),
    )
    s = draw(_vector(0.3, 10.0))
    inertia = np.diag([s[1] + s[2], s[0] + s[2], s[0] + s[1]])
    return Vehicle("fwd", RigidBody(150.0, G, inertia), mounts), kx, np.array([z1, z2, z3])


@settings(max_examples=CORE_EXAMPLES)
@given(layout=fwd_three_mount_layouts())
def test_fwd_layout_solved_from_eqs_34_35_is_decoupled(layout):
    vehicle, kx, z = layout
    tra = analyze(vehicle).tra
    assert tra.residual < RESIDUAL_ZERO
    omega_tra = np.sqrt(np.sum(kx * z**2) / vehicle.powerplant.inertia[1, 1])  # eq. (28)
    assert 2 * np.pi * tra.rayleigh_frequency_hz == pytest.approx(omega_tra, rel=1e-12)


@given(data=st.data())
def test_residual_is_between_0_and_1(data, random_layout):
    result = analyze(data.draw(random_layout()))
    tra = result.tra
    assert 0.0 <= tra.residual <= 1.0
    # The TRA's energy fractions over all modes sum to 1 (Φ Φᵀ = M⁻¹ for mass-normalised Φ),
    # and the TRA mode is the one with the largest.
    M = result.matrices.M_e
    q = tra.direction
    fractions = (result.grounded.shapes.T @ M @ q) ** 2 / (q @ M @ q)
    assert fractions.sum() == pytest.approx(1.0, rel=1e-10)
    assert tra.energy_fraction == pytest.approx(fractions.max(), rel=1e-12)
    # The TRA mode holds the largest fraction; two modes can tie to round-off (the TRA split
    # evenly between them), so it is checked by value, not by the index argmax picks here.
    assert fractions[tra.mode_index] == pytest.approx(fractions.max(), rel=1e-12)
    assert 0.0 <= tra.energy_fraction <= 1.0 + 1e-12  # a share of a mass-normalised shape
    assert np.linalg.norm(tra.axis) == pytest.approx(1.0, rel=1e-12)
