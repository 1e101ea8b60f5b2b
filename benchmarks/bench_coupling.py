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
import os
import sys
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from machine import describe, summary  # noqa: E402 - benchmarks/machine.py
from method import child_cpu, format_load, load_average, paired, pin_blas_threads  # noqa: E402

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


def compiled_startup() -> float:
    """CPU [s] a fresh process pays to import numba and load the cached ρ(D) kernel, beyond
    ``import numpy`` (min of 3)."""
    code = ("import numpy as np; from mountopt.coupling import kernels; "
            "kernels.spectral_radius_compiled(np.eye(6)[None] + 0j)")
    env = dict(os.environ, PYTHONPATH=str(REPO))
    child_cpu([sys.executable, "-c", code], env=env)  # compiles into the cache if needed
    costs = [child_cpu([sys.executable, "-c", code], env=env)[0]
             - child_cpu([sys.executable, "-c", "import numpy"], env=env)[0] for _ in range(3)]
    return min(costs)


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
        *([("ρ(D), COMPILED=True",  # the kernel for complex A B; real A B: LAPACK dgeev
            _with_compiled(True, _with_threads(1, lambda: spectral_radius(fresh(), omegas))),
            lambda: naive.spectral_radius_loop(reference, omegas), _scalar_difference)]
          if kernels.compiled_available() else []),
        ("‖D‖_F and ‖D‖₂, 1 thread",
         _with_threads(1, lambda: np.stack(coupling_norms(fresh(), omegas))),
         lambda: np.stack(naive.norms_loop(reference, omegas)),
         lambda a, b: max(_scalar_difference(a[0], b[0]), _scalar_difference(a[1], b[1]))),
    ]


def _viscous_only(vehicle):
    """The vehicle with its viscous damping but no hysteretic damping (a real state space)."""
    mounts = [dataclasses.replace(m, loss_factor=0.0) for m in vehicle.mounts]
    suspensions = [dataclasses.replace(s, loss_factor=0.0) for s in vehicle.chassis.suspensions]
    chassis = dataclasses.replace(vehicle.chassis, suspensions=tuple(suspensions))
    return dataclasses.replace(vehicle, name=vehicle.name + " (viscous only)",
                               mounts=tuple(mounts), chassis=chassis)


def frf_limit(model, omegas):
    """The arithmetic limit of the exact FRF, as a callable.

    The least any modal method must compute once the system is factorised: the gains
    ``g_r(ω)`` (one division per frequency and pole) and one matrix product with residues
    precomputed outside the timing, ``q = g R``, (n_f × m) · (m × 12), in pure NumPy, real when
    the poles are real — the same sizes and arithmetic as the fast path, without its
    factorisation, excitation or bookkeeping.
    """
    r = model.resolvents["coupled"]
    w = np.asarray(omegas, dtype=float)[:, None]
    real = not np.iscomplexobj(r.poles)
    residues = np.ones((r.poles.size, 12), dtype=float if real else complex)
    if r.method == "modal":
        return lambda: (1.0 / (r.poles[None, :] - w**2)) @ residues
    return lambda: (1.0 / (1j * w - r.poles[None, :])) @ residues


def _state_space(model, force):
    """``ẋ = A x + B u``, ``q = C x`` of the coupled 12-dof system (A complex with hysteresis)."""
    s = model.coupled
    n = s.size
    M_inv = np.linalg.inv(s.M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-M_inv @ (s.K + 1j * s.H), -M_inv @ s.C]])
    B = np.concatenate([np.zeros(n), M_inv @ force])[:, None]
    C = np.hstack([np.eye(n), np.zeros((n, n))])
    return A, B, C, np.zeros((n, 1))


def _python_control(A, B, C, D, omegas):
    import control

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        system = control.ss(A, B, C, D)
    response = control.frequency_response(system, omegas)
    return np.asarray(response.complex)[:, 0, :].T, [str(w.message) for w in caught]


def _scipy_signal(A, B, C, D, omegas):
    from scipy import signal

    out = np.empty((len(omegas), C.shape[0]), dtype=complex)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # BadCoefficients: recorded as the error below
        for k in range(C.shape[0]):  # freqresp is SISO only: one output at a time
            out[:, k] = signal.freqresp(signal.StateSpace(A, B, C[k:k + 1], D[k:k + 1]),
                                        omegas)[1]
    return out


