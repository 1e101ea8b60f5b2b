"""The ρ(D) kernels of mountopt.coupling.kernels equal the naive 12×12 eigenvalue loop.

The compiled kernel (characteristic polynomial + Aberth–Ehrlich, numba) is an optional extra;
its tests are skipped without numba. The LAPACK path and the dispatch are always tested.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import mountopt
from mountopt.coupling import coupling_blocks, coupling_model, kernels, naive, spectral_radius
from mountopt.units import rad_s_from_hz

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"
IDENTICAL = 1e-9  # the requirement for every fast path against its naive path


def _undamped(vehicle):
    mounts = [dataclasses.replace(m, loss_factor=0.0, damping=np.zeros(3)) for m in vehicle.mounts]
    suspensions = [dataclasses.replace(s, loss_factor=0.0, damping=np.zeros((3, 3)))
                   for s in vehicle.chassis.suspensions]
    return dataclasses.replace(vehicle, mounts=tuple(mounts),
                               chassis=dataclasses.replace(vehicle.chassis,
                                                           suspensions=tuple(suspensions)))


@pytest.fixture(scope="module")
def demo():
    return mountopt.load_problem(PROBLEMS / "demo-4cyl-chassis.toml").vehicle


@pytest.fixture
def compiled(monkeypatch):
    pytest.importorskip("numba")
    monkeypatch.setattr(kernels, "COMPILED", True)


def _relative(a, b):
    return float(np.max(np.abs(a - b) / np.abs(b)))


# 1–40 Hz, as the benchmark: the low end holds the ill-conditioned frequencies (a close
# cluster of the largest eigenvalues of A B) that the compiled kernel sends back to LAPACK.
OMEGAS = rad_s_from_hz(np.linspace(1.0, 40.0, 1500))


@pytest.mark.parametrize("damped", [True, False], ids=["damped", "undamped"])
def test_compiled_spectral_radius_equals_naive_loop(demo, compiled, damped):
    vehicle = demo if damped else _undamped(demo)
    model = coupling_model(vehicle)
    fast = spectral_radius(model, OMEGAS)
    slow = naive.spectral_radius_loop(model, OMEGAS)
    assert _relative(fast, slow) <= IDENTICAL


def test_compiled_kernel_uses_the_fallback_and_agrees_elsewhere(demo, compiled):
    A, B = coupling_blocks(coupling_model(demo), OMEGAS)
    X = A @ B
    radius, fallback = kernels.spectral_radius_compiled(X)
    lapack = kernels.spectral_radius_lapack(X)
    assert fallback.any() and not fallback.all()  # both paths are exercised on this sweep
    np.testing.assert_array_equal(radius[fallback], lapack[fallback])  # LAPACK's own value
    # Where the polynomial is trusted, it is far inside the requirement (round-off: ~1e-14).
    assert _relative(radius[~fallback], lapack[~fallback]) <= 1e-12
    # The frequencies sent back are the low ones where the largest roots cluster.
    assert np.all(OMEGAS[fallback] < rad_s_from_hz(5.0))


def _adversarial(rng) -> np.ndarray:
    """6×6 complex matrices that are hard for a polynomial root finder."""
    out = []

    def similar(mu, scale=1.0):
        V = rng.normal(size=(6, 6)) + 1j * rng.normal(size=(6, 6))
        D = np.diag(scale ** rng.uniform(-1, 1, 6))  # badly scaled rows and columns
        V = D @ V
        return V @ np.diag(mu) @ np.linalg.inv(V)

    for _ in range(40):
        base = rng.normal() + 1j * rng.normal()
        out.append(similar([base, base * (1 + 1e-9), 0.3, 0.1j, 1e-3, 1e-6]))  # close pair
        out.append(similar([base, -base, 0.5, 0.2, 0.1, 0.05]))  # two largest, equal modulus
        out.append(similar([base, base * np.exp(0.7j), base * 0.999, 0.2, 0.0, 0.0]))
        out.append(similar(rng.normal(size=6) + 1j * rng.normal(size=6), scale=1e8))
        J = np.diag(np.full(6, base)) + np.diag(np.ones(5), 1)  # Jordan block, perturbed
        J[5, 0] = 1e-12
        out.append(J)
        u, v = rng.normal(size=(2, 6)) + 1j * rng.normal(size=(2, 6))
        out.append(np.outer(u, v))  # rank one: five zero roots
        out.append(rng.normal(size=(6, 6)) + 1j * rng.normal(size=(6, 6)))
        out.append(rng.normal(size=(6, 6)).astype(complex))  # real: conjugate pairs
    out.append(np.zeros((6, 6), dtype=complex))
    return np.array(out)


def test_compiled_kernel_on_adversarial_matrices_equals_lapack(compiled):
    X = _adversarial(np.random.default_rng(16))
    radius, fallback = kernels.spectral_radius_compiled(X)
    lapack = kernels.spectral_radius_lapack(X)
    nonzero = lapack > 0.0
    assert np.all(radius[~nonzero] == 0.0)  # the zero matrix
    assert _relative(radius[nonzero], lapack[nonzero]) <= IDENTICAL
    assert fallback.any()  # the Jordan blocks and close pairs go back to LAPACK


def test_dispatch_takes_lapack_below_the_threshold(monkeypatch, demo):
    """With ``COMPILED = None`` a small sweep never touches the compiled kernel."""
    monkeypatch.setattr(kernels, "COMPILED", None)
    monkeypatch.setattr(kernels, "_kernel", lambda: pytest.fail("compiled kernel used"))
    model = coupling_model(demo)
    omegas = OMEGAS[:200]
    assert _relative(spectral_radius(model, omegas),
                     naive.spectral_radius_loop(model, omegas)) <= IDENTICAL


def test_lapack_path_equals_naive_loop(monkeypatch, demo):
    monkeypatch.setattr(kernels, "COMPILED", False)
    model = coupling_model(demo)
    assert _relative(spectral_radius(model, OMEGAS),
                     naive.spectral_radius_loop(model, OMEGAS)) <= IDENTICAL


def test_spectral_radius_of_rejects_a_non_square_stack():
    with pytest.raises(ValueError, match="square"):
        kernels.spectral_radius_of(np.zeros((3, 6, 5)))


def test_a_numba_that_does_not_import_falls_back_to_lapack(monkeypatch):
    """numba installed but broken (found by review: 'Numba needs NumPy 2.3 or less'): the
    automatic choice gives LAPACK's values; an explicit COMPILED = True raises the ImportError."""
    from mountopt.coupling import kernels

    def broken():
        raise ImportError("Numba needs NumPy 2.3 or less")

    rng = np.random.default_rng(3)
    X = rng.standard_normal((4, 6, 6)) + 1j * rng.standard_normal((4, 6, 6))
    monkeypatch.setattr(kernels, "_kernel", broken)
    monkeypatch.setattr(kernels, "compiled_available", lambda: True)
    monkeypatch.setattr(kernels, "COMPILED_MIN_MATRICES", 1)
    monkeypatch.setattr(kernels, "COMPILED", None)
    expected = np.abs(np.linalg.eigvals(X)).max(axis=1)
    assert np.array_equal(kernels.spectral_radius_of(X), expected)  # the same LAPACK call
    monkeypatch.setattr(kernels, "COMPILED", True)
    with pytest.raises(ImportError, match="Numba needs"):
        kernels.spectral_radius_of(X)
