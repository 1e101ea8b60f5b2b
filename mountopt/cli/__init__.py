"""The ``mountopt`` command line: a thin layer over the public API.

Each subcommand lives in its own module, which defines ``HELP`` (one line), ``add_arguments``
(argparse setup) and ``run(args) -> int``, in the manner of OpenMDAO's ``om`` command. Modules are
imported only when their subcommand runs, so that ``mountopt --help`` stays fast.

Every :class:`~mountopt.errors.MountoptError` (bad input, solver failure) and every
:class:`OSError` (an output that cannot be written) becomes one line on stderr and exit status 2;
there is never a traceback for a user error.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

__all__ = ["main", "COMMANDS"]

COMMANDS = {
    "analyze": ("mountopt.cli.analyze", "modal, energy and TRA analysis of a problem file"),
    "loads": ("mountopt.cli.loads", "static load cases on the mount rate curves: equilibrium, "
                                    "deflections, forces, margins"),
    "identify": ("mountopt.cli.identify", "model updating: identify parameters from target frequencies"),
    "solve": ("mountopt.cli.solve", "optimise the mount layout ([optimize]) with IPOPT, verified"),
    "pareto": ("mountopt.cli.pareto", "Pareto front of 2-3 objective terms ([optimize.pareto]): "
                                      "verified ε-constraint sweeps, hypervolume"),
    "tolerance": ("mountopt.cli.tolerance", "tolerance analysis: certified ranges, Monte Carlo, "
                  "reliability, Sobol, sensitivities ([tolerances])"),
    "study": ("mountopt.cli.study", "parameter study ([study]): factorial, Latin hypercube or "
                                    "Sobol variants, every output in one table"),
    "reproduce": ("mountopt.cli.reproduce", "regenerate results/paper/ (Tables 3-4, Figures 4-9)"),
    "compare": ("mountopt.cli.compare", "compare problem files side by side (table, markdown, CSV)"),
}
"""Subcommand name → (module, one-line help)."""

ONE_BLAS_THREAD = frozenset({"analyze"})
"""Commands run with one BLAS thread (``OPENBLAS_NUM_THREADS=1``) unless the user set it.

Their matrices are 6×6 and 12×12 (below any size OpenBLAS splits between threads), yet the
pool thread OpenBLAS starts at import spins on an idle core: on a quiet 2-core machine
``analyze`` took about a third more CPU than with one thread. Only commands whose every output
is bit-for-bit the same with one thread are listed: regenerating results/ and the analyze
documents of every shipped problem with and without it showed no difference
(docs/performance.md). ``solve`` is not: IPOPT's trajectory moves at round-off."""


class _OneLineParser(argparse.ArgumentParser):
    """An argparse parser whose usage errors are one line and exit status 2."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message} (see '{self.prog} --help')\n")


def _parser() -> argparse.ArgumentParser:
    from .._version import __version__

    parser = _OneLineParser(
        prog="mountopt",
        description="Powerplant mounting-system design for automotive NVH.",
    )
    parser.add_argument("--version", action="version", version=f"mountopt {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (_, help_text) in COMMANDS.items():
        sub.add_parser(name, help=help_text, add_help=False)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``mountopt`` console script; returns the exit status.

    Nothing escapes as a traceback: SIGINT (also during start-up) is one line and status 130, a
    stdout whose reader has gone ends the run quietly (status 141), see :mod:`.console`. The
    signal handlers are installed only when ``argv`` is None (this process is the command).
    """
    from .console import (
        BROKEN_PIPE_STATUS,
        INTERRUPTED_STATUS,
        install_signal_handlers,
        protect_streams,
        silence_stdout,
    )

    name = "mountopt"
    try:
        command_line = argv is None
        argv = list(sys.argv[1:] if argv is None else argv)
        if argv and argv[0] in COMMANDS:
            name = f"mountopt {argv[0]}"
        if command_line:
            install_signal_handlers(name)
            _limit_blas_threads(argv)
        protect_streams()
        status = _main(argv)
        sys.stdout.flush()  # a closed pipe shows here, inside the try, not at interpreter exit
        return status
    except KeyboardInterrupt:  # in-process, or during an atomic write (after its clean-up)
        print(f"{name}: interrupted", file=sys.stderr)
        return INTERRUPTED_STATUS
    except BrokenPipeError:
        silence_stdout()
        return BROKEN_PIPE_STATUS


def _limit_blas_threads(argv: list[str]) -> None:
    """One BLAS thread for the commands of :data:`ONE_BLAS_THREAD`.

    Only when this process is the command (the variable is read once, when NumPy and SciPy
    load their OpenBLAS, and is inherited by child processes) and only if the user has not set
    it."""
    if argv and argv[0] in ONE_BLAS_THREAD and "numpy" not in sys.modules:
        os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")


def _main(argv: list[str]) -> int:
    from ..errors import MountoptError

    top = _parser()
    if not argv or argv[0] not in COMMANDS:
        args = top.parse_args(argv)  # prints help / version / usage error and exits
        top.print_help()
        return 0 if args.command is None and not argv else 2
    name = argv[0]
    module_name, help_text = COMMANDS[name]
    module = importlib.import_module(module_name)
    parser = _OneLineParser(prog=f"mountopt {name}", description=module.HELP)
    module.add_arguments(parser)
    parser.add_argument("--strict", action="store_true",
                        help="plausibility warnings (docs/problem-format.md) are errors")
    args = parser.parse_args(argv[1:])
    from ..executor import TaskFailed

    try:
        return int(module.run(args) or 0)
    except TaskFailed as exc:  # a task of a batch failed: not bad input
        print(f"mountopt {name}: error: {_one_line(exc)}", file=sys.stderr)
        return 1
    except MountoptError as exc:
        print(f"mountopt {name}: error: {_one_line(exc)}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        raise  # stdout's reader has gone: quiet, see main()
    except OSError as exc:  # a result that cannot be written (read errors are ProblemFileError)
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"mountopt {name}: error: {where}{_one_line(exc.strerror or exc)}", file=sys.stderr)
        return 2


def _one_line(exc: Exception) -> str:
    return " ".join(str(exc).split())


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
