"""Evaluate every variant of a study into one table (docs/studies.md).

The variants go to :func:`mountopt.executor.run_tasks` in fixed blocks of consecutive variants
(:data:`BLOCK`, :data:`BATCHED_BLOCK`), so the table is the same, row for row and bit for bit,
whatever the executor and the number of workers. A block is evaluated one of two ways:

* **one analysis per variant** (any factor): the variant's vehicle through
  :func:`~mountopt.analysis.run.analyze_vehicle`, exactly what ``mountopt analyze`` computes;
* **batched** (every factor a mount rate): the stiffness of each system is affine in the mount
  rates (eq. 10: ``K = Σ k_ia b_ia b_iaᵀ`` plus the suspensions), so one assembly per varied
  rate gives ``K(k) = K_fixed + Σ_j (k_j / k_ref,j) ΔK_j`` for every variant of the block at
  once, and one batched eigen-solve per system
  (:func:`mountopt.robust.batch.batched_modes`) gives the modes, energies and labels; the TRA
  metrics use the analysis' own functions (eq. 26–27). No analysis runs per variant; the rows
  equal single analyses to 1e-12 (``tests/test_studies.py``).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..analysis.modal import system_mode_labels
from ..analysis.run import analyze_vehicle
from ..analysis.tra import tra_direction, tra_rayleigh_omega, tra_residual
from ..model.fields import field_value, with_field_values
from ..model.systems import vehicle_matrices
from ..units import hz_from_rad_s
from .sample import variants as design_variants
from .spec import StudySpec

__all__ = ["StudyResult", "run_study", "output_columns", "analysis_row", "variant_vehicle",
           "load_columns", "load_row", "study_loads", "BLOCK", "BATCHED_BLOCK", "TRA_COLUMNS",
           "LOAD_QUANTITIES"]

BLOCK = 25
"""Variants per task when every variant is analysed (a few ms each: tasks of ~0.1 s)."""

BATCHED_BLOCK = 2500
"""Variants per task on the batched path (a few µs each)."""

TRA_COLUMNS = ("tra_residual", "tra_rayleigh_frequency_Hz", "tra_mode", "tra_mode_frequency_Hz",
               "tra_energy_fraction")
"""The TRA metrics of every row (:class:`~mountopt.analysis.tra.TRAResult`; ``tra_mode``
1-based, as the frequency columns)."""

LOAD_QUANTITIES = ("deflection_mm", "force_N", "travel_margin_mm", "force_margin_N")
"""The keys of :func:`mountopt.loads.tables.table_rows` a study tabulates per case, mount and
axis (a margin only where the axis has that limit)."""

_UNIT_KEYS = {"N/mm": "N_per_mm", "kg·m²": "kg_m2", "N·m": "N_m"}


def _systems(vehicle) -> tuple:
    return ("grounded", "blocked_chassis", "coupled") if vehicle.has_chassis else ("grounded",)


def factor_column(parameter) -> str:
    """``mounts[1].stiffness.u_N_per_mm``: the factor's name and its engineer's unit (the name
    alone for a dimensionless factor, a curve scale)."""
    if not parameter.unit:
        return parameter.name
    return f"{parameter.name}_{_UNIT_KEYS.get(parameter.unit, parameter.unit)}"


def study_loads(problem):
    """The load cases a study solves for every variant, or None.

    Present when the problem has ``[[load_cases]]`` or its vehicle has rate curves (whose modes
    are those at the ``[loads] modes_at`` equilibrium, as ``mountopt analyze``): the
    :class:`~mountopt.loads.settings.LoadSettings` of ``mountopt loads``.
    """
    from ..loads.operating import is_nonlinear
    from ..loads.settings import read_load_settings

    if "load_cases" in problem.sections or is_nonlinear(problem.vehicle):
        return read_load_settings(problem)
    return None


def load_columns(vehicle, loads) -> list:
    """The load-case columns: per case ``loads.<case>.status`` and (with a travel limit
    somewhere) ``loads.<case>.worst_travel_margin_mm``, then per mount and axis
    ``loads.<case>.<mount>.<axis>_<quantity>`` (:data:`LOAD_QUANTITIES`; a margin only where
    the axis has a travel or force limit)."""
    from ..loads.equilibrium import characteristic_of
    from ..model.curves import AXES

    if loads is None:
        return []
    limits = {"travel_margin_mm": "travel_limit", "force_margin_N": "force_limit"}
    columns = []
    sets = [characteristic_of(m) for m in vehicle.mounts]
    travel = any(np.any(np.isfinite(s.travel_limit)) for s in sets)
    for case in loads.cases:
        columns.append(f"loads.{case.name}.status")
        if travel:
            columns.append(f"loads.{case.name}.worst_travel_margin_mm")
        for mount in vehicle.mounts:
            law_set = characteristic_of(mount)
            for a, axis in enumerate(AXES):
                columns += [f"loads.{case.name}.{mount.name}.{axis}_{q}" for q in LOAD_QUANTITIES
                            if q not in limits or np.isfinite(getattr(law_set, limits[q])[a])]
    return columns


def load_row(equilibria, names) -> list:
    """The values of :func:`load_columns` ``names`` from a variant's equilibria.

    The numbers are :func:`mountopt.loads.tables.table_rows` and ``case_rows``, as
    ``mountopt loads`` reports them; a case that failed (no equilibrium within its curves) is
    ``failed`` with NaN values.
    """
    from ..loads.tables import case_rows, table_rows

    status = {eq.case.name: eq.ok for eq in equilibria}
    found = {}
    for row in table_rows(equilibria):
        stem = f"loads.{row['case']}.{row['mount']}.{row['axis']}_"
        for q in LOAD_QUANTITIES:
            value = row[q]
            found[stem + q] = value if status[row["case"]] and value is not None else np.nan
    for case in case_rows(equilibria):
        ok = status[case["case"]]
        found[f"loads.{case['case']}.status"] = "ok" if ok else "failed"
        worst = case["worst_travel_margin_mm"]
        found[f"loads.{case['case']}.worst_travel_margin_mm"] = \
            worst if ok and worst is not None else np.nan
    return [found[name] for name in names]


def output_columns(vehicle, loads=None) -> list:
    """The output columns of a vehicle's study rows, in table order (``loads``: the
    :func:`study_loads` of the problem, adding :func:`load_columns`)."""
    columns = []
    for system in _systems(vehicle):
        n = 6 if system != "coupled" else 12
        columns += [f"{system}_f{i}_Hz" for i in range(1, n + 1)]
        columns += [f"{system}_label{i}" for i in range(1, n + 1)]
        columns += [f"{system}_ked{i}_percent" for i in range(1, n + 1)]
    return columns + list(TRA_COLUMNS) + load_columns(vehicle, loads)


def analysis_row(analysis, vehicle=None) -> list:
    """The outputs of one :class:`~mountopt.analysis.run.Analysis`, in :func:`output_columns` order.

    ``ked`` is each mode's dominant kinetic-energy share [%] (its purity), ``label`` the dof that
    holds it. ``analysis`` None (the ``modes_at`` case of a vehicle with rate curves has no
    equilibrium): NaN numbers and empty labels, for ``vehicle``'s columns.
    """
    if analysis is None:
        return [("" if "_label" in name else np.nan) for name in output_columns(vehicle)]
    row = []
    for result in analysis.systems.values():
        row += [float(f) for f in result.frequencies_hz]
        row += list(result.labels)
        row += [float(e) for e in result.dominant_energy_percent]
    t = analysis.tra
    return row + [t.residual, t.rayleigh_frequency_hz, t.mode_index + 1, t.mode_frequency_hz,
                  t.energy_fraction]


def variant_vehicle(vehicle, factors, values):
    """The vehicle of one variant: each factor's value [SI] set in each of its fields."""
    updates = {}
    for p, v in zip(factors, values):
        for name, factor in zip(p.fields, p.factors):
            if name not in updates:
                updates[name] = np.array(field_value(vehicle, name), dtype=float)
            updates[name][p.index] = factor * v
    return with_field_values(vehicle, updates)


