"""Benchmark: batched Monte Carlo of the grounded modes and KED against a per-sample loop.

N samples (10⁵ by default) of ±10 % rates, ±1 mm positions and ±0.5° angles on every mount of
``problems/paper-6cyl.toml`` are drawn once. Two comparisons:

* **eigen stage** (N samples): from the same (N, 6, 6) stiffness stack, the fast path whitens
  once by the fixed mass matrix and runs ONE batched ``numpy.linalg.eigh`` plus the energy
  shares; the baseline loops over the samples with ``scipy.linalg.eigh(K_s, M)`` and the
  analysis's ``energy_distribution``;
* **the issue's benchmark** (N samples): the batched Monte Carlo of the grounded modes and
  KED (vectorised assembly, one whitening, one batched eigh, batched shares) against the
  per-sample loop a user writes by hand: perturb each mount's rates, position and angles
  (``scipy.spatial.transform.Rotation.from_rotvec``), assemble ``K(e) = Σ Tᵀ Πᵀ diag(k) Π T``
  in NumPy, ``scipy.linalg.eigh(K, M)`` and the energy shares;
* **whole Monte Carlo through the model** (``--pipeline-samples``, 10⁴ by default, to keep the
  loop short): the same fast path against a per-sample loop that builds each perturbed vehicle,
  assembles it with mountopt's ``vehicle_matrices`` and calls ``scipy.linalg.eigh`` and
  ``energy_distribution``.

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
from scipy.spatial.transform import Rotation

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

    def fast_monte_carlo(count):
        m = batched_modes(grounded_stiffness(nom, rates[:count], pos[:count], ang[:count]),
                          nom.M)
        return m.eigenvalues, m.energy

    lever = nom.positions - nom.cg

    def user_loop():
        N = rates.shape[0]
        lam = np.empty((N, 6))
        energy = np.empty((N, 6, 6))
        for s in range(N):
            K = np.zeros((6, 6))
            for i in range(n):
                k = nom.stiffness[i] * (1.0 + rates[s, i])
                x, y, z = lever[i] + pos[s, i]
                T = np.hstack([np.eye(3), [[0.0, z, -y], [-z, 0.0, x], [y, -x, 0.0]]])
                Pi = Rotation.from_rotvec(ang[s, i]).as_matrix() @ nom.rotations[i]
                G = Pi.T @ np.diag(k) @ Pi
                K += T.T @ G @ T
            lam[s], phi = scipy.linalg.eigh(K, nom.M)
            energy[s] = energy_distribution(nom.M, phi) / 100.0
        return lam, energy

    def loop_pipeline():
        lam = np.empty((P, 6))
        energy = np.empty((P, 6, 6))
        for s in range(P):
            K = vehicle_matrices(perturbed_vehicle(vehicle, rates[s], pos[s], ang[s])).K_e
            lam[s], phi = scipy.linalg.eigh(K, nom.M)
            energy[s] = energy_distribution(nom.M, phi) / 100.0
        return lam, energy

    pair = paired(fast, baseline, pairs=args.pairs)
    user = paired(lambda: fast_monte_carlo(rates.shape[0]), user_loop, pairs=args.pairs)
    pipe = paired(lambda: fast_monte_carlo(P), loop_pipeline, pairs=args.pairs)
    after = load_average()

    def differences(fast_result, baseline_result):
        """max |Δλ|/λ_max, and max |Δ share| over modes with a relative gap > 1e-3 (the shares
        of a near-double mode are not unique), and the fraction of such modes."""
        (lf, ef), (lb, eb) = fast_result, baseline_result
        d_l = float(np.max(np.abs(lf - lb) / lb.max(axis=1, keepdims=True)))
        gaps = np.diff(lb, axis=1) / lb.max(axis=1, keepdims=True)
        ok = np.ones(lb.shape, bool)
        ok[:, :-1] &= gaps > 1e-3
        ok[:, 1:] &= gaps > 1e-3
        return d_l, float(np.max(np.abs(ef - eb).max(axis=1)[ok])), ok

    d_lam, d_e, simple = differences(pair.fast_result, pair.baseline_result)
    d_user, d_user_e, _ = differences(user.fast_result, user.baseline_result)
    d_pipe, d_pipe_e, _ = differences(pipe.fast_result, pipe.baseline_result)
    info = describe("numpy", "scipy")
    out = {"samples": args.samples, "pairs": args.pairs, "machine": info,
           "load_before": before, "load_after": after, "timing": pair.to_dict(),
           "user_loop_timing": user.to_dict(), "user_loop_max_rel_diff_lambda": d_user,
           "user_loop_max_abs_diff_ked_share": d_user_e,
           "pipeline_samples": P, "pipeline_timing": pipe.to_dict(),
           "pipeline_max_rel_diff_lambda": d_pipe, "pipeline_max_abs_diff_ked_share": d_pipe_e,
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
    for title, pr, count, dl, de in (
            ("the issue's benchmark: hand-written per-sample NumPy assembly + scipy eigh + KED",
             user, rates.shape[0], d_user, d_user_e),
            ("whole Monte Carlo through the model: perturbed_vehicle + vehicle_matrices + "
             "scipy eigh + KED", pipe, P, d_pipe, d_pipe_e)):
        print(f"{title}, {count} samples: batched cpu min {pr.fast.cpu_min:.3f} s, loop cpu min "
              f"{pr.baseline.cpu_min:.3f} s")
        print(f"ratio: cpu min {pr.ratio_cpu_min:.1f}x, cpu median of pairs "
              f"{pr.ratio_cpu_median:.1f}x, wall median {pr.ratio_wall_median:.1f}x; "
              f"max |Δλ|/λ_max = {dl:.2e}; max |Δ KED share| = {de:.2e}")
    if args.json:
        write_text_atomic(args.json, json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
