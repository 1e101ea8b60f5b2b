"""A study gives the same table on every executor, and a killed Dask worker loses no row."""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np
import pytest

from dask_helpers import local_cluster  # noqa: F401 - the fixture
import mountopt
from mountopt.executor import ExecutorSettings
from mountopt.studies import read_study, run_study

REPO = Path(__file__).resolve().parents[1]
SERIAL = ExecutorSettings("serial")
PROCESSES = ExecutorSettings("processes", workers=2)


def _equal(a, b) -> bool:
    return list(a.columns) == list(b.columns) and all(
        np.array_equal(a.columns[n], b.columns[n], equal_nan=a.columns[n].dtype.kind == "f")
        for n in a.columns)


@pytest.fixture(scope="module")
def mounts():
    """The shipped factorial study (one analysis per variant, 256 variants in 11 tasks)."""
    problem = mountopt.load_problem(REPO / "problems" / "study-4cyl-mounts.toml")
    return problem, run_study(problem, executor=SERIAL)


@pytest.fixture(scope="module")
def rates():
    """The shipped rate study cut to 6000 variants: 3 batched tasks."""
    problem = mountopt.load_problem(REPO / "problems" / "study-4cyl-rates.toml")
    spec = dataclasses.replace(read_study(problem), count=6000)
    return problem, spec, run_study(problem, spec, executor=SERIAL)


@pytest.fixture(scope="module")
def loads():
    """The shipped load study (rate curves, load-case factors) cut to 60 variants: 3 tasks."""
    problem = mountopt.load_problem(REPO / "problems" / "study-4cyl-loads.toml")
    spec = dataclasses.replace(read_study(problem), count=60)
    return problem, spec, run_study(problem, spec, executor=SERIAL)


def test_a_study_in_processes_equals_serial(mounts, rates, loads):
    problem, serial = mounts
    assert _equal(run_study(problem, executor=PROCESSES), serial)
    for problem, spec, serial in (rates, loads):
        assert _equal(run_study(problem, spec, executor=PROCESSES), serial)


def test_a_study_on_a_local_cluster_equals_serial(mounts, rates, loads,
                                                  local_cluster):  # noqa: F811
    _, settings = local_cluster
    problem, serial = mounts
    assert _equal(run_study(problem, executor=settings), serial)
    for problem, spec, serial in (rates, loads):
        assert _equal(run_study(problem, spec, executor=settings), serial)


def test_a_killed_dask_worker_in_the_middle_of_a_study_loses_no_row(mounts, local_cluster):  # noqa: F811
    distributed = pytest.importorskip("distributed")
    cluster, settings = local_cluster
    problem, serial = mounts
    with distributed.Client(cluster.scheduler_address, set_as_default=False) as client:
        client.wait_for_workers(2)
        before = client.run(os.getpid)
        victim = max(before.values())
        killed = []

        def progress(done, total):
            if not killed:  # the first block is back: the others are running or queued
                os.kill(victim, 9)
                killed.append(done)

        result = run_study(problem, executor=settings, progress=progress)
        client.wait_for_workers(2)
        after = client.run(os.getpid)
    assert killed and killed[0] < serial.rows  # the worker died in the middle of the study
    assert victim not in after.values()
    assert _equal(result, serial)  # every row, once, in order, the same numbers
