"""``mountopt pareto FILE``: the Pareto front of the terms named in ``[optimize.pareto]``.

ε-constraint sweeps with IPOPT, every point verified (``docs/pareto.md``). Writes
``results/pareto-<problem>/`` (or ``--out DIR``) atomically: ``front.csv``, ``points.csv``,
``front.json``, ``summary.md``, ``front.png`` and ``points/point-NN.toml``. Exit status: 0
when the front has at least two verified points, 1 otherwise (its tables are still written) or
when a term minimised alone has no verified optimum (nothing to sweep from, nothing written),
2 for bad input.
"""

from __future__ import annotations

from pathlib import Path

from .executor_flags import add_executor_arguments, executor_settings

HELP = ("Pareto front of 2 or 3 objective terms ([optimize.pareto]): ε-constraint sweeps with "
        "IPOPT, every point verified; tables, figure, hypervolume, a problem file per point.")


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt pareto``."""
    parser.add_argument("file", help="problem file with [optimize] and [optimize.pareto] "
                                     "(docs/pareto.md)")
    parser.add_argument("--out", metavar="DIR",
                        help="output folder (default: results/pareto-<problem name>)")
    parser.add_argument("--points", type=int, metavar="N",
                        help="2 … 50: ε values per constrained term (grid), or ε-problems in "
                             "all (adaptive); overrides [optimize.pareto] points")
    parser.add_argument("--interpolate", type=int, metavar="M",
                        help="0 … 20 verified designs on each edge between neighbouring front "
                             "points (overrides [optimize.pareto] interpolate)")
    parser.add_argument("--predict", type=int, metavar="M",
                        help="0 … 100 verified designs predicted along the tangent of each "
                             "ε-optimum on the front (overrides [optimize.pareto] predict)")
    # design.pareto.METHODS, spelled out: the parser imports nothing heavy (--help's speed)
    parser.add_argument("--method", choices=("grid", "adaptive"),
                        help="how the ε limits are placed (overrides [optimize.pareto] method)")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    parser.add_argument("--no-plots", dest="plots", action="store_false",
                        help="do not draw front.png (the tables are still written)")
    add_executor_arguments(parser)


def run(args) -> int:
    """Sweep, verify, write; return 0 (a front of ≥ 2 verified points) or 1."""
    from ..design import design_problem
    from ..design.pareto import checked_overrides, pareto_settings
    from ..io.problem_file import load_problem
    from ..pareto import pareto_front
    from ..pareto.front import PayoffFailed
    from ..report.pareto_report import write_pareto_results
    from ..report.progress import Progress
    from .checks import output_folder, plausibility

    overrides = checked_overrides("command line", flags=True, method=args.method,
                                  points=args.points, interpolate=args.interpolate,
                                  predict=args.predict)
    executor = executor_settings(args)
    problem = load_problem(args.file)
    warnings = plausibility(problem, args, "pareto")
    design = design_problem(problem)
    settings = pareto_settings(problem, design).overridden(**overrides)
    out = Path(args.out) if args.out else Path("results") / f"pareto-{design.name}"
    output_folder(out)  # before the sweep: never lose a run to a bad --out
    progress = None if args.quiet else Progress("pareto", unit="tasks")
    try:
        front = pareto_front(design, settings, executor=executor, progress=progress)
    except PayoffFailed as exc:  # a solver failure, not bad input: exit 1, nothing written
        print(f"mountopt pareto: {exc}")
        return 1
    write_pareto_results(out, problem, design, front, warnings, plots=args.plots)
    print(f"Pareto front of {', '.join(front.keys)}: {front.describe()}")
    print(f"wrote {out}/ (front.csv, points.csv, front.json, summary.md"
          f"{', front.png' if args.plots else ''}, points/point-NN.toml)")
    return 0 if len(front.front) >= 2 else 1