def _columns_of_rows(rows: list, names: list) -> dict:
    return {name: np.array([row[j] for row in rows]) for j, name in enumerate(names)}


def _variant_row(vehicle, factors, value, loads, names) -> list:
    """One variant's outputs: its analysis, and with ``loads`` its load cases.

    The load cases are solved on the variant's vehicle and cases by
    :func:`mountopt.loads.equilibrium.solve_cases`; with rate curves the modes are those of the
    vehicle linearised at the ``modes_at`` equilibrium (:func:`mountopt.loads.operating.
    operating_vehicle`), as :func:`mountopt.analyze_loads` and ``mountopt analyze`` give them.
    """
    from ..loads.equilibrium import solve_cases
    from ..loads.operating import is_nonlinear, operating_vehicle
    from .factors import variant_cases

    variant = variant_vehicle(vehicle, factors, value)
    if loads is None:
        return analysis_row(analyze_vehicle(variant))
    equilibria = solve_cases(variant, variant_cases(loads.cases, factors, value))
    if is_nonlinear(variant):
        at = next(eq for eq in equilibria if eq.case.name == loads.modes_at)
        analysis = analyze_vehicle(operating_vehicle(variant, at), loads.modes_at) if at.ok \
            else None
    else:
        analysis = analyze_vehicle(variant)
    return analysis_row(analysis, vehicle) + load_row(equilibria, names)


