"""Outputs of an identification: the identified problem file, JSON and text reports.

The identified problem file is a complete vehicle (loadable by ``mountopt analyze``) with its
provenance in ``[meta.provenance]``; every number in the reports comes from the NumPy analysis
of the identified vehicle (:mod:`mountopt.identify.run`).
"""

from __future__ import annotations

import dataclasses
import datetime

import numpy as np

from ..io.toml_writer import dumps_problem
from .run import IdentificationResult

__all__ = ["SCHEMA", "identify_document", "format_identification", "identified_problem_text",
           "residual_rows"]

SCHEMA = "mountopt.identify/1"


def _f(value, digits: int = 10):
    value = float(value)
    return value if not np.isfinite(value) else float(f"{value:.{digits}g}")


def residual_rows(result: IdentificationResult) -> list[dict]:
    """One row per target frequency: system, mode, target, identified, error, label."""
    rows, k = [], 0
    best = result.best
    for target in result.settings.targets:
        for mode, f_star, w in zip(target.modes, target.frequencies_hz, target.weights,
                                   strict=True):
            rows.append({
                "system": target.system,
                "mode": int(mode) + 1,
                "target_hz": _f(f_star),
                "identified_hz": _f(best.frequencies_hz[k]),
                "error_percent": _f(best.errors_percent[k], 6),
                "weight": _f(w),
                "label": result.labels[k] if result.labels else "",
                "close_to_neighbour": bool(result.close_modes[k]) if result.close_modes else False,
                "source": target.source,
            })
            k += 1
    return rows


def _parameter_rows(result: IdentificationResult) -> list[dict]:
    rows = []
    ident = {p.name: p for p in result.identifiability.parameters}
    for p, value, scaled in zip(result.settings.parameters, result.best.values,
                                result.best.start.scaled, strict=True):
        q = ident[p.name]
        rows.append({
            "name": p.name,
            "fields": list(p.fields),
            "unit": p.unit,
            "value": _f(value / p.scale),
            "lower": _f(min(p.lower / p.scale, p.upper / p.scale)),
            "upper": _f(max(p.lower / p.scale, p.upper / p.scale)),
            "start": _f(p.start / p.scale),
            "scaled": _f(scaled),
            "reference": _f(q.reference),
            "std": _f(q.std),
            "std_percent": _f(q.std_percent, 6),
            "std_data_percent": _f(q.std_data_percent, 6),
            "at_bound": q.at_bound,
            "verdict": q.verdict,
        })
    return rows


def _summary(result: IdentificationResult) -> dict:
    errors = result.best.errors_percent
    finite = np.all(np.isfinite(errors))
    return {
        "max_abs_error_percent": _f(np.max(np.abs(errors))) if finite else None,
        "rms_error_percent": _f(np.sqrt(np.mean(errors**2))) if finite else None,
        "objective": _f(result.best.objective),
    }


def identify_document(result: IdentificationResult) -> dict:
    """The JSON-ready document of an identification (schema ``mountopt.identify/1``)."""
    from .._version import __version__

    st = result.settings
    return {
        "schema": SCHEMA,
        "mountopt_version": __version__,
        "problem": result.problem.name,
        "source_file": result.problem.source,
        "success": result.success,
        "message": result.failure_message(),
        "tolerance_percent": st.tolerance_percent,
        "hessian": st.hessian,
        "seed": st.seed,
        "best_start": result.best.start.index,
        "best_strategy": result.best.start.strategy,
        **_summary(result),
        "residuals": residual_rows(result),
        "parameters": _parameter_rows(result),
        "identifiability": _identifiability_document(result),
        "starts": [
            {
                "index": c.start.index,
                "strategy": c.start.strategy,
                "ipopt_status": c.start.return_status,
                "status": c.start.status,
                "iterations": c.start.iterations,
                "objective": _f(c.objective),
                "max_abs_error_percent": _f(c.max_error_percent),
                "physical": not c.problem,
                "accepted": c.accepted,
            }
            for c in result.checks
        ],
    }


def _direction_document(d) -> dict:
    return {
        "std_percent": _f(d.std_percent, 6),
        "coefficients": {k: _f(v, 4) for k, v in d.coefficients.items()},
        "fixed": None if d.fixed is None else {k: _f(v, 4) for k, v in d.fixed.items()},
        "fixed_std_percent": None if d.fixed_std_percent is None else _f(d.fixed_std_percent, 6),
        "text": d.describe(),
    }


