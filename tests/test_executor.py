"""The one executor (mountopt/executor.py): ordered results, retries, killed workers, progress.

Serial and local processes here; Dask's LocalCluster in tests/test_executor_dask.py.
"""

from __future__ import annotations

import numpy as np
import pytest

import executor_helpers as helpers
from mountopt import executor
from mountopt.executor import ExecutorSettings, TaskFailed, run_tasks

SERIAL = ExecutorSettings("serial")
PROCESSES = ExecutorSettings("processes", workers=2)


def _seeded_tasks(n=7):
    return [(i, 1000 + i) for i in range(n)]


def _same(a, b):
    return len(a) == len(b) and all(i == j and np.array_equal(x, y)
                                    for (i, x), (j, y) in zip(a, b))


@pytest.mark.parametrize("settings", [SERIAL, PROCESSES], ids=["serial", "processes"])
def test_results_come_back_in_task_order_bit_for_bit(settings):
    tasks = _seeded_tasks()
    expected = [helpers.seeded(t) for t in tasks]
    assert _same(run_tasks(helpers.seeded, tasks, settings=settings), expected)


def test_progress_counts_every_completion_once():
    totals = set()
    seen, log = _progress_log()
    run_tasks(helpers.seeded, _seeded_tasks(9), settings=PROCESSES,
              progress=lambda done, total, index, result: (totals.add(total),
                                                           log(done, total, index, result)))
    assert _reported_once_each(seen, 9) and totals == {9}


@pytest.mark.parametrize("settings", [SERIAL, PROCESSES], ids=["serial", "processes"])
def test_a_task_that_fails_once_is_retried(settings, tmp_path):
    tasks = [(i, 1000 + i, str(tmp_path / f"marker-{i}")) for i in range(4)]
    results = run_tasks(helpers.fails_once, tasks, settings=settings, retries=1)
    assert _same(results, [helpers.seeded((i, s)) for i, s, _ in tasks])


@pytest.mark.parametrize("settings", [SERIAL, PROCESSES], ids=["serial", "processes"])
def test_a_task_that_always_fails_is_named_after_its_retries(settings, tmp_path):
    count = tmp_path / "count"
    tasks = [(i, str(count)) for i in range(1)]
    with pytest.raises(TaskFailed) as info:
        run_tasks(helpers.always_fails, tasks, settings=settings, names=["variant 7"], retries=2)
    assert str(info.value).startswith("task 'variant 7' failed after 3 attempts: ValueError: "
                                      "task 0 cannot be done")
    assert count.read_text() == "xxx"  # the first attempt and two retries, no more


@pytest.mark.parametrize("settings", [SERIAL, PROCESSES], ids=["serial", "processes"])
def test_an_input_error_in_a_task_is_raised_as_it_is_without_retry(settings, tmp_path):
    from mountopt.errors import MountoptError

    count = tmp_path / "count"
    with pytest.raises(MountoptError) as info:
        run_tasks(helpers.refuses_if_victim, [(3, 1003, 3, str(count))], settings=settings,
                  retries=2)
    assert not isinstance(info.value, TaskFailed)
    assert str(info.value) == "variant 3: key 'x': got -1; expected ≥ 0"
    assert count.read_text() == "x"  # one attempt: the same input fails the same way again


@pytest.mark.parametrize("victim, n", [(3, 8), (0, 60)], ids=["mid-batch", "while-submitting"])
def test_a_killed_worker_loses_no_task_and_counts_none_twice(tmp_path, victim, n):
    tasks, runs = helpers.marked_tasks(tmp_path, n, victim, 1000)
    seen, progress = _progress_log()
    results = run_tasks(helpers.dies_once, tasks, settings=PROCESSES, retries=1,
                        progress=progress)
    assert _same(results, [helpers.seeded((i, s)) for i, s, _, _ in tasks])
    assert _reported_once_each(seen, n)
    ran = [int(line) for line in runs.read_text().split()]
    assert ran.count(victim) == 2  # the attempt that killed its worker, then the re-run
    # and the pool works again afterwards
    assert _same(run_tasks(helpers.seeded, _seeded_tasks(3), settings=PROCESSES),
                 [helpers.seeded(t) for t in _seeded_tasks(3)])


def test_a_task_that_kills_every_worker_is_named():
    # two attempts in the pool (the first and its retry), the third alone
    with pytest.raises(TaskFailed, match=r"task 'variant 1' failed after 3 attempts \(the last "
                                         r"alone in a worker of its own\): BrokenProcessPool"):
        run_tasks(helpers.always_dies, [0], settings=PROCESSES, names=["variant 1"], retries=1)


@pytest.mark.parametrize("victim", [0, 3, 7])
def test_the_task_that_kills_its_workers_is_named_not_one_that_shared_its_pool(victim):
    # Every unfinished task of a broken pool fails with it, so without running the suspects
    # alone the first innocent task to run out of retries was named (seen: 'variant 5' and
    # 'variant 1' for victim 3, in two of three runs).
    tasks = [(i, 1000 + i, victim) for i in range(8)]
    with pytest.raises(TaskFailed) as info:
        run_tasks(helpers.kills_if_victim, tasks, settings=PROCESSES,
                  names=[f"variant {i}" for i in range(8)], retries=1)
    assert info.value.name == f"variant {victim}"
    assert "alone in a worker of its own" in str(info.value)


