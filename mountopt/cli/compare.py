"""``mountopt compare A.toml B.toml …``: variants side by side, one table.

Rows: every mode of every system (frequency, label, purity), the TRA metrics (ρ, the TRA mode's
energy along the TRA, TRA–eTRA misalignment, CG-to-eTRA distance), the static deflection of
each mount under the powerplant's weight, and — when the first file has an ``[optimize]``
section — the objective terms and the constraint count of *that* design problem evaluated by the
NumPy verifier at each variant (so that every variant is measured by the same yardstick).
Columns: one per variant. Units are per row (a ``unit`` column), in the problem files' units.
Documented in ``docs/compare.md``.

It lives in the CLI layer because it combines the analysis, the design problems and the
verifier; ``compare_table(problems)`` is the Python call; ``--markdown PATH`` and ``--csv PATH``
write it ('-' for stdout).
"""

from __future__ import annotations

import sys

import numpy as np

from ..report.tables import Table

__all__ = ["compare_table", "variant_name"]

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
    from .checks import output_file, plausibility

    if len(args.files) < 2:
        raise MountoptError(f"compare needs two or more problem files, got {len(args.files)}")
    for path, flag in ((args.markdown, "--markdown"), (args.csv, "--csv")):
        if path != "-":
            output_file(path, flag)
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




def variant_name(problem) -> str:
    """The column title of a variant: its file name (``meta.name`` may repeat across variants)."""
    from pathlib import Path

    return Path(str(problem.source)).name


def _design_point(design, vehicle):
    """The design vector [SI] of ``vehicle`` in ``design``'s space, or None if it lacks a field."""
    from ..model.fields import field_value

    try:
        return np.array([field_value(vehicle, v.field)[v.component]
                         for v in design.space.variables])
    except (KeyError, ValueError, IndexError):
        return None


def compare_table(problems) -> Table:
    """Compare problems (loaded files) side by side.

    Parameters
    ----------
    problems : sequence of Problem
        Two or more; the first one's ``[optimize]`` (if any) is the yardstick for objective terms.

    Returns
    -------
    Table
    """
    from ..analysis.decoupling import coincident_modes
    from ..analysis.run import analyze
    from ..model.systems import vehicle_matrices
    from ..verify.quantities import mount_deflections, static_deflection, static_load

    analyses = [analyze(p) for p in problems]
    rows = []

    def add(quantity, unit, values):
        rows.append((quantity, unit) + tuple(values))

    systems = [s for s in analyses[0].systems if all(s in a.systems for a in analyses)]
    for system in systems:
        n = max(a.systems[system].frequencies_hz.size for a in analyses)
        for i in range(n):
            freqs, labels, purity = [], [], []
            for a in analyses:
                modal = a.systems[system]
                coincident = {k for g in coincident_modes(modal) for k in g.indices}
                freqs.append(float(modal.frequencies_hz[i]))
                labels.append("(coincident)" if i in coincident else modal.labels[i])
                purity.append(None if i in coincident
                              else float(modal.dominant_energy_percent[i]))
            add(f"{system} mode {i + 1} frequency", "Hz", freqs)
            add(f"{system} mode {i + 1} label", "", labels)
            add(f"{system} mode {i + 1} purity", "%", purity)
    decouplings = [a.decoupling for a in analyses]
    add("TRA residual ρ (eq. 27)", "", [float(a.tra.residual) for a in analyses])
    add("TRA mode frequency", "Hz", [float(a.tra.mode_frequency_hz) for a in analyses])
    add("TRA mode energy along the TRA", "%",
        [None if d.tra_mode_coincident else 100.0 * d.tra_mode_energy_fraction
         for d in decouplings])
    add("TRA-eTRA misalignment", "deg", [d.misalignment_deg for d in decouplings])
    add("CG to eTRA", "mm", [1e3 * d.cg_to_etra_m for d in decouplings])
    mounts = [m.name for m in analyses[0].vehicle.mounts]
    deflections = []
    for a in analyses:
        vehicle = a.vehicle
        q = static_deflection(vehicle_matrices(vehicle), static_load(vehicle, "weight"))
        deflections.append(mount_deflections(vehicle, q))
    for name in mounts:
        for k, axis in enumerate("uvw"):  # the mount's local axes (its rows of Π)
            add(f"static deflection under weight, {name} {axis}", "mm",
                [1e3 * float(d[name][k]) if name in d else None for d in deflections])
    if "optimize" in problems[0].sections:
        from ..design import design_problem
        from ..verify.verifier import verify

        design = design_problem(problems[0])
        verifications = []
        for a in analyses:
            x = _design_point(design, a.vehicle)
            verifications.append(None if x is None else verify(design, x))
        terms = next((v.terms for v in verifications if v is not None), {})
        for key in terms:
            add(f"objective term {key} (first file's [optimize])", "",
                [None if v is None else float(v.terms[key]) for v in verifications])
        add("weighted objective (first file's [optimize])", "",
            [None if v is None else float(v.objective) for v in verifications])
        add("constraints violated (first file's [optimize])", "",
            [None if v is None else len(v.violated) for v in verifications])
    return Table("variants side by side",
                 (("quantity", ""), ("unit", "")) + tuple((variant_name(p), "") for p in problems),
                 tuple(rows))
