"""Benchmark: frequency-dependent mounts, the state-space path against per-frequency solves.

On ``problems/hydro-4cyl.toml`` (a hydraulic engine mount, a rational model) and on the same
vehicle with a Prony elastomer on a second mount, a sweep of N frequencies (10,000 by default)
of the exact FRF (eq. 14) and of the coupling blocks of D(ω) is timed in one process:

* **fast**: the state space augmented by the mounts' internal states, factorised once (inside
  the timing) and evaluated for all frequencies at once (:mod:`mountopt.coupling.dynamic`);
* **batched direct**: K̄(ω) assembled for all frequencies at once and one batched
  ``numpy.linalg.solve`` (``method="direct"``, the path of tables);
* **naive**: the per-frequency direct solve of :mod:`mountopt.coupling.naive`, K̄(ω) assembled
  and solved one frequency at a time (the reference the issue names).

It prints the speed ratios and the largest relative difference (norm-wise per frequency and per
body). Timing follows ``benchmarks/method.py``: interleaved pairs, CPU time beside wall time,
BLAS pinned to one thread, min and median, the load average before and after.

Usage::

    python benchmarks/bench_dynamic.py [--points 10000] [--pairs 5] [--json PATH]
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

from mountopt.coupling import (  # noqa: E402
    coupling_blocks,
    coupling_model,
    exact_response,
    ground_displacement,
    idle_torque,
    naive,
)
from mountopt.io.atomic import write_text_atomic  # noqa: E402
from mountopt.io.problem_file import load_problem  # noqa: E402
from mountopt.model.dynamic import ConstantStiffness, PronyElastomer  # noqa: E402
from mountopt.units import rad_s_from_hz  # noqa: E402

HYDRO = REPO / "problems" / "hydro-4cyl.toml"
IDENTICAL = 1e-9
"""The issue's figure: the state-space FRF equals the per-frequency direct solve to 1e-9."""


def _with_prony(vehicle):
    """A second frequency-dependent axis: a Prony elastomer on mount 2's vertical axis."""
    mounts = []
    for m in vehicle.mounts:
        if m.name == "2":
            k = m.stiffness[0]
            axes = [None, None, None]
            axes[0] = PronyElastomer(equilibrium_rate=0.7 * k, rates=[0.3 * k, 0.2 * k],
                                     relaxation_times=[1e-2, 2e-3])
            for i in (1, 2):
                axes[i] = ConstantStiffness(rate=m.stiffness[i], loss_factor=m.loss_factor)
            m = dataclasses.replace(m, dynamic=tuple(axes), loss_factor=0.0,
                                    reference_frequency_hz=10.0)
        mounts.append(m)
    return dataclasses.replace(vehicle, name=vehicle.name + " + Prony", mounts=tuple(mounts))


def _difference(fast, slow) -> float:
    fast, slow = np.asarray(fast), np.asarray(slow)
    worst = 0.0
    halves = (slice(0, 6), slice(6, 12)) if fast.ndim == 2 else (slice(None),)
    for part in halves:
        a = fast[:, part].reshape(fast.shape[0], -1)
        b = slow[:, part].reshape(slow.shape[0], -1)
        worst = max(worst, float(np.max(np.linalg.norm(a - b, axis=1)
                                        / np.linalg.norm(b, axis=1))))
    return worst


def _cases(vehicle, omegas):
    excitation = idle_torque(vehicle, 60.0) + ground_displacement(
        vehicle, {vehicle.chassis.suspensions[0].name: [0.0, 0.0, 1e-3]})
    force = excitation.force(omegas)
    reference = coupling_model(vehicle, method="direct")

    def blocks(method):
        def run():
            A, B = coupling_blocks(coupling_model(vehicle, method=method), omegas)
            return np.concatenate([A, B], axis=1)
        return run

    def blocks_naive():
        D = [naive.coupling_matrix_at(reference, w) for w in omegas]
        return np.array([np.concatenate([d[:6, 6:], d[6:, :6]], axis=0) for d in D])

    return [
        ("exact FRF, state space vs naive",
         lambda: exact_response(coupling_model(vehicle), omegas, excitation),
         lambda: naive.exact_response_loop(reference, omegas, force)),
        ("exact FRF, state space vs batched",
         lambda: exact_response(coupling_model(vehicle), omegas, excitation),
         lambda: exact_response(coupling_model(vehicle, method="direct"), omegas, excitation)),
        ("exact FRF, batched vs naive",
         lambda: exact_response(coupling_model(vehicle, method="direct"), omegas, excitation),
         lambda: naive.exact_response_loop(reference, omegas, force)),
        ("D(ω) blocks, state space vs naive", blocks("auto"), blocks_naive),
    ]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10_000)
    parser.add_argument("--pairs", type=int, default=5, help="interleaved pairs (≥ 5)")
    parser.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    args = parser.parse_args(argv)
    pinned = pin_blas_threads(1)
    omegas = rad_s_from_hz(np.linspace(0.5, 60.0, args.points))
    hydro = load_problem(HYDRO).vehicle
    machine = describe("numpy", "scipy")
    load_before = load_average()
    print(f"machine: {summary(machine)}\n{pinned}")
    print(f"sweep: {args.points} frequencies 0.5–60 Hz, {args.pairs} interleaved pairs; "
          f"CPU = process time [s], ratio = baseline / fast\n")
    header = (f"{'vehicle':<22} {'comparison':<36} {'fast CPU min':>12} {'base CPU min':>12} "
              f"{'ratio min':>9} {'ratio med':>9} {'wall ratio med':>14} {'max rel diff':>12}")
    print(header)
    print("-" * len(header))
    rows, ok = [], True
    for vehicle in (hydro, _with_prony(hydro)):
        states = coupling_model(vehicle).resolvents["coupled"].poles.size - 24
        label = f"{vehicle.name} ({states} z)"
        for name, fast, slow in _cases(vehicle, omegas):
            pair = paired(fast, slow, args.pairs)
            diff = _difference(pair.fast_result, pair.baseline_result)
            ok &= diff <= IDENTICAL
            rows.append({"vehicle": label, "comparison": name, **pair.to_dict(),
                         "max_relative_difference": diff})
            print(f"{label:<22} {name:<36} {pair.fast.cpu_min:12.4f} {pair.baseline.cpu_min:12.4f} "
                  f"{pair.ratio_cpu_min:8.1f}x {pair.ratio_cpu_median:8.1f}x "
                  f"{pair.ratio_wall_median:13.1f}x {diff:12.2e}")
    load_after = load_average()
    print(f"\nall results identical to {IDENTICAL:g} relative: {'yes' if ok else 'NO'}; "
          f"{format_load(load_before, load_after)}")
    if args.json:
        write_text_atomic(args.json, json.dumps(
            {"machine": machine, "points": args.points, "pairs": args.pairs,
             "blas": pinned, "rows": rows, "load_before": load_before,
             "load_after": load_after}, indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
