"""Benchmark: batched Monte Carlo of the grounded modes and KED against a per-sample loop.

N samples (10⁵ by default) of ±10 % rates, ±1 mm positions and ±0.5° angles on every mount of
``problems/paper-6cyl.toml`` are drawn once. The fast path is the product's own
(``mountopt.robust.batch``), run on both of its paths: **compiled** (``batch.COMPILED = True``,
numba, ``mountopt[fast]``; the automatic choice takes it from ``COMPILED_MIN_SAMPLES``) and
**NumPy/LAPACK** (``batch.COMPILED = False``). The comparisons:

* **eigen stage** (N samples): from the same (N, 6, 6) stiffness stack, ``batched_modes``
  (compiled: Jacobi in the stack's modal basis; NumPy: one whitening by the fixed mass matrix,
  ONE batched ``numpy.linalg.eigh``, the energy shares); the baseline loops over the samples
  with ``scipy.linalg.eigh(K_s, M)`` and the analysis's ``energy_distribution``;
* **the issue's benchmark** (N samples): the batched Monte Carlo of the grounded modes and
  KED, ``sampled_modes`` (compiled: the fused assembly + Jacobi + shares loop; NumPy:
  vectorised assembly, one whitening, one batched eigh, batched shares) against the
  per-sample loop a user writes by hand: perturb each mount's rates, position and angles
  (``scipy.spatial.transform.Rotation.from_rotvec``), assemble ``K(e) = Σ Tᵀ Πᵀ diag(k) Π T``
  in NumPy, ``scipy.linalg.eigh(K, M)`` and the energy shares;
* **whole Monte Carlo through the model** (``--pipeline-samples``, 10⁴ by default, to keep the
  loop short): ``sampled_modes`` (compiled) against a per-sample loop that builds each
  perturbed vehicle, assembles it with mountopt's ``vehicle_matrices`` and calls
  ``scipy.linalg.eigh`` and ``energy_distribution``;
* the **one-time cost** of the compiled path, in a fresh process: importing numba and loading
  the cached kernels (CPU).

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
from mountopt.robust import batch  # noqa: E402
from mountopt.robust.batch import batched_modes, grounded_stiffness, nominal, sampled_modes  # noqa: E402,E501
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
    compiled = batch.compiled_available()
    if not compiled:
        print("numba not installed: the compiled rows are skipped (pip install '.[fast]')")

    def on_path(function, use_compiled):
        def run():
            batch.COMPILED = use_compiled
            try:
                m = function()
            finally:
                batch.COMPILED = None
            return m.eigenvalues, m.energy
        return run

    def fast_eigen(use_compiled):
        return on_path(lambda: batched_modes(K_all, nom.M), use_compiled)

    def baseline():
        lam = np.empty((K_all.shape[0], 6))
        energy = np.empty((K_all.shape[0], 6, 6))
        for s in range(K_all.shape[0]):
            lam[s], phi = scipy.linalg.eigh(K_all[s], nom.M)
            energy[s] = energy_distribution(nom.M, phi) / 100.0
        return lam, energy

    P = args.pipeline_samples

    def fast_monte_carlo(count, use_compiled):
        return on_path(lambda: sampled_modes(nom, rates[:count], pos[:count], ang[:count]),
                       use_compiled)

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

    N = rates.shape[0]
    rows = []  # (title, count, Pair)
    for use_compiled in ([True] if compiled else []) + [False]:
        path = "compiled" if use_compiled else "NumPy/LAPACK"
        rows.append((f"eigen stage + KED ({path}) vs scipy.linalg.eigh + energy_distribution "
                     "per sample, same K stack", N,
                     paired(fast_eigen(use_compiled), baseline, pairs=args.pairs)))
        rows.append((f"the issue's benchmark ({path}): hand-written per-sample NumPy assembly "
                     "+ scipy eigh + KED", N,
                     paired(fast_monte_carlo(N, use_compiled), user_loop, pairs=args.pairs)))
    rows.append((f"whole Monte Carlo through the model ({'compiled' if compiled else 'NumPy'}):"
                 " perturbed_vehicle + vehicle_matrices + scipy eigh + KED", P,
                 paired(fast_monte_carlo(P, compiled), loop_pipeline, pairs=args.pairs)))
    one_time = _one_time_cost() if compiled else None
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

    info = describe("numpy", "scipy", *(["numba"] if compiled else []))
    out = {"samples": args.samples, "pipeline_samples": P, "pairs": args.pairs, "machine": info,
           "load_before": before, "load_after": after, "one_time_cpu_s": one_time, "rows": []}
    print(summary(info))
    print(format_load(before, after))
    print(f"{args.samples} samples, {args.pairs} pairs")
    for title, count, pr in rows:
        dl, de, simple = differences(pr.fast_result, pr.baseline_result)
        out["rows"].append({"comparison": title, "samples": count, "timing": pr.to_dict(),
                            "max_rel_diff_lambda": dl, "max_abs_diff_ked_share": de,
                            "simple_mode_fraction": float(simple.mean())})
        print(f"{title}, {count} samples: fast cpu min {pr.fast.cpu_min:.3f} s (median "
              f"{pr.fast.cpu_median:.3f} s), loop cpu min {pr.baseline.cpu_min:.3f} s (median "
              f"{pr.baseline.cpu_median:.3f} s)")
        print(f"  ratio: cpu min {pr.ratio_cpu_min:.1f}x, cpu median of pairs "
              f"{pr.ratio_cpu_median:.1f}x, wall median {pr.ratio_wall_median:.1f}x; "
              f"max |Δλ|/λ_max = {dl:.2e}; max |Δ KED share| = {de:.2e} "
              f"({100 * simple.mean():.1f} % of modes simple to 1e-3)")
    if one_time is not None:
        print(f"one-time cost of the compiled path in a fresh process (CPU): import numba "
              f"{one_time['import_numba']:.3f} s, load the cached kernels "
              f"{one_time['load_kernels']:.3f} s")
    if args.json:
        write_text_atomic(args.json, json.dumps(out, indent=2) + "\n")
    return 0


_ONE_TIME = """
import time
import numpy as np
from mountopt.io.problem_file import load_problem
from mountopt.robust import batch
vehicle = load_problem({problem!r}).vehicle
nom = batch.nominal(vehicle)
zero = np.zeros((2, len(vehicle.mounts), 3))
batch.COMPILED = True
t0 = time.process_time()
import numba  # noqa: F401
t1 = time.process_time()
batch.sampled_modes(nom, zero, zero, zero)  # the first calls load the cached kernels
batch.batched_modes(batch.grounded_stiffness(nom, zero), nom.M)
t2 = time.process_time()
print(t1 - t0, t2 - t1)
"""


def _one_time_cost() -> dict:
    """CPU seconds a fresh process spends importing numba and loading the cached kernels (the
    kernels are compiled and cached by the timed runs before)."""
    import os
    import subprocess

    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [str(REPO)] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    best = None
    for _ in range(3):
        code = _ONE_TIME.format(problem=str(REPO / "problems" / "paper-6cyl.toml"))
        done = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                              text=True, check=True)
        numba_s, kernels_s = (float(x) for x in done.stdout.split())
        if best is None or numba_s + kernels_s < sum(best.values()):
            best = {"import_numba": numba_s, "load_kernels": kernels_s}
    return best


if __name__ == "__main__":
    raise SystemExit(main())
