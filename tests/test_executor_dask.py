"""The Dask executor on a real LocalCluster of worker processes: order, retries, killed workers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import executor_helpers as helpers
from dask_helpers import local_cluster  # noqa: F401 - the fixture
from mountopt.executor import ExecutorSettings, TaskFailed, run_tasks


def _same(a, b):
    return len(a) == len(b) and all(i == j and np.array_equal(x, y)
                                    for (i, x), (j, y) in zip(a, b))


def test_results_in_task_order_equal_serial(local_cluster):  # noqa: F811
    _, settings = local_cluster
    tasks = [(i, 50 + i) for i in range(9)]
    seen = []
    results = run_tasks(helpers.seeded, tasks, settings=settings,
                        progress=lambda done, total, index, result: seen.append(done))
    assert _same(results, [helpers.seeded(t) for t in tasks])
    assert seen == list(range(1, 10))


def test_a_failing_task_is_retried_then_named(local_cluster, tmp_path):  # noqa: F811
    _, settings = local_cluster
    tasks = [(i, 50 + i, str(tmp_path / f"m{i}")) for i in range(3)]
    assert _same(run_tasks(helpers.fails_once, tasks, settings=settings, retries=1),
                 [helpers.seeded((i, s)) for i, s, _ in tasks])
    with pytest.raises(TaskFailed, match="task 'variant 2' failed after 2 attempts: "
                                         "ValueError: task 0 cannot be done"):
        run_tasks(helpers.always_fails, [(0, str(tmp_path / "count"))], settings=settings,
                  names=["variant 2"], retries=1)


def test_a_killed_dask_worker_loses_no_task(local_cluster, tmp_path):  # noqa: F811
    _, settings = local_cluster
    tasks, runs = helpers.marked_tasks(tmp_path, 10, 4, 50)
    results = run_tasks(helpers.dies_once, tasks, settings=settings)
    assert _same(results, [helpers.seeded((i, s)) for i, s, _, _ in tasks])
    ran = [int(line) for line in runs.read_text().split()]
    assert ran.count(4) == 2  # killed under it once, then re-run by the scheduler


def test_a_local_cluster_of_n_workers_is_started_for_workers_n():
    pytest.importorskip("distributed")
    from mountopt import executor

    tasks = [(i, 7 + i) for i in range(4)]
    try:
        results = run_tasks(helpers.seeded, tasks, settings=ExecutorSettings("dask", workers=1))
        assert _same(results, [helpers.seeded(t) for t in tasks])
        assert len(executor._CLUSTERS["local-1"].workers) == 1
    finally:
        executor._CLIENTS.pop("local-1").close()
        executor._CLUSTERS.pop("local-1").close()


def test_an_unreachable_scheduler_is_one_line(monkeypatch, capsys, tmp_path):
    pytest.importorskip("distributed")
    from mountopt import executor
    from mountopt.cli import main

    monkeypatch.setattr(executor, "CONNECT_TIMEOUT_S", 0.5)  # nothing listens on port 1
    study = Path(__file__).resolve().parents[1] / "problems" / "study-4cyl-mounts.toml"
    status = main(["study", str(study), "-o", str(tmp_path / "o"), "--scheduler",
                   "tcp://127.0.0.1:1"])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1, err
    assert err.startswith("mountopt study: error: cannot reach the Dask scheduler "
                          "'tcp://127.0.0.1:1' within 0.5 s")
