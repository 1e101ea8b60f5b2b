"""The coupling matrix D(ω): eigenvalues (18), spectral radius, norms (23), eq. (19), bands.

Fast paths (one eigendecomposition per system, 6×6 products) against the naive per-frequency
12×12 loops of :mod:`mountopt.coupling.naive`.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from mountopt.coupling import (
    assemble_coupling_matrix,
    bands_below_one,
    coupling_blocks,
    coupling_model,
    coupling_spectrum,
    determinant_identity,
    onset_frequency,
)
from mountopt.coupling import naive
from mountopt.units import rad_s_from_hz
from test_coupling_vehicles import DAMPINGS, passenger_car

# Paths are "identical" to this relative tolerance (the requirement).
IDENTICAL = 1e-9


def _grid(n=160):
    return rad_s_from_hz(np.linspace(1.0, 40.0, n))


def _relative(a, b):
    return np.abs(a - b) / np.abs(b)


@pytest.mark.parametrize("damping", DAMPINGS)
def test_blocks_equal_direct_solves(damping):
    model = coupling_model(passenger_car(damping))
    omegas = _grid()
    A, B = coupling_blocks(model, omegas)
    D = assemble_coupling_matrix(A, B)
    for i in range(0, len(omegas), 7):
        reference = naive.coupling_matrix_at(model, omegas[i])
        assert np.linalg.norm(D[i] - reference) <= IDENTICAL * np.linalg.norm(reference)


@pytest.mark.parametrize("damping", DAMPINGS)
def test_spectral_radius_and_norms_equal_the_12x12_loop(damping):
    model = coupling_model(passenger_car(damping))
    omegas = _grid()
    spectrum = coupling_spectrum(model, omegas)
    assert _relative(spectrum.spectral_radius,
                     naive.spectral_radius_loop(model, omegas)).max() <= IDENTICAL
    fro, two = naive.norms_loop(model, omegas)
    assert _relative(spectrum.norm_frobenius, fro).max() <= IDENTICAL
    assert _relative(spectrum.norm_2, two).max() <= IDENTICAL


def test_eigenvalues_are_plus_minus_roots_of_the_6x6_product():
    model = coupling_model(passenger_car("mixed"))
    omegas = _grid(40)
    fast = coupling_spectrum(model, omegas).eigenvalues
    slow = naive.eigenvalues_loop(model, omegas)
    for lam_fast, lam_slow in zip(fast, slow):
        scale = np.abs(lam_slow).max()
        # Match each 12×12 eigenvalue to its nearest ± root, relative to the largest
        # eigenvalue: eigenvalues near 0 are only known to eps·‖D‖ absolutely, by either path.
        distance = np.abs(lam_slow[:, None] - lam_fast[None, :]).min(axis=1)
        assert distance.max() <= IDENTICAL * scale
        # Eigenvalues come in ± pairs (D is block off-diagonal).
        np.testing.assert_allclose(np.sort_complex(lam_fast), np.sort_complex(-lam_fast),
                                   atol=1e-12 * scale)


@pytest.mark.parametrize("damping", DAMPINGS)
def test_determinant_identity_19(damping):
    model = coupling_model(passenger_car(damping))
    rng = np.random.default_rng(19)
    omegas = rad_s_from_hz(np.sort(rng.uniform(1.0, 40.0, 25)))
    formula = determinant_identity(model, omegas)
    D = assemble_coupling_matrix(*coupling_blocks(model, omegas))
    det_D = np.linalg.det(D)
    product = np.prod(np.linalg.eigvals(D), axis=1)
    kappa = np.linalg.cond(D)
    # det by LU is accurate to ~ n·eps·κ(D) relative; κ(D) stays below 1e7 on this grid.
    assert kappa.max() < 1e7
    assert _relative(formula, det_D).max() <= 1e-7
    # The product of the 12 eigenvalues loses more: its smallest factors are known only to
    # eps·‖D‖ absolutely (relative error up to ~ eps ‖D‖ / |λ_min|), hence 1e-6.
    assert _relative(formula, product).max() <= 1e-6


def test_spectral_radius_peaks_at_the_blocked_resonances():
    """Eq. (19): det D diverges where det Z(e) or det Z(c) vanishes (undamped: at the
    blocked bodies' natural frequencies), so ρ(D) is unbounded there."""
    from mountopt.analysis.modal import modal_analysis

    model = coupling_model(passenger_car("none"))
    names = model.vehicle.conventions.mode_names
    for system in (model.powerplant, model.chassis):
        f_n = modal_analysis(system, names).frequencies_hz
        near = rad_s_from_hz(f_n * (1.0 + 1e-7))
        rho = coupling_spectrum(model, near).spectral_radius
        # 1e-7 away from a pole, |det Z| ~ 1e-7 × its typical size: ρ is far above 1.
        assert np.all(rho > 30.0), (system.name, rho)


@given(data=st.data())
def test_fast_spectrum_on_random_vehicles(data, random_layout):
    vehicle = data.draw(random_layout(chassis=True))
    model = coupling_model(vehicle)
    f = data.draw(st.lists(st.floats(0.5, 60.0), min_size=1, max_size=4, unique=True))
    omegas = rad_s_from_hz(np.sort(np.array(f)))
    Z = model.coupled.dynamic_stiffness(omegas)
    # Near an undamped resonance the naive reference itself is only accurate to κ(Z)·eps;
    # beyond 1e6 neither path can be checked to 1e-9.
    assume(np.linalg.cond(Z).max() < 1e6)
    fast = coupling_spectrum(model, omegas)
    assert _relative(fast.spectral_radius, naive.spectral_radius_loop(model, omegas)).max() \
        <= IDENTICAL
    assert _relative(fast.norm_frobenius, naive.norms_loop(model, omegas)[0]).max() <= IDENTICAL


def test_bands_and_onset_interpolate_the_crossings():
    f = np.array([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    v = np.array([0.5, 1.5, 1.5, 0.5, 0.5, 0.5])
    # Crossings by linear interpolation: 0.5→1.5 crosses 1 half-way.
    assert bands_below_one(f, v) == ((1.0, 1.5), (3.5, 6.0))
    assert onset_frequency(f, v) == 3.5
    assert onset_frequency(f, v[::-1]) == 5.5
    assert onset_frequency(f, np.array([0.5, 0.5, 1.5, 1.5, 0.5, 1.5])) is None
    assert bands_below_one(f, np.full(6, 2.0)) == ()
    assert onset_frequency(f, np.full(6, 0.1)) == 1.0


def test_norm_onset_on_the_demo_vehicle(repo_root):
    """The demo chassis is not the paper's; its onset (24.05 Hz) is pinned to notice changes.

    The paper reports ‖D‖_F < 1 "from approximately 22 Hz" for its 4-cylinder with its
    (unpublished) chassis.
    """
    from mountopt.io.problem_file import load_problem

    model = coupling_model(load_problem(repo_root / "problems/demo-4cyl-chassis.toml"))
    f = np.linspace(1.0, 40.0, 3901)
    spectrum = coupling_spectrum(model, rad_s_from_hz(f))
    onset = onset_frequency(f, spectrum.norm_frobenius)
    # Grid step 0.01 Hz, linear interpolation: the onset is known to far better than 0.01 Hz.
    assert onset == pytest.approx(24.05, abs=0.01)
    # ρ(D) ≤ ‖D‖₂ ≤ ‖D‖_F everywhere (eq. 23), up to round-off.
    assert np.all(spectrum.spectral_radius <= spectrum.norm_2 * (1 + 1e-12))
    assert np.all(spectrum.norm_2 <= spectrum.norm_frobenius * (1 + 1e-12))
