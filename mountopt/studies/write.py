"""The outputs of a study: the table (CSV always, Parquet with pyarrow) and its figures.

Numbers are written with Python's shortest round-trip representation (``repr``), so a row
read back from ``study.csv`` is the row computed, bit for bit. Everything is written at once,
atomically, into a folder mountopt owns (:func:`mountopt.io.atomic.write_folder_atomic`).
"""

from __future__ import annotations

import csv
import io
import json

import numpy as np

from ..io.atomic import write_folder_atomic
from ..report.plotting import fixed_title_builder, new_figure, png_bytes

__all__ = ["table_csv", "table_parquet", "parquet_available", "write_study", "scatter_png",
           "parallel_png", "plotted_columns", "MAX_LINES"]

MAX_LINES = 2000
"""Most variants drawn in the parallel-coordinate figure (evenly spaced over the table)."""


def _cell(value) -> str:
    if isinstance(value, (float, np.floating)):
        return repr(float(value))
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    return str(value)


def table_csv(columns: dict) -> bytes:
    """The table as CSV (a header of column names, then one row per variant)."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    names = list(columns)
    writer.writerow(names)
    data = [columns[n].tolist() for n in names]
    for row in zip(*data):
        writer.writerow([_cell(v) for v in row])
    return out.getvalue().encode("utf-8")


def parquet_available() -> bool:
    """True when pyarrow imports (the ``study`` extra)."""
    try:
        import pyarrow  # noqa: F401
        import pyarrow.parquet  # noqa: F401
    except ImportError:
        return False
    return True


def table_parquet(columns: dict) -> bytes:
    """The table as Parquet (pyarrow; one typed column per table column)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({name: pa.array(np.asarray(values).tolist()) for name, values in
                      columns.items()})
    sink = io.BytesIO()
    pq.write_table(table, sink)
    return sink.getvalue()


def plotted_columns(result) -> tuple:
    """``(factor columns, output columns)`` of the figures: every factor (at most 6) and the
    grounded frequencies, the TRA residual and each load case's worst travel margin."""
    names = list(result.columns)
    factors = names[1:1 + len(result.spec.factors)][:6]
    outputs = [n for n in names if n.startswith("grounded_f")] + ["tra_residual"] + \
        [n for n in names if n.endswith(".worst_travel_margin_mm")]
    return factors, outputs


@fixed_title_builder
def scatter_png(result) -> bytes:
    """Every plotted output (rows) against every factor (columns), one dot per variant."""
    factors, outputs = plotted_columns(result)
    figure = new_figure((2.2 * len(factors) + 0.8, 1.5 * len(outputs) + 0.8), left=0.09,
                        right=0.98, bottom=0.08, top=0.95, wspace=0.08, hspace=0.1)
    axes = figure.subplots(len(outputs), len(factors), squeeze=False, sharex="col",
                           sharey="row")
    step = max(1, result.rows // 5000)  # ≤ 5000 dots per panel: the figure stays cheap
    for i, out in enumerate(outputs):
        for j, fac in enumerate(factors):
            ax = axes[i][j]
            ax.plot(result.columns[fac][::step], result.columns[out][::step], ".",
                    markersize=2.0, color="tab:blue", alpha=0.5, rasterized=True)
            if j == 0:
                ax.set_ylabel(out.replace("grounded_", "").replace("_Hz", " [Hz]")
                              .replace(".worst_travel_margin_mm", "\nmargin [mm]")
                              .replace("loads.", ""), fontsize=7)
            if i == len(outputs) - 1:
                ax.set_xlabel(fac, fontsize=6)
            ax.tick_params(labelsize=6)
    figure.suptitle(f"{result.rows} variants ({result.spec.design}): outputs against factors",
                    fontsize=9)
    return png_bytes(figure)


@fixed_title_builder
def parallel_png(result) -> bytes:
    """Parallel coordinates: factors then outputs, each scaled to its range, one line per
    variant (at most :data:`MAX_LINES`), coloured by the TRA residual."""
    from matplotlib import colormaps
    from matplotlib.collections import LineCollection

    factors, outputs = plotted_columns(result)
    names = factors + outputs
    take = np.unique(np.linspace(0, result.rows - 1, min(result.rows, MAX_LINES)).astype(int))
    data = np.array([np.asarray(result.columns[n], dtype=float)[take] for n in names]).T
    lo, hi = np.nanmin(data, axis=0), np.nanmax(data, axis=0)
    scaled = (data - lo) / np.where(hi > lo, hi - lo, 1.0)
    x = np.arange(len(names))
    figure = new_figure((max(6.0, 0.9 * len(names)), 5.0), left=0.06, right=0.98, bottom=0.4,
                        top=0.92)
    ax = figure.add_subplot()
    colour = scaled[:, names.index("tra_residual")]
    lines = LineCollection([np.column_stack([x, s]) for s in scaled], linewidths=0.4,
                           alpha=0.35, colors=colormaps["viridis"](np.nan_to_num(colour)))
    ax.add_collection(lines)
    ax.set_xlim(-0.2, len(names) - 0.8)
    ax.set_ylim(-0.03, 1.03)
    ax.set_xticks(x)
    ax.set_xticklabels(names, rotation=60, ha="right", fontsize=6)
    ax.set_ylabel("each axis scaled to its range", fontsize=7)
    for i in x:
        ax.axvline(i, color="0.6", linewidth=0.5)
    ax.set_title(f"{len(take)} of {result.rows} variants; colour: TRA residual (yellow high)",
                 fontsize=8)
    return png_bytes(figure)


def summary_json(result, problem, parquet: bool) -> bytes:
    """``study.json``: what was run (design, factors, executor, timings) and the files."""
    spec = result.spec
    document = {
        "problem": str(problem.source), "design": spec.design, "variants": result.rows,
        "seed": spec.seed, "count": spec.count or None, "levels": list(spec.levels) or None,
        "factors": [{"name": p.name, "fields": list(p.fields), "component": p.index,
                     "lower": p.lower / p.scale, "upper": p.upper / p.scale, "unit": p.unit}
                    for p in spec.factors],
        "path": result.stats["path"], "executor": result.stats["executor"],
        "tasks": result.stats["tasks"], "seconds": result.stats["seconds"],
        "columns": list(result.columns),
        "files": ["study.csv"] + (["study.parquet"] if parquet else []),
    }
    return (json.dumps(document, indent=2, ensure_ascii=False) + "\n").encode("utf-8")


def write_study(folder, result, problem, *, plots: bool = True, parquet: bool | None = None):
    """Write ``study.csv`` (+ ``study.parquet``), ``study.json`` and the figures, atomically.

    Parameters
    ----------
    folder : str or Path
        A folder mountopt may replace (absent, empty, or written by mountopt).
    result : StudyResult
    problem : Problem
    plots : bool
        Also ``scatter.png`` and ``parallel.png``.
    parquet : bool, optional
        Default: when pyarrow imports.

    Returns
    -------
    list of str
        The files written.
    """
    parquet = parquet_available() if parquet is None else parquet
    files = {"study.csv": table_csv(result.columns)}
    if parquet:
        files["study.parquet"] = table_parquet(result.columns)
    if plots:
        files["scatter.png"] = scatter_png(result)
        files["parallel.png"] = parallel_png(result)
    files["study.json"] = summary_json(result, problem, parquet)
    write_folder_atomic(folder, files)
    return list(files)
