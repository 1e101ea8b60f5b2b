"""``mountopt analyze FILE``: modal, energy and TRA analysis of a problem file.

With ``--coupling`` it also runs the coupling analysis (paper sections 2.3–4.2, see
``docs/coupling.md``) and writes ``coupling.json`` and the coupling plots under
``results/<problem>/`` (or ``--out DIR``).
"""

from __future__ import annotations

import sys
import time

HELP = ("Modal analysis (grounded, blocked chassis, coupled), energy distribution and TRA; "
        "with --coupling, the coupling matrix, coupling order and forced response.")

# Flag (argparse dest) → key of [analysis] or [excitation.idle_torque] it overrides.
_COUPLING_FLAGS = {
    "fmin": "fmin_hz",
    "fmax": "fmax_hz",
    "points": "points",
    "tolerance": "tolerance",
    "rpm": "rpm",
    "cylinders": "cylinders",
    "torque": "torque_N_m",
}

PROGRESS_AFTER_S = 0.5
"""A sweep still running after this long shows a progress line on stderr."""


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt analyze``."""
    parser.add_argument("file", help="problem file (TOML, see docs/problem-format.md)")
    parser.add_argument(
        "--json", metavar="PATH",
        help="also write the machine-readable document to PATH ('-' for stdout, which then "
             "holds only the JSON)",
    )
    group = parser.add_argument_group(
        "coupling analysis (docs/coupling.md; values override [analysis] and [excitation])")
    group.add_argument("--coupling", action="store_true",
                       help="also run the coupling analysis and write coupling.json and plots "
                            "(needs a [chassis])")
    group.add_argument("--no-plots", dest="plots", action="store_false",
                       help="write coupling.json only, no PNGs (the plots are most of the time)")
    group.add_argument("--out", metavar="DIR",
                       help="folder of the coupling results (default results/<problem>/)")
    group.add_argument("--fmin", type=float, metavar="HZ", help="lowest frequency [Hz]")
    group.add_argument("--fmax", type=float, metavar="HZ", help="highest frequency [Hz]")
    group.add_argument("--points", type=int, metavar="N", help="number of frequencies")
    group.add_argument("--tolerance", type=float, metavar="REL",
                       help="relative tolerance of the coupling order (0.01 = 1 %%)")
    group.add_argument("--rpm", type=float, help="idle speed [rev/min]")
    group.add_argument("--cylinders", type=int, metavar="N", help="number of cylinders (4-stroke)")
    group.add_argument("--torque", type=float, metavar="N_M",
                       help="idle torque amplitude about the crankshaft [N·m]")


def _coupling_overrides(args) -> dict:
    from ..errors import ProblemFileError

    given = {flag: getattr(args, flag) for flag in _COUPLING_FLAGS
             if getattr(args, flag) is not None}
    if not args.coupling and (given or args.out is not None or not args.plots):
        flag = next(iter(given), "out" if args.out is not None else "no-plots")
        value = given.get(flag, args.out if flag == "out" else True)
        raise ProblemFileError("command line", f"--{flag}", value, "this flag only applies "
                                                                  "with --coupling")
    return {_COUPLING_FLAGS[flag]: value for flag, value in given.items()}


class _Progress:
    """``progress(done, total)`` that prints to stderr once a sweep takes more than a moment."""

    def __init__(self, stream=None):
        self.stream = sys.stderr if stream is None else stream
        self.start = time.perf_counter()
        self.shown = False

    def __call__(self, done: int, total: int) -> None:
        if done < total and time.perf_counter() - self.start < PROGRESS_AFTER_S:
            return
        if not self.shown and done == total:
            return
        self.shown = True
        end = "\n" if done == total else ("\r" if self.stream.isatty() else "\n")
        self.stream.write(f"coupling sweep: {done}/{total} frequencies{end}")
        self.stream.flush()


def _write_coupling(problem, overrides: dict, folder, report, warnings: list,
                    plots: bool = True) -> None:
    from ..coupling import analyze_coupling
    from ..coupling.document import dumps_document, format_summary
    from ..io.atomic import mark_folder, write_text_atomic

    sweep = analyze_coupling(problem, overrides, progress=_Progress())
    document = dict(sweep.to_dict(), **({"warnings": warnings} if warnings else {}))
    mark_folder(folder)  # first: even an interrupted run leaves a folder the next may rewrite
    written = [write_text_atomic(folder / "coupling.json", dumps_document(document))]
    if plots:
        from ..report.coupling_plots import write_coupling_plots  # imports matplotlib

        written += write_coupling_plots(sweep, folder)
    report.write("\n" + format_summary(sweep))
    report.write(f"wrote {len(written)} files to {folder}/: "
                 f"{', '.join(p.name for p in written)}\n")


def run(args) -> int:
    """Run the analysis and print or write its report."""
    from pathlib import Path

    from ..analysis.run import analyze
    from ..io.atomic import write_text_atomic
    from ..io.problem_file import load_problem
    from ..report.json_document import dumps_json
    from ..report.text import format_analysis
    from .checks import output_file, output_folder, plausibility

    overrides = _coupling_overrides(args)
    problem = load_problem(args.file)
    warnings = plausibility(problem, args, "analyze")
    folder = None
    if args.coupling:
        # Validate everything the coupling run needs before printing anything.
        from ..coupling import coupling_model, read_excitation, read_settings

        coupling_model(problem)
        read_settings(problem, {k: overrides.get(k) for k in
                                ("fmin_hz", "fmax_hz", "points", "tolerance")})
        read_excitation(problem, {k: overrides.get(k) for k in ("rpm", "cylinders", "torque_N_m")})
        folder = output_folder(Path(args.out) if args.out is not None
                               else Path("results") / problem.name)
    output_file(args.json)
    analysis = analyze(problem)
    data = dict(analysis.to_dict(), **({"warnings": warnings} if warnings else {}))
    document = dumps_json(data) if args.json else None
    # With the JSON on stdout, every other line goes to stderr.
    report = sys.stderr if args.json == "-" else sys.stdout
    if args.json == "-":
        sys.stdout.write(document)
    else:
        sys.stdout.write(format_analysis(analysis))
        if args.json:
            write_text_atomic(args.json, document)
            print(f"wrote {args.json}")
    if args.coupling:
        _write_coupling(problem, overrides, folder, report, warnings, args.plots)
    return 0
