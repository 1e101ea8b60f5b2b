"""``mountopt tolerance FILE``: tolerance analysis of a problem file's ``[tolerances]`` section.

Prints the certified frequency ranges under rate scatter, the position/angle bounds, the Monte
Carlo spread, the reliability of the ``[optimize]`` constraints, the Sobol indices and the
sensitivity table (docs/robust.md). ``--json`` and ``--plot`` are checked before anything runs
and written atomically, every table also as CSV beside the JSON. Exit status 0, or 2 for bad
input.
"""

from __future__ import annotations

import json

HELP = "Tolerance analysis ([tolerances]): certified ranges, Monte Carlo, reliability, Sobol."


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt tolerance``."""
    parser.add_argument("file", help="problem file with a [tolerances] section (docs/robust.md)")
    parser.add_argument("--json", metavar="FILE",
                        help="write the full report as JSON, and every table beside it as "
                             "FILE-<table>.csv")
    parser.add_argument("--plot", metavar="PNG", help="write the sensitivity figure")
    parser.add_argument("--mc-samples", type=int, default=100_000, metavar="N",
                        help="batched Monte Carlo samples of the grounded modes (default 1e5)")
    parser.add_argument("--samples", type=int, metavar="N",
                        help="reliability samples (overrides [tolerances] samples; 0: none)")
    parser.add_argument("--sobol-samples", type=int, default=512, metavar="N",
                        help="SALib base samples (default 512)")
    parser.add_argument("--no-sobol", dest="sobol", action="store_false",
                        help="skip the Sobol indices (they need SALib)")
    from .executor_flags import add_executor_arguments

    add_executor_arguments(parser)


def csv_path(json_path, key: str):
    """``PATH-<key>.csv`` beside ``--json PATH`` (``tol.json`` → ``tol-certified.csv``)."""
    from pathlib import Path

    path = Path(json_path)
    return path.with_name(f"{path.stem}-{key}.csv")


def run(args) -> int:
    """Run the analysis and print it; return 0."""
    from ..io.atomic import write_text_atomic
    from ..io.problem_file import load_problem
    from ..io.validate import FileReader
    from ..robust.run import tolerance_analysis
    from .checks import output_file, plausibility
    from .executor_flags import executor_settings

    reader = FileReader("command line")
    reader.integer(args.mc_samples, "--mc-samples", minimum=0, maximum=10_000_000)
    reader.integer(args.sobol_samples, "--sobol-samples", minimum=1, maximum=1_000_000)
    if args.samples is not None:
        reader.integer(args.samples, "--samples", minimum=0, maximum=10_000_000)
    executor = executor_settings(args)
    json_path, plot_path = output_file(args.json, "--json"), output_file(args.plot, "--plot")
    problem = load_problem(args.file)
    plausibility(problem, args, "tolerance")
    report = tolerance_analysis(problem, mc_samples=args.mc_samples,
                                reliability_samples=args.samples,
                                sobol_samples=args.sobol_samples, sobol=args.sobol,
                                executor=executor)
    print(report.text())
    if json_path is not None:
        write_text_atomic(json_path, json.dumps(report.to_dict(), indent=2) + "\n")
        print(f"wrote {json_path}")
        for key, table in report.tables().items():
            path = csv_path(json_path, key)
            write_text_atomic(path, table.to_csv())
            print(f"wrote {path}")
    if plot_path is not None:
        from ..robust.figure import sensitivity_figure

        sensitivity_figure(report.sensitivities, report.mount_names, plot_path)
        print(f"wrote {plot_path}")
    return 0
