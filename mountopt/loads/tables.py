"""The engineer's table of the load cases: mount × axis × case, as text, CSV, markdown and JSON.

Engineer's units at this boundary: mm, N, N/mm, deg.
"""

from __future__ import annotations

import csv
import io
import math

import numpy as np

from ..model.curves import AXES
from ..units import DEG, MM, N_PER_MM

__all__ = ["COLUMNS", "table_rows", "case_rows", "format_text", "format_csv", "format_markdown",
           "loads_document", "SCHEMA"]

SCHEMA = "mountopt.loads/1"

COLUMNS = (
    ("case", ""), ("mount", ""), ("axis", ""), ("deflection_mm", "mm"), ("force_N", "N"),
    ("static_rate_N_per_mm", "N/mm"), ("dynamic_rate_N_per_mm", "N/mm"),
    ("travel_margin_mm", "mm"), ("force_margin_N", "N"), ("within_curve", ""),
)
"""The columns of a table row: key and unit."""


def _margin(value, unit):
    """A margin in the engineer's unit; None when there is no limit."""
    return None if math.isinf(value) else float(value / unit)


def table_rows(equilibria) -> list[dict]:
    """One row per case, mount and axis (engineer's units; a margin is None without a limit)."""
    rows = []
    for eq in equilibria:
        for state in eq.mounts:
            for a, axis in enumerate(AXES):
                rows.append({
                    "case": eq.case.name, "mount": state.name, "axis": axis,
                    "deflection_mm": float(state.deflection[a] / MM),
                    "force_N": float(state.force[a]),
                    "static_rate_N_per_mm": float(state.rate[a] / N_PER_MM),
                    "dynamic_rate_N_per_mm": float(state.dynamic_rate[a] / N_PER_MM),
                    "travel_margin_mm": _margin(state.travel_margin[a], MM),
                    "force_margin_N": _margin(state.force_margin[a], 1.0),
                    "within_curve": axis not in state.beyond_table,
                })
    return rows


def case_rows(equilibria) -> list[dict]:
    """One row per case: CG displacement [mm] and rotation [deg], residual, iterations, status."""
    rows = []
    for eq in equilibria:
        q = eq.displacement
        rows.append({
            "case": eq.case.name, "description": eq.case.description,
            "cg_displacement_mm": [float(v) for v in q[:3] / MM],
            "cg_rotation_deg": [float(v) for v in q[3:] / DEG],
            "load_N": [float(v) for v in eq.load[:3]],
            "load_moment_N_m": [float(v) for v in eq.load[3:]],
            "residual": float(eq.residual), "iterations": int(eq.iterations),
            "status": "ok" if eq.ok else "failed", "failure": eq.failure,
            "worst_travel_margin_mm": _worst(eq, "travel_margin", MM),
            "worst_force_margin_N": _worst(eq, "force_margin", 1.0),
            "limits_exceeded": _exceeded(eq),
        })
    return rows


def _exceeded(eq) -> list[str]:
    """``"RHM u travel by 0.57 mm"`` for every negative margin."""
    found = []
    for state in eq.mounts:
        for a, axis in enumerate(AXES):
            if state.travel_margin[a] < 0.0:
                found.append(f"{state.name} {axis} travel by {-state.travel_margin[a] / MM:.2f} mm")
            if state.force_margin[a] < 0.0:
                found.append(f"{state.name} {axis} force by {-state.force_margin[a]:.0f} N")
    return found


def _worst(eq, what, unit):
    return _margin(min(float(np.min(getattr(s, what))) for s in eq.mounts), unit)


def _number(value, digits=1) -> str:
    if isinstance(value, bool):
        return "yes" if value else "NO"
    if value is None:
        return "—"
    if isinstance(value, float):
        return f"{value:.{digits}f}"
    return str(value)


_HEADERS = ("mount", "axis", "δ [mm]", "f [N]", "k_stat [N/mm]", "k_dyn [N/mm]",
            "travel margin [mm]", "force margin [N]", "in curve")
_KEYS = ("mount", "axis", "deflection_mm", "force_N", "static_rate_N_per_mm",
         "dynamic_rate_N_per_mm", "travel_margin_mm", "force_margin_N", "within_curve")
_DIGITS = {"deflection_mm": 2, "force_N": 0, "static_rate_N_per_mm": 1,
           "dynamic_rate_N_per_mm": 1, "travel_margin_mm": 2, "force_margin_N": 0}


