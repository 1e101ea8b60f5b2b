"""Monte Carlo over the tolerance box: batched grounded modes and KED, reliability of the
``[optimize]`` constraints with a Wilson interval (docs/robust.md)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.run import analyze
from ..executor import run_tasks
from ..verify.context import NumericContext
from ..verify.verifier import constraint_checks
from .batch import nominal, sampled_modes, whitening
from .certificate import perturbed_vehicle, unpack

__all__ = ["draw", "wilson_interval", "GroundedSpread", "grounded_spread", "Reliability",
           "reliability", "reliability_tasks", "reliability_chunk", "RELIABILITY_CHUNK"]

RATE_FLOOR = -0.99
"""Lowest rate factor a normal draw is clipped to (a rate stays > 0; docs/robust.md)."""


def draw(tolerances, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` points of the box's parameters (flat, :meth:`Tolerances.lower` order).

    ``uniform``: uniform over the box. ``normal``: independent normals centred on the middle of
    each interval, σ = ``sigma_fraction`` × half-width, rates clipped at :data:`RATE_FLOOR`.
    """
    lo, hi = tolerances.lower(), tolerances.upper()
    if tolerances.distribution == "uniform":
        u = lo + (hi - lo) * rng.random((n, lo.size))
    else:
        mid, half = (lo + hi) / 2.0, (hi - lo) / 2.0
        u = mid + tolerances.sigma_fraction * half * rng.standard_normal((n, lo.size))
        rates = u.reshape(n, -1, 9)[:, :, 0:3]
        np.maximum(rates, RATE_FLOOR, out=rates)
    return u


def wilson_interval(successes: int, n: int, z: float = 1.959963984540054) -> tuple:
    """Wilson's score interval of a binomial proportion (95 % for the default ``z``)."""
    if n <= 0:
        return (0.0, 1.0)
    p = successes / n
    denom = 1.0 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z * math.sqrt(p * (1.0 - p) / n + z * z / (4 * n * n)) / denom
    lo = 0.0 if successes == 0 else max(0.0, centre - half)  # exact ends: no round-off
    hi = 1.0 if successes == n else min(1.0, centre + half)
    return (lo, hi)


@dataclass(frozen=True)
class GroundedSpread:
    """Sampled spread of the grounded frequencies and KED purities (``samples`` points).

    Attributes
    ----------
    frequencies_hz : (S, 6) array [Hz]
    dominant_percent : (S, 6) array [%]
        KED purity (largest dof share) of each sorted mode.
    """

    frequencies_hz: np.ndarray
    dominant_percent: np.ndarray

    def summary(self) -> dict:
        f, d = self.frequencies_hz, self.dominant_percent
        return {"samples": int(f.shape[0]),
                "frequency_min_hz": f.min(0).tolist(), "frequency_max_hz": f.max(0).tolist(),
                "frequency_p05_hz": np.percentile(f, 5, axis=0).tolist(),
                "frequency_p95_hz": np.percentile(f, 95, axis=0).tolist(),
                "ked_worst_percent": d.min(0).tolist(),
                "ked_p05_percent": np.percentile(d, 5, axis=0).tolist()}


def grounded_spread(vehicle, tolerances, samples: int, seed: int = 1) -> GroundedSpread:
    """Grounded frequencies and KED purity of ``samples`` draws, batched
    (:func:`mountopt.robust.batch.sampled_modes`: compiled with ``mountopt[fast]``)."""
    nom = nominal(vehicle)
    u = draw(tolerances, samples, np.random.default_rng(seed))
    rates, pos, ang = unpack(u, len(vehicle.mounts))
    modes = sampled_modes(nom, rates, pos, ang, whitening(nom.M))
    return GroundedSpread(modes.frequencies_hz, 100.0 * modes.dominant_share)