def _analysed_block(task) -> dict:
    """One block, one analysis per variant: its output columns."""
    vehicle, factors, values, loads = task
    names = output_columns(vehicle, loads)
    load_names = load_columns(vehicle, loads)
    rows = [_variant_row(vehicle, factors, v, loads, load_names) for v in values]
    return _columns_of_rows(rows, names)


def _rate_slots(vehicle, factors) -> list:
    """``[(field, axis, reference rate [N/m])]`` of every varied mount rate, first-seen order.

    The reference is the nominal rate, or (a nominal 0) the largest the factor's bounds allow:
    never 0, so that ``ΔK_j = K(k_ref) − K_fixed`` is a difference of numbers of one size.
    """
    slots = {}
    for p in factors:
        for name, factor in zip(p.fields, p.factors):
            nominal = float(field_value(vehicle, name)[p.index])
            ref = nominal if nominal != 0.0 else max(abs(factor * p.lower), abs(factor * p.upper))
            slots.setdefault((name, p.index), ref)
    return [(name, axis, ref) for (name, axis), ref in slots.items()]


def _stiffnesses(vehicle, slots) -> tuple:
    """``(K_fixed, ΔK)`` per system: K of every system with the varied rates at 0, and the
    change of each when one varied rate is set to its reference (one assembly each)."""
    systems = _systems(vehicle)

    def with_rates(rates):
        updates = {}
        for (name, axis, _), k in zip(slots, rates):
            if name not in updates:
                updates[name] = np.array(field_value(vehicle, name), dtype=float)
            updates[name][axis] = k
        matrices = vehicle_matrices(with_field_values(vehicle, updates))
        return {s: matrices.system(s).K for s in systems}

    fixed = with_rates([0.0] * len(slots))
    delta = {s: [] for s in systems}
    for j, (_, _, ref) in enumerate(slots):
        rates = [0.0] * len(slots)
        rates[j] = ref
        K = with_rates(rates)
        for s in systems:
            delta[s].append(K[s] - fixed[s])
    return fixed, {s: np.array(d) for s, d in delta.items()}


def _batched_block(task) -> dict:
    """One block of a rates-only study: one assembly per varied rate, batched eigen-solves."""
    from ..robust.batch import batched_modes, whitening

    vehicle, factors, values, _ = task
    values = np.asarray(values, dtype=float)
    slots = _rate_slots(vehicle, factors)
    index = {(name, axis): j for j, (name, axis, _) in enumerate(slots)}
    # Slot values of every variant, relative to the references.
    nominal = np.array([field_value(vehicle, name)[axis] for name, axis, _ in slots])
    rates = np.broadcast_to(nominal, (len(values), len(slots))).copy()
    for i, p in enumerate(factors):
        for name, factor in zip(p.fields, p.factors):
            rates[:, index[name, p.index]] = factor * values[:, i]
    scale = rates / np.array([ref for _, _, ref in slots])
    fixed, delta = _stiffnesses(vehicle, slots)
    matrices = vehicle_matrices(vehicle)
    columns = {}
    conventions = vehicle.conventions
    for system in _systems(vehicle):
        M = matrices.system(system).M
        K = fixed[system] + np.einsum("sj,jab->sab", scale, delta[system])
        modes = batched_modes(K, M, whitening(M))
        f = hz_from_rad_s(np.sqrt(np.clip(modes.eigenvalues, 0.0, None)))
        names = np.array(system_mode_labels(conventions, system), dtype=object)
        labels = names[np.argmax(modes.energy, axis=-2)]
        ked = 100.0 * modes.dominant_share
        n = f.shape[1]
        for i in range(n):
            columns[f"{system}_f{i + 1}_Hz"] = f[:, i]
        for i in range(n):
            columns[f"{system}_label{i + 1}"] = labels[:, i].astype(str)
        for i in range(n):
            columns[f"{system}_ked{i + 1}_percent"] = ked[:, i]
        if system == "grounded":
            grounded_K, shapes, f_grounded = K, modes.shapes, f
    # The TRA (eqs. 26-27) with the analysis' own functions, on the stack of K(e).
    M_e = matrices.M_e
    q = tra_direction(M_e, conventions.torque_axis)
    fractions = np.einsum("sij,i->sj", shapes, M_e @ q) ** 2 / float(q @ M_e @ q)
    mode = np.argmax(fractions, axis=1)
    rows = np.arange(len(values))
    residual = tra_residual(grounded_K, M_e, q)  # NaN where K(e) q_TRA = 0, as in tra_analysis
    rayleigh = hz_from_rad_s(tra_rayleigh_omega(grounded_K, M_e, q))
    columns.update(tra_residual=residual, tra_rayleigh_frequency_Hz=rayleigh,
                   tra_mode=mode + 1, tra_mode_frequency_Hz=f_grounded[rows, mode],
                   tra_energy_fraction=fractions[rows, mode])
    return {name: columns[name] for name in output_columns(vehicle)}


