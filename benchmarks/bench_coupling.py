"""Benchmark: coupling sweeps, fast paths against naive per-frequency loops, in one run.

For each quantity, a sweep of N frequencies (10,000 by default) is timed twice in the same
process: the fast path of :mod:`mountopt.coupling` (one eigendecomposition per system, batched
6×6 algebra; the factorisation is inside the timing) and the naive loop of
:mod:`mountopt.coupling.naive` (``numpy.linalg.solve`` / ``numpy.linalg.eigvals`` on the 12×12,
one frequency at a time). It prints the speed ratio and the largest relative difference
(norm-wise per frequency for vectors, per body). Timing follows ``benchmarks/method.py``: fast
and naive in ``--pairs`` interleaved pairs, CPU time beside wall time, BLAS pinned to one
thread, min and median, the load average before and after.

Usage::

    python benchmarks/bench_coupling.py [--points 10000] [--pairs 5] [--json PATH]

Two vehicles: ``problems/demo-4cyl-chassis.toml`` as shipped (hysteretic mounts and viscous
suspensions: the state-space path) and the same vehicle undamped (the real modal path).
ρ(D) is timed with the batched eigenvalues on one thread and on every CPU available.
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
from mountopt.coupling import coupling_matrix, kernels, naive  # noqa: E402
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


def _with_compiled(flag, function):
    def run():
        saved = kernels.COMPILED
        kernels.COMPILED = flag
        try:
            return function()
        finally:
            kernels.COMPILED = saved
    return run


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
        ("ρ(D), LAPACK, 1 thread",
         _with_compiled(False, _with_threads(1, lambda: spectral_radius(fresh(), omegas))),
         lambda: naive.spectral_radius_loop(reference, omegas), _scalar_difference),
        (f"ρ(D), LAPACK, {coupling_matrix._threads()} threads",
         _with_compiled(False, _with_threads(None, lambda: spectral_radius(fresh(), omegas))),
         lambda: naive.spectral_radius_loop(reference, omegas), _scalar_difference),
        *([("ρ(D), compiled kernel",
            _with_compiled(True, _with_threads(1, lambda: spectral_radius(fresh(), omegas))),
            lambda: naive.spectral_radius_loop(reference, omegas), _scalar_difference)]
          if kernels.compiled_available() else []),
        ("‖D‖_F and ‖D‖₂, 1 thread",
         _with_threads(1, lambda: np.stack(coupling_norms(fresh(), omegas))),
         lambda: np.stack(naive.norms_loop(reference, omegas)),
         lambda a, b: max(_scalar_difference(a[0], b[0]), _scalar_difference(a[1], b[1]))),
    ]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10_000)
    parser.add_argument("--pairs", type=int, default=5, help="interleaved pairs (≥ 5)")
    parser.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    args = parser.parse_args(argv)
    pinned = pin_blas_threads(1)
    omegas = rad_s_from_hz(np.linspace(1.0, 40.0, args.points))
    demo = load_problem(DEMO).vehicle
    machine = describe("numpy", "scipy")
    load_before = load_average()
    print(f"machine: {summary(machine)}\n{pinned}")
    print(f"sweep: {args.points} frequencies 1–40 Hz, {args.pairs} interleaved pairs; "
          f"CPU = process time [s], ratio = naive / fast\n")
    header = (f"{'vehicle':<34} {'quantity':<28} {'fast CPU min':>12} {'naive CPU min':>13} "
              f"{'ratio min':>9} {'ratio med':>9} {'wall ratio med':>14} {'max rel diff':>12}")
    print(header)
    print("-" * len(header))
    rows, ok = [], True
    for vehicle in (demo, _undamped(demo)):
        method = coupling_model(vehicle).resolvents["coupled"].method
        label = f"{vehicle.name} [{method}]"
        for name, fast, slow, difference in _cases(vehicle, omegas):
            pair = paired(fast, slow, args.pairs)
            diff = difference(pair.fast_result, pair.baseline_result)
            ok &= diff <= IDENTICAL
            rows.append({"vehicle": label, "quantity": name, **pair.to_dict(),
                         "max_relative_difference": diff})
            print(f"{label:<34} {name:<28} {pair.fast.cpu_min:12.4f} {pair.baseline.cpu_min:13.4f} "
                  f"{pair.ratio_cpu_min:8.1f}x {pair.ratio_cpu_median:8.1f}x "
                  f"{pair.ratio_wall_median:13.1f}x {diff:12.2e}")
    load_after = load_average()
    print(f"\nall results identical to {IDENTICAL:g} relative: {'yes' if ok else 'NO'}; "
          f"{format_load(load_before, load_after)}")
    if args.json:
        machine.update(load_average_before=load_before, load_average_after=load_after,
                       blas=pinned)
        write_text_atomic(args.json, json.dumps({"machine": machine, "points": args.points,
                                               "pairs": args.pairs, "rows": rows}, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
