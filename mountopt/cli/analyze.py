"""``mountopt analyze FILE``: modal, energy and TRA analysis of a problem file."""

from __future__ import annotations

import sys

HELP = "Modal analysis (grounded, blocked chassis, coupled), energy distribution and TRA."


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt analyze``."""
    parser.add_argument("file", help="problem file (TOML, see docs/problem-format.md)")
    parser.add_argument(
        "--json", metavar="PATH",
        help="also write the machine-readable document to PATH ('-' for stdout, which then "
             "holds only the JSON)",
    )


def run(args) -> int:
    """Run the analysis and print or write its report."""
    from ..api import analyze
    from ..io.atomic import write_text_atomic
    from ..io.problem_file import load_problem
    from ..report.json_document import dumps_json
    from ..report.text import format_analysis

    analysis = analyze(load_problem(args.file))
    document = dumps_json(analysis.to_dict()) if args.json else None
    if args.json == "-":
        sys.stdout.write(document)
        return 0
    sys.stdout.write(format_analysis(analysis))
    if args.json:
        write_text_atomic(args.json, document)
        print(f"wrote {args.json}")
    return 0
