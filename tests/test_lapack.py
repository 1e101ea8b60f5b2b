"""``mountopt.lapack.eigh`` gives scipy.linalg.eigh's digits exactly, without importing it.

The shortcut exists only to save the import of ``scipy.linalg`` (docs/performance.md); it is
acceptable only if every number is bit for bit the one ``scipy.linalg.eigh`` returns, so these
tests compare with ``np.array_equal`` (no tolerance: the same LAPACK routine on the same
inputs must give the same bits).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from mountopt.io.problem_file import load_problem
from mountopt.lapack import eigh
from mountopt.model.systems import vehicle_matrices

REPO = Path(__file__).resolve().parents[1]


def _pair(n: int, seed: int):
    rng = np.random.default_rng(seed)
    a = rng.standard_normal((n, n)) * 10.0 ** rng.uniform(-3, 6)
    b = rng.standard_normal((n, n))
    return a + a.T, b @ b.T + n * np.eye(n)


@pytest.mark.parametrize("n", [1, 2, 6, 12, 30])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_bit_for_bit_with_scipy_on_random_matrices(n, seed):
    a, b = _pair(n, seed)
    for ours, theirs in (
            (eigh(a, b), scipy.linalg.eigh(a, b)),
            ((eigh(a, b, eigvals_only=True),), (scipy.linalg.eigh(a, b, eigvals_only=True),)),
            (eigh(a), scipy.linalg.eigh(a)),
            ((eigh(a, eigvals_only=True),), (scipy.linalg.eigh(a, eigvals_only=True),))):
        for x, y in zip(ours, theirs, strict=True):
            assert x.dtype == y.dtype and np.array_equal(x, y)


@pytest.mark.parametrize("name", ["paper-3cyl", "paper-4cyl", "paper-6cyl", "demo-4cyl-chassis",
                                  "paper-4cyl-tra"])
def test_bit_for_bit_with_scipy_on_the_shipped_vehicles(name):
    m = vehicle_matrices(load_problem(REPO / "problems" / f"{name}.toml").vehicle)
    systems = ("grounded",) + (("blocked_chassis", "coupled") if m.M_c is not None else ())
    for system in map(m.system, systems):
        w, v = eigh(system.K, system.M)
        w_s, v_s = scipy.linalg.eigh(system.K, system.M)
        assert np.array_equal(w, w_s) and np.array_equal(v, v_s)
        assert np.array_equal(eigh(system.M)[1], scipy.linalg.eigh(system.M)[1])


def test_errors_as_scipy():
    with pytest.raises(ValueError, match="infs or NaNs"):
        eigh(np.array([[np.nan]]))
    with pytest.raises(ValueError, match="square"):
        eigh(np.ones((2, 3)))
    with pytest.raises(ValueError, match="dimensions"):
        eigh(np.eye(2), np.eye(3))
    with pytest.raises(np.linalg.LinAlgError, match="not positive definite"):
        eigh(np.eye(2), -np.eye(2))
    w, v = eigh(np.empty((0, 0)))
    assert w.shape == (0,) and v.shape == (0, 0)


def test_no_scipy_linalg_import_and_the_same_bits_after_it():
    """In a fresh process: the shortcut imports no scipy.linalg; importing scipy.linalg later
    (as ``solve``'s other code may) works and gives the same bits as the shortcut did."""
    code = """
import json, sys
import numpy as np
from mountopt.lapack import eigh
a = np.arange(16.0).reshape(4, 4); a = a + a.T; b = np.diag([1.0, 2.0, 3.0, 4.0])
w, v = eigh(a, b)
before = "scipy.linalg" in sys.modules
import scipy.linalg
w_s, v_s = scipy.linalg.eigh(a, b)
print(json.dumps([before, bool(np.array_equal(w, w_s) and np.array_equal(v, v_s))]))
"""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=120, check=True).stdout.splitlines()[-1]
    assert json.loads(out) == [False, True]


def test_fallback_when_the_extension_cannot_be_loaded_alone(monkeypatch):
    """Another SciPy layout (or a platform that needs SciPy's DLL set-up): the ordinary import
    of scipy.linalg._flapack is used, with the same digits."""
    import mountopt.lapack as lapack

    def refuse():
        raise ImportError("planted: no _flapack here")

    monkeypatch.setattr(lapack, "_load_flapack", refuse)
    monkeypatch.delitem(sys.modules, "scipy.linalg._flapack", raising=False)
    lapack._flapack.cache_clear()
    try:
        a, b = _pair(6, 7)
        w, v = eigh(a, b)
        w_s, v_s = scipy.linalg.eigh(a, b)
        assert np.array_equal(w, w_s) and np.array_equal(v, v_s)
    finally:
        lapack._flapack.cache_clear()


def test_fallback_to_scipy_eigh_when_the_drivers_change(monkeypatch):
    """A future SciPy whose extension lacks the drivers (or renamed their keywords):
    ``scipy.linalg.eigh`` itself answers, with its own digits, and LAPACK errors still raise."""
    import types

    import mountopt.lapack as lapack

    monkeypatch.setattr(lapack, "_flapack", lambda: types.SimpleNamespace())  # no drivers
    a, b = _pair(6, 8)
    for args in ((a, b), (a, None)):
        w, v = eigh(*args)
        w_s, v_s = scipy.linalg.eigh(*args)
        assert np.array_equal(w, w_s) and np.array_equal(v, v_s)
    assert np.array_equal(eigh(a, b, eigvals_only=True), scipy.linalg.eigh(a, b, eigvals_only=True))
    with pytest.raises(np.linalg.LinAlgError):
        eigh(a, -b)  # not positive definite: scipy's LinAlgError, not swallowed
