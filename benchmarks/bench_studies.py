"""Benchmark: the executor (multi-start in local processes) and parameter studies.

Three measurements, all in one run (``benchmarks/method.py``: interleaved pairs, CPU beside
wall, BLAS pinned to one thread in this process and, through the environment, in every worker,
min and median, load before and after):

* **multi-start**: ``solve_layout`` of ``problems/paper-4cyl-tra.toml`` with 8 starts, serial
  against local processes (2 workers, a warm pool: the pool starts once per Python process),
  paired; the wall-time ratio is the figure (the CPU time of this process does not count the
  workers'). Both give the same optimum (checked).
* **study, batched**: the 10⁴ rate variants of ``problems/study-4cyl-rates.toml`` in this
  process (serial executor), timed whole; and, paired on ``--baseline-variants`` of them, the
  batched path against one analysis per variant (the ``--no-batch`` path).
* **multi-start phases**: the same 8 starts, instrumented (``--phases``, on by default): each
  task is wrapped to record, in the process that runs it, its wall interval and its thread CPU
  time; the parent's CPU time (every thread of this process: pickling, the pool's IPC, the
  start points, choosing the best) is split into before the batch, during it and after it.
  CPU times do not depend much on the load, so this shows where the parallel time goes even on
  a shared machine: the parent's serial part and its CPU taken from the workers.
* **multi-start against its number of starts** (``--starts-sweep 1,2,4,8,16``): the minimum
  wall time of ``--sweep-calls`` calls of ``solve_layout`` with each number of starts, serial and
  in 2 local processes (warm pool, after a warm-up call with the most starts), and their ratio.
* **scaling and the cost model**: the factorial study ``problems/study-4cyl-mounts.toml``
  (256 variants in 11 tasks, one analysis per variant) and the 8-start multi-start, serial,
  in local processes and on a Dask LocalCluster with 1 and 2 workers. The cost model
  ``T(w) = tasks × t_task / w + overhead`` takes ``t_task`` from the serial run and the
  overhead from the 1-worker run of the same executor, and predicts the 2-worker wall time,
  printed beside the measured one.

Usage::

    python benchmarks/bench_studies.py [--pairs 5] [--repeats 3] [--phase-runs 15] [--json PATH]
                                       [--no-dask] [--multistart-only]
                                       [--starts-sweep 1,2,4,8,16 [--sweep-calls 9]]
"""

from __future__ import annotations

import argparse
import dataclasses
import functools
import json
import os
import statistics
import sys
import time
from contextlib import contextmanager
from pathlib import Path

for _name in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_name] = "1"  # before numpy is imported here and in every spawned worker

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from machine import describe, summary  # noqa: E402 - benchmarks/machine.py
from method import format_load, load_average, measure, paired, pin_blas_threads  # noqa: E402

import numpy as np  # noqa: E402

import mountopt  # noqa: E402
from mountopt.design import design_problem  # noqa: E402
from mountopt.executor import ExecutorSettings, shutdown  # noqa: E402
from mountopt.io.atomic import write_text_atomic  # noqa: E402
from mountopt.nlp.solve import solve_layout  # noqa: E402
from mountopt.studies import read_study, run_study  # noqa: E402

SERIAL = ExecutorSettings("serial")


def _multistart(design, executor):
    return solve_layout(design, starts=8, seed=1, progress=False, executor=executor)


def _timed_start(task):
    """``solve._start_task`` of one task, with ``(pid, wall start, wall end, thread CPU)`` of
    the process that ran it (``time.perf_counter`` is system-wide on Linux)."""
    from mountopt.nlp.solve import _start_task

    w0, c0 = time.perf_counter(), time.thread_time()
    outcome = _start_task(task)
    return outcome, (os.getpid(), w0, time.perf_counter(), time.thread_time() - c0)


@contextmanager
def _instrumented(record):
    """Within: ``solve_layout``'s batch runs ``_timed_start``; ``record`` gets the phases."""
    from mountopt import executor as ex
    from mountopt.nlp import solve

    original = ex.run_tasks

    def run_tasks(function, tasks, **kwargs):
        assert function is solve._start_task
        record["cpu_in"], record["wall_in"] = time.process_time(), time.perf_counter()
        out = original(_timed_start, tasks, **kwargs)
        record["cpu_out"], record["wall_out"] = time.process_time(), time.perf_counter()
        record["tasks"] = [timing for _, timing in out]
        return [outcome for outcome, _ in out]

    ex.run_tasks = run_tasks
    try:
        yield
    finally:
        ex.run_tasks = original