def _identifiability_document(result: IdentificationResult) -> dict:
    st = result.settings
    ident = result.identifiability
    return {
        "frequency_accuracy_percent": ident.accuracy_percent,
        "determined_percent": ident.determined_percent,
        "singular_values": [_f(v) for v in ident.singular_values],
        "condition": _f(ident.condition),
        "rank": ident.rank,
        "free_parameters": list(ident.free),
        "parameters_count": len(st.parameters),
        "targets_count": st.n_targets,
        "determined": ident.names("determined"),
        "not_determined": ident.names("not determined"),
        "at_bound": ident.names("at bound"),
        "undetermined_directions": [_direction_document(d) for d in ident.directions],
    }


def format_identification(result: IdentificationResult) -> str:
    """Readable report: starts, residual per frequency, parameters and identifiability."""
    st = result.settings
    summary = _summary(result)
    lines = [f"mountopt identify '{result.problem.name}': {len(st.parameters)} parameters, "
             f"{st.n_targets} target frequencies, {st.starts} starts (seed {st.seed}), each "
             f"solved two ways, Hessian {st.hessian}"]
    lines += ["", "Starts (IPOPT status, then the NumPy re-check)",
              f"  {'#':>3}  {'run':<8}{'IPOPT return_status':<36} {'it':>5}  {'max |err| %':>11}"
              f"  accepted"]
    for c in result.checks:
        lines.append(f"  {c.start.index:>3}  {c.start.strategy:<8}{c.start.return_status:<36}"
                     f" {c.start.iterations:>5}"
                     f"  {c.max_error_percent:11.4f}  {'yes' if c.accepted else 'no'}"
                     + (f"  ({c.problem})" if c.problem else ""))
    verdict = "accepted" if result.success else "NOT accepted: " + result.failure_message()
    lines += ["", f"Best: start {result.best.start.index} ({result.best.start.strategy}), "
                  f"{verdict}"]
    if summary["max_abs_error_percent"] is not None:
        lines.append(f"  largest |error| {summary['max_abs_error_percent']:.4f} %, "
                     f"rms {summary['rms_error_percent']:.4f} % "
                     f"(tolerance {st.tolerance_percent:g} %)")
    lines += ["", "Residual per frequency (NumPy analysis of the identified vehicle)",
              f"  {'system':<16}{'mode':>5}{'target Hz':>11}{'model Hz':>11}{'error %':>9}  label"]
    for row in residual_rows(result):
        flag = "  (close to a neighbour: modes may swap)" if row["close_to_neighbour"] else ""
        lines.append(f"  {row['system']:<16}{row['mode']:>5}{row['target_hz']:11.3f}"
                     f"{row['identified_hz']:11.3f}{row['error_percent']:9.3f}  {row['label']}"
                     f"{flag}")
    ident = result.identifiability
    lines += ["", f"Parameters and identifiability (std: one standard deviation for a "
                  f"{ident.accuracy_percent:g} % accuracy of every frequency, relative to the "
                  f"value; determined when ≤ {ident.determined_percent:g} %; docs/identify.md)",
              f"  {'parameter':<34}{'value':>11} {'unit':<6}{'bounds':>21}{'std':>11}"
              f"{'std %':>10}  verdict"]
    for row in _parameter_rows(result):
        bounds = f"[{row['lower']:.6g}, {row['upper']:.6g}]"
        std = "-" if row["at_bound"] else f"{row['std']:.3g}"
        percent = "-" if row["at_bound"] else f"{row['std_percent']:.3g}"
        lines.append(f"  {row['name']:<34}{row['value']:11.5g} {row['unit']:<6}{bounds:>21}"
                     f"{std:>11}{percent:>10}  {row['verdict']}")
    sv = ", ".join(f"{v:.3g}" for v in ident.singular_values)
    lines += ["", f"  singular values of the scaled Jacobian (residuals in accuracy units per "
                  f"relative parameter change): {sv}",
              f"  rank {ident.rank} of {len(ident.free)} free parameters "
              f"({len(st.parameters) - len(ident.free)} rest on a bound), condition "
              f"{ident.condition:.3g}"]
    if ident.directions:
        lines += ["", f"Combinations the targets do not fix (std > {ident.determined_percent:g} "
                      f"% along the direction; coefficients of relative changes)"]
        lines += [f"  {i + 1}. {d.describe()}" for i, d in enumerate(ident.directions)]
    else:
        lines += ["", "  Every combination of the free parameters is fixed by the targets."]
    return "\n".join(lines) + "\n"


