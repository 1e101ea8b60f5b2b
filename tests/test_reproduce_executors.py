"""``mountopt reproduce`` writes the same files, byte for byte, on every executor.

Its four sections (Tables 3–4; Figures 4–5; Figure 7; section 4.3 with Figures 6, 8, 9) are
tasks of ``run_tasks``: serial, 2 local processes (through the command line's ``--workers 2``)
and a real Dask LocalCluster (2 worker processes) must give the same REPRODUCTION.md,
reproduction.json and PNGs (the document holds no timings, so nothing is removed before
comparing).
"""

from __future__ import annotations

from pathlib import Path

import pytest

from dask_helpers import local_cluster  # noqa: F401 - the fixture
from mountopt.executor import ExecutorSettings
from mountopt.reproduce import reproduce
from mountopt.reproduce.document import FIGURE_FILES
from mountopt.reproduce.run import SECTIONS

REPO = Path(__file__).resolve().parents[1]
PROBLEMS = REPO / "problems"
FILES = sorted([*FIGURE_FILES.values(), "REPRODUCTION.md", "reproduction.json"])


def _files(folder: Path) -> dict:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


@pytest.fixture(scope="module")
def serial(tmp_path_factory):
    """The serial run's files (also the reference of the other executors)."""
    out = tmp_path_factory.mktemp("reproduce") / "serial"
    reproduce(out, PROBLEMS, progress=False, executor=ExecutorSettings("serial"))
    files = _files(out)
    # Every file of the reproduction, beside the marker of a folder mountopt wrote.
    assert sorted(name for name in files if not name.startswith(".")) == FILES
    return files


def test_reproduce_in_local_processes_writes_the_same_files(serial, tmp_path, capsys):
    from mountopt.cli import main

    out = tmp_path / "processes"
    assert main(["reproduce", "--out", str(out), "--problems", str(PROBLEMS),
                 "--workers", "2"]) == 0
    assert _files(out) == serial
    # Progress as the sections complete: one line per section, each named once.
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("[")]
    assert sorted(line.split("]")[0] + "]" for line in lines) == [f"[{i}/4]" for i in
                                                                   range(1, 5)]
    for _, title, *_ in SECTIONS:
        assert sum(title in line for line in lines) == 1, title


def test_reproduce_on_a_local_cluster_writes_the_same_files(serial, tmp_path,
                                                            local_cluster):  # noqa: F811
    _, settings = local_cluster
    out = tmp_path / "dask"
    reproduce(out, PROBLEMS, progress=False, executor=settings)
    assert _files(out) == serial


def test_reproduce_refuses_a_bad_executor_flag_in_one_line(tmp_path, capsys):
    from mountopt.cli import main

    status = main(["reproduce", "--out", str(tmp_path / "o"), "--workers", "0"])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1, err
    assert "key '--workers': got 0; expected an integer ≥ 1" in err
    assert not (tmp_path / "o").exists()
