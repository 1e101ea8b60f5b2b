"""Benchmark: batched Monte Carlo of the grounded modes and KED against a per-sample loop.

N samples (10⁵ by default) of ±10 % rates, ±1 mm positions and ±0.5° angles on every mount of
``problems/paper-6cyl.toml`` are drawn once. Two comparisons:

* **eigen stage** (N samples): from the same (N, 6, 6) stiffness stack, the fast path whitens
  once by the fixed mass matrix and runs ONE batched ``numpy.linalg.eigh`` plus the energy
  shares; the baseline loops over the samples with ``scipy.linalg.eigh(K_s, M)`` and the
  analysis's ``energy_distribution``;
* **whole Monte Carlo** (``--pipeline-samples``, 10⁴ by default, to keep the loop short): the
  fast path's batched assembly + batched eigen stage against a per-sample loop that builds
  each perturbed vehicle, assembles it with ``vehicle_matrices`` and calls ``scipy.linalg.eigh``.

It prints the speed ratios and the largest differences of λ (relative to λ_max) and of the KED
shares. Timing follows ``benchmarks/method.py`` (interleaved pairs, CPU beside wall, BLAS
pinned to one thread, min and median, load before and after).

Usage::

    python benchmarks/bench_robust.py [--samples 100000] [--pairs 5] [--json PATH]
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import scipy.linalg

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from machine import describe, summary  # noqa: E402 - benchmarks/machine.py
from method import format_load, load_average, paired, pin_blas_threads  # noqa: E402

from mountopt.analysis.modal import energy_distribution  # noqa: E402
from mountopt.io.atomic import write_text_atomic  # noqa: E402
from mountopt.io.problem_file import load_problem  # noqa: E402
from mountopt.robust.batch import batched_modes, grounded_stiffness, nominal  # noqa: E402
from mountopt.model.systems import vehicle_matrices  # noqa: E402
from mountopt.robust.certificate import perturbed_vehicle, unpack  # noqa: E402
from mountopt.robust.montecarlo import draw  # noqa: E402
from mountopt.robust.tolerances import Tolerances  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--samples", type=int, default=100_000)
    parser.add_argument("--pipeline-samples", type=int, default=10_000)
    parser.add_argument("--pairs", type=int, default=5)
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args(argv)
    print(pin_blas_threads(1))
    before = load_average()
    vehicle = load_problem(REPO / "problems" / "paper-6cyl.toml").vehicle
    n = len(vehicle.mounts)
    tol = Tolerances.uniform(n, rate_percent=10.0, position_mm=1.0, angle_deg=0.5)
    rates, pos, ang = unpack(draw(tol, args.samples, np.random.default_rng(1)), n)
    nom = nominal(vehicle)

    K_all = grounded_stiffness(nom, rates, pos, ang)

    def fast():
        m = batched_modes(K_all, nom.M)
        return m.eigenvalues, m.energy

    def baseline():
        lam = np.empty((K_all.shape[0], 6))
        energy = np.empty((K_all.shape[0], 6, 6))
        for s in range(K_all.shape[0]):
            lam[s], phi = scipy.linalg.eigh(K_all[s], nom.M)
            energy[s] = energy_distribution(nom.M, phi) / 100.0
        return lam, energy

    P = args.pipeline_samples

    def fast_pipeline():
        return batched_modes(grounded_stiffness(nom, rates[:P], pos[:P], ang[:P]),
                             nom.M).eigenvalues

    def loop_pipeline():
        lam = np.empty((P, 6))
        for s in range(P):
            K = vehicle_matrices(perturbed_vehicle(vehicle, rates[s], pos[s], ang[s])).K_e
            lam[s] = scipy.linalg.eigh(K, nom.M, eigvals_only=True)
        return lam

    pair = paired(fast, baseline, pairs=args.pairs)
    pipe = paired(fast_pipeline, loop_pipeline, pairs=args.pairs)
    after = load_average()
    lam_f, e_f = pair.fast_result
    lam_b, e_b = pair.baseline_result
    d_pipe = float(np.max(np.abs(pipe.fast_result - pipe.baseline_result)
                          / pipe.baseline_result.max(axis=1, keepdims=True)))
    d_lam = float(np.max(np.abs(lam_f - lam_b) / lam_b.max(axis=1, keepdims=True)))
    # energy shares of near-double modes are not unique; compare modes with a relative gap > 1e-3
    gaps = np.diff(lam_b, axis=1) / lam_b.max(axis=1, keepdims=True)
    simple = np.ones(lam_b.shape, bool)
    simple[:, :-1] &= gaps > 1e-3
    simple[:, 1:] &= gaps > 1e-3
    d_e = float(np.max(np.abs(e_f - e_b).max(axis=1)[simple]))
    info = describe("numpy", "scipy")
    out = {"samples": args.samples, "pairs": args.pairs, "machine": info,
           "load_before": before, "load_after": after, "timing": pair.to_dict(),
           "pipeline_samples": P, "pipeline_timing": pipe.to_dict(),
           "pipeline_max_rel_diff_lambda": d_pipe,
           "max_rel_diff_lambda": d_lam, "max_abs_diff_ked_share": d_e,
           "simple_mode_fraction": float(simple.mean())}
    print(summary(info))
    print(format_load(before, after))
    print(f"{args.samples} samples, {args.pairs} pairs")
    print("eigen stage:")
    print(f"fast (batched eigh): cpu min {pair.fast.cpu_min:.3f} s, median "
          f"{pair.fast.cpu_median:.3f} s; wall median {pair.fast.wall_median:.3f} s")
    print(f"loop (scipy eigh):   cpu min {pair.baseline.cpu_min:.3f} s, median "
          f"{pair.baseline.cpu_median:.3f} s; wall median {pair.baseline.wall_median:.3f} s")
    print(f"ratio: cpu min {pair.ratio_cpu_min:.1f}x, cpu median of pairs "
          f"{pair.ratio_cpu_median:.1f}x, wall median {pair.ratio_wall_median:.1f}x")
    print(f"max |Δλ|/λ_max = {d_lam:.2e}; max |Δ KED share| = {d_e:.2e} "
          f"({100 * simple.mean():.1f} % of modes simple to 1e-3)")
    print(f"whole Monte Carlo, {P} samples: batched cpu min {pipe.fast.cpu_min:.3f} s, "
          f"per-sample assembly + scipy eigh cpu min {pipe.baseline.cpu_min:.3f} s")
    print(f"ratio: cpu min {pipe.ratio_cpu_min:.1f}x, cpu median of pairs "
          f"{pipe.ratio_cpu_median:.1f}x, wall median {pipe.ratio_wall_median:.1f}x; "
          f"max |Δλ|/λ_max = {d_pipe:.2e}")
    if args.json:
        write_text_atomic(args.json, json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
