"""``mountopt analyze FILE``: modal, energy and TRA analysis of a problem file.

With ``--coupling`` it also runs the coupling analysis (paper sections 2.3–4.2, see
``docs/coupling.md``) and writes ``coupling.json`` and the coupling plots under
``results/<problem>/`` (or ``--out DIR``). A problem with frequency-dependent mounts also gets
its complex-mode tables (text, the JSON's ``complex_modes``, CSV with ``--report``); with
``--dynamic`` the idle isolation and engine shake of ``[dynamic_analysis]`` are written there
too (``dynamic.json``, CSV tables, figures; ``docs/frequency-dependent.md``).
"""

from __future__ import annotations

import sys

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
    parser.add_argument(
        "--report", metavar="DIR",
        help="also write DIR/ (replaced whole): every table as CSV, the mode map and a mode-shape "
             "PNG per grounded mode (docs/figures.md)")
    parser.add_argument(
        "--html", metavar="PATH",
        help="also write a self-contained HTML report (interactive FRFs, animated 3-D modes; "
             "needs the 'report' extra: pip install 'mountopt[report]')")
    group = parser.add_argument_group(
        "coupling analysis (docs/coupling.md; values override [analysis] and [excitation])")
    group.add_argument("--coupling", action="store_true",
                       help="also run the coupling analysis and write coupling.json and plots "
                            "(needs a [chassis])")
    group.add_argument("--dynamic", action="store_true",
                       help="also run the complex modes, idle isolation and engine shake "
                            "([dynamic_analysis], docs/frequency-dependent.md) and write "
                            "dynamic.json, CSV tables and figures")
    group.add_argument("--no-plots", dest="plots", action="store_false",
                       help="write the JSON and CSV only, no PNGs (the plots are most of the "
                            "time)")
    group.add_argument("--out", metavar="DIR",
                       help="folder of the coupling and dynamic results (default "
                            "results/<problem>/)")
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
    if not args.coupling and given:
        flag = next(iter(given))
        raise ProblemFileError("command line", f"--{flag}", given[flag], "this flag only "
                                                                         "applies with --coupling")
    if not (args.coupling or args.dynamic) and (args.out is not None or not args.plots):
        flag = "out" if args.out is not None else "no-plots"
        raise ProblemFileError("command line", f"--{flag}",
                               args.out if flag == "out" else True,
                               "this flag only applies with --coupling or --dynamic")
    return {_COUPLING_FLAGS[flag]: value for flag, value in given.items()}


def _write_coupling(problem, overrides: dict, folder, report, warnings: list,
                    plots: bool = True) -> None:
    from ..coupling import analyze_coupling
    from ..report.progress import Progress
    from ..coupling.document import dumps_document, format_summary
    from ..io.atomic import mark_folder, write_text_atomic

    sweep = analyze_coupling(problem, overrides, progress=Progress(
        "coupling sweep", delay_s=PROGRESS_AFTER_S, unit="frequencies"))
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
    if args.report:
        from ..io.atomic import check_replaceable_folder
        from ..report.settings import read_report_settings

        check_replaceable_folder(args.report)  # before any work: never lose a run to a bad DIR
        read_report_settings(problem)
    if args.html:
        from ..report.html import require_plotly

        require_plotly()
    if args.coupling:
        # Validate everything the coupling run needs before printing anything.
        from ..coupling import coupling_model, read_excitation, read_settings

        coupling_model(problem)
        read_settings(problem, {k: overrides.get(k) for k in
                                ("fmin_hz", "fmax_hz", "points", "tolerance")})
        read_excitation(problem, {k: overrides.get(k) for k in ("rpm", "cylinders", "torque_N_m")})
    if args.dynamic:
        from ..coupling.dynamic_settings import read_dynamic_settings

        read_dynamic_settings(problem)
    if args.coupling or args.dynamic:
        folder = output_folder(Path(args.out) if args.out is not None
                               else Path("results") / problem.name)
    output_file(args.json, "--json")
    output_file(args.html, "--html")
    analysis = analyze(problem)
    dynamic = _dynamic(problem, args.dynamic)
    document = None
    if args.json:  # the document only when asked for
        data = dict(analysis.to_dict(), **({"warnings": warnings} if warnings else {}))
        if dynamic is not None:
            data["complex_modes"] = {name: modes.to_dict()
                                     for name, modes in dynamic.complex_modes.items()}
        document = dumps_json(data)
    # With the JSON on stdout, every other line goes to stderr.
    report = sys.stderr if args.json == "-" else sys.stdout
    if args.json == "-":
        sys.stdout.write(document)
    else:
        sys.stdout.write(format_analysis(analysis))
        if dynamic is not None:
            from ..report.dynamic_report import format_dynamic

            sys.stdout.write(format_dynamic(dynamic))
        if args.json:
            write_text_atomic(args.json, document)
            print(f"wrote {args.json}")
    if args.report:
        _write_report(problem, analysis, args.report, report, dynamic)
    if args.html:
        from ..report.html import analysis_html

        write_text_atomic(args.html, analysis_html(problem, analysis))
        report.write(f"wrote {args.html}\n")
    if args.coupling:
        _write_coupling(problem, overrides, folder, report, warnings, args.plots)
    if args.dynamic:
        _write_dynamic(problem, dynamic, folder, report, warnings, args.plots)
    return 0


def _dynamic(problem, requested: bool):
    """The dynamic analysis: with ``--dynamic``, or the complex modes of dynamic mounts."""
    from ..analysis.dynamic_system import has_dynamic_mounts

    if not requested and not has_dynamic_mounts(problem.vehicle):
        return None
    from ..coupling.dynamic_run import analyze_dynamic

    return analyze_dynamic(problem, sweeps=requested)


def _write_dynamic(problem, dynamic, folder, report, warnings: list, plots: bool) -> None:
    from ..io.atomic import mark_folder, write_bytes_atomic, write_text_atomic
    from ..report.dynamic_report import dynamic_files
    from ..report.json_document import dumps_json

    document = dict(dynamic.to_dict(), **({"warnings": warnings} if warnings else {}))
    mark_folder(folder)
    written = [write_text_atomic(folder / "dynamic.json", dumps_json(document))]
    for name, data in dynamic_files(problem, dynamic, plots).items():
        written.append(write_bytes_atomic(folder / name, data))
    if dynamic.idle is None and dynamic.shake is None:
        report.write("no [dynamic_analysis.idle_isolation] or [dynamic_analysis.engine_shake] "
                     "in the file: only the complex modes were written\n")
    report.write(f"wrote {len(written)} files to {folder}/: "
                 f"{', '.join(p.name for p in written)}\n")


def _write_report(problem, analysis, folder, report, dynamic=None) -> None:
    from ..io.atomic import write_folder_atomic
    from ..report.engineer_outputs import analysis_files

    files = analysis_files(problem, analysis)
    if dynamic is not None:
        from ..report.dynamic_report import dynamic_tables

        files.update({name: table.to_csv().encode("utf-8")
                      for name, table in dynamic_tables(dynamic)})
    write_folder_atomic(folder, files)
    report.write(f"wrote {len(files)} files to {folder}/: tables as CSV, mode-map.png, "
                 f"mode-shape-1..{analysis.grounded.frequencies_hz.size}.png\n")
