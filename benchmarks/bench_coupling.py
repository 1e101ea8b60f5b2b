"""Benchmark: coupling sweeps, fast paths against naive per-frequency loops, in one run.

For each quantity, a sweep of N frequencies (10,000 by default) is timed twice in the same
process: the fast path of :mod:`mountopt.coupling` (one eigendecomposition per system, batched
6×6 algebra; the factorisation is inside the timing) and the naive loop of
:mod:`mountopt.coupling.naive` (``numpy.linalg.solve`` / ``numpy.linalg.eigvals`` on the 12×12,
one frequency at a time). It prints the speed ratio and the largest relative difference
(norm-wise per frequency for vectors, per body). Times are the best of ``--repeat`` runs.

Usage::

    python benchmarks/bench_coupling.py [--points 10000] [--repeat 3] [--json PATH]

Two vehicles: ``problems/demo-4cyl-chassis.toml`` as shipped (hysteretic mounts and viscous
suspensions: the state-space path) and the same vehicle undamped (the real modal path).
ρ(D) is timed with the batched eigenvalues on one thread and on every CPU available.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from machine import describe, summary  # noqa: E402 - benchmarks/machine.py

from mountopt.io.atomic import write_text_atomic  # noqa: E402
from mountopt.coupling import (  # noqa: E402
    blocked_response,
    coupling_blocks,
    coupling_model,
    coupling_norms,
    exact_response,
    ground_displacement,
    idle_torque,
    partial_sums,
    spectral_radius,
)
from mountopt.coupling import coupling_matrix, naive  # noqa: E402
from mountopt.coupling.model import CouplingModel  # noqa: E402
from mountopt.model.systems import vehicle_matrices  # noqa: E402
from mountopt.io.problem_file import load_problem  # noqa: E402
from mountopt.units import rad_s_from_hz  # noqa: E402

DEMO = REPO / "problems" / "demo-4cyl-chassis.toml"
# Results are "identical" within this relative difference (the requirement).
IDENTICAL = 1e-9


def _undamped(vehicle):
    mounts = [dataclasses.replace(m, loss_factor=0.0, damping=np.zeros(3)) for m in vehicle.mounts]
    suspensions = [dataclasses.replace(s, loss_factor=0.0, damping=np.zeros((3, 3)))
                   for s in vehicle.chassis.suspensions]
    chassis = dataclasses.replace(vehicle.chassis, suspensions=tuple(suspensions))
    return dataclasses.replace(vehicle, name=vehicle.name + " (undamped)", mounts=tuple(mounts),
                               chassis=chassis)


def _best(function, repeat: int):
    best, result = np.inf, None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        best = min(best, time.perf_counter() - start)
    return best, result


def _scalar_difference(fast, slow) -> float:
    return float(np.max(np.abs(fast - slow) / np.abs(slow)))


def _vector_difference(fast, slow) -> float:
    worst = 0.0
    for part in (slice(0, 6), slice(6, 12)):  # each body, so the small one is not hidden
        error = np.linalg.norm(fast[:, part] - slow[:, part], axis=1)
        size = np.linalg.norm(slow[:, part], axis=1)
        if np.any((size == 0.0) & (error > 0.0)):
            return float("inf")
        nonzero = size > 0.0
        if nonzero.any():
            worst = max(worst, float(np.max(error[nonzero] / size[nonzero])))
    return worst


def _with_threads(threads, function):
    def run():
        saved = coupling_matrix.THREADS
        coupling_matrix.THREADS = threads
        try:
            return function()
        finally:
            coupling_matrix.THREADS = saved
    return run


def _cases(vehicle, omegas):
    """(name, fast, naive, difference) of each quantity; fast paths rebuild the model."""
    # Idle torque on the powerplant and a road input at one wheel: both bodies are loaded, so
    # neither blocked response is zero.
    excitation = idle_torque(vehicle, 60.0) + ground_displacement(
        vehicle, {vehicle.chassis.suspensions[0].name: [0.0, 0.0, 1e-3]})
    force = excitation.force(omegas)
    matrices = vehicle_matrices(vehicle)

    def fresh():
        # The system matrices are shared with the naive loops; the eigendecompositions of the
        # fast paths are computed afresh inside each timing.
        return CouplingModel(vehicle, matrices)

    def order_2():
        model = fresh()
        A, B = coupling_blocks(model, omegas)
        return partial_sums(A, B, blocked_response(model, omegas, excitation), [2])[2]

    reference = CouplingModel(vehicle, matrices)
    return [
        ("exact FRF, eq. (14)",
         lambda: exact_response(fresh(), omegas, excitation),
         lambda: naive.exact_response_loop(reference, omegas, force), _vector_difference),
        ("blocked responses, eq. (16)",
         lambda: blocked_response(fresh(), omegas, excitation),
         lambda: naive.blocked_response_loop(reference, omegas, force), _vector_difference),
        ("order-2 response, eq. (24)", order_2,
         lambda: naive.order_n_response_loop(reference, omegas, force, 2), _vector_difference),
        ("ρ(D), 1 thread",
         _with_threads(1, lambda: spectral_radius(fresh(), omegas)),
         lambda: naive.spectral_radius_loop(reference, omegas), _scalar_difference),
        (f"ρ(D), {coupling_matrix._threads()} threads",
         _with_threads(None, lambda: spectral_radius(fresh(), omegas)),
         lambda: naive.spectral_radius_loop(reference, omegas), _scalar_difference),
        ("‖D‖_F and ‖D‖₂, 1 thread",
         _with_threads(1, lambda: np.stack(coupling_norms(fresh(), omegas))),
         lambda: np.stack(naive.norms_loop(reference, omegas)),
         lambda a, b: max(_scalar_difference(a[0], b[0]), _scalar_difference(a[1], b[1]))),
    ]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    args = parser.parse_args(argv)
    omegas = rad_s_from_hz(np.linspace(1.0, 40.0, args.points))
    demo = load_problem(DEMO).vehicle
    machine = describe("numpy")
    print(f"machine: {summary(machine)}")
    print(f"sweep: {args.points} frequencies 1–40 Hz, best of {args.repeat}\n")
    header = f"{'vehicle':<28} {'quantity':<30} {'fast [s]':>9} {'naive [s]':>10} " \
             f"{'ratio':>7} {'max rel diff':>13}"
    print(header)
    print("-" * len(header))
    rows, ok = [], True
    for vehicle in (demo, _undamped(demo)):
        method = coupling_model(vehicle).resolvents["coupled"].method
        label = f"{vehicle.name} [{method}]"
        for name, fast, slow, difference in _cases(vehicle, omegas):
            t_fast, a = _best(fast, args.repeat)
            t_slow, b = _best(slow, args.repeat)
            diff = difference(a, b)
            ok &= diff <= IDENTICAL
            rows.append({"vehicle": label, "quantity": name, "fast_s": t_fast, "naive_s": t_slow,
                         "ratio": t_slow / t_fast, "max_relative_difference": diff})
            print(f"{label:<28} {name:<30} {t_fast:9.4f} {t_slow:10.4f} "
                  f"{t_slow / t_fast:6.1f}x {diff:13.2e}")
    machine["load_average_after"] = [round(x, 2) for x in os.getloadavg()]
    print(f"\nall results identical to {IDENTICAL:g} relative: {'yes' if ok else 'NO'}"
          f" (load average after: {machine['load_average_after']})")
    if args.json:
        write_text_atomic(args.json, json.dumps({"machine": machine, "points": args.points,
                                               "rows": rows}, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
