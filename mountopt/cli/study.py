"""``mountopt study FILE``: a parameter study of a problem file's ``[study]`` section.

Writes ``results/<problem>/`` (or ``-o/--out DIR``) atomically: ``study.csv`` (and
``study.parquet`` when pyarrow is installed), ``study.json`` and the figures ``scatter.png``
and ``parallel.png``. Exit status 0, or 2 for bad input (docs/studies.md).
"""

from __future__ import annotations

from pathlib import Path

HELP = ("Parameter study ([study] section): a full-factorial, Latin-hypercube or Sobol design "
        "over rates, curve scales, positions, angles, masses and load-case parameters; every "
        "output of the analysis and the load cases in one table.")


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt study``."""
    from .executor_flags import add_executor_arguments

    parser.add_argument("file", help="problem file with a [study] section (docs/studies.md)")
    parser.add_argument("-o", "--out", metavar="DIR",
                        help="output folder (default: results/<problem name>)")
    parser.add_argument("--no-plots", dest="plots", action="store_false",
                        help="write no PNGs (scatter.png, parallel.png); the tables are still "
                             "written")
    parser.add_argument("--no-batch", dest="batched", action="store_false", default=None,
                        help="analyse every variant in full even when only mount rates vary "
                             "(the reference the batched path is tested against)")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")
    add_executor_arguments(parser)


def run(args) -> int:
    """Run the study, write its folder; return 0."""
    from ..io.problem_file import load_problem
    from ..report.progress import Progress
    from ..studies import read_study, run_study, write_study
    from .checks import output_folder, plausibility
    from .executor_flags import executor_settings

    executor = executor_settings(args)
    problem = load_problem(args.file)
    plausibility(problem, args, "study")
    spec = read_study(problem)
    out = Path(args.out) if args.out else Path("results") / problem.vehicle.name
    output_folder(out)  # before the work: never lose a study to a bad --out
    report = None if args.quiet else Progress("study", unit="variants", delay_s=0.5)
    result = run_study(problem, spec, executor=executor, batched=args.batched,
                       progress=(lambda done, total: report(done, total)) if report else None)
    files = write_study(out, result, problem, plots=args.plots)
    s = result.stats
    print(f"{s['variants']} variants ({spec.design}, {len(spec.factors)} factors) by "
          f"{s['path']}, {s['tasks']} tasks on {s['executor']}: {s['seconds']:.2f} s")
    print(f"wrote {out}/ ({', '.join(files)})")
    return 0
