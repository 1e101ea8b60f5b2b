"""The engineer's outputs of ``analyze`` and ``solve``: tables (CSV), figures and the data behind
them (forced responses under the idle torque). Documented in ``docs/figures.md``.
"""

from __future__ import annotations

import numpy as np

from .tables import Table

__all__ = ["modal_tables", "decoupling_table", "analysis_tables", "idle_responses",
           "analysis_files", "solve_files", "RESPONSE_HZ"]

RESPONSE_HZ = np.geomspace(1.0, 60.0, 400)
"""Frequencies of the response figures [Hz] (log-spaced)."""


def modal_tables(analysis) -> list:
    """Per system: the frequency table and the dof × mode energy table (%)."""
    from ..analysis.decoupling import coincident_modes

    tables = []
    for name, modal in analysis.systems.items():
        groups = {i: g for g in coincident_modes(modal) for i in g.indices}
        rows = []
        for i, (f, label, share) in enumerate(zip(modal.frequencies_hz, modal.labels,
                                                  modal.dominant_energy_percent)):
            if i in groups:
                others = "+".join(str(j + 1) for j in groups[i].indices if j != i)
                rows.append((i + 1, float(f), None, f"(coincides with mode {others})"))
            else:
                rows.append((i + 1, float(f), float(share), label))
        tables.append((f"modes-{name}.csv", Table(
            f"{name}: modes", (("mode", ""), ("frequency", "Hz"), ("dominant energy", "%"),
                               ("label", "")), tuple(rows))))
        n = modal.energy_percent.shape[1]
        energy_rows = tuple((dof,) + tuple(float(v) for v in row)
                            for dof, row in zip(modal.dof_labels, modal.energy_percent))
        tables.append((f"energy-{name}.csv", Table(
            f"{name}: kinetic-energy distribution (rows dofs, columns modes)",
            (("dof", ""),) + tuple((f"mode {i}", "%") for i in range(1, n + 1)), energy_rows)))
    return tables


def decoupling_table(analysis) -> Table:
    """The TRA and decoupling metrics, one per row (docs/decoupling.md)."""
    tra, d = analysis.tra, analysis.decoupling

    def vec(v, scale=1.0):
        return None if v is None else " ".join(f"{scale * x:.6g}" for x in v)

    rows = [
        ("TRA residual ρ (eq. 27)", float(tra.residual), ""),
        ("TRA Rayleigh frequency", float(tra.rayleigh_frequency_hz), "Hz"),
        ("TRA mode", tra.mode_index + 1, ""),
        ("TRA mode frequency", float(tra.mode_frequency_hz), "Hz"),
        ("TRA mode energy along the TRA", None if d.tra_mode_coincident
         else 100.0 * d.tra_mode_energy_fraction, "%"),
        ("bound on TRA mode energy off the TRA", 100.0 * d.tra_mode_leak_bound, "%"),
        ("TRA direction", vec(d.tra.direction), ""),
        ("eTRA direction", vec(None if d.etra is None else d.etra.direction), ""),
        ("eTRA point closest to G", vec(None if d.etra is None else d.etra.point, 1e3), "mm"),
        ("eTRA pitch", None if d.etra is None else 1e3 * d.etra.pitch, "mm/rad"),
        ("TRA-eTRA misalignment", d.misalignment_deg, "deg"),
        ("CG to eTRA", 1e3 * d.cg_to_etra_m, "mm"),
        ("elastic centre", vec(d.elastic_centre, 1e3), "mm"),
        ("coupling left at the elastic centre", d.elastic_centre_coupling_left, ""),
    ]
    return Table("decoupling (grounded powerplant)",
                 (("metric", ""), ("value", ""), ("unit", "")), tuple(rows))


def analysis_tables(analysis) -> list:
    """``(file name, Table)`` of every table ``mountopt analyze`` prints."""
    return modal_tables(analysis) + [("decoupling.csv", decoupling_table(analysis))]


def idle_responses(vehicle, frequencies_hz=RESPONSE_HZ, torque_N_m: float = 1.0) -> dict:
    """Responses to a crank torque: grounded FRF at G, mount forces and chassis acceleration.

    With a chassis the mount forces and the chassis acceleration come from the exact coupled
    response (eq. 14, :mod:`mountopt.coupling`); without one, from the grounded response with
    the chassis fixed (``f_i = K̄_i T_i(e) q(e)``).

    Returns
    -------
    dict
        ``grounded`` (n_f, 6) complex [m, rad per N·m]; ``forces`` (n_f, n_mounts, 3) complex
        [N per N·m]; ``chassis_acceleration`` (n_f, 3) complex [m/s² per N·m] or None.
    """
    from ..model.assembly import mount_global_matrix
    from ..model.kinematics import transfer_matrix
    from ..model.systems import vehicle_matrices
    from ..units import rad_s_from_hz

    omegas = rad_s_from_hz(np.asarray(frequencies_hz, dtype=float))
    torque = np.concatenate([np.zeros(3), torque_N_m * vehicle.conventions.torque_axis])
    Z = vehicle_matrices(vehicle).system("grounded").dynamic_stiffness(omegas)
    grounded = np.linalg.solve(Z, np.broadcast_to(torque.astype(complex), (len(omegas), 6))
                               [..., None])[..., 0]
    if vehicle.has_chassis:
        from ..coupling import coupling_model, idle_torque
        from ..coupling.response import accelerations, exact_response, mount_forces

        model = coupling_model(vehicle)
        q = exact_response(model, omegas, idle_torque(vehicle, torque_N_m))
        forces = mount_forces(model, omegas, q)
        acc = accelerations(omegas, q)[:, 6:9]
    else:
        forces = np.empty((len(omegas), len(vehicle.mounts), 3), dtype=complex)
        for i, m in enumerate(vehicle.mounts):
            K = mount_global_matrix(m.rotation, m.stiffness)
            C = mount_global_matrix(m.rotation, m.damping)
            Kbar = K * (1.0 + 1j * m.loss_factor) + 1j * omegas[:, None, None] * C
            delta = grounded @ transfer_matrix(m.position - vehicle.powerplant.cg).T
            forces[:, i] = np.einsum("fij,fj->fi", Kbar, delta)
        acc = None
    return {"grounded": grounded, "forces": forces, "chassis_acceleration": acc}


