"""Benchmark: CPU time of each ``mountopt`` command, as the user runs it (a fresh process).

Each command runs as ``python -m mountopt …`` in a new interpreter (imports included), output
to a temporary folder, timed by ``benchmarks/method.py``: the CPU time of the child process
(user + system) beside its wall time, in ``--pairs`` interleaved pairs, min and median, the load
average before and after. The pair of each run is, with ``--baseline TREE``, the same command
run from another source tree (e.g. an earlier commit exported with ``git archive``), else
``python -c "import numpy"``, the floor any command that computes pays.

Usage::

    python benchmarks/bench_cli.py [--pairs 5] [--baseline TREE] [--json PATH]

The targets are those of docs/performance.md; the script prints them beside each measurement
but asserts nothing (times depend on the machine).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import tempfile
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from machine import describe, summary  # noqa: E402 - benchmarks/machine.py
from method import child_cpu, format_load, load_average  # noqa: E402

from mountopt.io.atomic import write_text_atomic  # noqa: E402

PROBLEMS = REPO / "problems"

# (label, arguments after "python -m mountopt", target CPU [s] from issue 16)
COMMANDS = (
    ("mountopt --help", ["--help"], 0.15),
    ("analyze paper-6cyl", ["analyze", str(PROBLEMS / "paper-6cyl.toml")], 0.3),
    ("analyze paper-6cyl --coupling", ["analyze", str(PROBLEMS / "paper-6cyl.toml"),
                                       "--coupling", "--out", "{out}/coupling"], 1.5),
    ("analyze paper-6cyl --coupling --no-plots",
     ["analyze", str(PROBLEMS / "paper-6cyl.toml"), "--coupling", "--no-plots",
      "--out", "{out}/coupling-np"], None),
    ("solve paper-4cyl-tra", ["solve", str(PROBLEMS / "paper-4cyl-tra.toml"), "--quiet",
                              "--out", "{out}/solve"], 1.0),
    ("solve paper-4cyl-tra --no-plots", ["solve", str(PROBLEMS / "paper-4cyl-tra.toml"),
                                         "--quiet", "--no-plots", "--out", "{out}/solve-np"],
     None),
    ("reproduce", ["reproduce", "--quiet", "--problems", str(PROBLEMS),
                   "--out", "{out}/paper"], 3.0),
)


def _env(tree: Path, pycache: str) -> dict:
    """The child's environment: what the user gets.

    BLAS threads are not pinned. Bytecode is cached, as in an installed package (``pip
    install`` byte-compiles): ``PYTHONDONTWRITEBYTECODE``, which some shells and sandboxes set,
    would make every run compile mountopt's modules from source (about 0.05-0.1 s of CPU per
    command). The cache goes to ``pycache`` (``PYTHONPYCACHEPREFIX``, a scratch folder, so no
    ``__pycache__`` is written into the trees); the untimed first pair fills it.
    """
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONPATH=str(tree), PYTHONPYCACHEPREFIX=pycache)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    return env


def _supports(tree: Path, args: list) -> bool:
    """Whether ``tree``'s CLI knows every flag of ``args`` (--no-plots is new)."""
    if "--no-plots" not in args:
        return True
    source = "".join(p.read_text(encoding="utf-8") for p in (tree / "mountopt" / "cli").glob("*.py"))
    return "--no-plots" in source


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=5, help="interleaved pairs (≥ 5)")
    parser.add_argument("--baseline", type=Path, metavar="TREE",
                        help="source tree to compare with (its mountopt/ is run instead)")
    parser.add_argument("--only", nargs="+", metavar="LABEL", help="run only these commands")
    parser.add_argument("--json", metavar="PATH")
    args = parser.parse_args(argv)
    machine = describe("numpy", "scipy", "matplotlib", "casadi")
    load_before = load_average()
    print(f"machine: {summary(machine)}")
    base_label = f"baseline tree {args.baseline}" if args.baseline else 'python -c "import numpy"'
    print(f"{args.pairs} interleaved pairs per command; pair: {base_label}; CPU = user + system "
          "of the child [s]; bytecode cached (PYTHONPYCACHEPREFIX in a scratch folder)\n")
    header = (f"| command | target CPU [s] | CPU min [s] | CPU median [s] | wall median [s] | "
              f"{'baseline' if args.baseline else 'import numpy'} CPU min [s] | "
              f"{'baseline' if args.baseline else 'import numpy'} CPU median [s] | "
              f"{'baseline / this (CPU median)' if args.baseline else 'exit status'} |")
    print(header)
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    rows = []
    with tempfile.TemporaryDirectory() as scratch:
        for who in ("ours", "theirs"):
            os.mkdir(os.path.join(scratch, who))
        pycache = os.path.join(scratch, "pycache")
        for label, command, target in COMMANDS:
            if args.only and label not in args.only:
                continue
            # Separate output folders: a tree may refuse a folder the other one wrote.
            mine_args = [a.replace("{out}", os.path.join(scratch, "ours")) for a in command]
            their_args = [a.replace("{out}", os.path.join(scratch, "theirs")) for a in command]
            ours = [sys.executable, "-m", "mountopt", *mine_args]
            if args.baseline is not None:
                theirs = ([sys.executable, "-m", "mountopt", *their_args]
                          if _supports(args.baseline, command) else None)
                their_env = _env(args.baseline, pycache)
            else:
                theirs, their_env = [sys.executable, "-c", "import numpy"], _env(REPO, pycache)
            mine, base, statuses = [], [], set()
            for i in range(args.pairs + 1):  # the first pair warms the file cache, untimed
                order = [("ours", ours, _env(REPO, pycache)), ("theirs", theirs, their_env)]
                for who, cmd, env in (order if i % 2 == 0 else order[::-1]):
                    if cmd is None:
                        continue
                    cpu, wall, status = child_cpu(cmd, env=env, cwd=scratch)
                    if i == 0:
                        continue
                    (mine if who == "ours" else base).append((cpu, wall))
                    statuses.add(status if who == "ours" else f"baseline {status}")
            row = {"command": label, "arguments": mine_args, "target_cpu_s": target,
                   "cpu_s": [c for c, _ in mine], "wall_s": [w for _, w in mine],
                   "baseline_cpu_s": [c for c, _ in base],
                   "exit_status": sorted(map(str, statuses))}
            cpu_min, cpu_med = min(row["cpu_s"]), statistics.median(row["cpu_s"])
            wall_med = statistics.median(row["wall_s"])
            if base:
                b_min, b_med = min(row["baseline_cpu_s"]), statistics.median(row["baseline_cpu_s"])
                b_text = f"{b_min:.3f} | {b_med:.3f}"
            else:
                b_min = b_med = None
                b_text = "n/a | n/a"
            exits = ", ".join(sorted(map(str, statuses)))
            last = f"{b_med / cpu_med:.2f}× (exit {exits})" if args.baseline and b_med else exits
            print(f"| {label} | {target if target is not None else '-'} | {cpu_min:.3f} | "
                  f"{cpu_med:.3f} | {wall_med:.3f} | {b_text} | {last} |", flush=True)
            rows.append(row)
    load_after = load_average()
    print(f"\n{format_load(load_before, load_after)}")
    if args.json:
        machine.update(load_average_before=load_before, load_average_after=load_after)
        write_text_atomic(args.json, json.dumps({"machine": machine, "pairs": args.pairs,
                                               "baseline": str(args.baseline or ""),
                                               "rows": rows}, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
