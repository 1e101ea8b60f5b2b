"""Benchmark: the ε-constraint Pareto sweep (IPOPT, verified) against pymoo's NSGA-II.

The problem is ``problems/pareto-4cyl.toml``: chassis response at idle against TRA-eTRA
misalignment against full-load travel, 12 design variables, 20 verifier rows (every grounded
mode in 5-17 Hz, sag, the force at idle, the variable bounds).

* ε-constraint: :func:`mountopt.pareto.pareto_front` with the file's settings (3 payoff rows,
  the adaptive placement of at most 10 ε-problems, 60 designs predicted along the tangent of
  each ε-optimum) or those the options give, every point verified.
* NSGA-II (pymoo, ``pip install ".[bench]"``): the same 12 variables (scaled to [0, 1]), the
  three terms as objectives and every verifier row as a constraint ``g = −margin / scale ≤ 0``,
  every evaluation one call of the NumPy verifier; seeded. Its front is the non-dominated set
  of the feasible points of its final population, and — kinder to it — of every feasible point
  it ever evaluated (an archive).

**Model evaluations.** An NSGA-II evaluation is one verifier call (every term and every row).
An ε-constraint evaluation is each call IPOPT makes through CasADi — objective, constraints,
objective gradient, constraint Jacobian and Lagrangian Hessian, each counted as one (CasADi's
``n_call_*`` statistics) — plus every verifier call: a conservative count for the sweep, since
one verifier call evaluates more than any single one of those.

**Hypervolume.** Both fronts in the same normalised space, ``(f − ideal) / (nadir − ideal)``
with the sweep's payoff ideal and nadir, against the reference point 1.1 in each term (points
beyond it add nothing), by mountopt's exact hypervolume and, as a check, pymoo's. NSGA-II's
hypervolume is also recorded every ``--every`` generations, with the evaluations it had spent.

``--method``, ``--points``, ``--interpolate``, ``--predict`` and ``--starts`` override the
file's ``[optimize.pareto] method``, ``points``, ``interpolate`` and ``predict`` and the payoff
rows' ``[optimize] starts``; ``--no-nsga`` runs the sweep only
(NSGA-II's run does not depend on them). The sweep's IPOPT iterations are printed beside its
evaluations (an extra column; the counting rule above is unchanged).

Run from the repository root::

    python benchmarks/bench_pareto.py [--population 100] [--generations 100] [--seed 0]
        [--every 10] [--method grid|adaptive] [--points N] [--interpolate M] [--predict M]
        [--starts N] [--no-nsga]
        [--json FILE]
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
from method import format_load, load_average, pin_blas_threads  # noqa: E402

import mountopt  # noqa: E402
from mountopt.design import design_problem  # noqa: E402
from mountopt.design.pareto import checked_overrides, pareto_settings  # noqa: E402
from mountopt.executor import ExecutorSettings  # noqa: E402
from mountopt.io.atomic import write_text_atomic  # noqa: E402
from mountopt.pareto import hypervolume, non_dominated, pareto_front  # noqa: E402
from mountopt.verify import objective_scales, verify  # noqa: E402

PACKAGES = ("numpy", "scipy", "casadi", "pymoo")
PROBLEM = REPO / "problems" / "pareto-4cyl.toml"
REFERENCE = 1.1  # the normalised reference point, as mountopt.pareto (REFERENCE_MARGIN = 0.1)


class VerifierModel:
    """The design problem as NSGA-II sees it: objectives and constraint rows, by the verifier."""

    def __init__(self, design, keys):
        self.design, self.keys = design, keys
        self.scales = objective_scales(design)
        self.lower, self.width = design.space.lower, design.space.upper - design.space.lower
        self.calls = 0
        self.feasible = 0  # feasible evaluations
        self.archive = np.zeros((0, len(keys)))  # their non-dominated terms, kept as they come

    def __call__(self, z):
        self.calls += 1
        x = self.lower + self.width * np.clip(z, 0.0, 1.0)
        try:
            check = verify(self.design, x, self.scales)
        except (np.linalg.LinAlgError, ValueError):  # a singular layout: worst of all
            return np.full(len(self.keys), 1e3), np.full(self.rows, 1e3)
        f = np.array([check.terms[k] for k in self.keys], dtype=float)
        rows = [c for c in check.checks if c.kind != "bounds"]
        g = np.array([1e3 if np.isnan(c.margin) else -c.margin / (c.scale or 1.0) for c in rows])
        if check.feasible:
            self.feasible += 1
            self._archive(f)
        return f, g

    def _archive(self, f):
        """Keep the archive non-dominated (its hypervolume is that of every feasible point)."""
        a = self.archive
        if len(a) and np.any(np.all(a <= f, axis=1)):
            return  # dominated by (or equal to) an archived point
        keep = ~(np.all(f <= a, axis=1) & np.any(f < a, axis=1))
        self.archive = np.vstack([a[keep], f])

    @property
    def rows(self) -> int:
        check = verify(self.design, self.design.space.baseline, self.scales)
        return sum(c.kind != "bounds" for c in check.checks)


def run_nsga2(design, keys, normalise, population, generations, seed, every):
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.callback import Callback
    from pymoo.core.problem import ElementwiseProblem
    from pymoo.optimize import minimize

    model = VerifierModel(design, keys)
    n_rows = model.rows

    class Problem(ElementwiseProblem):
        def __init__(self):
            super().__init__(n_var=design.space.size, n_obj=len(keys), n_ieq_constr=n_rows,
                             xl=0.0, xu=1.0)

        def _evaluate(self, z, out, *args, **kwargs):
            out["F"], out["G"] = model(z)

    history = []

    class Record(Callback):
        def notify(self, algorithm):
            if algorithm.n_gen % every == 0 or algorithm.n_gen == generations:
                history.append({"generation": int(algorithm.n_gen), "evaluations": model.calls,
                                "hypervolume_archive": _hv(model.archive, normalise)})

    began, cpu = time.perf_counter(), time.process_time()
    result = minimize(Problem(), NSGA2(pop_size=population), ("n_gen", generations), seed=seed,
                      callback=Record(), verbose=False)
    seconds, cpu_s = time.perf_counter() - began, time.process_time() - cpu
    final = np.zeros((0, len(keys))) if result.F is None else np.atleast_2d(result.F)
    feasible_final = final if result.CV is None else final[np.ravel(result.CV) <= 0.0]
    return {"evaluations": model.calls, "seconds": seconds, "cpu_seconds": cpu_s,
            "final_front_points": int(non_dominated(feasible_final).sum()),
            "hypervolume_final": _hv(feasible_final, normalise),
            "hypervolume_final_pymoo": _hv_pymoo(feasible_final, normalise),
            "feasible_evaluations": model.feasible,
            "archive_points": len(model.archive),
            "hypervolume_archive": _hv(model.archive, normalise),
            "hypervolume_archive_pymoo": _hv_pymoo(model.archive, normalise),
            "history": history}


def _hv(values, normalise) -> float:
    values = np.asarray(values, dtype=float).reshape(-1, 3)
    return hypervolume(normalise(values), np.full(values.shape[1], REFERENCE)) if len(values) \
        else 0.0


def _hv_pymoo(values, normalise) -> float:
    from pymoo.indicators.hv import HV

    values = np.asarray(values, dtype=float).reshape(-1, 3)
    if not len(values):
        return 0.0
    return float(HV(ref_point=np.full(values.shape[1], REFERENCE))(normalise(values)))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--population", type=int, default=100)
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--every", type=int, default=10, help="record NSGA-II's hypervolume "
                                                              "every N generations")
    parser.add_argument("--method", choices=("grid", "adaptive"),
                        help="the sweep's ε placement (default: the file's)")
    parser.add_argument("--points", type=int, help="the sweep's points (default: the file's)")
    parser.add_argument("--interpolate", type=int, help="the sweep's interpolate (default: "
                                                        "the file's)")
    parser.add_argument("--predict", type=int, help="the sweep's predict (default: the "
                                                    "file's)")
    parser.add_argument("--starts", type=int, help="[optimize] starts of the sweep's payoff "
                                                   "rows (default: the file's)")
    parser.add_argument("--no-nsga", dest="nsga", action="store_false",
                        help="the sweep only")
    parser.add_argument("--json", metavar="FILE")
    args = parser.parse_args(argv)
    pinned = pin_blas_threads()
    before = load_average()
    info = describe(*PACKAGES)
    print(summary(info))
    print(pinned)

    problem = mountopt.load_problem(PROBLEM)
    design = design_problem(problem)
    settings = pareto_settings(problem, design).overridden(**checked_overrides(
        "bench_pareto", flags=True, method=args.method, points=args.points,
        interpolate=args.interpolate, predict=args.predict))
    if args.starts is not None:
        design = dataclasses.replace(design, settings=dataclasses.replace(design.settings,
                                                                          starts=args.starts))
    began, cpu = time.perf_counter(), time.process_time()
    # serial: the CPU time of this process is then the sweep's whole CPU time
    front = pareto_front(design, settings, executor=ExecutorSettings("serial"))
    sweep = {"method": settings.method, "points": settings.points,
             "interpolate": settings.interpolate,
             "interpolation_calls": front.interpolation_calls,
             "predict": settings.predict, "prediction_evaluations": front.prediction_calls,
             "predicted_front_points": front.counts["front_predicted"],
             "predicted_feasible": front.counts["predicted"],
             "hypervolume_optima": front.hypervolume_normalised_optima,
             "starts": design.settings.starts, "evaluations": front.evaluations,
             "ipopt_iterations": sum(r.iterations for p in front.points
                                     for r in p.result.starts), "seconds": time.perf_counter() - began,
             "cpu_seconds": time.process_time() - cpu, "front_points": len(front.front),
             "solved_points": front.counts["solved"],
             "verified_points": front.counts["verified"],
             "hypervolume": front.hypervolume_normalised}
    span = front.nadir - front.ideal

    def normalise(values):
        return (np.asarray(values, dtype=float) - front.ideal) / span

    sweep["hypervolume_recomputed"] = _hv(front.values, normalise)
    sweep["hypervolume_pymoo"] = _hv_pymoo(front.values, normalise)
    payoff = sum(p.evaluations for p in front.points if p.role == "payoff")
    print(f"ε-constraint ({settings.method}, points {settings.points}, interpolate "
          f"{settings.interpolate}, predict {settings.predict}, starts {design.settings.starts}): "
          f"normalised hypervolume of the optima alone "
          f"{front.hypervolume_normalised_optima:.6f}; "
          f"{front.interpolation_calls} verifier calls on interpolated designs; "
          f"{front.prediction_calls} evaluations on predicted designs "
          f"({front.counts['predicted']} feasible, {front.counts['front_predicted']} on the "
          "front); "
          f"{sweep['front_points']} front points of "
          f"{sweep['verified_points']} verified ({sweep['solved_points']} solved), normalised "
          f"hypervolume {sweep['hypervolume']:.6f} (pymoo {sweep['hypervolume_pymoo']:.6f}), "
          f"{sweep['evaluations']} model evaluations ({payoff} in the payoff rows), "
          f"{sweep['ipopt_iterations']} IPOPT iterations, {sweep['cpu_seconds']:.1f} s CPU")
    if not args.nsga:
        after = load_average()
        print(format_load(before, after))
        _write_json(args, info, before, after, sweep, None, front)
        return 0

    nsga = run_nsga2(design, front.keys, normalise, args.population, args.generations,
                     args.seed, args.every)
    print(f"NSGA-II: population {args.population}, {args.generations} generations, "
          f"{nsga['evaluations']} model evaluations, {nsga['cpu_seconds']:.1f} s CPU; "
          f"normalised hypervolume of its final population {nsga['hypervolume_final']:.6f} "
          f"(pymoo {nsga['hypervolume_final_pymoo']:.6f}), of every feasible point it "
          f"evaluated {nsga['hypervolume_archive']:.6f}")
    print("NSGA-II's hypervolume (archive) against its evaluations:")
    for row in nsga["history"]:
        print(f"  generation {row['generation']:4d}: {row['evaluations']:6d} evaluations, "
              f"{row['hypervolume_archive']:.6f}")
    reached = [r for r in nsga["history"] if r["hypervolume_archive"] >= sweep["hypervolume"]]
    ratio = nsga["evaluations"] / sweep["evaluations"]
    print(f"evaluations NSGA-II / ε-constraint: {ratio:.1f}×; hypervolume ε-constraint − "
          f"NSGA-II (archive): {sweep['hypervolume'] - nsga['hypervolume_archive']:+.6f}; "
          + (f"NSGA-II first reaches the sweep's hypervolume at {reached[0]['evaluations']} "
             "evaluations" if reached else "NSGA-II does not reach the sweep's hypervolume in "
             "this run"))
    after = load_average()
    print(format_load(before, after))
    _write_json(args, info, before, after, sweep, nsga, front)
    return 0


def _write_json(args, info, before, after, sweep, nsga, front) -> None:
    """``--json FILE``: every figure of the run (``nsga2`` null with ``--no-nsga``)."""
    if args.json:
        document = {"machine": info, "load_average_before": before, "load_average_after": after,
                    "settings": vars(args), "epsilon_constraint": sweep, "nsga2": nsga,
                    "ideal": front.ideal.tolist(), "nadir": front.nadir.tolist(),
                    "keys": list(front.keys)}
        write_text_atomic(args.json, json.dumps(document, indent=2))


if __name__ == "__main__":
    sys.exit(main())
