"""The outputs of ``mountopt solve``: optimised problem file, report.json, summary.md, plots.

Everything is computed from the verifier's numbers (:class:`~mountopt.verify.Verification`)
and from direct NumPy solves; nothing here trusts a solver. The folder is written atomically:
all files go to a temporary sibling folder that replaces the destination only once complete.
"""

from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np

from ..conventions import DOF_SYMBOLS
from ..io.atomic import write_folder_atomic
from ..io.toml_writer import dumps_problem
from ..model.fields import field_value
from ..model.systems import vehicle_matrices
from ..units import DEG, MM, N_PER_MM, rad_s_from_hz
from .json_document import dumps_json
from .plotting import fixed_title_builder, log_minor_ticks, new_figure, png_bytes

__all__ = ["SCHEMA", "grounded_frf", "torque_purity", "coupling_errors", "solve_document",
           "summary_markdown", "optimised_problem_text", "write_solve_results"]

SCHEMA = "mountopt.solve/1"
FRF_HZ = np.geomspace(1.0, 40.0, 397)
"""Frequencies of the grounded FRF plot and of the θ_y-purity check [Hz] (log-spaced, so that
no point falls exactly on the round-number resonance of an undamped test layout)."""
COUPLING_HZ = np.linspace(20.0, 30.0, 101)
"""The paper's band for the coupling-order finding (section 4.2, Figures 8-9) [Hz]."""


def _torque(vehicle, torque_N_m: float = 1.0) -> np.ndarray:
    return np.concatenate([np.zeros(3), torque_N_m * vehicle.conventions.torque_axis])


def grounded_frf(vehicle, frequencies_hz=FRF_HZ, torque_N_m: float = 1.0) -> np.ndarray:
    """Grounded powerplant response to the crank torque (eqs. 16, 25), one solve per frequency
    in one batched call: ``(n_f, 6)`` complex [m, rad]."""
    system = vehicle_matrices(vehicle).system("grounded")
    Z = system.dynamic_stiffness(rad_s_from_hz(np.asarray(frequencies_hz, dtype=float)))
    force = np.broadcast_to(_torque(vehicle, torque_N_m).astype(complex), (Z.shape[0], 6))
    return np.linalg.solve(Z, force[..., None])[..., 0]


def torque_purity(vehicle, frf: np.ndarray) -> dict:
    """How purely the grounded powerplant rotates about the torque axis (paper Figure 6).

    Returns the dominant rotation dof of the torque axis and ``max_f max_k |q_k| / |q_dom|`` over
    the other dofs (SI: m or rad per rad), 0 for a perfectly decoupled TRA.
    """
    dof = 3 + int(np.argmax(np.abs(vehicle.conventions.torque_axis)))
    others = [k for k in range(6) if k != dof]
    ratio = np.abs(frf[:, others]) / np.abs(frf[:, [dof]])
    return {"dof": DOF_SYMBOLS[dof], "max_other_to_dominant": float(ratio.max()),
            "frequencies_hz": [float(FRF_HZ[0]), float(FRF_HZ[-1])]}


def coupling_errors(vehicle, frequencies_hz=COUPLING_HZ, torque_N_m: float = 1.0) -> dict:
    """Relative error of the order-N responses (eq. 24) against the exact one (eq. 14).

    Computed by :mod:`mountopt.coupling` under the crank torque; ``powerplant_order_2`` and
    ``chassis_order_1`` are ``‖q_N − q‖ / ‖q‖`` of each body in its kinetic-energy norm, per
    frequency (the paper's 1 % finding, section 4.2).
    """
    from ..coupling import coupling_sweep, idle_torque

    sweep = coupling_sweep(vehicle, np.asarray(frequencies_hz, dtype=float),
                           idle_torque(vehicle, torque_N_m), orders=(1, 2))
    pp = sweep.order.error(2, "powerplant")
    ch = sweep.order.error(1, "chassis")
    return {"frequencies_hz": [float(f) for f in frequencies_hz], "norm": "kinetic",
            "powerplant_order_2": pp.tolist(), "chassis_order_1": ch.tolist(),
            "max_powerplant_order_2": float(pp.max()), "max_chassis_order_1": float(ch.max()),
            "within_1_percent": bool(pp.max() <= 0.01 and ch.max() <= 0.01)}


# --- the document ---------------------------------------------------------------------------
def _variables(design, x) -> list:
    rows = []
    for v, base, value in zip(design.space.variables, design.space.baseline, x):
        unit, scale = v.unit
        rows.append({"name": v.name, "unit": unit, "lower": v.lower / scale,
                     "upper": v.upper / scale, "baseline": base / scale, "optimum": value / scale})
    return rows


