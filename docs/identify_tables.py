"""Print the "Residuals and identified values" tables of ``docs/identify.md``.

Run from the repository root, after the identification (``results/identify/paper-*.json``)::

    python docs/identify_tables.py

Every number comes from the JSON reports written by ``mountopt identify --report`` (the NumPy
analysis of the identified files).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
SYSTEM = {"blocked_chassis": "Table 3 chassis", "coupled": "Table 4", "grounded": "Table 3"}


def _g(value, digits: int = 4) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "inf" if value is not None else "-"
    return f"{value:.{digits}g}"


def tables(vehicle: str) -> str:
    """Markdown of one vehicle's identification report."""
    doc = json.loads((REPO / f"results/identify/paper-{vehicle}.json").read_text("utf-8"))
    ident = doc["identifiability"]
    n_starts = max(s["index"] for s in doc["starts"]) + 1
    lines = [f"#### paper-{vehicle}: largest |error| {doc['max_abs_error_percent']:.2f} %, rms "
             f"{doc['rms_error_percent']:.2f} % (best start {doc['best_start']} "
             f"({doc['best_strategy']}) of {n_starts}, seed {doc['seed']})", "",
             "| system | mode | paper (Hz) | identified (Hz) | error (%) | label |",
             "|---|---|---|---|---|---|"]
    for r in doc["residuals"]:
        flag = " (close to a neighbour)" if r["close_to_neighbour"] else ""
        lines.append(f"| {SYSTEM[r['system']]} | {r['mode']} | {r['target_hz']:g} | "
                     f"{r['identified_hz']:.3f} | {r['error_percent']:+.2f} | {r['label']}{flag} |")
    lines += ["", "| parameter | identified | unit | bounds | std | std (% of value) | verdict |",
              "|---|---|---|---|---|---|---|"]
    for p in doc["parameters"]:
        std = "-" if p["at_bound"] else _g(p["std"], 3)
        pct = "-" if p["at_bound"] else _g(p["std_percent"], 3)
        lines.append(f"| {p['name']} | {_g(p['value'])} | {p['unit']} | {_g(p['lower'])} – "
                     f"{_g(p['upper'])} | {std} | {pct} | {p['verdict']} |")
    lines += ["", f"Accuracy {ident['frequency_accuracy_percent']:g} % per frequency, determined "
                  f"≤ {ident['determined_percent']:g} %: {len(ident['determined'])} determined, "
                  f"{len(ident['not_determined'])} not determined, {len(ident['at_bound'])} at a "
                  f"bound; rank {ident['rank']} of {len(ident['free_parameters'])} free "
                  f"parameters, condition {_g(ident['condition'], 3)}. Combinations the targets "
                  f"do not fix (best fixed first):", ""]
    lines += [f"- {d['text']}" for d in ident["undetermined_directions"]]
    return "\n".join(lines)


def main() -> None:
    for vehicle in ("6cyl", "4cyl", "3cyl"):
        print(tables(vehicle))
        print()


if __name__ == "__main__":
    main()
