"""``mountopt solve FILE``: optimise the layout of a problem file's ``[optimize]`` section.

Writes ``results/<problem>/`` (or ``--out DIR``) atomically: the optimised problem file,
``report.json``, ``summary.md`` and plots. Exit status: 0 for a verified optimum, 1 when the
result is verified infeasible or the solver failed (the report is still written), 2 for bad
input.
"""

from __future__ import annotations

import json
from pathlib import Path

HELP = "Optimise the mount layout ([optimize] section) with IPOPT; verify and report it."


def add_arguments(parser) -> None:
    """Set up the arguments of ``mountopt solve``."""
    parser.add_argument("file", help="problem file with an [optimize] section (docs/optimize.md)")
    parser.add_argument("--out", metavar="DIR",
                        help="output folder (default: results/<problem name>)")
    parser.add_argument("--starts", type=int, metavar="N", help="number of starts (overrides "
                        "[optimize] starts; the first is the baseline or the warm start)")
    parser.add_argument("--seed", type=int, metavar="S", help="seed of the random starts")
    parser.add_argument("--stage", choices=("layout", "stiffness", "alternate"),
                        help="optimisation stage (overrides [optimize] stage)")
    parser.add_argument("--quiet", action="store_true", help="no per-start progress on stderr")
    parser.add_argument("--html", action="store_true",
                        help="also write report.html, a self-contained interactive report "
                             "(needs the 'report' extra: pip install 'mountopt[report]')")
    parser.add_argument("--no-plots", dest="plots", action="store_false",
                        help="write no PNGs (frequencies.png, frf.png and the engineer's "
                             "figures): the fastest solve; the CSV tables are still written")
    parser.add_argument("--mode-shapes", dest="mode_shapes", action="store_true",
                        help="also draw mode-shape-<n>.png of every grounded mode at the optimum "
                             "(about 2 s of CPU)")
    parser.add_argument("--warm-start", metavar="FILE",
                        help="start from a previous solution: its optimised problem file (.toml) "
                             "or its report.json")
    from .executor_flags import add_executor_arguments

    add_executor_arguments(parser)


def _bad(source: str, key: str, value, allowed: str):
    from ..errors import ProblemFileError

    return ProblemFileError(source, key, value, allowed)


def warm_start_point(path, design):
    """The design vector [SI] of a previous solution (optimised ``.toml`` or ``report.json``)."""
    import numpy as np

    from ..io.problem_file import load_problem
    from ..model.fields import field_value

    path = Path(path)
    names = [v.name for v in design.space.variables]
    if path.suffix == ".json":
        try:
            document = json.loads(path.read_text(encoding="utf-8"))
            rows = {row["name"]: row for row in document["variables"]}
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise _bad(str(path), "variables", None,
                       f"a report.json written by mountopt solve ({exc})") from None
        missing = [n for n in names if n not in rows]
        if missing:
            raise _bad(str(path), "variables", missing[:3],
                       "the same design variables as the problem being solved")
        try:
            return np.array([float(rows[v.name]["optimum"]) * v.unit[1]
                             for v in design.space.variables])
        except (KeyError, TypeError, ValueError) as exc:
            raise _bad(str(path), "variables[].optimum", None,
                       f"a number for every design variable, as mountopt solve writes ({exc})"
                       ) from None
    vehicle = load_problem(path).vehicle
    try:
        return np.array([field_value(vehicle, v.field)[v.component]
                         for v in design.space.variables])
    except (ValueError, KeyError) as exc:
        raise _bad(str(path), "mounts", None,
                   f"the same mounts as the problem being solved ({exc})") from None


def _refuse_what_the_stages_cannot_take(design) -> None:
    """Before any solve: the convex stage's own refusal (the ``stiffness`` and ``alternate``
    stages), so that ``alternate`` does not run the whole IPOPT multi-start first."""
    if design.settings.stage == "layout":
        return
    try:
        from ..convex.stage import StiffnessStage
    except ImportError:
        return  # solve_design names the missing convex stage, also before solving
    StiffnessStage(design)  # raises ConvexityError naming every entry the SDP cannot take


def run(args) -> int:
    """Solve, verify, write the results; return 0 (optimal), 1 (infeasible/failed)."""
    import dataclasses

    from ..design import design_problem
    from ..io.problem_file import load_problem
    from ..nlp import solve_design
    from ..report.solve_report import write_solve_results
    from .checks import count_flags, output_folder, plausibility

    from .executor_flags import executor_settings

    count_flags(args)
    executor = executor_settings(args)
    problem = load_problem(args.file)
    warnings = plausibility(problem, args, "solve")
    design = design_problem(problem)
    changes = {k: v for k, v in (("starts", args.starts), ("seed", args.seed),
                                 ("stage", args.stage)) if v is not None}
    if changes:
        design = dataclasses.replace(design, settings=dataclasses.replace(design.settings,
                                                                          **changes))
    x0 = warm_start_point(args.warm_start, design) if args.warm_start else None
    if design.robust is not None:  # refused before any work when a named tolerance is 0
        from ..solve_api import robust_tolerances

        tolerances = robust_tolerances(problem, design.robust.settings.tolerances)
    out = Path(args.out) if args.out else Path("results") / design.name
    output_folder(out)  # before the solve: never lose a run to a bad --out
    _refuse_what_the_stages_cannot_take(design)
    if args.html:
        from ..report.html import require_plotly

        require_plotly()
    if design.robust is not None:  # nominal → robust → exchanges → box check → reliability
        from ..robust.optimize import solve_robust

        result = solve_robust(design, tolerances, x0=x0, progress=not args.quiet,
                              executor=executor).robust
    else:
        result = solve_design(design, x0=x0, progress=not args.quiet, executor=executor)
    write_solve_results(out, problem, design, result, warnings, plots=args.plots,
                        html=args.html, mode_shapes=args.mode_shapes)
    print(result.message)
    if not result.verification.feasible:
        print("violated at the best point found:")
        for c in result.verification.violated:
            print(f"  {c.title}: {c.value:.6g} {c.unit} (bounds {c.lower:.6g} .. {c.upper:.6g}, "
                  f"margin {c.margin:.3g})")
    diagnosis = getattr(result, "diagnosis", None)
    if diagnosis is not None:  # every IPOPT start infeasible: the elastic phase (nlp/elastic.py)
        print("why infeasible:")
        for line in diagnosis.lines():
            print(f"  {line}")
    pngs = (", frequencies.png, frf.png, mode-map.png, modes-bands.png, frf-split.png, "
            "transmitted.png" + (", mode-shape-*.png" if args.mode_shapes else "")
            ) if args.plots else ""
    print(f"wrote {out}/ ({design.name}.toml, report.json, summary.md, the tables as CSV{pngs}"
          f"{', report.html' if args.html else ''})")
    return 0 if result.status == "optimal" else 1
