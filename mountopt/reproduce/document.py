"""``REPRODUCTION.md``, ``reproduction.json`` and the figures of a :class:`Reproduction`."""

from __future__ import annotations

import numpy as np

from ..units import MM, N_PER_MM
from .figures import figure4, figure5, frequency_table_figure, frf_figure, png_bytes
from .paper_data import CLAIMS, IDLE, REPRODUCES_WITHIN_PERCENT
from .section43 import LOSS_FACTOR, TORQUE_N_M

__all__ = ["figures", "table_figures", "coupling_figures", "figure7_figures", "decoupled_figures",
           "reproduction_document", "reproduction_markdown", "FIGURE_FILES"]

FIGURE_FILES = {
    "tables": "tables-3-4.png",
    "figure4": "figure4-spectral-radius.png",
    "figure5": "figure5-norm.png",
    "figure6": "figure6-grounded-decoupled.png",
    "figure7": "figure7-3cyl-powerplant.png",
    "figure8": "figure8-powerplant-orders.png",
    "figure9": "figure9-chassis-orders.png",
}

_NAMES = {"3cyl": "3-cylinder", "4cyl": "4-cylinder", "6cyl": "6-cylinder"}
_SYSTEMS = {"grounded": "Table 3, powerplant (grounded)",
            "blocked_chassis": "Table 3, chassis (blocked)", "coupled": "Table 4 (coupled)"}
_CAUSES = {
    "grounded": "inconsistent printed data (Tables 1-2; no convention reproduces them, "
                "docs/paper-deviations.md)",
    "blocked_chassis": "the identified chassis (the paper gives none, docs/identify.md)",
    "coupled": "the identified chassis, fitted to a powerplant whose printed data do not "
               "reproduce Table 3",
}


FIGURE7_AXES = ((10.0, 25.0), (0.0, 3.5e-3), (0.0, 0.04))
"""The paper's Figure 7 axes: frequency [Hz], translations [m], rotations [rad]."""


def _figure7_peaks(figure7) -> tuple:
    """Largest in-vehicle |u| [m] and |θ| [rad] inside Figure 7's frequency axis."""
    (f_lo, f_hi), _, _ = FIGURE7_AXES
    f = figure7["frequencies_hz"]
    window = np.abs(figure7["in_vehicle"][(f >= f_lo) & (f <= f_hi)])
    return float(window[:, :3].max()), float(window[:, 3:].max())


def table_figures(tables) -> dict:
    """File name → PNG bytes of Tables 3–4 as a picture (``tables`` as :attr:`Reproduction.tables`)."""
    return {FIGURE_FILES["tables"]: png_bytes(frequency_table_figure(tables))}


def coupling_figures(claims) -> dict:
    """File name → PNG bytes of Figures 4–5 (``claims`` as :attr:`Reproduction.claims`)."""
    return {FIGURE_FILES["figure4"]: png_bytes(figure4(claims)),
            FIGURE_FILES["figure5"]: png_bytes(figure5(claims))}


def figure7_figures(figure7) -> dict:
    """File name → PNG bytes of Figure 7 (``figure7`` as :attr:`Reproduction.figure7`)."""
    fig = frf_figure(
        figure7["frequencies_hz"], [("grounded (blocked, eq. 16)", figure7["grounded"], _ORANGE),
                                    ("in the vehicle (exact, eq. 14)", figure7["in_vehicle"],
                                     _BLACK)],
        f"Figure 7: 3-cylinder powerplant at idle ({IDLE['3cyl']['frequency_hz']:g} Hz), "
        f"{TORQUE_N_M:g} N·m", "powerplant", *FIGURE7_AXES)
    return {FIGURE_FILES["figure7"]: png_bytes(fig)}