@dataclass(frozen=True)
class Reliability:
    """Probability that every ``[optimize]`` constraint holds under the scatter.

    Attributes
    ----------
    samples, successes : int
    interval : (float, float)
        Wilson 95 % interval of the probability.
    failures_by_constraint : dict
        Constraint title → number of samples at which one of its rows failed.
    """

    samples: int
    successes: int
    interval: tuple
    failures_by_constraint: dict

    @property
    def probability(self) -> float:
        return self.successes / self.samples

    def to_dict(self) -> dict:
        return {"samples": self.samples, "successes": self.successes,
                "probability": self.probability, "interval_95": list(self.interval),
                "interval_method": "Wilson score",
                "failures_by_constraint": dict(self.failures_by_constraint)}


RELIABILITY_CHUNK = 250
"""Samples per reliability task: the draws of task *t* come from the *t*-th child of
``SeedSequence(seed)``, so the result depends on the seed and the number of samples only, not
on how (or where) the tasks run."""


def reliability_tasks(design, x, tolerances, samples: int, seed: int) -> list:
    """The reliability Monte Carlo as independent tasks of at most :data:`RELIABILITY_CHUNK`
    samples, each carrying its design, point, box, count and seed (plain data)."""
    counts = [min(RELIABILITY_CHUNK, samples - start)
              for start in range(0, samples, RELIABILITY_CHUNK)]
    seeds = np.random.SeedSequence(seed).spawn(len(counts))
    return [(design, np.asarray(x, dtype=float), tolerances, count, child)
            for count, child in zip(counts, seeds)]


def reliability_chunk(task) -> tuple:
    """One task of :func:`reliability_tasks`: ``(successes, failures by constraint title)``.

    Each sample's vehicle (``design.space.vehicle(x)`` perturbed) is analysed and every
    constraint's rows are checked by the verifier's own rows and tolerance.
    """
    design, x, tolerances, count, seed = task
    base = design.space.vehicle(x)
    u = draw(tolerances, count, np.random.default_rng(seed))
    rates, pos, ang = unpack(u, len(base.mounts))
    ok, failures = 0, {}
    for s in range(count):
        vehicle = perturbed_vehicle(base, rates[s], pos[s], ang[s])
        checks = constraint_checks(design, NumericContext(design, x, vehicle, analyze(vehicle)))
        failed = {c.constraint for c in checks if not c.satisfied}
        ok += not failed
        for title in failed:
            failures[title] = failures.get(title, 0) + 1
    return ok, failures


def reliability(design, x, tolerances, samples: int | None = None,
                seed: int | None = None, *, executor=None) -> Reliability:
    """Monte Carlo reliability of design ``x`` of a :class:`~mountopt.design.spec.DesignProblem`.

    The samples are split into tasks (:func:`reliability_tasks`, seeds per task) run by the
    studies executor (:func:`mountopt.executor.run_tasks`, docs/studies.md); their counts are
    summed in task order, so the result is the same on every executor.

    Parameters
    ----------
    design : DesignProblem
    x : (n,) array
        The design point (``design.space``).
    tolerances : Tolerances
    samples, seed : int, optional
        Default ``tolerances.samples`` and ``tolerances.seed``.
    executor : ExecutorSettings, optional
        Where the tasks run (default ``auto``).
    """
    samples = tolerances.samples if samples is None else samples
    seed = tolerances.seed if seed is None else seed
    tasks = reliability_tasks(design, x, tolerances, samples, seed)
    names = [f"reliability samples {RELIABILITY_CHUNK * t + 1}-{RELIABILITY_CHUNK * t + task[3]}"
             for t, task in enumerate(tasks)]
    ok, failures = 0, {}
    for task_ok, task_failures in run_tasks(reliability_chunk, tasks, settings=executor,
                                            names=names):
        ok += task_ok
        for title, count in task_failures.items():
            failures[title] = failures.get(title, 0) + count
    return Reliability(samples, ok, wilson_interval(ok, samples), failures)
