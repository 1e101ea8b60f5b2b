"""``mountopt identify FILE``: model updating from measured natural frequencies."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

HELP = ("Identify unknown parameters (e.g. a chassis) from target natural frequencies: "
        "the [identify] section, solved by IPOPT from several seeded starts.")


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt identify``."""
    parser.add_argument("file", help="problem file with an [identify] section "
                                     "(see docs/identify.md)")
    parser.add_argument("--out", metavar="PATH",
                        help="identified problem file (default: FILE's stem + "
                             "'-identified.toml', beside FILE)")
    parser.add_argument("--starts", type=int, metavar="N",
                        help="number of starts (overrides identify.starts)")
    parser.add_argument("--seed", type=int, metavar="S",
                        help="seed of the random starts (overrides identify.seed)")
    parser.add_argument("--report", metavar="PATH",
                        help="also write the JSON report to PATH and the text report beside "
                             "it (.txt)")
    from .executor_flags import add_executor_arguments

    add_executor_arguments(parser)


class _Progress:
    """One line per start (a bar above them on a terminal: :mod:`mountopt.report.progress`)."""

    def __init__(self):
        from ..report.progress import Progress

        self.report = Progress("identification", unit="starts")
        self.seen = set()  # the starts complete in any order on a parallel executor

    def __call__(self, check, total) -> None:
        s = check.start
        self.seen.add(s.index)
        self.report(len(self.seen), total,
                    f"start {s.index + 1}/{total} ({s.strategy}): IPOPT {s.return_status} "
                    f"({s.iterations} it), "
                    f"largest error {check.max_error_percent:.3g} %"
                    f"{', accepted' if check.accepted else ''}")


def run(args) -> int:
    """Identify, write the results, exit 2 with one line when nothing is accepted."""
    from ..identify import (format_identification, identified_problem_text, identify,
                            identify_document)
    from ..identify.run import IdentificationFailed
    from ..io.atomic import write_text_atomic
    from ..io.problem_file import load_problem
    from ..report.json_document import dumps_json
    from .checks import count_flags, output_file, plausibility

    from .executor_flags import executor_settings

    count_flags(args)
    executor = executor_settings(args)
    problem = load_problem(args.file)
    warnings = plausibility(problem, args, "identify")
    out = args.out or str(Path(args.file).with_name(Path(args.file).stem + "-identified.toml"))
    tables = _csv_paths(args.report)
    outputs = [(out, "--out"), (args.report, "--report"),
               (args.report and Path(args.report).with_suffix(".txt"), "--report (its .txt)"),
               *((path, "--report (its CSV tables)") for path in tables.values())]
    for path, flag in outputs:
        output_file(path or None, flag)  # before the identification, not after it
    result = identify(problem, starts=args.starts, seed=args.seed, progress=_Progress(),
                      executor=executor)
    text = format_identification(result)
    if warnings:
        text += "".join(f"warning: {w['text']}\n" for w in warnings)
    sys.stdout.write(text)
    if args.report:
        document = identify_document(result)
        if warnings:
            document["warnings"] = warnings
        write_text_atomic(args.report, dumps_json(document))
        write_text_atomic(Path(args.report).with_suffix(".txt"), text)
        _write_tables(document, tables)
        print(f"wrote {args.report}, {Path(args.report).with_suffix('.txt')} and the tables as "
              f"CSV ({', '.join(str(p) for p in tables.values())})")
    if not result.success:
        raise IdentificationFailed(result)
    write_text_atomic(out, identified_problem_text(result, _command(args)))
    print(f"wrote {out}")
    return 0


def _csv_paths(report) -> dict:
    """The CSV files beside ``--report PATH``: ``PATH-residuals.csv``, ``PATH-parameters.csv``."""
    if not report:
        return {}
    path = Path(report)
    return {key: path.with_name(f"{path.stem}-{key}.csv") for key in ("residuals", "parameters")}


def _write_tables(document: dict, paths: dict) -> None:
    """The printed residual and parameter tables as CSV, units in the headers (file units)."""
    from ..io.atomic import write_text_atomic
    from ..report.tables import Table

    units = {"target_hz": "Hz", "identified_hz": "Hz", "error_percent": "%"}
    for key, title in (("residuals", "residual per target frequency"),
                       ("parameters", "identified parameters (value, bounds, start in 'unit')")):
        write_text_atomic(paths[key], Table.from_records(title, document[key], units).to_csv())


def _command(args) -> str:
    parts = ["mountopt", "identify", args.file]
    for flag in ("out", "starts", "seed", "report"):
        value = getattr(args, flag)
        if value is not None:
            parts += [f"--{flag}", str(value)]
    return " ".join(shlex.quote(p) for p in parts)
