"""Benchmark: the convex stiffness stage, cold solve vs parametric re-solve, 3 to 12 mounts.

For each number of mounts n, a synthetic layout (a 150 kg powerplant with products of inertia,
n mounts on an ellipse around it, seeded random orientations, every k_u, k_v, k_w free in
[20, 400] N/mm) with the SDP's typical constraints: every grounded mode in [4, 25] Hz (two 6×6
LMIs), the TRA residual ρ ≤ 0.1 (a second-order cone), the static sag under the weight ≤ 4 mm
(a 7×7 LMI); objective: distance from the baseline.

* **cold**: a new :class:`~mountopt.convex.StiffnessStage` and its first solve: cvxpy model
  construction, canonicalisation, Clarabel, the verifier (cvxpy itself is imported beforehand);
* **re-solve**: the same stage at another geometry (every mount moved by up to 10 mm): new
  parameter values only, cvxpy's cached affine map instead of canonicalisation;
* **new targets**: the same stage retargeted (:meth:`~mountopt.convex.StiffnessStage.retarget`)
  to other frequency, TRA and sag limits, then solved: again parameters only;
* **compile**: the time in ``get_problem_data`` of each (canonicalisation vs parameter refill);
* **Clarabel**, **verifier**: the time in the solver itself and in the NumPy verifier (part of
  every solve: nothing is reported before it).

Times are CPU times (``benchmarks/method.py``), min and median of ``--repeats`` runs, taken
round-robin over the sizes (the machine is shared: the minimum is the run least disturbed by
other processes, as ``timeit`` reports);
ratios are to the 3-mount cold solve (scaling) or to
the cold solve of the same n (re-solve), all in this run. The 4-cylinder row compares with IPOPT
(:func:`mountopt.nlp.solve_layout`, one start) on the same fixed-geometry problem as
``tests/test_convex_paper.py``. Run from the repository root::

    python benchmarks/bench_convex.py [--repeats 5] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import sys
import statistics
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from machine import describe, summary  # noqa: E402 - benchmarks/machine.py
from method import format_load, load_average, measure, pin_blas_threads  # noqa: E402

sys.path.insert(0, str(REPO / "tests"))  # the shared case of tests/test_convex_paper.py
from convex_layouts import paper_4cyl_fixed_geometry  # noqa: E402

from mountopt.io.atomic import write_text_atomic  # noqa: E402

PACKAGES = ("numpy", "cvxpy", "clarabel")
from mountopt.convex import StiffnessStage  # noqa: E402
from mountopt.design import design_problem  # noqa: E402
from mountopt.io.problem_file import parse_problem  # noqa: E402

INF = float("inf")
CONSTRAINTS = [
    {"kind": "frequency_band", "min_hz": 4.0, "max_hz": 25.0},
    {"kind": "tra_residual", "max": 0.1},
    {"kind": "static_deflection", "load": "weight", "max_mm": [INF, INF, 4.0]},
]
RETARGETED = [  # the same structure, other targets
    {"kind": "frequency_band", "min_hz": 4.5, "max_hz": 22.0},
    {"kind": "tra_residual", "max": 0.12},
    {"kind": "static_deflection", "load": "weight", "max_mm": [INF, INF, 3.5]},
]


def ring_problem(n: int, seed: int = 0, constraints=CONSTRAINTS):
    """n mounts on an ellipse (semi-axes 0.45 × 0.35 m) around G, seeded orientations."""
    rng = np.random.default_rng(seed + n)
    mounts = []
    for i in range(n):
        angle = 2 * np.pi * i / n
        position = [450 * np.cos(angle), 350 * np.sin(angle), 80 * np.cos(3 * angle)]
        mounts.append({"name": f"m{i + 1}", "position_mm": position,
                       "euler_deg": rng.uniform(-30, 30, 3).tolist(),
                       "stiffness_N_per_mm": rng.uniform(80, 250, 3).tolist()})
    data = {
        "meta": {"name": f"ring-{n}"},
        "powerplant": {"mass_kg": 150.0, "cg_mm": [0.0, 0.0, 0.0],
                       "inertia_kg_m2": {"xx": 9.0, "yy": 6.0, "zz": 8.5, "xy": -1.2,
                                         "xz": 0.1, "yz": 1.0}},
        "mounts": mounts,
        "optimize": {
            "variables": [{"mount": m["name"], "position_mm": {"delta": [10, 10, 10]},
                           "stiffness_N_per_mm": {"lower": [20, 20, 20],
                                                  "upper": [400, 400, 400]}} for m in mounts],
            "constraints": constraints,
            "objectives": [{"kind": "baseline_distance"}],
        },
    }
    return design_problem(parse_problem(data, f"<ring-{n}>"))


def moved(problem, seed: int):
    """The baseline design with every position moved by up to 10 mm (seeded)."""
    x = problem.space.baseline.copy()
    rng = np.random.default_rng(seed)
    for j, v in enumerate(problem.space.variables):
        if v.field.endswith(".position"):
            x[j] += rng.uniform(-0.01, 0.01)
    return x


def measure_once(problem, seed: int, retargeted=None) -> dict:
    """One cold solve, one re-solve at a moved geometry and (given ``retargeted``) one with
    new targets [s] (the stage's own timings for the parts)."""
    def cold_solve():
        stage = StiffnessStage(problem)
        return stage, stage.solve(problem.space.baseline)

    cold, cold_wall, (stage, first) = measure(cold_solve)
    x = moved(problem, seed=seed)
    warm, warm_wall, again = measure(lambda: stage.solve(x))
    assert again.reused_model
    times, statuses = {}, {first.status, again.status}
    if retargeted is not None:
        def new_targets():
            stage.retarget(retargeted)
            return stage.solve(retargeted.space.baseline)

        times["retarget_s"], times["retarget_wall_s"], target = measure(new_targets)
        assert target.reused_model
        statuses.add(target.status)
    return {**times, "cold_s": cold, "cold_wall_s": cold_wall, "resolve_wall_s": warm_wall,
            "cold_compile_s": first.timings["compile"],
            "cold_clarabel_s": first.timings["solve"], "resolve_s": warm,
            "resolve_compile_s": again.timings["compile"],
            "resolve_clarabel_s": again.timings["solve"],
            "resolve_verify_s": again.timings["verify"],
            "statuses": statuses}


def best(runs: list) -> dict:
    """The minimum of every time over the runs (and ``<key>_median``), every status seen."""
    keys = [key for key in runs[0] if key != "statuses"]
    out = {key: min(run[key] for run in runs) for key in keys}
    out.update({f"{key}_median": statistics.median(run[key] for run in runs) for key in keys})
    out["statuses"] = sorted(set().union(*(run["statuses"] for run in runs)))
    return out


def paper_row(repeats: int) -> dict:
    """The 4-cylinder fixed-geometry problem of tests/test_convex_paper.py: SDP vs IPOPT."""
    from mountopt.nlp import solve_layout

    problem = paper_4cyl_fixed_geometry(REPO / "problems" / "paper-4cyl.toml")
    runs, ipopt = [], []
    for r in range(repeats):  # interleaved, so that a busy spell of the machine hits both
        runs.append(measure_once(problem, r))
        cpu, wall, layout = measure(lambda: solve_layout(problem, progress=False))
        ipopt.append(cpu)
    row = best(runs)
    sdp = StiffnessStage(problem).solve(problem.space.baseline)
    row.update(ipopt_s=min(ipopt), ipopt_median_s=statistics.median(ipopt),
               ipopt_status=layout.status,
               sdp_objective=sdp.objective, ipopt_objective=layout.objective)
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--mounts", type=int, nargs="+", default=[3, 4, 6, 8, 10, 12])
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args(argv)
    pinned = pin_blas_threads(1)
    load_before = load_average()
    import cvxpy  # noqa: F401 - imported before any timing

    StiffnessStage(ring_problem(3)).solve(ring_problem(3).space.baseline)  # warm caches
    problems = {n: ring_problem(n) for n in args.mounts}
    retargeted = {n: ring_problem(n, constraints=RETARGETED) for n in args.mounts}
    runs = {n: [] for n in args.mounts}
    for r in range(args.repeats):  # round-robin over n: a busy spell hits every size alike
        for n in args.mounts:
            runs[n].append(measure_once(problems[n], r, retargeted[n]))
    rows = {n: best(runs[n]) for n in args.mounts}
    base = rows[args.mounts[0]]["cold_s"]
    print(f"machine: {summary(describe(*PACKAGES))}\n{pinned}; CPU time (process_time), "
          f"min of {args.repeats} runs (medians in the JSON); compile, Clarabel and verifier "
          "are the stage's own wall-clock timings\n")
    print("| mounts | variables | cold CPU [ms] | cold / cold(3) | compile cold wall [ms] | "
          "re-solve CPU [ms] | re-solve / cold | new targets CPU [ms] | new targets / cold | "
          "compile re-solve wall [ms] | compile re-solve / compile cold | Clarabel wall [ms] | "
          "verifier wall [ms] | status |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|")
    for n, r in rows.items():
        print(f"| {n} | {3 * n} | {1e3 * r['cold_s']:.1f} | {r['cold_s'] / base:.2f} | "
              f"{1e3 * r['cold_compile_s']:.1f} | {1e3 * r['resolve_s']:.1f} | "
              f"{r['resolve_s'] / r['cold_s']:.3f} | {1e3 * r['retarget_s']:.1f} | "
              f"{r['retarget_s'] / r['cold_s']:.3f} | {1e3 * r['resolve_compile_s']:.2f} | "
              f"{r['resolve_compile_s'] / r['cold_compile_s']:.3f} | "
              f"{1e3 * r['resolve_clarabel_s']:.1f} | {1e3 * r['resolve_verify_s']:.1f} | "
              f"{', '.join(r['statuses'])} |")
    paper = paper_row(args.repeats)
    print("\n| paper 4-cyl (7 stiffnesses) | cold CPU [ms] | re-solve CPU [ms] | IPOPT CPU [ms] | "
          "re-solve / IPOPT | cold / IPOPT | objective SDP | objective IPOPT |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    print(f"| fixed geometry | {1e3 * paper['cold_s']:.1f} | {1e3 * paper['resolve_s']:.1f} | "
          f"{1e3 * paper['ipopt_s']:.1f} | {paper['resolve_s'] / paper['ipopt_s']:.2f} | "
          f"{paper['cold_s'] / paper['ipopt_s']:.2f} | {paper['sdp_objective']:.10g} | "
          f"{paper['ipopt_objective']:.10g} |")
    load_after = load_average()
    print("\ncold CPU median [ms]: " + ", ".join(f"{n} mounts {1e3 * r['cold_s_median']:.1f}"
                                              for n, r in rows.items())
          + f"; IPOPT median {1e3 * paper['ipopt_median_s']:.1f}")
    print(format_load(load_before, load_after))
    if args.json:
        machine = describe(*PACKAGES)
        machine.update(load_average_before=load_before, load_average_after=load_after,
                       blas=pinned)
        document = {"machine": machine, "rings": rows, "paper": paper}
        write_text_atomic(args.json, json.dumps(document, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
