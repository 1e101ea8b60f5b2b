"""Benchmark: one layout problem, IPOPT (exact CasADi derivatives) vs scipy.optimize.

The problem is ``problems/paper-4cyl-tra.toml`` (without its chassis) with the TRA residual
limited to 0.01 instead of 0 (so that every method faces smooth constraints): minimise the
distance from the baseline
layout, 13 variables, every grounded mode in [5, 17] Hz, the TRA mode in [8, 12] Hz, static sag
≤ 5 mm.

* IPOPT: :func:`mountopt.nlp.solve_layout` (build + solve of every start, each verified).
* SLSQP: :func:`scipy.optimize.minimize` with finite-difference gradients (its default), the
  objective and constraints evaluated by the NumPy verifier (eigh and direct solves), from the
  same starts.
* differential_evolution: the same functions as NonlinearConstraints, seeded, with the
  multi-start's first point in its initial population (``x0``), one run per start.

Every result is re-verified; the table gives CPU and wall time (``benchmarks/method.py``: IPOPT
and SLSQP in ``--pairs`` interleaved pairs, BLAS pinned to one thread, min and median, the load
average), the ratio to IPOPT in the same run, and the best verified objective among the
verifier-feasible points. differential_evolution (minutes per run) runs once, with ``--de``.
Run from the repository root::

    python benchmarks/bench_layout.py [--starts 4] [--seed 0] [--pairs 5] [--de] [--json FILE]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import statistics
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.optimize import NonlinearConstraint, differential_evolution, minimize

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from machine import describe, summary  # noqa: E402 - benchmarks/machine.py
from method import format_load, load_average, pin_blas_threads  # noqa: E402

from mountopt.io.atomic import write_text_atomic  # noqa: E402

PACKAGES = ("numpy", "scipy", "casadi")
import mountopt  # noqa: E402
from mountopt.design import TRAResidualLimit, design_problem  # noqa: E402
from mountopt.nlp import build_layout_nlp, solve_layout, start_points  # noqa: E402
from mountopt.verify import objective_scales, verify  # noqa: E402


def benchmark_problem():
    """paper-4cyl-tra with ρ_TRA ≤ 0.01 (a smooth inequality for every method), without its
    chassis: every constraint concerns the grounded powerplant, and the verifier would otherwise
    also run the 12-dof analysis at each scipy evaluation (which would flatter IPOPT)."""
    design = design_problem(mountopt.load_problem(REPO / "problems" / "paper-4cyl-tra.toml"))
    constraints = tuple(TRAResidualLimit(0.01) if isinstance(c, TRAResidualLimit) else c
                        for c in design.constraints)
    space = dataclasses.replace(design.space,
                                base=dataclasses.replace(design.space.base, chassis=None))
    return dataclasses.replace(design, constraints=constraints, space=space)


class VerifierFunctions:
    """Objective and constraint margins of the verifier as functions of z ∈ [0, 1]ⁿ (cached
    per point: SLSQP asks for f and g at the same point)."""

    def __init__(self, design):
        self.design = design
        self.lower, self.width = design.space.lower, design.space.upper - design.space.lower
        self.scales = objective_scales(design)
        self._z = None
        self._check = None
        self.calls = 0

    def x(self, z):
        return self.lower + self.width * np.clip(z, 0.0, 1.0)

    def check(self, z):
        z = np.asarray(z, dtype=float)
        if self._z is None or not np.array_equal(z, self._z):
            self.calls += 1
            self._z, self._check = z.copy(), verify(self.design, self.x(z), self.scales)
        return self._check

    def objective(self, z):
        return self.check(z).objective

    def margins(self, z):
        """Each non-bound check's margin over its bound scale (≥ 0 when satisfied)."""
        out = []
        for c in self.check(z).checks:
            if c.kind == "bounds":
                continue
            finite = [abs(b) for b in (c.lower, c.upper) if np.isfinite(b) and b != 0.0]
            out.append(c.margin / (max(finite) if finite else 1.0))
        return np.array(out)


def _best(design, points, scales):
    checks = [verify(design, x, scales) for x in points]
    feasible = [c for c in checks if c.feasible]
    return (min(c.objective for c in feasible) if feasible else np.nan), len(feasible)


def run_ipopt(design, starts, seed):
    began, cpu = time.perf_counter(), time.process_time()
    nlp = build_layout_nlp(design)
    built = time.perf_counter()
    result = solve_layout(design, starts=starts, seed=seed, progress=False, nlp=nlp)
    seconds, cpu = time.perf_counter() - began, time.process_time() - cpu
    best, feasible = _best(design, [r.x for r in result.starts], objective_scales(design))
    return {"method": "IPOPT (CasADi, exact Hessian)", "seconds": seconds, "cpu_seconds": cpu,
            "build_seconds": built - began, "best_verified_objective": best,
            "feasible_starts": feasible, "evaluations": None}