def _phases(design, executor, repeats):
    """Min and median over ``repeats`` instrumented 8-start runs of each phase [s]."""
    rows = []
    _multistart(design, executor)  # warm
    for _ in range(repeats):
        record = {}
        with _instrumented(record):
            c0, w0 = time.process_time(), time.perf_counter()
            _multistart(design, executor)
            c1, w1 = time.process_time(), time.perf_counter()
        tasks = record["tasks"]
        busy = {}
        for pid, _, _, cpu in tasks:
            busy[pid] = busy.get(pid, 0.0) + cpu
        rows.append({
            "wall_s": w1 - w0,
            "parent_cpu_before_s": record["cpu_in"] - c0,
            "parent_cpu_during_s": record["cpu_out"] - record["cpu_in"],
            "parent_cpu_after_s": c1 - record["cpu_out"],
            "parent_cpu_s": c1 - c0,
            "tasks_cpu_s": sum(t[3] for t in tasks),
            "busiest_worker_cpu_s": max(busy.values()),
            "first_task_starts_after_s": min(t[1] for t in tasks) - record["wall_in"],
            "batch_ends_after_last_task_s": record["wall_out"] - max(t[2] for t in tasks),
        })
    return {key: {"min": min(r[key] for r in rows),
                  "median": statistics.median(r[key] for r in rows)} for key in rows[0]}


def _starts_sweep(design, counts, calls, executors) -> list:
    """``[{"starts": n, "<executor>_min_s": …}]``: the minimum wall time of ``calls`` calls of
    each number of starts on each executor (warm: one call with the most starts first)."""
    for executor in executors.values():
        _multistart_n(design, max(counts), executor)
    rows = []
    for n in counts:
        row = {"starts": n}
        for key, executor in executors.items():
            call = functools.partial(_multistart_n, design, n, executor)
            row[f"{key}_min_s"] = min(measure(call)[1] for _ in range(calls))
        rows.append(row)
    return rows


def _multistart_n(design, starts, executor):
    return solve_layout(design, starts=starts, seed=1, progress=False, executor=executor)


def _walls(function, repeats):
    function()  # warm: imports, the pool or the cluster's workers, their NLP caches
    walls = [measure(function)[1] for _ in range(repeats)]
    return {"wall_min_s": min(walls), "wall_median_s": statistics.median(walls),
            "wall_s": walls}


