"""The outputs of ``mountopt pareto``: the front as tables (CSV, JSON), a figure, a summary and
the optimised problem file of every point on it, written atomically as one folder.

Every number is the verifier's (:class:`~mountopt.pareto.ParetoFront`); ``docs/pareto.md``
lists the files and the JSON schema ``mountopt.pareto/1``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

from ..io.atomic import write_folder_atomic
from ..io.toml_writer import dumps_problem
from .json_document import dumps_json
from .solve_report import _explicit_bounds, _variables
from .tables import Table

__all__ = ["SCHEMA", "pareto_document", "point_file_name", "write_pareto_results"]

SCHEMA = "mountopt.pareto/1"


def point_file_name(point) -> str:
    """``points/point-07.toml``: the optimised problem file of table row 7."""
    return f"points/point-{point.index:02d}.toml"


def _point_record(front, point) -> dict:
    limits = dict(zip(front.keys[1:], point.limits)) if point.limits else {}
    return {"index": point.index, "role": point.role, "status": point.status,
            "on_front": point.on_front,
            "limits": {k: float(v) for k, v in limits.items()},
            "terms": {k: float(v) for k, v in zip(front.keys, point.terms)},
            "evaluations": point.evaluations, "attempts": point.attempts,
            "message": point.result.message,
            "file": point_file_name(point) if point.on_front else None}


def pareto_document(problem, design, front) -> dict:
    """The JSON document (schema ``mountopt.pareto/1``)."""
    k = len(front.keys)
    return {
        "schema": SCHEMA,
        "problem": design.name,
        "source": str(problem.source),
        "objectives": [{"key": key, "unit": unit, "role": "minimised" if i == 0
                        else "ε-constrained"} for i, (key, unit) in
                       enumerate(zip(front.keys, front.units))],
        "method": front.settings.method,
        "points_per_limit": front.settings.points if front.settings.method == "grid" else None,
        "adaptive_budget": front.settings.points if front.settings.method == "adaptive" else None,
        "interpolate": front.settings.interpolate,
        "predict": front.settings.predict,
        "payoff": [{"minimised": front.keys[i],
                    "terms": dict(zip(front.keys, map(float, front.payoff[i])))}
                   for i in range(k)],
        "ideal": dict(zip(front.keys, map(float, front.ideal))),
        "nadir": dict(zip(front.keys, map(float, front.nadir))),
        "hypervolume": {"value": front.hypervolume,
                        "unit": " · ".join(front.units),
                        "reference": dict(zip(front.keys, map(float, front.reference))),
                        "normalised": front.hypervolume_normalised,
                        "normalised_reference": 1.0 + front.reference_margin,
                        "normalised_optima": front.hypervolume_normalised_optima},
        "counts": front.counts,
        "evaluations": front.evaluations,
        "seconds": front.seconds,
        "points": [_point_record(front, p) for p in front.points],
        "front_variables": {str(p.index): _variables(design, p.x) for p in front.front},
    }


def _table(front, points, title) -> Table:
    columns = (("point", ""), ("role", ""), ("status", ""), ("on_front", "")) + tuple(
        (k, u) for k, u in zip(front.keys, front.units)) + tuple(
        (f"limit {k}", u) for k, u in zip(front.keys[1:], front.units[1:])) + (
        ("evaluations", ""), ("file", ""))
    rows = tuple((p.index, p.role, p.status, p.on_front, *map(float, p.terms),
                  *([float(v) for v in p.limits] if p.limits else [None] * (len(front.keys) - 1)),
                  p.evaluations, point_file_name(p) if p.on_front else "")
                 for p in points)
    return Table(title, columns, rows)


def _point_text(problem, design, front, point) -> str:
    from .._version import __version__

    metadata = dict(point.result.vehicle.metadata)
    metadata["provenance"] = {
        "tool": f"mountopt {__version__} pareto", "source_file": str(problem.source),
        "point": point.index, "role": point.role, "status": point.status,
        "verified_feasible": bool(point.result.verification.feasible),
        **{f"term {k} [{u}]": float(v) for k, u, v in zip(front.keys, front.units, point.terms)},
        **{f"limit {k} [{u}]": float(v) for k, u, v in zip(front.keys[1:], front.units[1:],
                                                              point.limits)}}
    vehicle = dataclasses.replace(point.result.vehicle, metadata=metadata)
    header = (f"Point {point.index} of the Pareto front of {problem.source}, by mountopt pareto "
              "(verified by the NumPy verifier); see front.json.")
    return dumps_problem(vehicle, _explicit_bounds(problem, problem.sections), header=header)


def _summary(problem, design, front, document, plots: bool) -> str:
    lines = [f"# Pareto front: {design.name}", "",
             f"Source: `{problem.source}`. Minimised: `{front.keys[0]}`; ε-constrained: "
             + ", ".join(f"`{k}`" for k in front.keys[1:])
             + (f" ({front.settings.points} limits each)" if front.settings.method == "grid"
                else f" (adaptive placement, at most {front.settings.points} ε-problems)")
             + ". Every point below was re-checked by the NumPy verifier.", "",
             "## Payoff table", "",
             "| minimised alone | " + " | ".join(f"{k} [{u}]" for k, u in
                                                 zip(front.keys, front.units)) + " |",
             "|---|" + "---:|" * len(front.keys)]
    for i, key in enumerate(front.keys):
        lines.append(f"| {key} | " + " | ".join(f"{v:.6g}" for v in front.payoff[i]) + " |")
    hv = document["hypervolume"]
    lines += ["", "## Hypervolume", "",
              f"- {hv['value']:.6g} [{hv['unit']}] against the reference point "
              + ", ".join(f"{k} = {v:.6g}" for k, v in hv["reference"].items())
              + f" (nadir + {front.reference_margin:g} × (nadir − ideal))",
              f"- normalised (each term as (f − ideal)/(nadir − ideal), reference "
              f"{hv['normalised_reference']:g}): {hv['normalised']:.6f}"
              + (f"; of the verified optima alone (payoff and ε points) "
                 f"{hv['normalised_optima']:.6f}"
                 if front.settings.interpolate or front.settings.predict else ""),
              f"- {front.describe()}"
              + (f" ({front.interpolation_calls} of them verifier calls on designs interpolated "
                 f"between neighbouring front points, {document['counts']['interpolated']} "
                 "feasible: role `interpolated`, status `feasible`, verified but not optima)"
                 if front.settings.interpolate else "")
              + (f" ({front.prediction_calls} of them on designs predicted along the tangents "
                 f"of the front's ε-optima, {document['counts']['predicted']} feasible: role "
                 "`predicted`, status `feasible`, verified but not optima)"
                 if front.settings.predict else ""), "",
              "## Front", "", _table(front, front.front, "front").to_markdown(), ""]
    if plots:
        lines += ["![front](front.png)", ""]
    return "\n".join(lines)


def write_pareto_results(out_dir, problem, design, front, warnings=(), plots: bool = True
                         ) -> Path:
    """Write the front's folder atomically (replacing a folder mountopt wrote, whole).

    Files: ``front.csv`` (the front), ``points.csv`` (every solved point), ``front.json``,
    ``summary.md``, ``front.png`` (unless ``plots`` is False) and ``points/point-NN.toml``, the
    optimised problem file of each point on the front.
    """
    document = pareto_document(problem, design, front)
    if warnings:
        document["warnings"] = list(warnings)
    files = {
        "front.json": dumps_json(document).encode("utf-8"),
        "front.csv": _table(front, front.front, "front").to_csv().encode("utf-8"),
        "points.csv": _table(front, front.points, "points").to_csv().encode("utf-8"),
        "summary.md": _summary(problem, design, front, document, plots).encode("utf-8"),
    }
    for point in front.front:
        files[point_file_name(point)] = _point_text(problem, design, front, point).encode("utf-8")
    if plots:
        from .pareto_plots import front_png

        files["front.png"] = front_png(front, design.name)
    return write_folder_atomic(Path(out_dir), files)
