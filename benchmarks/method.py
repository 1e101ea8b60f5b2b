"""The benchmark method shared by every script in benchmarks/ (see docs/performance.md).

The machines this project runs on are small and shared, so a single wall-clock time means
little. Every comparison here is therefore made the same way:

* **paired and interleaved**: the fast path and its baseline run in alternation, ``pairs``
  times (≥ 5), the order flipped every other pair, so that a busy spell of the machine hits
  both alike;
* **CPU time beside wall time**: :func:`time.process_time` (every thread of this process),
  which other processes on the machine inflate far less than the wall clock;
* **BLAS threads pinned** (:func:`pin_blas_threads`, threadpoolctl, one thread by default):
  OpenBLAS spinning threads otherwise burn CPU the work does not need and make CPU times
  depend on the load;
* **min and median** of the pairs, and the ratio ``baseline / fast`` both of the minima and as
  the median of the per-pair ratios;
* the **load average** printed before and after (:func:`load_average`).

Commands (the CLI benchmark) are timed the same way with the CPU time of the child process
(:func:`child_cpu`, from ``resource.getrusage(RUSAGE_CHILDREN)``).
"""

from __future__ import annotations

import math
import os
import resource
import statistics
import subprocess
import time
from dataclasses import dataclass, field

__all__ = ["PAIRS", "Samples", "Pair", "pin_blas_threads", "load_average", "measure",
           "paired", "child_cpu", "format_load"]

PAIRS = 5
"""Default number of interleaved pairs (the method's minimum)."""

_LIMITS = None  # the threadpoolctl context kept alive for the process


def pin_blas_threads(threads: int = 1) -> str:
    """Limit BLAS/OpenMP thread pools to ``threads`` for the rest of the process.

    Returns a one-line description for the printout ("BLAS threads pinned to 1 (openblas)"), or
    says that threadpoolctl is missing (``pip install ".[bench]"``): the timings are then taken
    with the library's default threads.
    """
    global _LIMITS
    try:
        from threadpoolctl import threadpool_info, threadpool_limits
    except ImportError:
        return "BLAS threads NOT pinned (threadpoolctl missing: pip install '.[bench]')"
    _LIMITS = threadpool_limits(limits=threads)
    apis = sorted({f"{i['internal_api']} {i['num_threads']}" for i in threadpool_info()})
    return f"BLAS threads pinned to {threads} ({', '.join(apis) or 'no pool found'})"


def load_average() -> list:
    """The 1, 5 and 15 min load averages, rounded."""
    return [round(x, 2) for x in os.getloadavg()]


def format_load(before: list, after: list) -> str:
    return f"load average before {before}, after {after} (1, 5, 15 min; {os.cpu_count()} CPUs)"


@dataclass
class Samples:
    """CPU and wall times [s] of repeated runs of one thing."""

    cpu: list = field(default_factory=list)
    wall: list = field(default_factory=list)

    def add(self, cpu: float, wall: float) -> None:
        self.cpu.append(cpu)
        self.wall.append(wall)

    @property
    def cpu_min(self) -> float:
        return min(self.cpu)

    @property
    def cpu_median(self) -> float:
        return statistics.median(self.cpu)

    @property
    def wall_min(self) -> float:
        return min(self.wall)

    @property
    def wall_median(self) -> float:
        return statistics.median(self.wall)

    def to_dict(self) -> dict:
        return {"cpu_s": self.cpu, "wall_s": self.wall, "cpu_min_s": self.cpu_min,
                "cpu_median_s": self.cpu_median, "wall_min_s": self.wall_min,
                "wall_median_s": self.wall_median}


@dataclass
class Pair:
    """A fast path and its baseline, timed in interleaved pairs."""

    fast: Samples
    baseline: Samples
    fast_result: object = None
    baseline_result: object = None
    numbers: dict = field(default_factory=dict)  # calls per sample of each

    @property
    def ratio_cpu_min(self) -> float:
        """``min(baseline CPU) / min(fast CPU)``."""
        return self.baseline.cpu_min / self.fast.cpu_min

    @property
    def ratio_cpu_median(self) -> float:
        """Median over the pairs of ``baseline CPU / fast CPU``."""
        return statistics.median(b / f for b, f in zip(self.baseline.cpu, self.fast.cpu))

    @property
    def ratio_wall_median(self) -> float:
        return statistics.median(b / f for b, f in zip(self.baseline.wall, self.fast.wall))

    def to_dict(self) -> dict:
        return {"fast": self.fast.to_dict(), "baseline": self.baseline.to_dict(),
                "ratio_cpu_min": self.ratio_cpu_min, "ratio_cpu_median": self.ratio_cpu_median,
                "ratio_wall_median": self.ratio_wall_median, "calls_per_sample": self.numbers}


def measure(function):
    """Run ``function()`` once: ``(cpu_s, wall_s, result)``."""
    c0, w0 = time.process_time(), time.perf_counter()
    result = function()
    return time.process_time() - c0, time.perf_counter() - w0, result


MIN_SAMPLE_S = 0.02
"""A timed sample lasts at least this long: a call shorter than that is repeated ``number``
times inside the sample and the sample divided by ``number`` (as :mod:`timeit` does), so that
the clock's resolution and the scheduler's time slice do not dominate."""


def _number(function, min_sample: float) -> int:
    cpu, wall, _ = measure(function)  # also the untimed warm-up (imports, caches, JIT)
    return max(1, math.ceil(min_sample / max(min(cpu, wall), 1e-6)))


def _sample(function, number: int):
    c0, w0 = time.process_time(), time.perf_counter()
    for _ in range(number):
        result = function()
    return (time.process_time() - c0) / number, (time.perf_counter() - w0) / number, result


def paired(fast, baseline, pairs: int = PAIRS, min_sample: float = MIN_SAMPLE_S) -> Pair:
    """Time ``fast()`` and ``baseline()`` in ``pairs`` interleaved pairs (order flipped each pair).

    Both callables are run once untimed first (imports, caches, JIT), so that every timed run is
    a warm run; that run also sets how many calls make one sample (:data:`MIN_SAMPLE_S`). Times
    are per call. The results kept are those of the last timed calls.
    """
    if pairs < 1:
        raise ValueError("pairs must be ≥ 1")
    numbers = {"fast": _number(fast, min_sample), "baseline": _number(baseline, min_sample)}
    out = Pair(Samples(), Samples())
    for i in range(pairs):
        order = (("fast", fast), ("baseline", baseline))
        for key, function in (order if i % 2 == 0 else order[::-1]):
            cpu, wall, result = _sample(function, numbers[key])
            getattr(out, key).add(cpu, wall)
            setattr(out, f"{key}_result", result)
    out.numbers = numbers
    return out


def child_cpu(command, env=None, cwd=None) -> tuple:
    """Run a command to completion: ``(cpu_s, wall_s, returncode)``.

    The CPU time is user + system of the child (and its children), from the difference of
    ``resource.getrusage(RUSAGE_CHILDREN)`` around it. Output is discarded.
    """
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    w0 = time.perf_counter()
    done = subprocess.run(command, env=env, cwd=cwd, stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL, check=False)
    wall = time.perf_counter() - w0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return cpu, wall, done.returncode