def run_slsqp(design, starts, seed):
    f = VerifierFunctions(design)
    points = start_points(design, starts, seed)
    began, cpu = time.perf_counter(), time.process_time()
    ends = []
    for _, x0 in points:
        z0 = (x0 - f.lower) / f.width
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = minimize(f.objective, z0, method="SLSQP", bounds=[(0.0, 1.0)] * z0.size,
                           constraints=[{"type": "ineq", "fun": f.margins}],
                           options={"maxiter": 500, "ftol": 1e-10})
        ends.append(f.x(out.x))
    seconds, cpu = time.perf_counter() - began, time.process_time() - cpu
    best, feasible = _best(design, ends, f.scales)
    return {"method": "SLSQP, finite differences", "seconds": seconds,
            "cpu_seconds": cpu, "best_verified_objective": best, "feasible_starts": feasible,
            "evaluations": f.calls}


def run_de(design, starts, seed):
    f = VerifierFunctions(design)
    points = start_points(design, starts, seed)
    began, cpu = time.perf_counter(), time.process_time()
    ends = []
    for i, (_, x0) in enumerate(points):
        z0 = (x0 - f.lower) / f.width
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = differential_evolution(
                f.objective, [(0.0, 1.0)] * z0.size, x0=z0, seed=seed + i, tol=1e-8,
                maxiter=300, polish=False,
                constraints=NonlinearConstraint(f.margins, 0.0, np.inf))
        ends.append(f.x(out.x))
    seconds, cpu = time.perf_counter() - began, time.process_time() - cpu
    best, feasible = _best(design, ends, f.scales)
    return {"method": "differential_evolution", "seconds": seconds,
            "cpu_seconds": cpu, "best_verified_objective": best, "feasible_starts": feasible,
            "evaluations": f.calls}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--starts", type=int, default=4)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--pairs", type=int, default=5,
                        help="interleaved IPOPT/SLSQP pairs (≥ 5)")
    parser.add_argument("--de", action="store_true",
                        help="also run differential_evolution once (≈ 7 min)")
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args(argv)
    pinned = pin_blas_threads(1)
    load_before = load_average()
    design = benchmark_problem()
    run_ipopt(design, args.starts, args.seed)  # warm-up: imports, CasADi's first build
    runs = {"ipopt": [], "slsqp": []}
    for i in range(args.pairs):  # interleaved, the order flipped every other pair
        order = [("ipopt", run_ipopt), ("slsqp", run_slsqp)]
        for key, runner in (order if i % 2 == 0 else order[::-1]):
            runs[key].append(runner(design, args.starts, args.seed))
    rows = [_summarise(runs["ipopt"]), _summarise(runs["slsqp"])]
    if args.de:
        rows.append(_summarise([run_de(design, args.starts, args.seed)]))
    reference = rows[0]
    load_after = load_average()
    machine = describe(*PACKAGES)
    print(f"Machine: {summary(machine)}\n{pinned}; {format_load(load_before, load_after)}")
    print(f"Problem: paper-4cyl-tra (no chassis), TRA residual ≤ 0.01, {design.space.size} variables, "
          f"{args.starts} starts (seed {args.seed}); {args.pairs} interleaved pairs "
          "(differential_evolution: one run)\n")
    print("| method | CPU min [s] | CPU median [s] | wall median [s] | × IPOPT (CPU min) | "
          "× IPOPT (CPU median) | best verified objective | feasible starts | verifier calls |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for row in rows:
        row["ratio_to_ipopt_cpu_min"] = row["cpu_min"] / reference["cpu_min"]
        row["ratio_to_ipopt_cpu_median"] = row["cpu_median"] / reference["cpu_median"]
        print(f"| {row['method']} | {row['cpu_min']:.3f} | {row['cpu_median']:.3f} | "
              f"{row['wall_median']:.3f} | {row['ratio_to_ipopt_cpu_min']:.1f} | "
              f"{row['ratio_to_ipopt_cpu_median']:.1f} | "
              f"{row['best_verified_objective']:.6g} | {row['feasible_starts']}/{args.starts} | "
              f"{row['evaluations'] if row['evaluations'] is not None else '-'} |")
    if args.json:
        machine.update(load_average_before=load_before, load_average_after=load_after,
                       blas=pinned)
        write_text_atomic(args.json, json.dumps({"machine": machine, "rows": rows}, indent=2))
    return 0


def _summarise(runs: list) -> dict:
    """The last run's outcome with the min and median CPU and wall times of all runs."""
    row = dict(runs[-1])
    cpu = [r["cpu_seconds"] for r in runs]
    wall = [r["seconds"] for r in runs]
    row.update(cpu_min=min(cpu), cpu_median=statistics.median(cpu), wall_min=min(wall),
               wall_median=statistics.median(wall), runs=len(runs))
    return row


if __name__ == "__main__":
    sys.exit(main())