def test_a_task_that_only_shared_a_broken_pool_gets_its_result_even_without_retries(tmp_path):
    tasks, runs = helpers.marked_tasks(tmp_path, 6, 2, 1000)
    results = run_tasks(helpers.dies_once, tasks, settings=PROCESSES, retries=0)
    assert _same(results, [helpers.seeded((i, s)) for i, s, _, _ in tasks])
    ran = [int(line) for line in runs.read_text().split()]
    assert ran.count(2) == 2  # the run that killed its worker, then the one alone


def test_auto_is_serial_on_a_busy_machine_and_processes_on_a_free_one(monkeypatch):
    monkeypatch.setattr(executor, "free_cores", lambda: 1)
    assert ExecutorSettings().resolve(8) == ("serial", 1)
    monkeypatch.setattr(executor, "free_cores", lambda: 2)
    assert ExecutorSettings().resolve(8) == ("processes", 2)
    assert ExecutorSettings().resolve(1)[0] == "serial"  # one task: no pool to start
    assert ExecutorSettings(scheduler="tcp://h:8786").resolve(8) == ("dask", None)


def _auto_run(monkeypatch, min_work_s):
    """``auto`` on a free 2-core machine without a warm pool: which process ran each task."""
    import os

    monkeypatch.setattr(executor, "free_cores", lambda: 2)
    monkeypatch.setattr(executor, "AUTO_MIN_WORK_S", min_work_s)
    monkeypatch.setattr(executor, "_POOLS", {})  # no warm pool (other tests' pools untouched)
    seen = []
    try:
        results = run_tasks(helpers.process_of, list(range(5)), settings=ExecutorSettings(),
                            progress=lambda done, total, index, result:
                            seen.append((done, total, index)))
    finally:
        for pool in executor._POOLS.values():
            pool.shutdown(wait=True)
    assert [i for i, _ in results] == [0, 1, 2, 3, 4]
    assert [done for done, _, _ in seen] == [1, 2, 3, 4, 5]  # in the batch's numbering
    assert {total for _, total, _ in seen} == {5}
    assert seen[0][2] == 0 and sorted(index for *_, index in seen) == [0, 1, 2, 3, 4]
    return [pid == os.getpid() for _, pid in results]


def test_auto_keeps_a_batch_of_short_tasks_in_this_process(monkeypatch):
    # Five trivial tasks (microseconds) estimate far below a minute of work: no pool starts.
    assert _auto_run(monkeypatch, 60.0) == [True] * 5
    assert executor._POOLS == {}


def test_auto_sends_the_rest_to_processes_when_the_first_task_repays_them(monkeypatch):
    # Any estimate is >= 0 s of work: the first task ran here, the other four in workers.
    assert _auto_run(monkeypatch, 0.0) == [True, False, False, False, False]


@pytest.mark.parametrize("kwargs, message", [
    ({"kind": "threads"}, "executor kind: got 'threads'; expected one of auto, serial, "
                          "processes, dask"),
    ({"workers": 0}, "executor workers: got 0; expected an integer ≥ 1"),
    ({"kind": "serial", "scheduler": "tcp://h:1"}, "a scheduler address needs kind 'dask'"),
])
def test_bad_settings_say_what_is_allowed(kwargs, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(").replace(")", r"\)")):
        ExecutorSettings(**kwargs)


def test_no_tasks_no_work():
    assert run_tasks(helpers.seeded, [], settings=PROCESSES) == []


def test_the_command_line_reports_a_failed_task_in_one_line_with_status_1(monkeypatch, capsys):
    import mountopt.cli.analyze as command
    from mountopt.cli import main

    def run(args):
        raise TaskFailed("start 3", 2, ValueError("planted"))

    monkeypatch.setattr(command, "run", run)
    assert main(["analyze", "any.toml"]) == 1  # not 2: a failed task is not bad input
    err = capsys.readouterr().err
    assert err == ("mountopt analyze: error: task 'start 3' failed after 2 attempts: "
                   "ValueError: planted\n")


@pytest.mark.parametrize("flags, default, kind", [
    ([], "auto", "auto"), ([], "serial", "serial"),  # reproduce's default is serial
    (["--workers", "2"], "serial", "processes"), (["--executor", "auto"], "serial", "auto"),
    (["--scheduler", "tcp://h:8786"], "serial", "dask")])
def test_the_flags_give_the_commands_default_kind_only_without_a_flag(flags, default, kind):
    import argparse

    from mountopt.cli.executor_flags import add_executor_arguments, executor_settings
    from mountopt.cli.reproduce import SECTIONS_DEFAULT_EXECUTOR

    assert SECTIONS_DEFAULT_EXECUTOR == "serial"
    parser = argparse.ArgumentParser()
    add_executor_arguments(parser, default=default)
    assert executor_settings(parser.parse_args(flags), default=default).kind == kind


