"""Task functions for the executor tests: top-level, so that worker processes import them.

Each takes plain data (its seed included) and may leave a marker file to behave differently on
its first attempt (a raised error, or the death of the worker process under it), which is how the
tests plant a flaky task or a killed worker without timing games.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


def seeded(task) -> tuple:
    """``(index, three numbers from default_rng(seed))``: the task's own randomness only."""
    index, seed = task
    return index, np.random.default_rng(seed).random(3)


def fails_once(task):
    """Raise on the first attempt (no marker yet), then return ``seeded`` of the task."""
    index, seed, marker = task
    marker = Path(marker)
    if not marker.exists():
        marker.write_text("failed once", encoding="utf-8")
        raise RuntimeError(f"planted failure of task {index}")
    return seeded((index, seed))


def always_fails(task):
    """Raise, always, counting the attempts in ``count_file``."""
    index, count_file = task
    with open(count_file, "a", encoding="utf-8") as handle:
        handle.write("x")
    raise ValueError(f"task {index} cannot be done")


def dies_once(task):
    """Kill the worker process under this task on its first attempt (``os._exit``); a plain
    ``seeded`` result afterwards. Runs once per attempt: ``runs`` counts them (tasks from
    :func:`marked_tasks`)."""
    index, seed, marker, runs = task
    with open(runs, "a", encoding="utf-8") as handle:
        handle.write(f"{index}\n")
    marker = Path(marker)
    if not marker.exists():
        try:
            fd = os.open(marker, os.O_CREAT | os.O_EXCL | os.O_WRONLY)
        except FileExistsError:
            pass
        else:
            os.close(fd)
            os._exit(17)  # the worker dies, as under the out-of-memory killer
    return seeded((index, seed))


def always_dies(task):
    """Kill the worker process under this task on every attempt."""
    os._exit(17)


def process_of(task) -> tuple:
    """``(index, the id of the process that ran the task)``."""
    return task, os.getpid()


def kills_if_victim(task):
    """Kill the worker process on every attempt of the task whose index is ``victim``; the
    others return ``seeded`` of themselves (they only share its pool)."""
    index, seed, victim = task
    if index == victim:
        os._exit(17)
    return seeded((index, seed))


def fails_once_logged(task):
    """:func:`fails_once`, recording every run (its index, a line each) in ``runs``."""
    index, seed, marker, runs = task
    with open(runs, "a", encoding="utf-8") as handle:
        handle.write(f"{index}\n")
    return fails_once((index, seed, marker))


def unpicklable_if_victim(task):
    """A result that cannot be pickled (a lock) for the task whose index is ``victim``, on every
    attempt; ``seeded`` of the others."""
    import threading

    index, seed, victim = task
    if index == victim:
        return threading.Lock()
    return seeded((index, seed))


def unpicklable_twice(task):
    """A result that cannot be pickled (a lock) on the first two runs of the task whose marker
    counts them (the one that finds no marker at first); ``seeded`` afterwards and for the
    others. Every run is recorded in ``runs``."""
    import threading

    index, seed, marker, runs = task
    with open(runs, "a", encoding="utf-8") as handle:
        handle.write(f"{index}\n")
    marker = Path(marker)
    unpicklable_so_far = len(marker.read_text()) if marker.exists() else 0
    if unpicklable_so_far < 2 and not marker.name.startswith("never-"):
        marker.write_text("x" * (unpicklable_so_far + 1), encoding="utf-8")
        return threading.Lock()
    return seeded((index, seed))


def refuses_if_victim(task):
    """A MountoptError (an input's error) from the task whose index is ``victim``, counting its
    attempts in ``count_file``; ``seeded`` of the others."""
    from mountopt.errors import MountoptError

    index, seed, victim, count_file = task
    if index == victim:
        with open(count_file, "a", encoding="utf-8") as handle:
            handle.write("x")
        raise MountoptError(f"variant {index}: key 'x': got -1; expected ≥ 0")
    return seeded((index, seed))


def marked_tasks(folder, n: int, victim: int, first_seed: int) -> tuple:
    """``(tasks, runs)``: ``n`` tasks ``(index, seed, marker, runs)`` in which only the task
    ``victim`` finds no marker (its first attempt misbehaves), seeds from ``first_seed``, and
    the file that records every run."""
    folder = Path(folder)
    runs = folder / "runs"
    tasks = [(i, first_seed + i, str(folder / ("marker" if i == victim else f"never-{i}")),
              str(runs)) for i in range(n)]
    for i in range(n):
        if i != victim:
            (folder / f"never-{i}").write_text("")
    return tasks, runs