def _modal(verification) -> dict:
    out = {}
    for name, modal in verification.analysis.systems.items():
        out[name] = {"frequencies_hz": modal.frequencies_hz.tolist(), "labels": list(modal.labels),
                     "dominant_energy_percent": modal.dominant_energy_percent.tolist()}
    return out


def _design_summary(verification) -> dict:
    tra = verification.analysis.tra
    vehicle = verification.analysis.vehicle
    frf = grounded_frf(vehicle)
    out = dict(verification.to_dict())
    out["x"] = verification.x.tolist()
    out["modes"] = _modal(verification)
    out["tra"] = {"residual": tra.residual, "rayleigh_frequency_hz": tra.rayleigh_frequency_hz,
                  "mode_index": tra.mode_index, "mode_frequency_hz": tra.mode_frequency_hz,
                  "energy_fraction_percent": 100.0 * tra.energy_fraction,
                  "axis": tra.axis.tolist()}
    out["grounded_torque_response"] = torque_purity(vehicle, frf)
    if vehicle.has_chassis:
        out["coupling_orders_20_30_hz"] = coupling_errors(vehicle)
    return out


def solve_document(problem, design, result) -> dict:
    """The JSON document of a solve (schema :data:`SCHEMA`, see ``docs/optimize.md``)."""
    from .._version import __version__

    s = design.settings
    return {
        "schema": SCHEMA,
        "mountopt_version": __version__,
        "problem": design.name,
        "source": problem.source,
        "stage": result.stage,
        "status": result.status,
        "feasible": bool(result.verification.feasible),
        "message": result.message,
        "settings": {"stage": s.stage, "starts": s.starts, "seed": s.seed,
                     "max_iter": s.max_iter, "tolerance": s.tolerance, "normalize": s.normalize,
                     "feasibility_tolerance": s.feasibility_tolerance},
        "variables": _variables(design, result.x),
        "baseline": _design_summary(result.baseline),
        "optimum": _design_summary(result.verification),
        "starts": [r.to_dict() for r in result.starts],
        "stats": {k: v for k, v in result.stats.items() if k != "robust"},
        **({"robust": result.stats["robust"]} if "robust" in result.stats else {}),
    }


# --- summary.md -----------------------------------------------------------------------------
def _fmt(value, digits=6) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, float) and (math.isnan(value) or math.isinf(value)):
        return "n/a" if math.isnan(value) else ("∞" if value > 0 else "−∞")
    return f"{value:.{digits}g}"


