"""Multi-start of ``solve`` and ``identify``: the same result on every executor, bit for bit.

Serial, local processes (2 workers) and a real Dask LocalCluster (2 worker processes) run the
same starts; everything the run reports (each start, the verified optimum, the JSON documents
the CLI writes) is equal exactly, apart from the wall times, which are removed before comparing.
"""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dask_helpers import local_cluster  # noqa: F401 - the fixture
import mountopt
from mountopt.design import design_problem
from mountopt.executor import ExecutorSettings
from mountopt.identify import identify_document
from mountopt.identify.run import identify
from mountopt.nlp.solve import solve_layout
from mountopt.report.json_document import dumps_json

REPO = Path(__file__).resolve().parents[1]
SERIAL = ExecutorSettings("serial")
PROCESSES = ExecutorSettings("processes", workers=2)


def without_timings(value):
    """A JSON-ready value with every ``*seconds*`` key removed (timings differ run to run)."""
    if isinstance(value, dict):
        return {k: without_timings(v) for k, v in value.items() if "seconds" not in k}
    if isinstance(value, list):
        return [without_timings(v) for v in value]
    return value


def _solve_view(result) -> dict:
    return without_timings({"status": result.status, "message": result.message,
                            "x": result.x.tolist(),
                            "starts": [r.to_dict() for r in result.starts],
                            "checks": [(c.title, c.value, c.margin)
                                       for c in result.verification.checks],
                            # the chosen start's analysis (sent as bytes by a worker) and the
                            # design vehicle of the optimum
                            "frequencies_hz":
                                result.verification.analysis.grounded.frequencies_hz.tolist(),
                            "terms": result.verification.terms,
                            "mounts_m": [m.position.tolist() for m in result.vehicle.mounts],
                            "stats": result.stats})


def _identify_view(result) -> str:
    return json.dumps(without_timings(json.loads(dumps_json(identify_document(result)))))


@pytest.fixture(scope="module")
def layout_problem():
    return design_problem(mountopt.load_problem(REPO / "problems" / "paper-4cyl-tra.toml"))


@pytest.fixture(scope="module")
def layout_serial(layout_problem):
    return _solve_view(solve_layout(layout_problem, starts=5, seed=3, progress=False,
                                    executor=SERIAL))


@pytest.fixture(scope="module")
def identify_problem():
    return mountopt.load_problem(REPO / "problems" / "identify" / "paper-4cyl-chassis.toml")


@pytest.fixture(scope="module")
def identify_serial(identify_problem):
    return _identify_view(identify(identify_problem, starts=3, executor=SERIAL))


def test_solve_multistart_in_processes_equals_serial(layout_problem, layout_serial):
    result = solve_layout(layout_problem, starts=5, seed=3, progress=False, executor=PROCESSES)
    assert _solve_view(result) == layout_serial


def test_solve_multistart_on_a_local_cluster_equals_serial(layout_problem, layout_serial,
                                                           local_cluster):  # noqa: F811
    _, settings = local_cluster
    result = solve_layout(layout_problem, starts=5, seed=3, progress=False, executor=settings)
    assert _solve_view(result) == layout_serial


def test_identify_multistart_in_processes_equals_serial(identify_problem, identify_serial):
    assert _identify_view(identify(identify_problem, starts=3, executor=PROCESSES)) \
        == identify_serial


def test_identify_multistart_on_a_local_cluster_equals_serial(identify_problem, identify_serial,
                                                              local_cluster):  # noqa: F811
    _, settings = local_cluster
    assert _identify_view(identify(identify_problem, starts=3, executor=settings)) \
        == identify_serial


def test_progress_lines_reach_every_start_in_processes(layout_problem, capsys):
    solve_layout(layout_problem, starts=4, seed=3, progress=True, executor=PROCESSES)
    lines = [line for line in capsys.readouterr().err.splitlines() if line.startswith("start ")]
    assert sorted(line.split()[1] for line in lines) == ["1/4", "2/4", "3/4", "4/4"]


def test_solve_cli_writes_the_same_files_whatever_the_executor(tmp_path):
    from mountopt.cli import main

    outputs = {}
    for flags in (["--executor", "serial"], ["--workers", "2"]):
        out = tmp_path / flags[-1]
        status = main(["solve", str(REPO / "problems" / "paper-4cyl-tra.toml"), "--out",
                       str(out), "--no-plots", "--quiet", "--starts", "4", *flags])
        assert status == 0
        outputs[flags[-1]] = out
    a, b = outputs["serial"], outputs["2"]
    names = sorted(p.name for p in a.iterdir())
    assert names == sorted(p.name for p in b.iterdir())
    for name in names:
        if name == "report.json":
            assert without_timings(json.loads((a / name).read_text())) == \
                without_timings(json.loads((b / name).read_text()))
        elif name == "summary.md":  # its table of starts has a "time [s]" column
            assert _without_time_column((a / name).read_text()) == \
                _without_time_column((b / name).read_text())
        else:
            assert (a / name).read_bytes() == (b / name).read_bytes(), name


def _without_time_column(summary: str) -> str:
    lines = summary.splitlines()
    header = next(i for i, line in enumerate(lines) if "| time [s] |" in line)
    column = lines[header].split("|").index(" time [s] ")
    out = []
    for i, line in enumerate(lines):
        if i > header + 1 and line.startswith("| "):
            cells = line.split("|")
            cells[column] = " (time) "
            line = "|".join(cells)
        elif i > header + 1:
            header = len(lines)  # the table has ended
        out.append(line)
    return "\n".join(out)


@pytest.mark.parametrize("argv, message", [
    (["--workers", "0"], "key '--workers': got 0; expected an integer ≥ 1"),
    (["--executor", "serial", "--scheduler", "tcp://h:1"],
     "a Dask scheduler needs --executor dask (got --executor serial)"),
])
def test_bad_executor_flags_are_one_line(argv, message, capsys, tmp_path):
    from mountopt.cli import main

    status = main(["solve", str(REPO / "problems" / "paper-4cyl-tra.toml"), "--out",
                   str(tmp_path / "o"), *argv])
    err = capsys.readouterr().err.strip()
    assert status == 2 and len(err.splitlines()) == 1 and message in err, err