def peers(demo, omegas, pairs: int) -> list:
    """mountopt's FRF against python-control and scipy.signal on the same 12-dof system."""
    import importlib.util

    rows = []
    if importlib.util.find_spec("control") is None:
        print("peers: python-control not installed (pip install '.[bench]'): skipped")
        return rows
    force = np.real(idle_torque(demo, 60.0).static)  # a real crank torque
    vehicle = _viscous_only(demo)  # real A: every peer can represent it
    matrices = vehicle_matrices(vehicle)
    reference_model = CouplingModel(vehicle, matrices)
    exact = naive.exact_response_loop(reference_model, omegas, force)
    ours = lambda: exact_response(CouplingModel(vehicle, matrices), omegas, force)  # noqa: E731
    A, B, C, D = (x.real for x in _state_space(reference_model, force))
    print(f"\npeers: exact FRF of {vehicle.name} under the idle torque, {len(omegas)} "
          "frequencies (ratio = peer / mountopt, CPU)")
    for name, peer in (("python-control ss + frequency_response",
                        lambda: _python_control(A, B, C, D, omegas)[0]),
                       ("scipy.signal.freqresp (12 SISO)",
                        lambda: _scipy_signal(A, B, C, D, omegas))):
        pair = paired(ours, peer, pairs)
        error = _vector_difference(pair.baseline_result, exact)
        own = _vector_difference(pair.fast_result, exact)
        rows.append({"peer": name, **pair.to_dict(), "peer_max_relative_difference": error,
                     "mountopt_max_relative_difference": own})
        print(f"  {name:<40} mountopt {pair.fast.cpu_min:.4f} s, peer {pair.baseline.cpu_min:.4f} s"
              f" CPU min: {pair.ratio_cpu_min:.1f}× (median {pair.ratio_cpu_median:.1f}×); "
              f"max rel diff to the naive loop: peer {error:.1e}, mountopt {own:.1e}")
    # The check: python-control on the hysteretic vehicle (complex stiffness K + jH).
    model = CouplingModel(demo, vehicle_matrices(demo))
    response, caught = _python_control(*_state_space(model, force), omegas)
    error = _vector_difference(response, naive.exact_response_loop(model, omegas, force))
    note = "; ".join(sorted(set(caught))) or "no warning"
    print(f"  python-control on {demo.name} (hysteretic K + jH): max rel diff to the naive loop "
          f"{error:.3g} — the imaginary part of A is dropped ({note})")
    rows.append({"peer": "python-control, hysteretic", "max_relative_difference": error,
                 "warnings": sorted(set(caught))})
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=10_000)
    parser.add_argument("--pairs", type=int, default=5, help="interleaved pairs (≥ 5)")
    parser.add_argument("--json", metavar="PATH", help="also write the results as JSON")
    parser.add_argument("--no-peers", action="store_true",
                        help="skip python-control and scipy.signal (the bench extra)")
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
    print("\nFRF against its arithmetic limit (see frf_limit: gains + one product with "
          "precomputed residues, pure NumPy, same sizes; ratio = fast path / limit, CPU):")
    limits = []
    for vehicle in (demo, _undamped(demo)):
        matrices = vehicle_matrices(vehicle)
        model = CouplingModel(vehicle, matrices)
        excitation = idle_torque(vehicle, 60.0) + ground_displacement(
            vehicle, {vehicle.chassis.suspensions[0].name: [0.0, 0.0, 1e-3]})
        pair = paired(frf_limit(model, omegas),
                      lambda v=vehicle, m=matrices, e=excitation: exact_response(
                          CouplingModel(v, m), omegas, e),
                      args.pairs)
        # The same evaluation on a model factorised beforehand (outside the timing).
        warm = paired(frf_limit(model, omegas),
                      lambda m=model, e=excitation: exact_response(m, omegas, e), args.pairs)
        limits.append({"vehicle": vehicle.name, **pair.to_dict(), "warm": warm.to_dict()})
        print(f"  {vehicle.name:<32} limit {pair.fast.cpu_min:.4f} s, fast path "
              f"{pair.baseline.cpu_min:.4f} s CPU min: {pair.ratio_cpu_min:.2f}× the limit "
              f"(median {pair.ratio_cpu_median:.2f}×); factorised beforehand "
              f"{warm.ratio_cpu_min:.2f}× (median {warm.ratio_cpu_median:.2f}×)")
    startup = compiled_startup() if kernels.compiled_available() else None
    if startup is not None:
        print(f"\ncompiled ρ(D) kernel start-up (import numba, load the cached kernel; fresh "
              f"process, CPU, min of 3): {startup:.2f} s")
    peer_rows = [] if args.no_peers else peers(demo, omegas, args.pairs)
    load_after = load_average()
    print(f"\nall results identical to {IDENTICAL:g} relative: {'yes' if ok else 'NO'}; "
          f"{format_load(load_before, load_after)}")
    if args.json:
        machine.update(load_average_before=load_before, load_average_after=load_after,
                       blas=pinned)
        write_text_atomic(args.json, json.dumps(
            {"machine": machine, "points": args.points, "pairs": args.pairs, "rows": rows,
             "frf_limit": limits, "compiled_startup_cpu_s": startup, "peers": peer_rows},
            indent=2) + "\n")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
