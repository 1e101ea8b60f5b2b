"""Each command imports only the heavy modules it needs (docs/performance.md).

Every case runs the command in a fresh interpreter and lists which of the heavy modules ended up
in ``sys.modules``. No timing is asserted (speed is measured by benchmarks/bench_cli.py); what is
pinned here is the import structure that the timings rest on.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PROBLEMS = REPO / "problems"

HEAVY = ("numpy", "scipy", "scipy.linalg", "matplotlib", "matplotlib.pyplot", "casadi", "cvxpy",
         "numpy.f2py", "numba")

_DRIVER = """
import contextlib, io, json, sys
from mountopt.cli import main
out = io.StringIO()
with contextlib.redirect_stdout(out), contextlib.redirect_stderr(out):
    try:
        status = main(sys.argv[1:])
    except SystemExit as exc:
        status = exc.code
print(json.dumps({"status": status, "output": out.getvalue(),
                  "loaded": [m for m in json.loads(HEAVY) if m in sys.modules]}))
"""


def _imports(args, cwd) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
               MPLBACKEND="Agg")
    driver = _DRIVER.replace("json.loads(HEAVY)", repr(list(HEAVY)))
    done = subprocess.run([sys.executable, "-c", driver, *args], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=300, check=True)
    return json.loads(done.stdout.splitlines()[-1])


# (arguments, modules it must not import, modules it must import)
CASES = {
    "help": (["--help"], HEAVY, ()),
    "version": (["--version"], HEAVY, ()),
    # No scipy.linalg (0.3 s): the eigenproblems call its LAPACK drivers through
    # mountopt.lapack, which loads scipy.linalg._flapack alone (the same digits, test_lapack.py).
    "analyze": (["analyze", str(PROBLEMS / "paper-6cyl.toml")],
                ("scipy.linalg", "matplotlib", "casadi", "cvxpy", "numba"), ("numpy",)),
    "analyze json": (["analyze", str(PROBLEMS / "paper-6cyl.toml"), "--json", "-"],
                     ("scipy.linalg", "matplotlib", "casadi", "cvxpy", "numba"), ("numpy",)),
    "analyze coupling no plots": (
        ["analyze", str(PROBLEMS / "paper-6cyl.toml"), "--coupling", "--no-plots", "--out", "c"],
        ("scipy.linalg", "matplotlib", "casadi", "cvxpy", "numba"), ("numpy",)),
    "analyze coupling": (
        ["analyze", str(PROBLEMS / "paper-6cyl.toml"), "--coupling", "--out", "c",
         "--points", "50"],
        ("scipy.linalg", "matplotlib.pyplot", "casadi", "cvxpy", "numba"), ("matplotlib",)),
    "solve no plots": (
        ["solve", str(PROBLEMS / "paper-4cyl-tra.toml"), "--quiet", "--no-plots", "--out", "s"],
        ("scipy.linalg", "matplotlib", "cvxpy"), ("casadi",)),
    "solve": (["solve", str(PROBLEMS / "paper-4cyl-tra.toml"), "--quiet", "--out", "s"],
              ("scipy.linalg", "matplotlib.pyplot", "cvxpy"), ("casadi", "matplotlib")),
    "reproduce help": (["reproduce", "--help"], HEAVY, ()),
}


@pytest.mark.parametrize("name", list(CASES))
def test_command_imports_only_what_it_needs(name, tmp_path):
    args, absent, present = CASES[name]
    run = _imports(args, tmp_path)
    assert run["status"] in (0, None), run["output"]
    loaded = set(run["loaded"])
    assert not loaded & set(absent), f"{name} imported {sorted(loaded & set(absent))}"
    assert set(present) <= loaded, f"{name} did not import {sorted(set(present) - loaded)}"


def test_no_plots_writes_no_png(tmp_path):
    run = _imports(["analyze", str(PROBLEMS / "paper-6cyl.toml"), "--coupling", "--no-plots",
                    "--out", "c", "--points", "40"], tmp_path)
    assert run["status"] in (0, None), run["output"]
    written = sorted(p.name for p in (tmp_path / "c").iterdir())
    assert written == [".mountopt-results", "coupling.json"]  # the marker and the document


def test_no_plots_needs_coupling(tmp_path):
    run = _imports(["analyze", str(PROBLEMS / "paper-6cyl.toml"), "--no-plots"], tmp_path)
    assert run["status"] == 2
    assert "--no-plots" in run["output"] and "only applies with --coupling" in run["output"]


def test_import_mountopt_is_light_and_complete():
    """``import mountopt`` loads no heavy module; every public name still resolves."""
    code = ("import sys, mountopt; light = [m for m in %r if m in sys.modules]; "
            "names = [getattr(mountopt, n) for n in mountopt.__all__]; "
            "print(light, len(names), mountopt.__version__)" % (HEAVY,))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]))
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         timeout=120, check=True).stdout.split()
    assert out[0] == "[]"
    import mountopt

    assert int(out[1]) == len(mountopt.__all__)
    assert out[2] == mountopt.__version__


_BLAS_DRIVER = """
import contextlib, io, os, sys
from mountopt.cli import main
sys.argv = ["mountopt", *sys.argv[1:]]
with contextlib.redirect_stdout(io.StringIO()):
    try:
        status = main()  # argv None: this process is the command
    except SystemExit as exc:
        status = exc.code
print(status, os.environ.get("OPENBLAS_NUM_THREADS", "unset"))
"""


@pytest.mark.parametrize("args, user, expected", [
    (["analyze", str(PROBLEMS / "paper-6cyl.toml")], None, "1"),
    (["analyze", str(PROBLEMS / "paper-6cyl.toml")], "2", "2"),  # the user's choice is kept
    (["--version"], None, "unset"),
    (["solve", "--help"], None, "unset"),  # IPOPT's trajectory moves at round-off with it
])
def test_one_blas_thread_only_where_results_cannot_change(args, user, expected, tmp_path):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
               MPLBACKEND="Agg")
    env.pop("OPENBLAS_NUM_THREADS", None)
    if user is not None:
        env["OPENBLAS_NUM_THREADS"] = user
    done = subprocess.run([sys.executable, "-c", _BLAS_DRIVER, *args], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300, check=True)
    status, threads = done.stdout.split()[-2:]
    assert status in ("0", "None") and threads == expected
