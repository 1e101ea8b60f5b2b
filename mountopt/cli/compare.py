"""``mountopt compare A.toml B.toml …``: variants side by side (``docs/compare.md``).

Prints the table (frequencies, labels, purity, TRA metrics, static deflections, objective
terms); ``--markdown PATH`` and ``--csv PATH`` also write it ('-' for stdout).
"""

from __future__ import annotations

import sys

HELP = ("Compare problem files side by side: modes, purity, TRA metrics, static deflections and "
        "the first file's objective terms; as a table, markdown and CSV.")


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt compare``."""
    parser.add_argument("files", nargs="+", metavar="FILE",
                        help="two or more problem files (e.g. a baseline and its optimised file)")
    parser.add_argument("--markdown", metavar="PATH", help="also write the table as markdown")
    parser.add_argument("--csv", metavar="PATH", help="also write the table as CSV")


def run(args) -> int:
    """Load, compare, print and write; return 0."""
    from ..errors import MountoptError
    from ..io.atomic import write_text_atomic
    from ..io.problem_file import load_problem
    from ..report.compare import compare_table
    from .checks import output_file, plausibility

    if len(args.files) < 2:
        raise MountoptError(f"compare needs two or more problem files, got {len(args.files)}")
    for path in (args.markdown, args.csv):
        if path != "-":
            output_file(path)
    problems = []
    for path in args.files:
        problem = load_problem(path)
        plausibility(problem, args, "compare")
        problems.append(problem)
    table = compare_table(problems)
    outputs = [(args.markdown, table.to_markdown()), (args.csv, table.to_csv())]
    to_stdout = any(path == "-" for path, _ in outputs)
    report = sys.stderr if to_stdout else sys.stdout
    report.write(table.to_text())
    for path, text in outputs:
        if path == "-":
            sys.stdout.write(text)
        elif path:
            write_text_atomic(path, text)
            report.write(f"wrote {path}\n")
    return 0
