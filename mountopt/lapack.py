"""Symmetric eigenproblems by the LAPACK routines of :func:`scipy.linalg.eigh`, without its import.

``import scipy.linalg`` costs about 0.3 s of CPU (its ``__init__`` pulls in NumPy's ``testing``,
``f2py``, ``ma``, ``polynomial`` and ``random`` packages through ``array_api_compat``), more than
``mountopt analyze`` computes. What mountopt needs of it is two LAPACK drivers, which SciPy
compiles into one extension module, ``scipy/linalg/_flapack``; this module loads that extension
directly (10 ms) and calls the same driver with the same arguments as ``scipy.linalg.eigh``:

* :func:`eigh` ``(K, M)``, the generalised problem ``K φ = λ M φ``: ``dsygvd`` (``eigh``'s
  driver ``"gvd"``, its default when every eigenpair is asked for), ``itype = 1``, lower
  triangle, the wrapper's default work sizes (``eigh`` passes none for ``gvd``);
* :func:`eigh` ``(A)``, the standard problem: ``dsyevr`` (``eigh``'s default ``"evr"``), lower
  triangle, work sizes from the ``dsyevr_lwork`` query truncated to integers as SciPy's
  ``_compute_lwork`` does.

Same routine, same inputs, same library: the digits are SciPy's (``tests/test_lapack.py``
checks them bit for bit). If the extension cannot be loaded this way (another SciPy layout, a
platform that needs SciPy's own DLL set-up), the module falls back to importing it through
``scipy.linalg``, with the same result and the old cost; if the extension no longer has these
drivers or their keywords (a future SciPy), every call goes to ``scipy.linalg.eigh`` itself.
A leaf: it imports nothing of mountopt.
"""

from __future__ import annotations

import functools
import importlib.machinery
import importlib.util
import os
import sys

import numpy as np

__all__ = ["eigh"]

_FLAPACK = "scipy.linalg._flapack"


def _load_flapack():
    """SciPy's ``_flapack`` extension, loaded without running ``scipy/linalg/__init__.py``.

    Not registered in :data:`sys.modules`: a later ``import scipy.linalg`` loads its own copy
    the usual way (CPython shares the extension's initialised state between both).
    """
    spec = importlib.util.find_spec("scipy")  # a top-level spec: scipy itself is not imported
    if spec is None or spec.origin is None:
        raise ImportError("scipy is not installed")
    folder = os.path.join(os.path.dirname(spec.origin), "linalg")
    for suffix in importlib.machinery.EXTENSION_SUFFIXES:
        path = os.path.join(folder, "_flapack" + suffix)
        if os.path.isfile(path):
            loader = importlib.machinery.ExtensionFileLoader(_FLAPACK, path)
            module = importlib.util.module_from_spec(
                importlib.util.spec_from_file_location(_FLAPACK, path, loader=loader))
            loader.exec_module(module)
            return module
    raise ImportError(f"no _flapack extension in {folder}")


@functools.cache
def _flapack():
    if _FLAPACK in sys.modules:  # scipy.linalg already imported: use its copy
        return sys.modules[_FLAPACK]
    try:
        return _load_flapack()
    except Exception:  # noqa: BLE001 - any failure of the shortcut: the ordinary import
        from scipy.linalg import _flapack

        return _flapack


def _square(a, name: str) -> np.ndarray:
    # As scipy.linalg.eigh (check_finite=True): finite, square, float64 (the 'd' routines).
    a = np.asarray_chkfinite(a)
    if a.ndim != 2 or a.shape[0] != a.shape[1]:
        raise ValueError(f"expected a square matrix {name}, got shape {a.shape}")
    if np.iscomplexobj(a):
        raise TypeError(f"{name} must be real (mountopt's symmetric problems are)")
    return a.astype(np.float64, copy=False)


def eigh(a, b=None, *, eigvals_only: bool = False):
    """Eigenvalues (ascending) and eigenvectors of a real symmetric ``a``, or of ``(a, b)``.

    The same call and the same digits as ``scipy.linalg.eigh(a, b, eigvals_only=...)`` with
    its defaults (lower triangle, ``type=1``, every eigenpair).

    Parameters
    ----------
    a : (n, n) array_like
        Real symmetric matrix (its lower triangle is read).
    b : (n, n) array_like, optional
        Real symmetric positive-definite matrix of the generalised problem ``a φ = λ b φ``.
    eigvals_only : bool
        Only the eigenvalues.

    Returns
    -------
    w : (n,) ndarray
        The eigenvalues, ascending.
    v : (n, n) ndarray
        The eigenvectors, one per column (``vᵀ b v = I`` for the generalised problem); not
        returned with ``eigvals_only``.

    Raises
    ------
    numpy.linalg.LinAlgError
        LAPACK did not converge, or ``b`` is not positive definite.
    """
    a1 = _square(a, "a")
    n = a1.shape[0]
    if n == 0:
        empty = np.empty(0, dtype=np.float64)
        return empty if eigvals_only else (empty, np.empty((0, 0), dtype=np.float64))
    try:
        w, v, info, routine = _drivers(_flapack(), a1, b, eigvals_only)
    except (AttributeError, TypeError):  # the extension's drivers moved or changed keywords
        import scipy.linalg

        return scipy.linalg.eigh(a, b, eigvals_only=eigvals_only)
    if info != 0:
        if b is not None and info > n:
            raise np.linalg.LinAlgError(f"The leading minor of order {info - n} of B is not "
                                        "positive definite (LAPACK dsygvd)")
        raise np.linalg.LinAlgError(f"LAPACK {routine} failed (info = {info})")
    return w if eigvals_only else (w, v)


def _drivers(lapack, a1: np.ndarray, b, eigvals_only: bool):
    """``(w, v, info, routine)`` of ``dsyevr`` (``b`` None) or ``dsygvd``, called as
    ``scipy.linalg.eigh`` calls them."""
    n = a1.shape[0]
    if b is None:
        work, iwork, info = lapack.dsyevr_lwork(n=n, lower=True)
        if info != 0:
            raise ValueError(f"Internal work array size computation failed: {info}")
        w, v, _m, _isuppz, info = lapack.dsyevr(
            a=a1, overwrite_a=False, lower=True, compute_v=0 if eigvals_only else 1,
            lwork=int(work.real), liwork=int(iwork.real))
        routine = "dsyevr"
    else:
        b1 = _square(b, "b")
        if b1.shape != a1.shape:
            raise ValueError(f"wrong b dimensions {b1.shape}, should be {a1.shape}")
        w, v, info = lapack.dsygvd(a=a1, b=b1, overwrite_a=False, uplo="L",
                                   jobz="N" if eigvals_only else "V")
        routine = "dsygvd"
    return w, v, info, routine