@dataclass(frozen=True)
class StudyResult:
    """The table of a study.

    Attributes
    ----------
    spec : StudySpec
    columns : dict
        Column name → array, in table order: ``variant`` (1-based), the factors in the
        engineer's units (:func:`factor_column`), then :func:`output_columns`.
    values : (variants, factors) array [SI]
        The factors of every variant.
    batched : bool
        True when the batched path evaluated it.
    stats : dict
        ``variants``, ``tasks``, ``executor``, ``seconds`` (wall time of the evaluation).
    """

    spec: StudySpec
    columns: dict
    values: np.ndarray
    batched: bool
    stats: dict = field(default_factory=dict)

    @property
    def rows(self) -> int:
        """Number of variants (rows)."""
        return len(self.values)


def run_study(problem, spec: StudySpec | None = None, *, executor=None, progress=None,
              batched: bool | None = None) -> StudyResult:
    """Evaluate every variant of a problem's ``[study]``.

    Parameters
    ----------
    problem : Problem
        A loaded problem file (its vehicle is the nominal design).
    spec : StudySpec, optional
        Default :func:`~mountopt.studies.read_study` of the problem.
    executor : ExecutorSettings, optional
        Where the blocks run (:func:`mountopt.executor.run_tasks`; default ``auto``).
    progress : callable, optional
        ``progress(done, total)`` in variants, as blocks complete.
    batched : bool, optional
        Force the batched path on (only when every factor is a mount rate) or off; default: on
        when it applies.

    Returns
    -------
    StudyResult
    """
    from ..executor import ExecutorSettings, run_tasks
    from .spec import read_study

    spec = spec or read_study(problem)
    vehicle = problem.vehicle
    loads = study_loads(problem)
    batchable = spec.rates_only and loads is None
    if batched is None:
        batched = batchable
    elif batched and not batchable:
        raise ValueError("the batched path needs every factor to be a mount rate, linear "
                         "mounts and no load cases")
    values = design_variants(spec)
    size = BATCHED_BLOCK if batched else BLOCK
    starts = list(range(0, len(values), size))
    tasks = [(vehicle, spec.factors, values[i:i + size], loads) for i in starts]
    settings = executor or ExecutorSettings()
    done = [0]

    def shown(_, total, index, block):
        done[0] += len(tasks[index][2])
        progress(done[0], len(values))

    began = time.perf_counter()
    blocks = run_tasks(_batched_block if batched else _analysed_block, tasks, settings=settings,
                       names=[f"variants {i + 1}-{min(i + size, len(values))} of the study"
                              for i in starts],
                       progress=shown if progress is not None else None)
    seconds = time.perf_counter() - began
    columns = {"variant": np.arange(1, len(values) + 1)}
    for i, p in enumerate(spec.factors):
        columns[factor_column(p)] = values[:, i] / p.scale
    for name in output_columns(vehicle, loads):
        columns[name] = np.concatenate([b[name] for b in blocks])
    stats = {"variants": len(values), "tasks": len(tasks), "seconds": seconds,
             "executor": settings.describe(len(tasks)), "path": "batched" if batched else
             "one analysis per variant"}
    return StudyResult(spec, columns, values, bool(batched), stats)