def _scaling(name, function, tasks, executors, repeats):
    rows = {}
    for key, executor in executors.items():
        rows[key] = _walls(lambda executor=executor: function(executor), repeats)
    t_task = rows["serial"]["wall_min_s"] / tasks
    model = {"tasks": tasks, "t_task_s": t_task}
    for kind in ("processes", "dask"):
        if f"{kind} 1" not in rows:
            continue
        overhead = rows[f"{kind} 1"]["wall_min_s"] - tasks * t_task
        predicted = tasks * t_task / 2 + overhead
        model[kind] = {"overhead_s": overhead, "predicted_2_workers_s": predicted,
                       "measured_2_workers_s": rows[f"{kind} 2"]["wall_min_s"]}
    return {"name": name, "walls": rows, "cost_model": model}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=5)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--baseline-variants", type=int, default=500)
    parser.add_argument("--no-dask", action="store_true", help="skip the Dask measurements")
    parser.add_argument("--multistart-only", action="store_true",
                        help="only the multi-start measurements (its pairs and phases)")
    parser.add_argument("--phase-runs", type=int, default=15,
                        help="instrumented multi-start runs per executor (0: none)")
    parser.add_argument("--starts-sweep", metavar="N,N,…",
                        help="also time multi-start with each of these numbers of starts, "
                             "serial and in 2 local processes (e.g. 1,2,4,8,16)")
    parser.add_argument("--sweep-calls", type=int, default=9,
                        help="calls per number of starts and executor; the minimum is kept")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args(argv)
    try:
        sweep_counts = [int(v) for v in args.starts_sweep.split(",")] if args.starts_sweep \
            else []
    except ValueError:
        parser.error(f"--starts-sweep: got {args.starts_sweep!r}; expected integers ≥ 1 "
                     "separated by commas, e.g. 1,2,4,8,16")
    if any(n < 1 for n in sweep_counts) or args.sweep_calls < 1:
        parser.error("--starts-sweep and --sweep-calls: expected integers ≥ 1")
    print(pin_blas_threads(1))
    before = load_average()
    processes2 = ExecutorSettings("processes", workers=2)

    # 1. multi-start, serial vs local processes, paired.
    design = design_problem(mountopt.load_problem(REPO / "problems" / "paper-4cyl-tra.toml"))
    multi = paired(lambda: _multistart(design, processes2), lambda: _multistart(design, SERIAL),
                   pairs=args.pairs, min_sample=0.0)
    same = bool(np.array_equal(multi.fast_result.x, multi.baseline_result.x))
    phases = {}
    if args.phase_runs:
        phases = {"serial": _phases(design, SERIAL, args.phase_runs),
                  "processes 2": _phases(design, processes2, args.phase_runs)}

    sweep = (_starts_sweep(design, sweep_counts, args.sweep_calls,
                           {"serial": SERIAL, "processes_2": processes2})
             if sweep_counts else [])

    study = cpu_study = batch = None
    scaling, clusters = [], []
    if not args.multistart_only:
        # 2. the 10⁴-variant rate study in this process; batched vs analysed on a subset.
        rates = mountopt.load_problem(REPO / "problems" / "study-4cyl-rates.toml")
        spec = read_study(rates)
        study = _walls(lambda: run_study(rates, spec, executor=SERIAL), args.repeats)
        cpu_study = [measure(lambda: run_study(rates, spec, executor=SERIAL))[0]
                     for _ in range(args.repeats)]
        small = dataclasses.replace(spec, count=args.baseline_variants)
        batch = paired(lambda: run_study(rates, small, executor=SERIAL),
                       lambda: run_study(rates, small, executor=SERIAL, batched=False),
                       pairs=args.pairs, min_sample=0.0)

        # 3. scaling: serial, processes 1/2, dask 1/2, and the cost model.
        executors = {"serial": SERIAL, "processes 1": ExecutorSettings("processes", workers=1),
                     "processes 2": processes2}
        clusters = []
        if not args.no_dask:
            from distributed import LocalCluster

            for n in (1, 2):
                cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                       dashboard_address=":0")
                clusters.append(cluster)
                executors[f"dask {n}"] = ExecutorSettings("dask", scheduler=cluster.scheduler_address)
        mounts = mountopt.load_problem(REPO / "problems" / "study-4cyl-mounts.toml")
        mounts_spec = read_study(mounts)
        study_tasks = run_study(mounts, mounts_spec, executor=SERIAL).stats["tasks"]
        scaling = [
            _scaling("study-4cyl-mounts (256 variants, one analysis each)",
                     lambda ex: run_study(mounts, mounts_spec, executor=ex), study_tasks, executors,
                     args.repeats),
            _scaling("multi-start, 8 starts of paper-4cyl-tra",
                     lambda ex: _multistart(design, ex), 8, executors, args.repeats),
        ]
    shutdown()
    for cluster in clusters:
        cluster.close()
    after = load_average()

    info = describe("numpy", "scipy", "casadi", "distributed")
    print(summary(info))
    print(format_load(before, after))
    print(f"multi-start, 8 starts, {args.pairs} pairs: serial wall median "
          f"{multi.baseline.wall_median:.3f} s (min {multi.baseline.wall_min:.3f}); "
          f"2 local processes wall median {multi.fast.wall_median:.3f} s (min "
          f"{multi.fast.wall_min:.3f}); ratio wall median of pairs {multi.ratio_wall_median:.2f}x, "
          f"of minima {multi.baseline.wall_min / multi.fast.wall_min:.2f}x; same optimum: {same}; "
          f"CPU of this process: serial median {multi.baseline.cpu_median * 1e3:.1f} ms, 2 "
          f"processes median {multi.fast.cpu_median * 1e3:.1f} ms (the parent's share)")
    for key, table in phases.items():
        print(f"multi-start phases, {key} ({args.phase_runs} runs, min / median, ms): " + "; ".join(
            f"{name[:-2].replace('_', ' ')} {v['min'] * 1e3:.1f} / {v['median'] * 1e3:.1f}"
            for name, v in table.items()))
    if sweep:
        print(f"multi-start against its starts (min of {args.sweep_calls} calls, ms; serial / 2 "
              "local processes = ratio): " + "; ".join(
                  f"{r['starts']}: {r['serial_min_s'] * 1e3:.0f} / "
                  f"{r['processes_2_min_s'] * 1e3:.0f} = "
                  f"{r['serial_min_s'] / r['processes_2_min_s']:.2f}x" for r in sweep))
    if study is not None:
        print(f"study of {spec.variants} rate variants, batched, in process: wall min "
              f"{study['wall_min_s']:.2f} s, median {study['wall_median_s']:.2f} s; CPU min "
              f"{min(cpu_study):.2f} s")
        print(f"{args.baseline_variants} variants, batched vs one analysis each ({args.pairs} pairs): "
              f"CPU {batch.fast.cpu_min:.3f} s vs {batch.baseline.cpu_min:.3f} s, ratio cpu min "
              f"{batch.ratio_cpu_min:.1f}x, cpu median of pairs {batch.ratio_cpu_median:.1f}x")
    for s in scaling:
        print(f"scaling, {s['name']}: " + "; ".join(
            f"{k} {v['wall_min_s']:.3f} s" for k, v in s["walls"].items()))
        m = s["cost_model"]
        for kind in ("processes", "dask"):
            if kind in m:
                print(f"  cost model {kind}: t_task {m['t_task_s'] * 1e3:.1f} ms × {m['tasks']} "
                      f"tasks / 2 + overhead {m[kind]['overhead_s']:.3f} s = predicted "
                      f"{m[kind]['predicted_2_workers_s']:.3f} s, measured "
                      f"{m[kind]['measured_2_workers_s']:.3f} s")
    if args.json:
        out = {"machine": info, "load_before": before, "load_after": after,
               "multistart": {**multi.to_dict(), "same_optimum": same},
               "multistart_phases": phases,
               "starts_sweep": sweep,
               "scaling": scaling}
        if study is not None:
            out["study"] = {"variants": spec.variants, **study, "cpu_s": cpu_study}
            out["batched_vs_analysed"] = {"variants": args.baseline_variants, **batch.to_dict()}
        write_text_atomic(args.json, json.dumps(out, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