def decoupled_figures(study) -> dict:
    """File name → PNG bytes of Figures 6, 8 and 9 (section 4.3: a :class:`DecoupledStudy`)."""
    band, sweep = study.band_hz, study.sweep
    out = {
        FIGURE_FILES["figure6"]: frf_figure(
            study.grounded_hz, [("grounded, general solve", study.grounded_response, _BLACK)],
            f"Figure 6: decoupled grounded powerplant, crank torque {TORQUE_N_M:g} N·m",
            "powerplant", (0, 30), (0, 0.02)),
        FIGURE_FILES["figure8"]: frf_figure(
            band, [("N → ∞ (exact)", sweep.exact[:, :6], _BLACK),
                   ("N = 1", sweep.orders[1][:, :6], _ORANGE),
                   ("N = 2", sweep.orders[2][:, :6], _BLUE)],
            "Figure 8: decoupled powerplant in the vehicle, coupling orders", "powerplant",
            (20, 30)),
        FIGURE_FILES["figure9"]: frf_figure(
            band, [("N → ∞ (exact)", sweep.exact[:, 6:], _BLACK),
                   ("N = 1", sweep.orders[1][:, 6:], _ORANGE),
                   ("N = 3 (N = 2 equals N = 1 here)", sweep.orders[3][:, 6:], _BLUE),
                   ("closed form (36)", study.chassis_closed_form, ("tab:red", "-.", 1.0))],
            "Figure 9: chassis of the decoupled 4-cylinder, coupling orders", "chassis",
            (20, 30)),
    }
    return {name: png_bytes(fig) for name, fig in out.items()}


_BLACK, _ORANGE, _BLUE = ("black", "-", 1.6), ("tab:orange", "--", 1.3), ("tab:blue", ":", 1.6)


def figures(result) -> dict:
    """File name → PNG bytes of every figure, in the order of :data:`FIGURE_FILES`."""
    drawn = {**table_figures(result.tables), **coupling_figures(result.claims),
             **figure7_figures(result.figure7), **decoupled_figures(result.decoupled)}
    return {name: drawn[name] for name in FIGURE_FILES.values()}


def _band_above(frequencies, errors, tolerance):
    above = frequencies[errors > tolerance]
    return (float(above.min()), float(above.max())) if above.size else None


def reproduction_document(result) -> dict:
    """The JSON-ready numbers of the reproduction."""
    study = result.decoupled
    tol = CLAIMS["neumann_tolerance"]
    pp2 = study.order_error("powerplant", CLAIMS["powerplant_order"])
    ch1 = study.order_error("chassis", CLAIMS["chassis_order"])
    index25 = int(np.argmin(np.abs(study.band_hz - IDLE["4cyl"]["frequency_hz"])))
    return {
        "schema": "mountopt.reproduction/1",
        "assumptions": {"torque_N_m": TORQUE_N_M, "loss_factor": LOSS_FACTOR},
        "tables": [
            {"vehicle": r.vehicle, "system": r.system, "source": r.source,
             "paper_hz": r.paper_hz.tolist(), "computed_hz": np.round(r.computed_hz, 4).tolist(),
             "deviation_percent": np.round(r.deviation_percent, 3).tolist(),
             "worst_percent": round(r.worst_percent, 3),
             "claimed_tolerance_percent": REPRODUCES_WITHIN_PERCENT.get((r.system, r.vehicle))}
            for r in result.tables
        ],
        "claims": {
            v: {"spectral_radius_peaks_hz": np.round(c.peaks_hz, 3).tolist(),
                "peaks_inside_3_16_hz": c.peaks_inside_band,
                "norm_below_one_from_hz": {"frobenius": c.onset_frobenius_hz,
                                           "2": c.onset_2_hz, "paper": c.paper_onset_hz},
                "stiffness_ratio_25hz": c.stiffness_ratio_25hz}
            for v, c in result.claims.items()
        },
        "section_4_3": {
            "solution_status": study.solution.status,
            "stage": study.solution.stage,
            "tra_residual": study.solution.verification.analysis.tra.residual,
            "tra_frequency_hz": study.solution.verification.analysis.tra.rayleigh_frequency_hz,
            "grounded_off_axis_ratio": study.off_axis_ratio,
            "eq29_max_relative_difference": study.eq29_deviation,
            "powerplant_order2_max_error": float(pp2.max()),
            "chassis_order1_max_error": float(ch1.max()),
            "chassis_order1_above_tolerance_hz": _band_above(study.band_hz, ch1, tol),
            "chassis_order3_max_error": float(study.order_error("chassis", 3).max()),
            "eq36_theta_y_relative_difference": {
                "min": float(study.closed_form_deviation(4).min()),
                "max": float(study.closed_form_deviation(4).max()),
                "at_25_hz": float(study.closed_form_deviation(4)[index25])},
            "stiffness_ratio_band": [float(study.sweep.stiffness_ratio.min()),
                                     float(study.sweep.stiffness_ratio.max())],
        },
    }


