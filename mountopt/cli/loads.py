"""``mountopt loads FILE``: the load cases on the mounts' rate curves (``docs/loads.md``).

Prints the engineer's table (mount × axis × case) and the modes at the operating point; writes
it as JSON, CSV or markdown on request, or a whole result folder with one figure per mount.
Exit status 1 when a case has no equilibrium within its curves (the report is still written).
"""

from __future__ import annotations

import sys

HELP = ("Static load cases on the mounts' rate curves: equilibrium, mount deflections, forces, "
        "rates and margins, modes at the operating point.")


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt loads``."""
    parser.add_argument("file", help="problem file (TOML, see docs/loads.md)")
    parser.add_argument("--cases", metavar="NAMES",
                        help="comma-separated load case names (default: every case of the file)")
    parser.add_argument("--modes-at", metavar="CASE", dest="modes_at",
                        help="the load case whose equilibrium gives the modal analysis its rates "
                             "(default [loads] modes_at, 'curb')")
    parser.add_argument("--json", metavar="PATH", help="write the JSON document ('-': stdout)")
    parser.add_argument("--csv", metavar="PATH", help="write the table as CSV")
    parser.add_argument("--markdown", metavar="PATH", help="write the table as markdown")
    parser.add_argument("--out", metavar="DIR",
                        help="write a result folder: loads.json, loads.csv, loads.md and one "
                             "figure per mount (replaced whole; only a folder mountopt wrote)")
    parser.add_argument("--no-plots", action="store_true", dest="no_plots",
                        help="with --out, write the tables only (no figure per mount)")


def _modal_lines(analysis) -> list[str]:
    if analysis.modal is None:
        return ["", f"modes at '{analysis.modes_at}': not computed, the case has no equilibrium"]
    grounded = analysis.modal.grounded
    lines = ["", f"Grounded modes at the equilibrium of '{analysis.modes_at}' (dynamic rates "
                 "= dynamic_to_static × tangent rates)",
             f"  {'mode':>4}  {'f [Hz]':>8}  {'energy [%]':>10}  label"]
    for i, (f, label, share) in enumerate(zip(grounded.frequencies_hz, grounded.labels,
                                              grounded.dominant_energy_percent), start=1):
        lines.append(f"  {i:>4}  {f:8.3f}  {share:10.1f}  {label}")
    lines.append(f"  TRA decoupling residual (eq. 27): {analysis.modal.tra.residual:.3e}")
    return lines


def run(args) -> int:
    """Solve the load cases and report them."""
    from ..io.problem_file import load_problem
    from ..io.atomic import check_replaceable_folder, write_folder_atomic, write_text_atomic
    from ..loads.tables import format_csv, format_markdown, format_text
    from ..loads_api import analyze_loads
    from ..report.json_document import dumps_json
    from .checks import output_file, plausibility

    problem = load_problem(args.file)
    warnings = plausibility(problem, args, "loads")
    for path, flag in ((args.json, "--json"), (args.csv, "--csv"), (args.markdown, "--markdown")):
        output_file(path, flag)  # before the work, not after
    names = None
    if args.cases is not None:
        names = [n.strip() for n in args.cases.split(",") if n.strip()]
    if args.out is not None:
        check_replaceable_folder(args.out)  # before the work, not after
    analysis = analyze_loads(problem, cases=names, modes_at=args.modes_at)
    title = f"mountopt load cases of '{problem.name}'"
    document = dumps_json(dict(analysis.to_dict(), **({"warnings": warnings} if warnings else {})))
    report = sys.stderr if args.json == "-" else sys.stdout
    if args.json == "-":
        sys.stdout.write(document)
    text = format_text(analysis.equilibria, title) + "\n".join(_modal_lines(analysis)) + "\n"
    report.write(text)
    written = []
    if args.json not in (None, "-"):
        written.append(write_text_atomic(args.json, document))
    if args.csv:
        written.append(write_text_atomic(args.csv, format_csv(analysis.equilibria)))
    if args.markdown:
        written.append(write_text_atomic(args.markdown, format_markdown(analysis.equilibria,
                                                                        title)))
    if args.out is not None:
        files = {"loads.json": document.encode("utf-8"),
                 "loads.csv": format_csv(analysis.equilibria).encode("utf-8"),
                 "loads.md": format_markdown(analysis.equilibria, title).encode("utf-8")}
        if not args.no_plots:
            from ..report.load_plots import load_plot_files  # imports matplotlib

            files.update(load_plot_files(analysis.vehicle, analysis.equilibria))
        written.append(write_folder_atomic(args.out, files))
    for path in written:
        report.write(f"wrote {path}\n")
    failed = [eq for eq in analysis.equilibria if not eq.ok]
    for eq in failed:
        print(f"mountopt loads: load case '{eq.case.name}' failed: {eq.failure}", file=sys.stderr)
    return 1 if failed else 0
