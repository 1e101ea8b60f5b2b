"""The variants of a design of experiments, from :mod:`scipy.stats.qmc` (docs/studies.md)."""

from __future__ import annotations

import itertools
import warnings

import numpy as np

from .spec import StudySpec

__all__ = ["unit_samples", "variants"]


def _sampler(kind, d: int, seed: int):
    from scipy.stats import qmc

    rng = np.random.default_rng(seed)
    cls = qmc.LatinHypercube if kind == "latin-hypercube" else qmc.Sobol
    extra = {} if kind == "latin-hypercube" else {"scramble": True}
    try:
        return cls(d, rng=rng, **extra)
    except TypeError:  # SciPy < 1.15 names the generator ``seed``
        return cls(d, seed=rng, **extra)


def unit_samples(spec: StudySpec) -> np.ndarray:
    """``(variants, factors)`` points of the design in the unit cube, in the design's order.

    Full factorial: every combination of equally spaced levels (both ends included), the last
    factor varying fastest. Latin hypercube and Sobol: ``count`` points of the seeded sampler
    (a Sobol design keeps its balance best when ``count`` is a power of two; any count is
    accepted).
    """
    d = len(spec.factors)
    if spec.design == "full-factorial":
        axes = [np.linspace(0.0, 1.0, n) for n in spec.levels]
        return np.array(list(itertools.product(*axes)), dtype=float).reshape(-1, d)
    sampler = _sampler(spec.design, d, spec.seed)
    with warnings.catch_warnings():
        # "The balance properties of Sobol' points require n to be a power of 2": documented.
        warnings.simplefilter("ignore", UserWarning)
        return sampler.random(spec.count)


def variants(spec: StudySpec) -> np.ndarray:
    """``(variants, factors)`` values of the factors [SI]."""
    lower = np.array([p.lower for p in spec.factors])
    upper = np.array([p.upper for p in spec.factors])
    return lower + unit_samples(spec) * (upper - lower)