def _csv_files(tables) -> dict:
    return {name: table.to_csv().encode("utf-8") for name, table in tables}


def analysis_files(problem, analysis) -> dict:
    """File name → bytes of ``mountopt analyze --out``: CSV tables, mode map, mode shapes."""
    from .engineer_figures import mode_map_png, mode_shape_pngs
    from .settings import read_report_settings

    settings = read_report_settings(problem)
    design = _design_or_none(problem)
    files = _csv_files(analysis_tables(analysis))
    files["mode-map.png"] = mode_map_png(analysis, settings, design)
    files.update(mode_shape_pngs(analysis))
    return files


def _design_or_none(problem):
    if "optimize" not in problem.sections:
        return None
    from ..design import design_problem

    return design_problem(problem)


def solve_tables(design, result, document: dict) -> list:
    """``(file name, Table)`` of the solve: variables, constraints, objective, modes."""
    # float(): a NumPy scalar would be written as its repr, np.float64(…), by NumPy ≥ 2
    var_rows = tuple((r["name"], r["unit"], float(r["lower"]), float(r["upper"]),
                      float(r["baseline"]), float(r["optimum"])) for r in document["variables"])
    tables = [("variables.csv", Table("design variables", (
        ("variable", ""), ("unit", ""), ("lower", "unit"), ("upper", "unit"),
        ("baseline", "unit"), ("optimum", "unit")), var_rows))]
    checks = []
    for label, verification in (("optimum", result.verification), ("baseline", result.baseline)):
        for c in verification.checks:
            checks.append((label, c.name, c.unit, float(c.value), float(c.lower), float(c.upper),
                           float(c.margin), bool(c.satisfied)))
    tables.append(("constraints.csv", Table("constraints (NumPy verifier)", (
        ("point", ""), ("constraint", ""), ("unit", ""), ("value", "unit"), ("lower", "unit"),
        ("upper", "unit"), ("margin", "-"), ("satisfied", "")), tuple(checks))))
    base, best = result.baseline, result.verification
    tables.append(("objective.csv", Table("objective terms", (
        ("term", ""), ("baseline", ""), ("optimum", "")),
        tuple((k, float(base.terms[k]), float(best.terms[k])) for k in best.terms)
        + (("weighted objective", float(base.objective), float(best.objective)),))))
    for name, modal in best.analysis.systems.items():
        before = base.analysis.systems[name]
        rows = tuple((i + 1, float(before.frequencies_hz[i]), before.labels[i],
                      float(before.dominant_energy_percent[i]), float(modal.frequencies_hz[i]),
                      modal.labels[i], float(modal.dominant_energy_percent[i]))
                     for i in range(modal.frequencies_hz.size))
        tables.append((f"modes-{name}.csv", Table(f"{name}: modes", (
            ("mode", ""), ("baseline frequency", "Hz"), ("baseline label", ""),
            ("baseline energy", "%"), ("optimum frequency", "Hz"), ("optimum label", ""),
            ("optimum energy", "%")), rows)))
    return tables


def solve_files(problem, design, result, document: dict, plots: bool = True,
                mode_shapes: bool = False) -> dict:
    """File name → bytes added to the ``mountopt solve`` folder: the CSV tables and, unless
    ``plots`` is False, the figures (the mode-shape pictures only with ``mode_shapes``)."""
    from .engineer_figures import (
        frequency_bands_png,
        frf_split_png,
        mode_map_png,
        mode_shape_pngs,
        transmitted_png,
    )
    from .settings import read_report_settings

    settings = read_report_settings(problem)
    files = _csv_files(solve_tables(design, result, document))
    if not plots:
        return files
    base, best = result.baseline.analysis, result.verification.analysis
    files["modes-bands.png"] = frequency_bands_png(design, base, best)
    files["mode-map.png"] = mode_map_png(best, settings, design,
                                         title=f"Mode map — {design.name}, optimum")
    if mode_shapes:
        files.update(mode_shape_pngs(best))
    responses = {"baseline": idle_responses(base.vehicle),
                 "optimum": idle_responses(best.vehicle)}
    files["frf-split.png"] = frf_split_png(
        RESPONSE_HZ, {k: r["grounded"] for k, r in responses.items()},
        "Grounded powerplant at G under a 1 N·m crank torque (eqs. 16, 25)")
    acc = {k: r["chassis_acceleration"] for k, r in responses.items()
           if r["chassis_acceleration"] is not None}
    where = "coupled vehicle (eq. 14)" if acc else "powerplant on a fixed ground"
    files["transmitted.png"] = transmitted_png(
        RESPONSE_HZ, {k: r["forces"] for k, r in responses.items()}, acc,
        [m.name for m in best.vehicle.mounts], settings.firing_hz,
        f"Under a 1 N·m crank torque, {where}")
    return files