def summary_markdown(problem, design, result, document: dict, plots: bool = True) -> str:
    """The human summary: baseline vs optimum, constraint tables, modes, TRA, idle, plots
    (``plots=False``: the folder has no PNGs, and the summary no "Plots" section)."""
    base, best = result.baseline, result.verification
    lines = [f"# {design.name}: layout optimisation", "",
             f"Source: `{problem.source}`; stage `{result.stage}`.", "",
             f"**Status: {result.status}** — {result.message}", "",
             "Every value below is the NumPy verifier's (eigh and direct solves), not the "
             "solver's.", "", "## Objective", "",
             "| term | baseline | optimum |", "|---|---:|---:|"]
    for key in best.terms:
        lines.append(f"| {key} | {_fmt(base.terms[key])} | {_fmt(best.terms[key])} |")
    lines.append(f"| **weighted objective** | {_fmt(base.objective)} | {_fmt(best.objective)} |")
    lines += ["", "## Design variables", "", "| variable | unit | lower | upper | baseline | optimum |",
              "|---|---|---:|---:|---:|---:|"]
    for row in document["variables"]:
        lines.append(f"| {row['name']} | {row['unit']} | {_fmt(row['lower'])} | "
                     f"{_fmt(row['upper'])} | {_fmt(row['baseline'])} | {_fmt(row['optimum'])} |")
    lines += ["", "## Constraints at the optimum", "",
              f"Satisfied when margin ≥ −{design.settings.feasibility_tolerance:g} × the check's "
              "scale: its largest finite non-zero bound, or for an equality (every bound 0) the "
              "size of the terms it cancels (docs/optimize.md).", "", best.table(), "",
              "## Constraints at the baseline", "", base.table(), "", "## Modes", ""]
    for name, modal in best.analysis.systems.items():
        before = base.analysis.systems[name]
        lines += [f"### {name}", "", "| mode | baseline [Hz] | label | energy [%] | optimum [Hz] "
                  "| label | energy [%] |", "|---:|---:|---|---:|---:|---|---:|"]
        for i in range(len(modal.frequencies_hz)):
            lines.append(
                f"| {i + 1} | {before.frequencies_hz[i]:.3f} | {before.labels[i]} | "
                f"{before.dominant_energy_percent[i]:.1f} | {modal.frequencies_hz[i]:.3f} | "
                f"{modal.labels[i]} | {modal.dominant_energy_percent[i]:.1f} |")
        lines.append("")
    tb, tr = document["baseline"], document["optimum"]
    lines += ["## Torque roll axis", "", "| | baseline | optimum |", "|---|---:|---:|",
              f"| residual of eq. (27) | {_fmt(tb['tra']['residual'])} | "
              f"{_fmt(tr['tra']['residual'])} |",
              f"| TRA frequency [Hz] | {_fmt(tb['tra']['rayleigh_frequency_hz'])} | "
              f"{_fmt(tr['tra']['rayleigh_frequency_hz'])} |",
              f"| energy of the TRA mode along the TRA [%] | "
              f"{_fmt(tb['tra']['energy_fraction_percent'])} | "
              f"{_fmt(tr['tra']['energy_fraction_percent'])} |",
              f"| grounded response to crank torque, max other dof / "
              f"{tr['grounded_torque_response']['dof']} (1–40 Hz) | "
              f"{_fmt(tb['grounded_torque_response']['max_other_to_dominant'])} | "
              f"{_fmt(tr['grounded_torque_response']['max_other_to_dominant'])} |", ""]
    if best.idle:
        bi, oi = base.idle, best.idle
        lines += [f"## Idle ({_fmt(oi['frequency_hz'])} Hz, {_fmt(oi['torque_N_m'])} N·m)", "",
                  "| | baseline | optimum |", "|---|---:|---:|"]
        for key in ("chassis_response_m_s2", "transmitted_force_N", "coupling_order_powerplant",
                    "coupling_order_chassis"):
            lines.append(f"| {key} | {_fmt(bi.get(key))} | {_fmt(oi.get(key))} |")
        lines.append("")
    if "coupling_orders_20_30_hz" in tr:
        c = tr["coupling_orders_20_30_hz"]
        lines += ["## Coupling order, 20–30 Hz (paper section 4.2)", "",
                  f"Optimum: powerplant N = 2 within {100 * c['max_powerplant_order_2']:.3g} %, "
                  f"chassis N = 1 within {100 * c['max_chassis_order_1']:.3g} % of the exact "
                  f"response (paper: both within 1 %): "
                  f"{'reproduced' if c['within_1_percent'] else 'NOT reproduced'}.", ""]
    if "robust" in result.stats:
        lines += _robust_section(result.stats["robust"])
    diagnosis = getattr(result, "diagnosis", None)
    if diagnosis is not None:
        lines += ["## Why infeasible (elastic phase)", "",
                  *[f"- {line.strip()}" for line in diagnosis.lines()], ""]
    if plots:
        lines += ["## Plots", "", "![frequencies](frequencies.png)", "",
                  "![grounded response to the crank torque](frf.png)", ""]
    lines += ["## Starts", "", "| start | origin | IPOPT status | iterations | time [s] | "
              "verified objective | feasible |", "|---:|---|---|---:|---:|---:|:---:|"]
    for r in result.starts:
        lines.append(f"| {r.index} | {r.origin} | {r.return_status} | {r.iterations} | "
                     f"{r.seconds:.3f} | {_fmt(r.objective)} | {'yes' if r.feasible else 'no'} |")
    if "stiffness_stage" in result.stats:
        st = result.stats["stiffness_stage"]
        lines += ["", f"Stiffness SDP: {st['status']} ({st['solver_status']}), verified objective "
                      f"{_fmt(st['verified_objective'])}, feasible "
                      f"{'yes' if st['verified_feasible'] else 'no'}; {st['message']}"]
    return "\n".join(lines) + "\n"


def _reliability_cell(rel) -> str:
    if rel is None:
        return "not run"
    lo, hi = rel["interval_95"]
    return (f"{100 * rel['probability']:.3f} % [{100 * lo:.3f}, {100 * hi:.3f}] "
            f"({rel['samples']} samples)")


