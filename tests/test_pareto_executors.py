"""A Pareto front is the same on every executor: serial, local processes and a real Dask
LocalCluster (worker processes) give the same points, terms, front and files, bit for bit apart
from the timings (the payoff rows and the chains are the tasks; docs/pareto.md)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from dask_helpers import local_cluster  # noqa: F401 - the fixture
import mountopt
from mountopt.design import design_problem
from mountopt.design.pareto import ParetoSettings
from mountopt.executor import ExecutorSettings
from mountopt.report.json_document import dumps_json
from mountopt.report.pareto_report import pareto_document
from test_multistart_executors import without_timings

pytest.importorskip("casadi")
from mountopt.pareto import pareto_front  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
SETTINGS = ParetoSettings((0, 1, 2), 2)  # 3 payoff rows and 2 chains of 2 points: 5 tasks


def _view(problem, design, front) -> dict:
    document = json.loads(dumps_json(pareto_document(problem, design, front)))
    return without_timings({"document": document,
                            "x": [p.x.tolist() for p in front.points],
                            "starts": [[r.to_dict() for r in p.result.starts]
                                       for p in front.points],
                            "evaluations": [[r.evaluations for r in p.result.starts]
                                            for p in front.points]})


@pytest.fixture(scope="module")
def shipped():
    problem = mountopt.load_problem(REPO / "problems" / "pareto-4cyl.toml")
    return problem, design_problem(problem)


@pytest.fixture(scope="module")
def serial_view(shipped):
    problem, design = shipped
    front = pareto_front(design, SETTINGS, executor=ExecutorSettings("serial"))
    assert len(front.front) >= 3  # a front worth comparing
    return _view(problem, design, front)


def test_local_processes_give_the_serial_front(shipped, serial_view):
    problem, design = shipped
    seen = []
    front = pareto_front(design, SETTINGS, executor=ExecutorSettings("processes", workers=2),
                         progress=lambda done, total, text: seen.append((done, total)))
    assert _view(problem, design, front) == serial_view
    assert seen == [(1, 3), (2, 3), (3, 3), (1, 2), (2, 2)]  # as the tasks complete


def test_a_dask_local_cluster_gives_the_serial_front(shipped, serial_view, local_cluster):  # noqa: F811
    problem, design = shipped
    _, settings = local_cluster
    front = pareto_front(design, SETTINGS, executor=settings)
    assert _view(problem, design, front) == serial_view


ADAPTIVE = ParetoSettings((0, 1, 2), 3, "adaptive", predict=4)  # 3 payoff tasks, then 3
# placed ε-problems and 4 designs predicted along the tangent of each ε-optimum on the front


def test_a_dask_local_cluster_gives_the_serial_adaptive_front(shipped, local_cluster):  # noqa: F811
    problem, design = shipped
    _, settings = local_cluster
    serial = pareto_front(design, ADAPTIVE, executor=ExecutorSettings("serial"))
    dask = pareto_front(design, ADAPTIVE, executor=settings)
    assert sum(p.role == "epsilon" for p in serial.points) == 3
    assert _view(problem, design, dask) == _view(problem, design, serial)