def test_ending_a_broken_pool_terminates_every_worker_it_still_has():
    # A worker that a submit starts while CPython cleans up a broken pool is joined without
    # being terminated (the interpreter then hangs at exit): _end_broken terminates them all.
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    pool = ProcessPoolExecutor(max_workers=1, mp_context=multiprocessing.get_context("spawn"))
    assert pool.submit(helpers.seeded, (0, 1)).result()[0] == 0
    (worker,) = pool._processes.values()
    assert worker.is_alive()  # idle, waiting for the next task
    executor._end_broken(pool)
    worker.join(timeout=30)  # SIGTERM: at once; 30 s only bounds a failure
    assert not worker.is_alive()


def test_nine_tasks_on_two_workers_go_as_chunks_of_3_2_1_1_1_1():
    assert executor._guided_chunks(list(range(9)), 2) == [[0, 1, 2], [3, 4], [5], [6], [7],
                                                          [8]]


@pytest.mark.parametrize("workers", [1, 2, 3, 4])
def test_guided_chunks_cover_every_task_once_in_order_largest_first(workers):
    per = executor.CHUNKS_PER_WORKER * workers
    for n in range(1, 400, 3):
        chunks = executor._guided_chunks(list(range(n)), workers)
        assert [i for chunk in chunks for i in chunk] == list(range(n))
        sizes = [len(chunk) for chunk in chunks]
        assert sizes == sorted(sizes, reverse=True) and max(sizes) <= executor.MAX_CHUNK
        # each is 1/(c w) of what is left, rounded up, and at most MAX_CHUNK
        assert sizes == [min(executor.MAX_CHUNK, -(-(n - sum(sizes[:k])) // per))
                         for k in range(len(sizes))]
        # the batch ends on single tasks, at least the last c w - 1 chunks (all of them for
        # n ≤ c w), so that the workers finish together
        assert set(sizes[-min(n, per - 1):]) == {1}


def _progress_log():
    seen = []
    return seen, lambda done, total, index, result: seen.append((done, index))


def _reported_once_each(seen, n):
    return [d for d, _ in seen] == list(range(1, n + 1)) and sorted(i for _, i in seen) \
        == list(range(n))


@pytest.mark.parametrize("function, retries, reruns", [
    # task 1 raises once: it alone is retried, its chunk-mates 0 and 2 ran once
    (helpers.fails_once_logged, 1, [1]),
    # task 1's result does not pickle on its first two runs: the first chunk (0, 1, 2) fails
    # as a whole and its tasks run again one by one, uncharged; task 1 fails once more on its
    # own and is retried. Had the split been charged, that retry would have been its third
    # attempt, beyond retries=1, and it would have been named instead.
    (helpers.unpicklable_twice, 1, [0, 1, 1, 2]),
], ids=["raises once", "result does not pickle twice"])
def test_a_task_that_misbehaves_inside_a_chunk_loses_nothing(tmp_path, function, retries,
                                                                  reruns):
    # 9 tasks on 2 workers: the first chunk holds tasks 0, 1 and 2
    tasks, runs = helpers.marked_tasks(tmp_path, 9, 1, 1000)
    seen, progress = _progress_log()
    results = run_tasks(function, tasks, settings=PROCESSES, retries=retries,
                        progress=progress)
    assert _same(results, [helpers.seeded((i, s)) for i, s, _, _ in tasks])
    assert sorted(int(line) for line in runs.read_text().split()) == sorted(
        list(range(9)) + reruns)
    assert _reported_once_each(seen, 9)


def test_a_chunk_whose_results_never_pickle_names_only_its_culprit():
    # task 2 shares the first chunk (0, 1, 2) with two innocent tasks: after the uncharged split
    # only task 2 fails, on its own, after 1 attempt (a charged split would make it 2)
    tasks = [(i, 1000 + i, 2) for i in range(9)]
    with pytest.raises(TaskFailed) as info:
        run_tasks(helpers.unpicklable_if_victim, tasks, settings=PROCESSES,
                  names=[f"variant {i}" for i in range(9)], retries=0)
    assert info.value.name == "variant 2"
    assert str(info.value).startswith("task 'variant 2' failed after 1 attempt: ")


def test_an_input_error_inside_a_chunk_is_raised_as_it_is_without_retry(tmp_path):
    from mountopt.errors import MountoptError

    count = tmp_path / "count"
    tasks = [(i, 1000 + i, 1, str(count)) for i in range(9)]  # task 1: in the first chunk
    with pytest.raises(MountoptError) as info:
        run_tasks(helpers.refuses_if_victim, tasks, settings=PROCESSES, retries=2)
    assert not isinstance(info.value, TaskFailed)
    assert str(info.value) == "variant 1: key 'x': got -1; expected ≥ 0"
    assert count.read_text() == "x"
