"""The compiled Monte Carlo kernels of mountopt/robust/batch.py (numba, the optional extra
``mountopt[fast]``) equal the NumPy/LAPACK path; the dispatch and the LAPACK fallback.

The kernels' tests are skipped without numba; the dispatch is always tested.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mountopt.io.problem_file import load_problem
from mountopt.robust import batch
from mountopt.robust.batch import batched_modes, grounded_stiffness, nominal, sampled_modes

PROBLEMS = Path(__file__).resolve().parents[1] / "problems"


@pytest.fixture
def compiled(monkeypatch):
    pytest.importorskip("numba")
    monkeypatch.setattr(batch, "COMPILED", True)


@contextlib.contextmanager
def _path(compiled: bool):
    """``batch.COMPILED`` set for the block, restored after (usable inside @given)."""
    saved = batch.COMPILED
    batch.COMPILED = compiled
    try:
        yield
    finally:
        batch.COMPILED = saved


def _compiled_path():
    return _path(True)


def _lapack(function, *args):
    """``function(*args)`` on the NumPy/LAPACK path (COMPILED = False)."""
    with _path(False):
        return function(*args)


def _simple(lam):
    """Modes more than 1e-3 (relative to λ_max) from their neighbours: a near-double mode has
    no unique shape, so its shares are not compared."""
    gaps = np.diff(lam, axis=-1) / lam.max(axis=-1, keepdims=True)
    ok = np.ones(lam.shape, bool)
    ok[..., :-1] &= gaps > 1e-3
    ok[..., 1:] &= gaps > 1e-3
    return ok


def _assert_same_modes(fast, ref, M, share_atol):
    lam = ref.eigenvalues
    # the 1e-10 relative to λ_max: Jacobi and LAPACK's syevd are both backward stable
    # on the same whitened matrix (errors ~ε·λ_max; measured ~2e-15)
    assert float((np.abs(fast.eigenvalues - lam) / lam.max(axis=1, keepdims=True)).max()) <= 1e-10
    simple = _simple(lam)
    diff = np.abs(fast.energy - ref.energy).max(axis=1)
    assert float(diff[simple].max(initial=0.0)) <= share_atol
    # mass-normalised shapes, φᵀ M φ = I: Jacobi's rotations are orthogonal to round-off, and
    # C = W Q₀ is M-orthonormal to the whitening's rounding, ~ε κ(M) (as the LAPACK path's
    # φ = W ψ); 1e3 ε κ(M), at least 1e-12, leaves margin for the 6-term sums
    gram = np.einsum("sdi,de,sej->sij", fast.shapes, M, fast.shapes)
    floor = max(1e-12, 1e3 * np.finfo(float).eps * np.linalg.cond(M))
    np.testing.assert_allclose(gram, np.broadcast_to(np.eye(6), gram.shape), rtol=0, atol=floor)


def _no_fallback(*args):
    raise AssertionError("a sample was sent to LAPACK: the Jacobi kernel did not converge")


@pytest.fixture(scope="module")
def six():
    vehicle = load_problem(PROBLEMS / "paper-6cyl.toml").vehicle
    n = len(vehicle.mounts)
    rng = np.random.default_rng(7)
    S = 3000
    # the benchmark's box: ±10 % rates, ±1 mm, ±0.5°
    return (nominal(vehicle), rng.uniform(-0.1, 0.1, (S, n, 3)),
            rng.uniform(-1e-3, 1e-3, (S, n, 3)), rng.uniform(-0.5, 0.5, (S, n, 3)) * np.pi / 180)


@pytest.mark.parametrize("kinds", ["rates", "rates+positions", "rates+angles", "all"])
def test_fused_kernel_equals_lapack_on_paper_6cyl(six, compiled, kinds, monkeypatch):
    nom, rates, pos, ang = six
    pos = pos if "positions" in kinds or kinds == "all" else None
    ang = ang if "angles" in kinds or kinds == "all" else None
    ref = _lapack(sampled_modes, nom, rates, pos, ang)
    monkeypatch.setattr(batch, "_lapack_modes", _no_fallback)
    fast = sampled_modes(nom, rates, pos, ang)
    # simple modes of paper-6cyl are ≥ 4 % apart: a shape's error ≲ ε λ_max / gap ~ 1e-14;
    # the 1e-10 on a share in [0, 1]
    _assert_same_modes(fast, ref, nom.M, share_atol=1e-10)


def test_stack_kernel_equals_lapack_on_paper_6cyl(six, compiled, monkeypatch):
    nom, rates, pos, ang = six
    K = grounded_stiffness(nom, rates, pos, ang)
    ref = _lapack(batched_modes, K, nom.M)
    monkeypatch.setattr(batch, "_lapack_modes", _no_fallback)
    _assert_same_modes(batched_modes(K, nom.M), ref, nom.M, share_atol=1e-10)


@given(data=st.data())
def test_compiled_equals_lapack_on_random_layouts(data, random_layout):
    pytest.importorskip("numba")
    vehicle = data.draw(random_layout())
    n = len(vehicle.mounts)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**31)))
    S = 60
    rates, pos, ang = (rng.uniform(-0.15, 0.15, (S, n, 3)), rng.uniform(-5e-3, 5e-3, (S, n, 3)),
                       rng.uniform(-0.05, 0.05, (S, n, 3)))
    nom = nominal(vehicle)
    ref = _lapack(sampled_modes, nom, rates, pos, ang)
    K = grounded_stiffness(nom, rates, pos, ang)
    with _compiled_path():
        fast, stack = sampled_modes(nom, rates, pos, ang), batched_modes(K, nom.M)
    # a random layout's simple modes may be only 1e-3 apart: a shape's error ≲ ε·κ(M)·λ_max/gap
    # (≤ ~1e-10), so 1e-7 on a share as tests/test_robust_batch.py
    _assert_same_modes(fast, ref, nom.M, share_atol=1e-7)
    _assert_same_modes(stack, ref, nom.M, share_atol=1e-7)


def test_unconverged_samples_go_to_lapack(six, compiled, monkeypatch):
    """With no sweep allowed every sample is 'not converged': all of them are solved by LAPACK,
    so the result is the LAPACK path's exactly."""
    nom, rates, pos, ang = six
    monkeypatch.setattr(batch, "MAX_SWEEPS", 0)
    ref = _lapack(sampled_modes, nom, rates[:50], pos[:50], ang[:50])
    fast = sampled_modes(nom, rates[:50], pos[:50], ang[:50])
    np.testing.assert_array_equal(fast.eigenvalues, ref.eigenvalues)
    np.testing.assert_array_equal(fast.energy, ref.energy)
    K = grounded_stiffness(nom, rates[:50], pos[:50], ang[:50])
    np.testing.assert_array_equal(batched_modes(K, nom.M).eigenvalues,
                                  _lapack(batched_modes, K, nom.M).eigenvalues)


