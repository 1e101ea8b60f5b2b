"""Benchmark: load cases on rate curves (docs/loads.md), as ratios in one run.

1. Every preset load case of ``problems/loads-4cyl-tra.toml`` (seven Newton solves from rest,
   :func:`mountopt.loads.equilibrium.solve_cases`) against the same seven loads on the linear
   zero-preload model (one ``np.linalg.solve`` each with K(e)): process time, best of repeats.
   The issue asks for all presets in < 10 ms in process.
2. The layout NLP of that problem with its load-case constraints (margins in first gear, reverse
   and a 3 g bump, a rod force, a bump travel: three more equilibrium blocks and their rows)
   against the same NLP without them (same variables, modal band, TRA limit and objective):
   build + IPOPT from the baseline, process time, best of repeats, and per IPOPT iteration.
   The issue asks for ≤ 5×.

Timing follows ``benchmarks/method.py``: interleaved pairs, CPU (process) time beside wall
time, BLAS pinned to one thread, minima and medians. Run from the repository root::

    python benchmarks/bench_loads.py [--pairs 7] [--json FILE]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from machine import describe, summary  # noqa: E402 - benchmarks/machine.py
from method import format_load, load_average, paired, pin_blas_threads  # noqa: E402

import mountopt  # noqa: E402
from mountopt.design import design_problem  # noqa: E402
from mountopt.design.kinds import kind_of  # noqa: E402
from mountopt.io.atomic import write_text_atomic  # noqa: E402
from mountopt.loads.cases import PRESETS, generalized_load  # noqa: E402
from mountopt.loads.equilibrium import solve_cases  # noqa: E402
from mountopt.loads.settings import read_load_settings  # noqa: E402
from mountopt.model.systems import vehicle_matrices  # noqa: E402

PROBLEM = REPO / "problems" / "loads-4cyl-tra.toml"


def presets(problem, pairs: int) -> dict:
    settings = read_load_settings(problem)
    cases = [settings.case(name) for name in PRESETS]
    vehicle = problem.vehicle
    linear = vehicle.with_mounts([dataclasses.replace(m, characteristic=None)
                                  for m in vehicle.mounts])
    K = vehicle_matrices(linear).K_e
    loads = [generalized_load(vehicle, c) for c in cases]
    timing = paired(lambda: solve_cases(vehicle, cases),
                    lambda: [np.linalg.solve(K, F) for F in loads], pairs)
    found = timing.fast_result
    assert all(eq.ok for eq in found)
    newton = timing.fast
    return {"cases": len(cases), "iterations": [eq.iterations for eq in found],
            "newton_cpu_min_ms": 1e3 * newton.cpu_min,
            "newton_cpu_median_ms": 1e3 * newton.cpu_median,
            "newton_wall_median_ms": 1e3 * newton.wall_median,
            "linear_cpu_min_ms": 1e3 * timing.baseline.cpu_min,
            "newton_over_linear": 1.0 / timing.ratio_cpu_min,
            "under_10_ms": newton.cpu_median < 0.010, "timing": timing.to_dict()}


def _without_loads(design):
    """The same NLP without its load-case constraints (the objective, the largest travel in
    first gear, keeps its one equilibrium block)."""
    kept = tuple(c for c in design.constraints if not kind_of(c).kind.startswith("load_"))
    return dataclasses.replace(design, constraints=kept)


def nlp(problem, pairs: int) -> dict:
    from mountopt.nlp import build_layout_nlp, solve_layout

    design = design_problem(problem)
    out, built = {}, {}
    for name, d in (("with_load_cases", design), ("without", _without_loads(design))):
        one = dataclasses.replace(d, settings=dataclasses.replace(d.settings, starts=1))
        built[name] = (one, build_layout_nlp(one))
        result = solve_layout(one, progress=False, nlp=built[name][1])
        out[name] = {"status": result.status, "ipopt": result.starts[0].return_status,
                     "iterations": result.starts[0].iterations, "size": list(built[name][1].size),
                     "objective": result.verification.objective,
                     "verified_feasible": bool(result.verification.feasible)}

    def total(name):
        one = built[name][0]
        return lambda: solve_layout(one, progress=False, nlp=build_layout_nlp(one))

    def solve(name):
        one, nlp_ = built[name]
        return lambda: solve_layout(one, progress=False, nlp=nlp_)

    whole = paired(total("with_load_cases"), total("without"), pairs, min_sample=0.0)
    ipopt = paired(solve("with_load_cases"), solve("without"), pairs, min_sample=0.0)
    for name, key in (("with_load_cases", "fast"), ("without", "baseline")):
        out[name]["total_cpu_min_s"] = getattr(whole, key).cpu_min
        out[name]["solve_cpu_min_s"] = getattr(ipopt, key).cpu_min
        out[name]["per_iteration_ms"] = (1e3 * out[name]["solve_cpu_min_s"]
                                         / max(out[name]["iterations"], 1))
    out["ratio"] = 1.0 / whole.ratio_cpu_min  # with / without, build + one start
    out["ratio_median"] = 1.0 / whole.ratio_cpu_median
    out["ratio_per_iteration"] = (out["with_load_cases"]["per_iteration_ms"]
                                  / out["without"]["per_iteration_ms"])
    out["within_5x"] = out["ratio"] <= 5.0
    out["timing"] = {"total": whole.to_dict(), "solve": ipopt.to_dict()}
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=7)
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args(argv)
    blas = pin_blas_threads()
    before = load_average()
    problem = mountopt.load_problem(PROBLEM)
    machine = describe("numpy", "scipy", "casadi")
    first = presets(problem, args.pairs)
    second = nlp(problem, args.pairs)
    print(f"machine: {summary(machine)}; {blas}")
    print(f"presets: {first['cases']} Newton solves from rest (iterations "
          f"{first['iterations']}): CPU {first['newton_cpu_min_ms']:.2f} ms min, "
          f"{first['newton_cpu_median_ms']:.2f} ms median (wall median "
          f"{first['newton_wall_median_ms']:.2f} ms); {first['newton_over_linear']:.0f}x seven "
          f"linear K(e) solves; < 10 ms: {first['under_10_ms']}")
    for name, r in (("with load-case constraints", second["with_load_cases"]),
                    ("without them", second["without"])):
        print(f"NLP {name}: {r['size'][0]} variables, {r['size'][1]} rows; build + one IPOPT "
              f"start {r['total_cpu_min_s']:.3f} s CPU, IPOPT alone {r['solve_cpu_min_s']:.3f} s "
              f"({r['ipopt']}, {r['iterations']} it, {r['per_iteration_ms']:.2f} ms/it); "
              f"verified objective {r['objective']:.4f}, feasible {r['verified_feasible']}")
    print(f"ratio with/without (build + start): {second['ratio']:.2f} min, "
          f"{second['ratio_median']:.2f} median of pairs; per IPOPT iteration "
          f"{second['ratio_per_iteration']:.2f}; within 5x: {second['within_5x']}")
    print(format_load(before, load_average()))
    if args.json:
        write_text_atomic(args.json, json.dumps({"machine": machine, "blas": blas,
                                                 "presets": first, "nlp": second},
                                                indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