def _provenance(result: IdentificationResult, command: str) -> dict:
    summary = _summary(result)
    targets = []
    rows = residual_rows(result)
    k = 0
    for target in result.settings.targets:
        n = target.frequencies_hz.size
        part = rows[k:k + n]
        k += n
        targets.append({
            "system": target.system,
            "source": target.source,
            "modes": [r["mode"] for r in part],
            "frequencies_hz": [r["target_hz"] for r in part],
            "identified_hz": [_f(r["identified_hz"], 6) for r in part],
            "error_percent": [_f(r["error_percent"], 4) for r in part],
        })
    return {
        "command": command,
        "date": datetime.date.today().isoformat(),
        "input": result.problem.source,
        "parameters": [p.name for p in result.settings.parameters],
        "seed": result.settings.seed,
        "starts": result.settings.starts,
        "best_start": result.best.start.index,
        "best_strategy": result.best.start.strategy,
        "max_abs_error_percent": _f(summary["max_abs_error_percent"], 4),
        "rms_error_percent": _f(summary["rms_error_percent"], 4),
        "targets": targets,
        "identifiability": _identifiability_provenance(result),
    }


def _identifiability_provenance(result: IdentificationResult) -> dict:
    """Verdicts, uncertainties and undetermined combinations, for ``[meta.provenance]``."""
    ident = result.identifiability
    return {
        "frequency_accuracy_percent": ident.accuracy_percent,
        "determined_percent": ident.determined_percent,
        "determined": ident.names("determined"),
        "not_determined": ident.names("not determined"),
        "at_bound": ident.names("at bound"),
        "std_percent": {p.name: _f(p.std_percent, 4) for p in ident.parameters
                        if not p.at_bound and np.isfinite(p.std_percent)},
        "undetermined_directions": [d.describe() for d in ident.directions],
    }


def identified_problem_text(result: IdentificationResult, command: str) -> str:
    """The identified vehicle as a problem file, with ``[meta.provenance]`` and a header.

    Every extension section of the input except ``[identify]`` is carried over.

    Parameters
    ----------
    result : IdentificationResult
        A result with a physical best point (``result.vehicle`` not None).
    command : str
        The command line that produced it, recorded in the provenance.
    """
    if result.vehicle is None:
        raise ValueError("the best point is not a physical vehicle; nothing to write")
    summary = _summary(result)
    names = ", ".join(p.name for p in result.settings.parameters)
    residual = (f"largest frequency error {summary['max_abs_error_percent']:.3g} %, "
                f"rms {summary['rms_error_percent']:.3g} %")
    sources = "; ".join(sorted({t.source for t in result.settings.targets if t.source}))
    note = (f"Identified by mountopt identify (model updating), not published: {names} were "
            f"fitted to the target frequencies ({sources or 'see meta.provenance.targets'}); "
            f"{residual}.")
    extra = result.settings.notes.strip()
    meta = dict(result.vehicle.metadata)
    meta["notes"] = f"{extra} {note}".strip() if extra else note
    meta["provenance"] = _provenance(result, command)
    vehicle = dataclasses.replace(result.vehicle, metadata=meta)
    sections = {k: v for k, v in result.problem.sections.items() if k != "identify"}
    header = "\n".join([
        f"{vehicle.name}: {meta.get('description', '')}".rstrip(": "),
        f"Generated by `{command}`; do not edit by hand, regenerate.",
        *(_wrap(extra) if extra else []),
        "Identified, not published: " + names + ".",
        f"Residual against the targets: {residual} (per frequency in meta.provenance.targets).",
    ])
    return dumps_problem(vehicle, sections, header=header)


def _wrap(text: str, width: int = 96) -> list[str]:
    words, lines, line = text.split(), [], ""
    for word in words:
        if line and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = word
        else:
            line = f"{line} {word}".strip()
    return lines + ([line] if line else [])
