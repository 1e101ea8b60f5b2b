"""The executor flags shared by ``solve``, ``pareto``, ``identify``, ``study``, ``tolerance`` and
``reproduce``.

``--executor serial|processes|dask``, ``--workers N`` and ``--scheduler ADDRESS`` become one
:class:`~mountopt.executor.ExecutorSettings` (docs/studies.md):

* nothing: the subcommand's default, ``auto`` (local processes when more than one core is free
  and the work repays starting them, else serial) or, for ``reproduce``, ``serial``;
* ``--workers N``: N local worker processes (``processes``; with ``--executor dask``, a Dask
  ``LocalCluster`` of N workers);
* ``--scheduler ADDRESS``: the tasks go to an existing Dask cluster (``--executor dask`` implied).
"""

from __future__ import annotations

MAX_WORKERS = 1024
"""Most workers ``--workers`` accepts."""


DEFAULT_HELP = {"auto": "auto: local processes when more than one core is free and the work "
                        "repays starting them, else serial",
                "serial": "serial"}
"""The ``--executor`` help's words for a subcommand's default kind."""


def add_executor_arguments(parser, default: str = "auto") -> None:
    """Add ``--executor``, ``--workers`` and ``--scheduler`` to a subcommand's parser.

    ``default`` is the kind without any of the flags (:func:`executor_settings` takes the
    same)."""
    group = parser.add_argument_group("where the independent tasks run (docs/studies.md)")
    group.add_argument("--executor", choices=("auto", "serial", "processes", "dask"),
                       help=f"serial, local processes, or Dask distributed (default "
                            f"{DEFAULT_HELP[default]})")
    group.add_argument("--workers", type=int, metavar="N",
                       help="worker processes (local processes, or the size of a local Dask "
                            "cluster with --executor dask)")
    group.add_argument("--scheduler", metavar="ADDRESS",
                       help="address of an existing Dask scheduler (tcp://host:8786); needs the "
                            "'dask' extra: pip install 'mountopt[dask]'")


def executor_settings(args, default: str = "auto"):
    """The :class:`~mountopt.executor.ExecutorSettings` of the parsed flags (one-line errors).

    ``default``: the kind when no flag is given (``"auto"``, or ``"serial"`` for a command
    whose batch is too short to repay starting workers)."""
    from ..executor import ExecutorSettings
    from ..io.validate import FileReader

    reader = FileReader("command line")
    kind = getattr(args, "executor", None)
    workers = getattr(args, "workers", None)
    scheduler = getattr(args, "scheduler", None)
    if workers is not None:
        reader.integer(workers, "--workers", minimum=1, maximum=MAX_WORKERS)
    if scheduler is not None:
        if kind not in (None, "dask"):
            raise reader.error("--scheduler", scheduler, f"a Dask scheduler needs --executor "
                               f"dask (got --executor {kind})")
        if kind is None:
            kind = "dask"
    if kind is None:
        kind = "processes" if workers is not None else default
    return ExecutorSettings(kind=kind, workers=workers, scheduler=scheduler)