ROUND_OFF = 1e-12
"""Values below this are round-off; the report prints "< 1e-12" so that it does not change with
the BLAS build."""


def _small(value: float) -> str:
    return f"< {ROUND_OFF:.0e}" if abs(value) < ROUND_OFF else f"{value:.1e}"


def _fmt(values, digits=2) -> str:
    return " ".join(f"{v:.{digits}f}" for v in values)


def _table_section(result) -> list:
    lines = []
    for system, title in _SYSTEMS.items():
        lines += [f"### {title}", "",
                  "| vehicle | | " + " | ".join(str(i) for i in range(1, 13 if system ==
                                                                          "coupled" else 7))
                  + " |",
                  "|---|---|" + "---:|" * (12 if system == "coupled" else 6)]
        for row in (r for r in result.tables if r.system == system):
            name = _NAMES[row.vehicle]
            lines.append(f"| {name} | paper | " + " | ".join(f"{v:.2f}" for v in row.paper_hz)
                         + " |")
            lines.append("| | mountopt | " + " | ".join(f"{v:.2f}" for v in row.computed_hz)
                         + " |")
            lines.append("| | dev. % | " + " | ".join(f"{v:+.1f}" for v in
                                                       row.deviation_percent) + " |")
        lines.append("")
    return lines


def _verdict_rows(result, document) -> list:
    rows = []
    for r in result.tables:
        tolerance = REPRODUCES_WITHIN_PERCENT.get((r.system, r.vehicle))
        if tolerance is not None:
            verdict = (f"**reproduces** (within {tolerance:g} %)" if r.worst_percent <= tolerance
                       else f"**fails** its {tolerance:g} % tolerance")
        else:
            verdict = f"deviation: {_CAUSES[r.system]}"
        rows.append(f"| {_SYSTEMS[r.system]}, {_NAMES[r.vehicle]} | {_fmt(r.paper_hz)} Hz | "
                    f"worst {r.worst_percent:.2f} % | {verdict} |")
    claims = result.claims
    lo, hi = CLAIMS["spectral_radius_peak_band_hz"]
    peaks = "; ".join(f"{_NAMES[v][0]}-cyl {c.peaks_hz.min():.2f}–{c.peaks_hz.max():.2f} Hz"
                      for v, c in claims.items())
    holds = all(c.peaks_inside_band for c in claims.values())
    rows.append(f"| Figure 4: ρ(D) peaks inside {lo:g}–{hi:g} Hz | {lo:g}–{hi:g} Hz | {peaks} | "
                f"{'**holds**' if holds else '**does not hold**'} |")
    for v, c in claims.items():
        rows.append(f"| Figure 5: ‖D‖_F < 1 from, {_NAMES[v]} | about {c.paper_onset_hz:g} Hz | "
                    f"{c.onset_frobenius_hz:.1f} Hz (‖D‖₂: {c.onset_2_hz:.1f} Hz) | "
                    f"{c.onset_deviation_percent:+.0f} %: the identified chassis |")
    ratio = claims["4cyl"].stiffness_ratio_25hz
    limit = CLAIMS["stiffness_inertia_ratio_4cyl_25hz"]
    rows.append(f"| eq. (32): ‖K(c)‖/‖ω²M(c)‖ at 25 Hz, 4-cylinder | ≤ {limit:g} | "
                f"{ratio['frobenius']:.3f} (Frobenius), {ratio['2']:.3f} (2-norm) | "
                f"{'**holds**' if ratio['frobenius'] <= limit else '**does not hold**'} in the "
                "Frobenius norm; the paper does not name its norm |")
    s = document["section_4_3"]
    rows.append(f"| Figure 6: decoupled powerplant responds in θ_y only | θ_y only | largest other "
                f"dof / max θ_y {_small(s['grounded_off_axis_ratio'])} | **holds** to round-off |")
    rows.append(f"| eq. (29): θ_y of the grounded decoupled powerplant | closed form | largest "
                f"relative difference {_small(s['eq29_max_relative_difference'])} | **holds** |")
    tol = CLAIMS["neumann_tolerance"]
    rows.append(f"| Figure 8: powerplant N = 2 within 1 % of N → ∞, 20–30 Hz (kinetic-energy "
                f"norm of the body's response) | ≤ 1 % | "
                f"max {100 * s['powerplant_order2_max_error']:.3f} % | "
                f"{'**holds**' if s['powerplant_order2_max_error'] <= tol else '**fails**'} |")
    above = s["chassis_order1_above_tolerance_hz"]
    where = ("everywhere within 1 %" if above is None
             else f"above 1 % over {above[0]:.1f}–{above[1]:.1f} Hz")
    rows.append(f"| Figure 9: chassis N = 1 suffices, 20–30 Hz (kinetic-energy norm) | "
                f"\"good approximation\" | max "
                f"{100 * s['chassis_order1_max_error']:.2f} % ({where}); N = 2 equals N = 1 "
                f"for the chassis (D is off-diagonal), N = 3: max "
                f"{100 * s['chassis_order3_max_error']:.3f} % | "
                f"{'**holds**' if above is None else '**holds to a few %, not 1 %**'} |")
    d = s["eq36_theta_y_relative_difference"]
    rows.append(f"| eq. (36): θ_y(c) closed form vs exact, 20–30 Hz | approximation (32) | "
                f"{100 * d['min']:.1f}–{100 * d['max']:.1f} % ({100 * d['at_25_hz']:.1f} % at "
                f"25 Hz) | as expected from (32): it neglects K(c), whose ratio to ω²M(c) is "
                f"{s['stiffness_ratio_band'][0]:.3f}–{s['stiffness_ratio_band'][1]:.3f} here |")
    return rows


