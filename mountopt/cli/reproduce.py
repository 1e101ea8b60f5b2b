"""``mountopt reproduce``: regenerate ``results/paper/`` (REPRODUCTION.md, figures, JSON)."""

from __future__ import annotations

HELP = ("Reproduce the paper's Tables 3-4, Figures 4-9 and section 4.3 from the shipped problem "
        "files into results/paper/.")


SECTIONS_DEFAULT_EXECUTOR = "serial"
"""Where the sections run without an executor flag (docs/studies.md)."""


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt reproduce``."""
    from .executor_flags import add_executor_arguments

    parser.add_argument("--out", default="results/paper", metavar="DIR",
                        help="output folder, replaced whole (default: results/paper)")
    parser.add_argument("--problems", default="problems", metavar="DIR",
                        help="folder holding paper-{3,4,6}cyl.toml and paper-4cyl-tra.toml "
                             "(default: problems)")
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    # serial by default: the four sections take about 2 s together on a 2-core machine (the
    # command about 4 s with its imports), and two fresh workers, which import mountopt,
    # CasADi, cvxpy and matplotlib first, do not finish sooner (docs/studies.md)
    add_executor_arguments(parser, default=SECTIONS_DEFAULT_EXECUTOR)


def run(args) -> int:
    """Compute the reproduction and write its folder."""
    from pathlib import Path

    from ..io.problem_file import load_problem
    from ..reproduce.run import VEHICLES, reproduce
    from .checks import output_folder, plausibility
    from .executor_flags import executor_settings

    executor = executor_settings(args, default=SECTIONS_DEFAULT_EXECUTOR)
    output_folder(args.out)  # before the hour of work, not after it
    for name in [f"paper-{v}.toml" for v in VEHICLES] + ["paper-4cyl-tra.toml"]:
        path = Path(args.problems) / name
        if path.is_file():  # a missing file is reported by reproduce itself
            plausibility(load_problem(path), args, "reproduce")
    folder = reproduce(args.out, args.problems, progress=not args.quiet, executor=executor)
    print(f"wrote {folder}/REPRODUCTION.md")
    return 0
