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

Run from the repository root::

    python benchmarks/bench_loads.py [--repeats 20] [--json FILE]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from machine import describe, summary  # noqa: E402 - benchmarks/machine.py

import mountopt  # noqa: E402
from mountopt.design import design_problem  # noqa: E402
from mountopt.design.kinds import kind_of  # noqa: E402
from mountopt.io.atomic import write_text_atomic  # noqa: E402
from mountopt.loads.cases import PRESETS, generalized_load  # noqa: E402
from mountopt.loads.equilibrium import solve_cases  # noqa: E402
from mountopt.loads.settings import read_load_settings  # noqa: E402
from mountopt.model.systems import vehicle_matrices  # noqa: E402

PROBLEM = REPO / "problems" / "loads-4cyl-tra.toml"


def _best(function, repeats: int) -> float:
    """Smallest process time of ``repeats`` calls [s] (the least disturbed by other jobs)."""
    times = []
    for _ in range(repeats):
        start = time.process_time()
        function()
        times.append(time.process_time() - start)
    return min(times)


def presets(problem, repeats: int) -> dict:
    settings = read_load_settings(problem)
    cases = [settings.case(name) for name in PRESETS]
    vehicle = problem.vehicle
    linear = vehicle.with_mounts([dataclasses.replace(m, characteristic=None)
                                  for m in vehicle.mounts])
    K = vehicle_matrices(linear).K_e
    loads = [generalized_load(vehicle, c) for c in cases]
    found = solve_cases(vehicle, cases)
    assert all(eq.ok for eq in found)
    newton = _best(lambda: solve_cases(vehicle, cases), repeats)
    direct = _best(lambda: [np.linalg.solve(K, F) for F in loads], repeats * 10)
    return {"cases": len(cases), "iterations": [eq.iterations for eq in found],
            "newton_ms": 1e3 * newton, "linear_solves_ms": 1e3 * direct,
            "ratio": newton / direct, "under_10_ms": newton < 0.010}


def _without_loads(design):
    """The same NLP without its load-case constraints (the objective, the largest travel in
    first gear, keeps its one equilibrium block)."""
    kept = tuple(c for c in design.constraints if not kind_of(c).kind.startswith("load_"))
    return dataclasses.replace(design, constraints=kept)


def nlp(problem, repeats: int) -> dict:
    from mountopt.nlp import build_layout_nlp, solve_layout

    design = design_problem(problem)
    plain = _without_loads(design)
    out = {}
    for name, d in (("with_load_cases", design), ("without", plain)):
        one = dataclasses.replace(d, settings=dataclasses.replace(d.settings, starts=1))
        built = build_layout_nlp(one)
        result = solve_layout(one, progress=False, nlp=built)
        iterations = result.starts[0].iterations
        build = _best(lambda one=one: build_layout_nlp(one), repeats)
        solve = _best(lambda one=one, built=built: solve_layout(one, progress=False, nlp=built),
                      repeats)
        out[name] = {"status": result.status, "ipopt": result.starts[0].return_status,
                     "iterations": iterations, "build_seconds": build, "solve_seconds": solve,
                     "seconds": build + solve, "size": list(built.size),
                     "per_iteration_ms": 1e3 * solve / max(iterations, 1),
                     "objective": result.verification.objective,
                     "verified_feasible": bool(result.verification.feasible)}
    out["ratio"] = out["with_load_cases"]["seconds"] / out["without"]["seconds"]
    out["ratio_per_iteration"] = (out["with_load_cases"]["per_iteration_ms"]
                                  / out["without"]["per_iteration_ms"])
    out["within_5x"] = out["ratio"] <= 5.0
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=20)
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args(argv)
    problem = mountopt.load_problem(PROBLEM)
    machine = describe("numpy", "scipy", "casadi")
    first = presets(problem, args.repeats)
    second = nlp(problem, max(3, args.repeats // 5))
    print(f"machine: {summary(machine)}")
    print(f"presets: {first['cases']} Newton solves (iterations {first['iterations']}) "
          f"{first['newton_ms']:.2f} ms process time; 7 linear solves "
          f"{first['linear_solves_ms']:.3f} ms; ratio {first['ratio']:.0f}; "
          f"< 10 ms: {first['under_10_ms']}")
    for name, r in (("with load-case constraints", second["with_load_cases"]),
                    ("without them", second["without"])):
        print(f"NLP {name}: {r['size'][0]} variables, {r['size'][1]} rows; build "
              f"{r['build_seconds']:.3f} s + one IPOPT start {r['solve_seconds']:.3f} s "
              f"({r['ipopt']}, {r['iterations']} it, {r['per_iteration_ms']:.2f} ms/it), "
              f"verified objective {r['objective']:.4f}, feasible {r['verified_feasible']}")
    print(f"ratio with/without: total {second['ratio']:.2f}, per IPOPT iteration "
          f"{second['ratio_per_iteration']:.2f}; within 5x: {second['within_5x']}")
    if args.json:
        write_text_atomic(args.json, json.dumps({"machine": machine, "presets": first,
                                                 "nlp": second}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