def test_dispatch(monkeypatch):
    monkeypatch.setattr(batch, "COMPILED", None)
    available = batch.compiled_available()
    assert batch._use_compiled(batch.COMPILED_MIN_SAMPLES, 6) is available
    assert batch._use_compiled(batch.COMPILED_MIN_SAMPLES - 1, 6) is False
    assert batch._use_compiled(10**9, 12) is False  # the kernels are of the 6-dof system only
    monkeypatch.setattr(batch, "COMPILED", True)
    assert batch._use_compiled(1, 6) is available
    monkeypatch.setattr(batch, "COMPILED", False)
    assert batch._use_compiled(10**9, 6) is False


def test_jacobi_sees_convergence_reached_in_its_last_allowed_sweep():
    """A matrix that is diagonal but for one pair needs one rotation: one sweep ends it, and
    ``max_sweeps = 1`` reports it converged (the check once ran only before each sweep, so the
    sample went to LAPACK); an already diagonal matrix converges with no sweep at all."""
    pytest.importorskip("numba")
    from mountopt.robust import _compiled

    a = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0])
    a[1, 4] = a[4, 1] = 0.3
    v = np.empty((6, 6))
    expected = np.linalg.eigvalsh(a)
    for sweeps, start in ((1, a), (0, np.diag(np.diag(a)))):
        work = start.copy()
        assert _compiled._jacobi(work, v, sweeps)
        if sweeps:
            # a single 2×2 rotation: the eigenvalues to a few ulps of LAPACK's
            assert np.allclose(np.sort(np.diag(work)), expected, rtol=4 * np.finfo(float).eps,
                               atol=0.0)
            # A V = V Λ: entries of size ≤ 6, so 1e-14 is a few ulps of the products
            assert np.allclose(start @ v, v * np.diag(work), rtol=0.0, atol=1e-14)
    blocked = a.copy()
    blocked[0, 5] = blocked[5, 0] = 0.2  # two disjoint pairs: still one sweep
    assert _compiled._jacobi(blocked, v, 1)
    coupled = a.copy()
    coupled[1, 2] = coupled[2, 1] = 0.2  # pairs that share row 1: one sweep is not enough
    assert not _compiled._jacobi(coupled, v, 1)