def _case_header(case: dict) -> list[str]:
    d, r = case["cg_displacement_mm"], case["cg_rotation_deg"]
    status = ("ok" if case["status"] == "ok" else f"FAILED: {case['failure']}")
    lines = [f"load case '{case['case']}'" + (f" — {case['description']}"
                                              if case["description"] else ""),
             f"  equilibrium: {case['iterations']} Newton iterations, relative residual "
             f"{case['residual']:.1e}, {status}",
             "  CG displacement [mm]: " + "  ".join(f"{s} {v:+.2f}" for s, v in zip("XYZ", d))
             + "   rotation [deg]: " + "  ".join(f"{s} {v:+.3f}" for s, v in zip("XYZ", r))]
    if case["limits_exceeded"]:
        lines.append("  LIMITS EXCEEDED: " + "; ".join(case["limits_exceeded"]))
    return lines


def format_text(equilibria, title: str = "") -> str:
    """The terminal table, grouped by case (a negative margin is a violated limit)."""
    rows = table_rows(equilibria)
    cells = [[_number(row[k], _DIGITS.get(k, 1)) for k in _KEYS] for row in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) for i, h in enumerate(_HEADERS)]
    lines = [title] if title else []
    for case in case_rows(equilibria):
        lines += [""] + _case_header(case)
        lines.append("  " + "  ".join(h.rjust(w) for h, w in zip(_HEADERS, widths)))
        for row, cell in zip(rows, cells):
            if row["case"] == case["case"]:
                lines.append("  " + "  ".join(c.rjust(w) for c, w in zip(cell, widths)))
    return "\n".join(lines) + "\n"


def format_csv(equilibria) -> str:
    """The table as CSV: one row per case, mount and axis; empty margin = no limit."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow([key for key, _ in COLUMNS])
    for row in table_rows(equilibria):
        writer.writerow(["" if row[k] is None
                         else (f"{row[k]:.10g}" if isinstance(row[k], float) else row[k])
                         for k, _ in COLUMNS])
    return buffer.getvalue()


def format_markdown(equilibria, title: str = "Load cases") -> str:
    """The table as markdown: a summary of the cases, then one table per case."""
    lines = [f"# {title}", "", "A negative margin is a violated limit; — means no limit.", "",
             "| case | iterations | residual | CG displacement [mm] | CG rotation [deg] | "
             "worst travel margin [mm] | worst force margin [N] | limits exceeded | status |",
             "|---|---|---|---|---|---|---|---|---|"]
    cases = case_rows(equilibria)
    for case in cases:
        status = "ok" if case["status"] == "ok" else f"**failed**: {case['failure']}"
        lines.append(
            f"| `{case['case']}` | {case['iterations']} | {case['residual']:.1e} | "
            + ", ".join(f"{v:+.2f}" for v in case["cg_displacement_mm"]) + " | "
            + ", ".join(f"{v:+.3f}" for v in case["cg_rotation_deg"]) + " | "
            + f"{_number(case['worst_travel_margin_mm'], 2)} | "
            + f"{_number(case['worst_force_margin_N'], 0)} | "
            + ("; ".join(case["limits_exceeded"]) or "none") + f" | {status} |")
    rows = table_rows(equilibria)
    for case in cases:
        lines += ["", f"## `{case['case']}`" + (f": {case['description']}"
                                                 if case["description"] else ""), "",
                  "| " + " | ".join(_HEADERS) + " |", "|" + "---|" * len(_HEADERS)]
        for row in rows:
            if row["case"] == case["case"]:
                lines.append("| " + " | ".join(_number(row[k], _DIGITS.get(k, 1))
                                               for k in _KEYS) + " |")
    return "\n".join(lines) + "\n"


def loads_document(equilibria, problem_name: str, modes_at: str | None = None,
                   modal: dict | None = None) -> dict:
    """The JSON-ready document of ``mountopt loads`` (schema ``mountopt.loads/1``)."""
    from .._version import __version__

    return {
        "schema": SCHEMA, "mountopt_version": __version__, "problem": problem_name,
        "units": {key: unit for key, unit in COLUMNS if unit},
        "cases": case_rows(equilibria),
        "rows": table_rows(equilibria),
        "modes_at": modes_at,
        "modal": modal,
    }