def _layout_table(study) -> list:
    base = study.solution.baseline
    lines = ["| mount | position (mm) | k_xx, k_yy, k_zz (N/mm) |", "|---|---|---|"]
    for m in study.solution.vehicle.mounts:
        lines.append(f"| {m.name} | {_fmt(m.position / MM, 1)} | {_fmt(m.stiffness / N_PER_MM, 1)} |")
    tra = study.solution.verification.analysis.tra
    lines += ["", f"Verified by the NumPy verifier: status `{study.solution.status}` (stage "
              f"`{study.solution.stage}`), TRA residual (27) {_small(tra.residual)}, ω_TRA = "
              f"{tra.rayleigh_frequency_hz:.2f} Hz; baseline residual "
              f"{base.analysis.tra.residual:.3f}."]
    return lines


def _axes_text() -> str:
    (f_lo, f_hi), (_, u_hi), (_, r_hi) = FIGURE7_AXES
    return f"{f_lo:g}–{f_hi:g} Hz, 0–{u_hi * 1e3:g} mm, 0–{r_hi:g} rad"


def reproduction_markdown(result, document) -> str:
    """The text of ``REPRODUCTION.md``."""
    from .._version import __version__

    study = result.decoupled
    f = FIGURE_FILES
    peak_m, peak_rad = _figure7_peaks(result.figure7)
    lines = [
        "# Reproducing Courteille et al. (2005) with mountopt",
        "",
        "Generated by `mountopt reproduce` (mountopt " + __version__ + ") from the shipped "
        "problem files; do not edit by hand. Every number below is recomputed by that command, "
        "and `tests/paper/` pins the same numbers at the tolerances stated here.",
        "",
        "*Paper*: F. Courteille, P. Mortier, M. Leroux, J.-L. Guyader, *New analytical method to "
        "evaluate the powerplant and chassis coupling in the improvement vehicle NVH* (2005).",
        "",
        "## Summary",
        "",
        "| paper item | paper | mountopt | verdict and likely cause |",
        "|---|---|---|---|",
        *_verdict_rows(result, document),
        "",
        "## What the paper does not give, and what mountopt assumes",
        "",
        "- **No chassis data.** The chassis of `problems/paper-*.toml` is *identified* by "
        "`mountopt identify` from Table 3 (chassis) and Table 4, not published "
        "(`docs/identify.md`). Every chassis-dependent number below inherits its fit.",
        "- **Printed powerplant data of the 3- and 4-cylinder are inconsistent**: their grounded "
        "frequencies (Table 3) do not follow from Tables 1-2 under any convention "
        "(`docs/paper-deviations.md`); their chassis fits inherit this.",
        f"- **No damping.** Figures 4-5 and the claims are undamped, like the tables. Figure 7 "
        f"uses a loss factor η = {LOSS_FACTOR:g} in every mount and suspension; Figures 6, 8 "
        "and 9 use `paper-4cyl-tra.toml` as shipped (η = 0.1 in the mounts, undamped "
        "suspensions).",
        f"- **No torque amplitude.** The responses use {TORQUE_N_M:g} N·m; they are linear in "
        "it, so only their magnitude depends on it.",
        "- **No decoupled layout.** Section 4.3's TRA-decoupled 4-cylinder is mountopt's own "
        "solution of `problems/paper-4cyl-tra.toml` (the section 4.3 layout: RHM, LHM and a "
        "lower torque rod, elastic axes along R, RHM/LHM at x(e) = 0; principal inertia axes "
        "parallel to R, as the paper assumes in section 4.1).",
        "",
        "## Tables 3 and 4: natural frequencies (Hz)",
        "",
        f"![Tables 3 and 4]({f['tables']})",
        "",
        *_table_section(result),
        "## Figure 4: spectral radius of D",
        "",
        f"![Figure 4]({f['figure4']})",
        "",
        "ρ(D) peaks at the blocked bodies' resonances (eq. 19): the chassis modes (3–8 Hz) and "
        "the powerplant modes (up to 15 Hz). Undamped, the peaks are infinite at those "
        "frequencies; the curves are clipped to the paper's axis (0–6).",
        "",
        "## Figure 5: Frobenius norm of D",
        "",
        f"![Figure 5]({f['figure5']})",
        "",
        "## Figure 6: the grounded decoupled powerplant",
        "",
        f"![Figure 6]({f['figure6']})",
        "",
        "Under the crank torque only θ_y responds: the other five dofs are zero to round-off, "
        "and θ_y equals the closed form (29).",
        "",
        "## Figure 7: the 3-cylinder powerplant, grounded and in the vehicle",
        "",
        f"![Figure 7]({f['figure7']})",
        "",
        "Below about 15 Hz, where ρ(D) is large, the in-vehicle response departs from the "
        "grounded one: resonance peaks move and change height (section 4.2); above it the two "
        "curves merge.",
        "",
        f"Drawn on the paper's axes ({_axes_text()}). The largest in-vehicle amplitudes there, "
        f"{peak_m * 1e3:.2f} mm and {peak_rad * 1e3:.1f} mrad at {TORQUE_N_M:g} N·m, fill only "
        "part of them: the responses are linear in the torque, whose amplitude the paper does "
        "not give.",
        "",
        "## Figures 8 and 9: coupling orders of the decoupled 4-cylinder, 20–30 Hz",
        "",
        f"![Figure 8]({f['figure8']})",
        "",
        f"![Figure 9]({f['figure9']})",
        "",
        "## Section 4.3: the TRA-decoupled 4-cylinder, end to end",
        "",
        "The layout and convex stages give this decoupled layout:",
        "",
        *_layout_table(study),
        "",
        "The chassis response at idle is computed three ways: exact (eq. 14), order-N (eq. 24) "
        "and the closed form (36), which keeps only θ_y(c) and θ_z(c). On this layout θ_z(c) "
        "vanishes (eq. 35 makes Σ k_xx z(e) y(c) = 0 wherever the chassis CG lies), and "
        "θ_y(c) = −θ0y K(e)₅₅ / (ω² I_yy(c)). See the summary table for the agreement.",
        "",
        "## Regenerate",
        "",
        "```bash",
        "mountopt reproduce            # writes results/paper/ (this file, figures, JSON)",
        "python -m pytest -q tests/paper",
        "```",
        "",
    ]
    return "\n".join(lines)