def _robust_section(robust: dict) -> list:
    """Nominal and robust optima side by side (``[optimize] robust``, docs/robust-design.md)."""
    nom, rob = robust["nominal_optimum"], robust["robust_optimum"]
    points = rob["checked_points"]
    geometry = bool({"positions", "angles"} & set(robust["scattered"]))
    lines = ["## Robust design: nominal and robust optima", "",
             f"Both optima re-checked by the verifier at every box point: {points} "
             f"({rob['box']['points']} points; every corner: "
             f"{'yes' if rob['box']['every_corner'] else 'no'}). Margins are relative to each "
             "row's scale (negative: violated somewhere in the box). Reliability: the Monte "
             "Carlo probability that every constraint holds under the whole [tolerances] "
             "scatter, with its 95 % Wilson interval.", "",
             "| | nominal optimum | robust optimum |", "|---|---:|---:|",
             f"| status (nominal rates) | {nom['status']} | {rob['status']} |",
             f"| weighted objective | {_fmt(nom['objective'])} | {_fmt(rob['objective'])} |",
             f"| every constraint over the box | {'yes' if nom['box']['feasible'] else 'no'} | "
             f"{'yes' if rob['box']['feasible'] else 'no'} |"]
    for title in rob["box"]["worst_by_constraint"]:
        a = nom["box"]["worst_by_constraint"][title]
        b = rob["box"]["worst_by_constraint"][title]
        lines.append(f"| worst margin of {title} | {_fmt(a['relative_margin'], 3)} "
                     f"({a['row']} @ {a['point']}) | {_fmt(b['relative_margin'], 3)} "
                     f"({b['row']} @ {b['point']}) |")
    lines += [f"| reliability | {_reliability_cell(nom['reliability'])} | "
              f"{_reliability_cell(rob['reliability'])} |", ""]
    if robust["exchanges"]:
        watched = "every constraint" if geometry else "the non-monotone constraints"
        lines += [f"Exchange rounds (worst box point of {watched}, added as a scenario):", ""]
        lines += [f"- round {e['round']}: {e['row']} violated by {_fmt(e['relative_violation'], 3)}"
                  " of its scale" for e in robust["exchanges"]]
        lines.append("")
    return lines


# --- plots ----------------------------------------------------------------------------------
@fixed_title_builder
def _frequencies_figure(design, result):
    from matplotlib.ticker import MaxNLocator

    from ..design.kinds import kind_of

    systems = list(result.verification.analysis.systems)
    width = 4.2 * len(systems)
    fig = new_figure((width, 3.6), left=0.75 / width, right=1.0 - 0.15 / width, bottom=0.14,
                     top=0.92, wspace=0.3)
    axes = fig.subplots(1, len(systems), squeeze=False)
    for ax, name in zip(axes[0], systems):
        highest = max(v.analysis.systems[name].frequencies_hz.max()
                      for v in (result.baseline, result.verification))
        bands = [band for c in design.constraints for band in kind_of(c).plot_bands(c)]
        for system, lo, hi in bands:
            if system == name:
                top = hi if np.isfinite(hi) else 1.2 * highest
                ax.axhspan(lo, top, color="tab:green", alpha=0.12, label="band (all modes)")
        for label, verification, marker in (("baseline", result.baseline, "o"),
                                            ("optimum", result.verification, "s")):
            f = verification.analysis.systems[name].frequencies_hz
            ax.plot(np.arange(1, f.size + 1), f, marker, label=label)
        ax.set_title(name)
        ax.xaxis.set_major_locator(MaxNLocator(integer=True))
        ax.set_xlabel("mode")
        ax.set_ylabel("frequency [Hz]")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return fig


def frequencies_png(design, result) -> bytes:
    """Natural frequencies of each system, baseline vs optimum, over the frequency bands."""
    return png_bytes(_frequencies_figure(design, result))


@fixed_title_builder
def _frf_figure(result):
    fig = new_figure((10, 3.8), left=0.08, right=0.99, bottom=0.13, top=0.85, wspace=0.06)
    axes = fig.subplots(1, 2, sharey=True)
    for ax, (title, verification) in zip(axes, (("baseline", result.baseline),
                                                ("optimum", result.verification))):
        frf = grounded_frf(verification.analysis.vehicle)
        for k in range(6):
            ax.semilogy(FRF_HZ, np.maximum(np.abs(frf[:, k]), 1e-16), label=DOF_SYMBOLS[k])
        ax.set_title(title)
        ax.set_xlabel("frequency [Hz]")
        ax.grid(alpha=0.3, which="both")
    for ax in axes:
        log_minor_ticks(ax)
    axes[0].set_ylabel("|q| [m or rad]")
    axes[1].legend(fontsize=8)
    fig.suptitle("Grounded powerplant at G under a 1 N·m crank torque (eqs. 16, 25)")
    return fig


