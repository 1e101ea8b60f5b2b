"""Batched Monte Carlo of the grounded modes (mountopt/robust/batch.py): the vectorised
assembly equals the model's own assembly, and one batched eigh equals a per-sample
scipy.linalg.eigh loop to 1e-10."""

from __future__ import annotations

import numpy as np
import scipy.linalg
from hypothesis import given
from hypothesis import strategies as st

from mountopt.analysis.modal import energy_distribution
from mountopt.model.systems import vehicle_matrices
from mountopt.robust.batch import batched_modes, grounded_stiffness, nominal, rotation_vectors
from mountopt.robust.certificate import perturbed_vehicle


def _perturbations(rng, S, n):
    return (rng.uniform(-0.15, 0.15, (S, n, 3)), rng.uniform(-5e-3, 5e-3, (S, n, 3)),
            rng.uniform(-0.05, 0.05, (S, n, 3)))


@given(data=st.data())
def test_batched_matches_per_sample_scipy_loop(data, random_layout):
    vehicle = data.draw(random_layout())
    n = len(vehicle.mounts)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    rates, pos, ang = _perturbations(rng, 40, n)
    nom = nominal(vehicle)
    K = grounded_stiffness(nom, rates, pos, ang)
    modes = batched_modes(K, nom.M)
    for s in range(K.shape[0]):
        # the model's own assembly of the same perturbed vehicle (eqs. 2, 6, 10): rounding of
        # a sum of 3n rank-one terms, 1e-12 of ‖K‖
        K_ref = vehicle_matrices(perturbed_vehicle(vehicle, rates[s], pos[s], ang[s])).K_e
        np.testing.assert_allclose(K[s], K_ref, rtol=0, atol=1e-12 * np.abs(K_ref).max())
        lam, phi = scipy.linalg.eigh(K_ref, nom.M)
        # the 1e-10, relative to λ_max (two backward-stable solvers of one pencil)
        np.testing.assert_allclose(modes.eigenvalues[s], lam, rtol=0, atol=1e-10 * lam.max())
        # energy shares are sign-free; a near-double eigenvalue has no unique shape, so compare
        # only modes separated from their neighbours by > 1e-3 relative; a shape's error is
        # ≲ ε·κ(M)·λ_max / gap (≤ ~1e-10 here), 1e-7 on a share in [0, 1] leaves margin
        gaps = np.diff(lam) / lam.max()
        simple = np.ones(6, bool)
        simple[:-1] &= gaps > 1e-3
        simple[1:] &= gaps > 1e-3
        ref = energy_distribution(nom.M, phi) / 100.0
        np.testing.assert_allclose(modes.energy[s][:, simple], ref[:, simple], rtol=0,
                                   atol=1e-7)


def test_rotation_vectors_are_rotations_of_the_given_angle():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(100, 3)) * rng.choice([1e-10, 1e-3, 1.0], size=(100, 1))
    R = rotation_vectors(a)
    np.testing.assert_allclose(R @ R.transpose(0, 2, 1), np.broadcast_to(np.eye(3), R.shape),
                               atol=1e-14)  # orthogonal to round-off
    np.testing.assert_allclose(np.linalg.det(R), 1.0, atol=1e-14)
    # ‖R − I‖₂ = 2 sin(|α|/2): the identity the Weyl bound uses (docs/robust.md)
    norms = np.linalg.norm(R - np.eye(3), ord=2, axis=(1, 2))
    np.testing.assert_allclose(norms, 2 * np.sin(np.linalg.norm(a, axis=1) / 2), rtol=1e-9,
                               atol=1e-15)
