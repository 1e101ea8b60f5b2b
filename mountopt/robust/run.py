"""``tolerance_analysis``: the whole tolerance study of a problem file (docs/robust.md).

Certified frequency ranges under rate scatter (two evaluations), the position/angle outer bound
with the attained worst case and their gap (every system the vehicle has), the batched Monte
Carlo spread of the grounded frequencies and KED, the reliability of every ``[optimize]``
constraint with its Wilson interval, Sobol indices (SALib) and exact local sensitivities.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..io.validate import MISSING
from ..report.tables import Table
from .certificate import certified_ranges, geometry_worst_case, ked_worst_case
from .montecarlo import grounded_spread, reliability
from .sensitivity import sensitivities
from .sobol import sobol_indices
from .tolerances import Tolerances, read_tolerances
from .worstcase import label_worst_case, tra_worst_case

__all__ = ["ToleranceReport", "tolerance_analysis"]


@dataclass(frozen=True)
class ToleranceReport:
    """Everything ``mountopt tolerance`` reports (see :func:`tolerance_analysis`)."""

    name: str
    mount_names: list
    tolerances: Tolerances
    certified: dict
    worst_case: object = None
    spread: object = None
    reliability: object = None
    sobol: object = None
    sensitivities: object = None
    ked_worst_percent: object = None
    tra_worst: object = None
    label_worst: object = None
    notes: list = field(default_factory=list)
    chassis_worst_cases: dict = field(default_factory=dict)

    @property
    def worst_cases(self) -> dict:
        """System name → :class:`~mountopt.robust.certificate.WorstCase` of its frequencies
        under position/angle scatter: the grounded one (``worst_case``), then the blocked
        chassis and the coupled system when the vehicle has a chassis."""
        grounded = {} if self.worst_case is None else {"grounded": self.worst_case}
        return {**grounded, **self.chassis_worst_cases}

    @property
    def parameter_names(self) -> list:
        return Tolerances.parameter_names(self.mount_names)

    def to_dict(self) -> dict:
        t = self.tolerances
        out = {"problem": self.name,
               "tolerances": {"rate_lo_percent": (100 * t.rate_lo).tolist(),
                              "rate_hi_percent": (100 * t.rate_hi).tolist(),
                              "position_mm": (1e3 * t.position).tolist(),
                              "angle_deg": np.degrees(t.angle).tolist(),
                              "distribution": t.distribution},
               "certified_rate_ranges": {k: v.to_dict() for k, v in self.certified.items()},
               "certificate_evaluations": 2, "notes": list(self.notes)}
        for system, w in self.worst_cases.items():
            out[f"geometry_worst_case_{system}"] = w.to_dict()
        if self.ked_worst_percent is not None:
            out["ked_worst_case_grounded_percent"] = list(map(float, self.ked_worst_percent))
        if self.label_worst is not None:
            out["ked_worst_case_by_label_grounded"] = [
                w.to_dict(self.parameter_names) for w in self.label_worst]
        if self.tra_worst is not None:
            out["tra_worst_case_grounded"] = self.tra_worst.to_dict(self.parameter_names)
        if self.spread is not None:
            out["monte_carlo_grounded"] = self.spread.summary()
        if self.reliability is not None:
            out["reliability"] = self.reliability.to_dict()
        if self.sobol is not None:
            out["sobol_grounded"] = self.sobol.to_dict()
        if self.sensitivities is not None:
            out["sensitivities_grounded"] = self.sensitivities.to_dict(self.mount_names)
        return out

    def text(self) -> str:
        lines = [f"tolerance analysis of {self.name}", "",
                 "certified frequency ranges under rate scatter (exact, 2 evaluations; per "
                 "sorted mode index):"]
        for system, c in self.certified.items():
            lines.append(f"  {system}:")
            for i, (f0, lo, hi) in enumerate(zip(c.nominal_hz, c.lower_hz, c.upper_hz)):
                flag = "  (label changes over the box: " + " / ".join(
                    dict.fromkeys((c.labels_lower[i], c.labels_nominal[i],
                                   c.labels_upper[i]))) + ")" if i in c.label_changes else ""
                lines.append(f"    mode {i + 1:2d} {c.labels_nominal[i]:<26} {f0:8.3f} Hz  in "
                             f"[{lo:8.3f}, {hi:8.3f}]{flag}")
        for system, w in self.worst_cases.items():
            lines += ["", f"{system} modes over the whole box (rates, positions, angles): attained "
                      "extremes (sampling + L-BFGS-B, exact gradients) and certified outer bound "
                      f"(Weyl, ε = {w.epsilon:.6g} rad²/s²):"]
            for i in range(len(w.found_lower_hz)):
                lines.append(f"    mode {i + 1:2d}: attained [{w.found_lower_hz[i]:8.3f}, "
                             f"{w.found_upper_hz[i]:8.3f}] Hz, bound [{w.bound_lower_hz[i]:8.3f}, "
                             f"{w.bound_upper_hz[i]:8.3f}] Hz, gap {w.gap_hz[i]:.3f} Hz")
        if self.ked_worst_percent is not None:
            lines += ["", "lowest KED purity of each sorted grounded mode over the box (attained: "
                      "sampling + L-BFGS-B, exact gradients; the true worst is at or below):",
                      "    " + "  ".join(f"mode {i + 1}: {v:6.2f} %"
                                          for i, v in enumerate(self.ked_worst_percent))]
        if self.label_worst is not None:
            lines += ["", "lowest KED purity of each labelled grounded mode over the box (the mode "
                      "followed by its MAC against the nominal one; attained, the true worst is "
                      "at or below):"]
            for w in self.label_worst:
                lost = (f"; label LOST in {100 * w.lost_fraction:.2f} % of the samples (to "
                        f"{', '.join(w.lost_to)})") if w.lost_fraction > 0.0 else ""
                if w.lost_along is not None:
                    lost += (f"; on the line to its worst point, lost from "
                             f"{100 * w.lost_along:.0f} % of the way")
                lines.append(f"    {w.label:<26} nominal {w.nominal_percent:6.2f} %, sampled "
                             f"{w.sampled_percent:6.2f} %, attained {w.attained_percent:6.2f} %, "
                             f"min MAC {w.min_mac:.3f}{lost}")
        if self.tra_worst is not None:
            lines += ["", "TRA metrics over the box (largest, attained: sampling + L-BFGS-B, exact "
                      "gradients; the true worst is at or above):"]
            for name, unit, nom, sampled, attained in self.tra_worst.rows():
                lines.append(f"    {name}: nominal {nom:.4f}, sampled {sampled:.4f}, attained "
                             f"{attained:.4f} [{unit}]")
        if self.spread is not None:
            s = self.spread.summary()
            lines += ["", f"Monte Carlo of the grounded modes ({s['samples']} samples, batched):"]
            for i in range(len(s["frequency_min_hz"])):
                lines.append(f"    mode {i + 1}: 5-95 % [{s['frequency_p05_hz'][i]:8.3f}, "
                             f"{s['frequency_p95_hz'][i]:8.3f}] Hz, worst KED purity "
                             f"{s['ked_worst_percent'][i]:6.2f} %")
        if self.reliability is not None:
            r = self.reliability
            lo, hi = r.interval
            lines += ["", f"reliability of the [optimize] constraints: {r.probability:.4f} "
                      f"({r.successes}/{r.samples}; Wilson 95 % [{lo:.4f}, {hi:.4f}])"]
            for title, count in r.failures_by_constraint.items():
                lines.append(f"    {title}: fails in {count} samples")
        if self.sobol is not None:
            lines += ["", f"Sobol indices of the grounded frequencies (SALib, "
                      f"{self.sobol.evaluations} evaluations):", self.sobol.table()]
        if self.sensitivities is not None:
            lines += ["", "exact local sensitivities (grounded):",
                      self.sensitivities.table(self.mount_names)]
        for note in self.notes:
            lines.append(f"note: {note}")
        return "\n".join(lines)

    def tables(self) -> dict:
        """Every table of the report as a :class:`~mountopt.report.tables.Table`, by file key
        (``mountopt tolerance --json PATH`` writes each as ``PATH-<key>.csv``)."""
        out = {}
        rows = []
        for system, c in self.certified.items():
            for i in range(len(c.nominal_hz)):
                rows.append((system, i + 1, c.labels_nominal[i], float(c.nominal_hz[i]),
                             float(c.lower_hz[i]), float(c.upper_hz[i]), c.labels_lower[i],
                             c.labels_upper[i], i in c.label_changes))
        out["certified"] = Table(
            "certified frequency ranges under rate scatter (exact, 2 evaluations)",
            (("system", ""), ("mode", ""), ("label", ""), ("nominal", "Hz"), ("lower", "Hz"),
             ("upper", "Hz"), ("label at lower", ""), ("label at upper", ""),
             ("label changes", "")), tuple(rows))
        for system, w in self.worst_cases.items():
            key = "geometry-worst-case" + ("" if system == "grounded"
                                           else "-" + system.replace("_", "-"))
            out[key] = Table(
                f"{system} frequencies over the whole box: attained extremes and Weyl outer "
                "bound",
                (("mode", ""), ("attained lower", "Hz"), ("attained upper", "Hz"),
                 ("bound lower", "Hz"), ("bound upper", "Hz"), ("gap", "Hz")),
                tuple((i + 1, *map(float, v)) for i, v in enumerate(zip(
                    w.found_lower_hz, w.found_upper_hz, w.bound_lower_hz, w.bound_upper_hz,
                    w.gap_hz))))
        if self.ked_worst_percent is not None:
            out["ked-worst-case"] = Table(
                "lowest KED purity of each sorted grounded mode over the box (attained)",
                (("mode", ""), ("worst purity", "%")),
                tuple((i + 1, float(v)) for i, v in enumerate(self.ked_worst_percent)))
        if self.label_worst is not None:
            out["ked-by-label"] = Table(
                "lowest KED purity of each labelled grounded mode over the box (MAC tracking)",
                (("label", ""), ("nominal mode", ""), ("nominal", "%"), ("sampled", "%"),
                 ("attained", "%"), ("min MAC", "-"), ("lost in samples", "%"),
                 ("lost to", ""), ("lost along line to worst", "%"),
                 ("sorted modes taken", "")),
                tuple((w.label, w.mode + 1, w.nominal_percent, w.sampled_percent,
                       w.attained_percent, w.min_mac, 100.0 * w.lost_fraction,
                       "; ".join(w.lost_to),
                       None if w.lost_along is None else 100.0 * w.lost_along,
                       "; ".join(str(i + 1) for i in w.indices))
                      for w in self.label_worst))
        if self.tra_worst is not None:
            out["tra-worst-case"] = Table(
                "largest TRA residual and misalignment over the box (attained)",
                (("metric", ""), ("unit", ""), ("nominal", ""), ("sampled", ""),
                 ("attained", "")), tuple(self.tra_worst.rows()))
        if self.spread is not None:
            s = self.spread.summary()
            out["monte-carlo"] = Table(
                f"Monte Carlo of the grounded modes ({s['samples']} samples)",
                (("mode", ""), ("min", "Hz"), ("p05", "Hz"), ("p95", "Hz"), ("max", "Hz"),
                 ("worst KED purity", "%"), ("p05 KED purity", "%")),
                tuple((i + 1, *(float(s[k][i]) for k in (
                    "frequency_min_hz", "frequency_p05_hz", "frequency_p95_hz",
                    "frequency_max_hz", "ked_worst_percent", "ked_p05_percent")))
                      for i in range(len(s["frequency_min_hz"]))))
        if self.reliability is not None:
            r = self.reliability
            out["reliability"] = Table(
                "reliability of the [optimize] constraints (Wilson 95 % interval)",
                (("samples", ""), ("successes", ""), ("probability", "-"),
                 ("interval lower", "-"), ("interval upper", "-")),
                ((r.samples, r.successes, r.probability, float(r.interval[0]),
                  float(r.interval[1])),))
        if self.sobol is not None:
            sob = self.sobol
            cols = [(f"{k} mode {m + 1}", "") for m in range(sob.S1.shape[1])
                    for k in ("S1", "ST")]
            out["sobol"] = Table(
                f"Sobol indices of the grounded frequencies (SALib, {sob.evaluations} "
                "evaluations)", (("parameter", ""), *cols),
                tuple((name, *(float(v) for m in range(sob.S1.shape[1])
                               for v in (s1[m], st[m])))
                      for name, s1, st in zip(sob.names, sob.S1, sob.ST)))
        if self.sensitivities is not None:
            freq, shape = self.sensitivities.tables(self.mount_names)
            out["sensitivity-frequencies"], out["sensitivity-shapes"] = freq, shape
        return out


def tolerance_analysis(problem, tolerances: Tolerances | None = None, *,
                       mc_samples: int = 100_000, reliability_samples: int | None = None,
                       sobol_samples: int = 512, worst_case: bool = True,
                       sobol: bool = True, executor=None) -> ToleranceReport:
    """The tolerance study of a loaded problem file.

    Parameters
    ----------
    problem : Problem
        :func:`mountopt.load_problem`; its ``[tolerances]`` section is read unless
        ``tolerances`` is given.
    tolerances : Tolerances, optional
    mc_samples : int
        Samples of the batched grounded Monte Carlo (0: none).
    reliability_samples : int, optional
        Samples of the reliability (default ``[tolerances] samples``; 0: none). Only with an
        ``[optimize]`` section.
    sobol_samples : int
        SALib base samples N (``N (D + 2)`` evaluations).
    worst_case, sobol : bool
        Run the worst cases (frequencies of every system the vehicle has under position/angle
        scatter when the box has any,
        KED purity per sorted mode and per label, TRA residual and misalignment) and the Sobol
        indices.
    executor : ExecutorSettings, optional
        Where the reliability Monte Carlo's tasks run (:func:`mountopt.executor.run_tasks`;
        default ``auto``); the result does not depend on it.

    Returns
    -------
    ToleranceReport
    """
    vehicle = problem.vehicle
    tol = tolerances if tolerances is not None else read_tolerances(problem)
    if tol is None:
        raise problem.reader().error("tolerances", MISSING,
                                     "a [tolerances] section is needed (docs/robust.md)")
    names = [m.name for m in vehicle.mounts]
    notes = []
    cert = certified_ranges(vehicle, tol)
    if tol.has_geometry:
        notes.append("position/angle scatter is not monotone: the certified ranges above cover "
                     "rate scatter only; see the outer bound")
    geometry = worst_case and tol.has_geometry
    wc = geometry_worst_case(vehicle, tol, seed=tol.seed) if geometry else None
    chassis_wc = {s: geometry_worst_case(vehicle, tol, seed=tol.seed, system=s)
                  for s in cert if s != "grounded"} if geometry else {}
    ked = ked_worst_case(vehicle, tol, seed=tol.seed) if worst_case and (
        tol.has_rates or tol.has_geometry) else None
    scatter = worst_case and (tol.has_rates or tol.has_geometry)
    if scatter:
        notes.append("the worst cases of the KED purity and TRA metrics and the Monte Carlo "
                     "cover the grounded system only; the rate certificate and the frequency "
                     "worst cases under position/angle scatter (with their Weyl bound) cover "
                     "every system")
    tra = tra_worst_case(vehicle, tol, seed=tol.seed) if scatter else None
    labels = label_worst_case(vehicle, tol, seed=tol.seed) if scatter else None
    spread = grounded_spread(vehicle, tol, mc_samples, tol.seed) if mc_samples else None
    rel = None
    if "optimize" in problem.sections and reliability_samples != 0:
        from ..design.parse import design_problem

        design = design_problem(problem)
        rel = reliability(design, design.space.baseline, tol, reliability_samples,
                          executor=executor)
    sob = None
    if sobol and (tol.has_rates or tol.has_geometry):
        sob = sobol_indices(vehicle, tol, sobol_samples, tol.seed)
    return ToleranceReport(problem.name, names, tol, cert, wc, spread, rel, sob,
                           sensitivities(vehicle), ked, tra, labels, notes, chassis_wc)