def frf_png(result) -> bytes:
    """Grounded powerplant response to a 1 N·m crank torque, baseline and optimum (Figure 6)."""
    return png_bytes(_frf_figure(result))


# --- problem file ---------------------------------------------------------------------------
def _explicit_bounds(problem, sections: dict) -> dict:
    """``delta`` bounds become explicit lower/upper, so the optimised file keeps the same
    design space (a delta is relative to the file's own, now optimised, values)."""
    sections = copy.deepcopy(sections)
    file_keys = {"position_mm": ("position", MM), "euler_deg": ("euler", DEG),
                 "stiffness_N_per_mm": ("stiffness", N_PER_MM)}
    for entry in sections.get("optimize", {}).get("variables", []):
        for key, (attr, unit) in file_keys.items():
            bounds = entry.get(key)
            if isinstance(bounds, dict) and "delta" in bounds:
                base = field_value(problem.vehicle, f"mounts[{entry['mount']}].{attr}") / unit
                delta = np.asarray(bounds["delta"], dtype=float)
                entry[key] = {"lower": [float(f"{v:.12g}") for v in base - delta],
                              "upper": [float(f"{v:.12g}") for v in base + delta]}
    return sections


def optimised_problem_text(problem, design, result) -> str:
    """The optimised problem file (TOML), re-analysable by ``mountopt analyze``."""
    import dataclasses

    from .._version import __version__

    provenance = {"tool": f"mountopt {__version__} solve", "source_file": str(problem.source),
                  "stage": result.stage, "status": result.status,
                  "verified_feasible": bool(result.verification.feasible),
                  "verified_objective": float(result.verification.objective),
                  "baseline_objective": float(result.baseline.objective),
                  "starts": int(design.settings.starts), "seed": int(design.settings.seed)}
    metadata = dict(result.vehicle.metadata)
    metadata["provenance"] = provenance
    vehicle = dataclasses.replace(result.vehicle, metadata=metadata)
    header = (f"Optimised by mountopt solve from {problem.source} ({result.status}).\n"
              "Every value re-checked by the NumPy verifier; see report.json and summary.md.")
    return dumps_problem(vehicle, _explicit_bounds(problem, problem.sections), header=header)


def write_solve_results(out_dir, problem, design, result, warnings=(),
                        plots: bool = True, html: bool = False,
                        mode_shapes: bool = False) -> Path:
    """Write the folder atomically: build it beside ``out_dir``, then swap it in.

    Parameters
    ----------
    warnings : sequence of dict, optional
        Plausibility warnings of the problem file
        (:meth:`~mountopt.io.plausibility.PlausibilityWarning.to_dict`): recorded as
        ``warnings`` in report.json and a "Warnings" section of summary.md, when there are any.
    plots : bool
        False: no PNG is drawn (most of the time of a small solve); the CSV tables still are.
    html : bool
        Also write ``report.html`` (:func:`mountopt.report.html.solve_html`; needs plotly).
    mode_shapes : bool
        Also draw ``mode-shape-<n>.png`` of every grounded mode at the optimum (with ``plots``;
        about 2 s of CPU for the six 3-D pictures, more than the rest of a small solve, so
        they are asked for: ``mountopt solve --mode-shapes``).

    Returns
    -------
    Path
        ``out_dir``.
    """
    out_dir = Path(out_dir)
    document = solve_document(problem, design, result)
    summary = summary_markdown(problem, design, result, document, plots)
    if warnings:
        document["warnings"] = list(warnings)
        summary += "\n## Warnings\n\n" + "".join(f"- warning: {w['text']}\n" for w in warnings)
    files = {
        f"{design.name}.toml": optimised_problem_text(problem, design, result).encode("utf-8"),
        "report.json": dumps_json(document).encode("utf-8"),
        "summary.md": summary.encode("utf-8"),
    }
    if plots:
        files["frequencies.png"] = frequencies_png(design, result)
        files["frf.png"] = frf_png(result)
    from .engineer_outputs import solve_files

    files.update(solve_files(problem, design, result, document, plots=plots,
                             mode_shapes=mode_shapes))
    if html:
        from .html import solve_html

        files["report.html"] = solve_html(problem, design, result, document).encode("utf-8")
    return write_folder_atomic(out_dir, files)
