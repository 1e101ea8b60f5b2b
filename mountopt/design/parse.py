"""Read the ``[optimize]`` section of a problem file into a :class:`DesignProblem`.

The keys, with units and defaults, are documented in ``docs/optimize.md``. In the file, mode
indices are 1-based (as in reports); inside mountopt they are 0-based.
"""

from __future__ import annotations

import math

import numpy as np

from ..conventions import DOF_KEYS
from ..errors import ProblemFileError
from ..io.problem_file import Problem
from ..io.validate import MISSING, FileReader
from ..model.engine import firing_frequency_hz
from ..units import DEG, MM, N_PER_MM
from .space import DesignSpaceBuilder
from .spec import (
    OBJECTIVE_KINDS,
    ChassisCouplingLimit,
    DesignProblem,
    EnergyDecoupling,
    FrequencyBand,
    IdleExcitation,
    ModeSelector,
    ModeSeparation,
    MountDeflectionLimit,
    Objective,
    SolverSettings,
    StaticDeflectionLimit,
    TRAFrequencyBand,
    TRAResidualLimit,
)

__all__ = ["design_problem", "STAGES", "SYSTEMS"]

STAGES = ("layout", "stiffness", "alternate")
SYSTEMS = ("grounded", "blocked_chassis", "coupled")
_VARIABLE_FIELDS = {  # file key → (field attribute, unit factor to SI)
    "position_mm": ("position", MM),
    "euler_deg": ("euler", DEG),
    "stiffness_N_per_mm": ("stiffness", N_PER_MM),
}
_AXES = ("u", "v", "w")
_CONSTRAINT_KEYS = {
    "frequency_band": ("system", "mode", "mode_index", "min_hz", "max_hz"),
    "mode_separation": ("system", "min_hz"),
    "energy_decoupling": ("system", "mode", "mode_index", "min_percent"),
    "tra_residual": ("max",),
    "tra_frequency": ("min_hz", "max_hz"),
    "static_deflection": ("load", "torque_N_m", "max_mm", "max_deg"),
    "mount_deflection": ("load", "torque_N_m", "mounts", "max_mm"),
    "chassis_coupling": ("max_N_per_rad", "max_N_m_per_rad"),
}


def design_problem(problem: Problem) -> DesignProblem:
    """The design problem of a problem file's ``[optimize]`` section.

    Raises
    ------
    ProblemFileError
        For a missing section or any invalid key, naming file, key, value and what is allowed.
    """
    reader = problem.reader()
    if "optimize" not in problem.sections:
        raise reader.error("optimize", MISSING, "a [optimize] section is needed to solve a layout")
    section = reader.table(
        problem.sections["optimize"], "optimize",
        ("stage", "starts", "seed", "max_iter", "tolerance", "normalize",
         "feasibility_tolerance", "idle", "variables", "links", "constraints", "objectives"),
        required=("variables",),
    )
    settings = _settings(reader, section)
    space = _space(reader, problem, section)
    constraints = tuple(
        _constraint(reader, problem, entry, f"optimize.constraints[{i}]")
        for i, entry in enumerate(reader.table_list(section.get("constraints", []),
                                                    "optimize.constraints"))
    )
    objectives = tuple(
        _objective(reader, entry, f"optimize.objectives[{i}]")
        for i, entry in enumerate(reader.table_list(section.get("objectives", []),
                                                    "optimize.objectives"))
    )
    idle = _idle(reader, section["idle"]) if "idle" in section else None
    needs_idle = [o.kind for o in objectives if o.kind in ("chassis_response", "transmitted_force")]
    if needs_idle and idle is None:
        raise reader.error("optimize.idle", MISSING,
                           f"objective '{needs_idle[0]}' needs [optimize.idle] "
                           "(cylinders and rpm, or frequency_hz, and torque_N_m)")
    if needs_idle and not problem.vehicle.has_chassis:
        raise reader.error("optimize.objectives", needs_idle[0],
                           "this objective needs a [chassis] in the problem file")
    if any(o.kind == "chassis_coupling" for o in objectives) and not problem.vehicle.has_chassis:
        raise reader.error("optimize.objectives", "chassis_coupling",
                           "this objective needs a [chassis] in the problem file")
    if not objectives:
        objectives = (Objective("baseline_distance"),)
    return DesignProblem(space=space, constraints=constraints, objectives=objectives, idle=idle,
                         settings=settings, name=problem.name)


def _settings(reader: FileReader, section) -> SolverSettings:
    kwargs = {}
    if "stage" in section:
        kwargs["stage"] = reader.choice(section["stage"], "optimize.stage", STAGES)
    for key, minimum in (("starts", 1), ("max_iter", 1)):
        if key in section:
            kwargs[key] = reader.integer(section[key], f"optimize.{key}", minimum=minimum)
    if "seed" in section:
        kwargs["seed"] = reader.integer(section["seed"], "optimize.seed", minimum=0)
    for key in ("tolerance", "feasibility_tolerance"):
        if key in section:
            kwargs[key] = reader.number(section[key], f"optimize.{key}", exclusive_minimum=0.0)
    if "normalize" in section:
        kwargs["normalize"] = reader.boolean(section["normalize"], "optimize.normalize")
    return SolverSettings(**kwargs)


def _idle(reader: FileReader, value) -> IdleExcitation:
    key = "optimize.idle"
    reader.table(value, key, ("cylinders", "rpm", "frequency_hz", "torque_N_m"))
    torque = reader.number(value.get("torque_N_m", 1.0), f"{key}.torque_N_m", exclusive_minimum=0)
    if "frequency_hz" in value:
        if "rpm" in value or "cylinders" in value:
            raise reader.error(f"{key}.frequency_hz", value["frequency_hz"],
                               "give either frequency_hz or cylinders and rpm, not both")
        return IdleExcitation(reader.number(value["frequency_hz"], f"{key}.frequency_hz",
                                            exclusive_minimum=0.0), torque)
    for name in ("cylinders", "rpm"):
        if name not in value:
            raise reader.error(f"{key}.{name}", MISSING,
                               "give cylinders and rpm (or frequency_hz) for the idle excitation")
    cylinders = reader.integer(value["cylinders"], f"{key}.cylinders", minimum=1, maximum=16)
    rpm = reader.number(value["rpm"], f"{key}.rpm", exclusive_minimum=0.0)
    return IdleExcitation(firing_frequency_hz(cylinders, rpm), torque)


def _mount_name(reader, problem, value, key) -> str:
    name = reader.string(value, key)
    names = [m.name for m in problem.vehicle.mounts]
    if name not in names:
        raise reader.error(key, value, f"expected a mount name, one of {names}")
    return name


def _space(reader, problem, section):
    builder = DesignSpaceBuilder(problem.vehicle)
    entries = reader.table_list(section["variables"], "optimize.variables", minimum=1)
    given = {}  # (mount, file key) → index of the entry that frees it
    for i, entry in enumerate(entries):
        key = f"optimize.variables[{i}]"
        reader.table(entry, key, ("mount",) + tuple(_VARIABLE_FIELDS), required=("mount",))
        name = _mount_name(reader, problem, entry["mount"], f"{key}.mount")
        for file_key, (attr, unit) in _VARIABLE_FIELDS.items():
            if file_key in entry:
                if (name, file_key) in given:
                    raise reader.error(f"{key}.{file_key}", entry[file_key],
                                       f"mount '{name}' {file_key} is already given by "
                                       f"optimize.variables[{given[name, file_key]}]; give "
                                       "each mount field in one entry")
                given[name, file_key] = i
                _free_components(reader, builder, problem, entry[file_key], f"{key}.{file_key}",
                                 f"mounts[{name}].{attr}", unit)
    for i, entry in enumerate(reader.table_list(section.get("links", []), "optimize.links")):
        _link(reader, builder, problem, entry, f"optimize.links[{i}]")
    if not builder.variables:
        raise reader.error("optimize.variables", entries,
                           "no component is free: give bounds with lower < upper or delta > 0")
    return builder.build()


def _free_components(reader, builder, problem, value, key, field, unit):
    from ..model.fields import field_value

    reader.table(value, key, ("lower", "upper", "delta"))
    if mount_has_no_euler(problem, field):
        raise reader.error(key, value, "this mount is oriented by direction_cosines; give "
                                       "euler_deg in its [[mounts]] entry to optimise its angles")
    baseline = field_value(problem.vehicle, field) / unit
    if "delta" in value:
        if "lower" in value or "upper" in value:
            raise reader.error(f"{key}.delta", value["delta"], "give delta or lower/upper, not both")
        delta = reader.vector(value["delta"], f"{key}.delta", minimum=0.0)
        lower, upper = baseline - delta, baseline + delta
    else:
        for bound in ("lower", "upper"):
            if bound not in value:
                raise reader.error(f"{key}.{bound}", MISSING, "give lower and upper, or delta")
        lower = reader.vector(value["lower"], f"{key}.lower")
        upper = reader.vector(value["upper"], f"{key}.upper")
        if np.any(lower > upper):
            raise reader.error(key, value, "expected lower ≤ upper for every component")
    if field.endswith(".stiffness") and np.any(lower < 0):
        raise reader.error(f"{key}.lower", lower.tolist(), "stiffness bounds must be ≥ 0")
    for i in range(3):
        if upper[i] > lower[i]:
            builder.free(field, i, lower[i] * unit, upper[i] * unit)


def mount_has_no_euler(problem, field) -> bool:
    """True if ``field`` is the Euler angles of a mount given by direction cosines."""
    if not field.endswith(".euler"):
        return False
    name = field[len("mounts["):-len("].euler")]
    return problem.vehicle.mount(name).euler_angles is None


def _link(reader, builder, problem, entry, key):
    kinds = ("ratio", "shared_stiffness", "symmetric")
    reader.table(entry, key, ("kind", "mount", "mounts", "axes", "value", "plane_normal",
                              "plane_mm"), required=("kind",))
    kind = reader.choice(entry["kind"], f"{key}.kind", kinds)
    try:
        if kind == "ratio":
            for name in ("mount", "axes", "value"):
                if name not in entry:
                    raise reader.error(f"{key}.{name}", MISSING, "a ratio link needs mount, "
                                       "axes = [numerator, denominator] and value")
            mount = _mount_name(reader, problem, entry["mount"], f"{key}.mount")
            axes = reader.string_list(entry["axes"], f"{key}.axes")
            if len(axes) != 2 or any(a not in _AXES for a in axes) or axes[0] == axes[1]:
                raise reader.error(f"{key}.axes", entry["axes"],
                                   "expected two different local axes out of ['u', 'v', 'w']")
            ratio = reader.number(entry["value"], f"{key}.value", minimum=0.0)
            field = f"mounts[{mount}].stiffness"
            builder.tie(field, _AXES.index(axes[0]), field, _AXES.index(axes[1]), ratio)
            return
        names = _mount_list(reader, problem, entry, key)
        first = f"mounts[{names[0]}]"
        for other in names[1:]:
            for i in range(3):
                if (f"{first}.stiffness", i) in builder.ties:
                    builder.tie(f"mounts[{other}].stiffness", i, f"{first}.stiffness", i, 1.0)
        if kind == "symmetric":
            normal = reader.choice(entry.get("plane_normal", "y"), f"{key}.plane_normal",
                                   ("x", "y", "z"))
            plane = reader.number(entry.get("plane_mm", 0.0), f"{key}.plane_mm") * MM
            axis = "xyz".index(normal)
            for i in range(3):
                if (f"{first}.position", i) in builder.ties:
                    factor, offset = (-1.0, 2.0 * plane) if i == axis else (1.0, 0.0)
                    builder.tie(f"mounts[{names[1]}].position", i, f"{first}.position", i,
                                factor, offset)
    except ProblemFileError:
        raise
    except ValueError as exc:  # a tie the design space refuses (e.g. a component tied twice)
        raise reader.error(key, dict(entry), str(exc)) from None


def _mount_list(reader, problem, entry, key):
    if "mounts" not in entry:
        raise reader.error(f"{key}.mounts", MISSING, "expected a list of at least two mounts")
    names = reader.string_list(entry["mounts"], f"{key}.mounts")
    if len(names) < 2 or (entry["kind"] == "symmetric" and len(names) != 2):
        raise reader.error(f"{key}.mounts", names,
                           "expected two mounts" if entry["kind"] == "symmetric"
                           else "expected at least two mounts")
    for j, name in enumerate(names):
        _mount_name(reader, problem, name, f"{key}.mounts[{j}]")
    return names


def _mode(reader, problem, entry, key, required: bool):
    system = reader.choice(entry.get("system", "grounded"), f"{key}.system", SYSTEMS)
    if system != "grounded" and not problem.vehicle.has_chassis:
        raise reader.error(f"{key}.system", system, "this system needs a [chassis]")
    if "mode" in entry and "mode_index" in entry:
        raise reader.error(f"{key}.mode_index", entry["mode_index"],
                           "give mode (a label) or mode_index (1-based), not both")
    size = 6 if system != "coupled" else 12
    if "mode" in entry:
        labels = _possible_labels(problem, system)
        label = reader.choice(entry["mode"], f"{key}.mode", labels)
        return system, ModeSelector(system, label=label)
    if "mode_index" in entry:
        index = reader.integer(entry["mode_index"], f"{key}.mode_index", minimum=1, maximum=size)
        return system, ModeSelector(system, index=index - 1)
    if required:
        raise reader.error(f"{key}.mode", MISSING, "give mode (a label) or mode_index (1-based)")
    return system, None


def _possible_labels(problem, system):
    names = [problem.vehicle.conventions.mode_names[k] for k in DOF_KEYS]
    if system == "coupled":
        return [f"powerplant {n}" for n in names] + [f"chassis {n}" for n in names]
    return names


def _limits(reader, entry, key, names_units, zero_allowed: bool = True):
    limits = []
    for name, unit in names_units:
        if name in entry:
            values = reader.vector(entry[name], f"{key}.{name}", minimum=0.0, allow_inf=True)
            if not zero_allowed and np.any(values == 0.0):
                raise reader.error(f"{key}.{name}", entry[name],
                                   "expected limits > 0: no layout deflects by exactly 0 under a "
                                   "load (use inf, or omit the key, to leave a dof free)")
            limits.extend(values * unit)
        else:
            limits.extend([np.inf] * 3)
    return tuple(float(v) for v in limits)


def _constraint(reader, problem, entry, key):
    reader.table(entry, key, ("kind",) + tuple(sorted({k for ks in _CONSTRAINT_KEYS.values()
                                                       for k in ks})), required=("kind",))
    kind = reader.choice(entry["kind"], f"{key}.kind", tuple(_CONSTRAINT_KEYS))
    reader.table(entry, key, ("kind",) + _CONSTRAINT_KEYS[kind])
    lo = reader.number(entry.get("min_hz", 0.0), f"{key}.min_hz", minimum=0.0)
    hi_raw = entry.get("max_hz", math.inf)
    hi = math.inf if hi_raw == math.inf else reader.number(hi_raw, f"{key}.max_hz", minimum=0.0)
    # max_hz = inf (TOML literal) means "no upper limit".
    if kind in ("frequency_band", "tra_frequency") and lo > hi:
        raise reader.error(f"{key}.max_hz", hi_raw, f"expected max_hz ≥ min_hz = {lo}")
    if kind == "frequency_band":
        system, mode = _mode(reader, problem, entry, key, required=False)
        return FrequencyBand(mode=mode, min_hz=lo, max_hz=hi, system=system)
    if kind == "mode_separation":
        system = reader.choice(entry.get("system", "grounded"), f"{key}.system", SYSTEMS)
        if system != "grounded" and not problem.vehicle.has_chassis:
            raise reader.error(f"{key}.system", system, "this system needs a [chassis]")
        if "min_hz" not in entry:
            raise reader.error(f"{key}.min_hz", MISSING, "give the minimum separation in Hz")
        return ModeSeparation(min_hz=lo, system=system)
    if kind == "energy_decoupling":
        _, mode = _mode(reader, problem, entry, key, required=True)
        if "min_percent" not in entry:
            raise reader.error(f"{key}.min_percent", MISSING, "give the minimum share in %")
        share = reader.number(entry["min_percent"], f"{key}.min_percent", minimum=0.0,
                              maximum=100.0)
        return EnergyDecoupling(mode=mode, min_percent=share)
    if kind == "tra_residual":
        return TRAResidualLimit(reader.number(entry.get("max", 0.0), f"{key}.max", minimum=0.0,
                                              maximum=1.0))
    if kind == "tra_frequency":
        return TRAFrequencyBand(min_hz=lo, max_hz=hi)
    if kind == "chassis_coupling":
        return _chassis_coupling(reader, problem, entry, key)
    load = reader.choice(entry.get("load", "weight"), f"{key}.load", ("weight", "torque"))
    torque = 0.0
    if load == "torque":
        if "torque_N_m" not in entry:
            raise reader.error(f"{key}.torque_N_m", MISSING, "load = 'torque' needs torque_N_m")
        torque = reader.number(entry["torque_N_m"], f"{key}.torque_N_m", exclusive_minimum=0.0)
    if kind == "static_deflection":
        limits = _limits(reader, entry, key, (("max_mm", MM), ("max_deg", DEG)),
                         zero_allowed=False)
        if all(math.isinf(v) for v in limits):
            raise reader.error(f"{key}.max_mm", MISSING, "give max_mm and/or max_deg")
        return StaticDeflectionLimit(load=load, limits=limits, torque_N_m=torque)
    mounts = tuple(_mount_name(reader, problem, n, f"{key}.mounts[{j}]")
                   for j, n in enumerate(reader.string_list(entry.get("mounts", []),
                                                            f"{key}.mounts")))
    if "max_mm" not in entry:
        raise reader.error(f"{key}.max_mm", MISSING, "give max_mm = [u, v, w]")
    limits = _limits(reader, entry, key, (("max_mm", MM),), zero_allowed=False)
    return MountDeflectionLimit(load=load, mounts=mounts, limits=limits, torque_N_m=torque)


def _chassis_coupling(reader, problem, entry, key) -> ChassisCouplingLimit:
    if not problem.vehicle.has_chassis:
        raise reader.error(f"{key}.kind", entry["kind"],
                           "this constraint needs a [chassis] in the problem file")
    # f = K(ce) q_TRA is already in SI per radian: forces [N/rad], moments [N·m/rad].
    names = ("max_N_per_rad", "max_N_m_per_rad")
    given = [name for name in names if name in entry]
    if not given:
        raise reader.error(f"{key}.max_N_per_rad", MISSING,
                           "give max_N_per_rad = [x, y, z] and/or max_N_m_per_rad = [rx, ry, rz]")
    limits = _limits(reader, entry, key, ((name, 1.0) for name in names))
    if all(math.isinf(v) for v in limits):
        raise reader.error(f"{key}.{given[-1]}", entry[given[-1]],
                           "every limit is inf (free): give at least one finite limit")
    return ChassisCouplingLimit(limits=limits)


def _objective(reader, entry, key) -> Objective:
    reader.table(entry, key, ("kind", "weight", "order"), required=("kind",))
    kind = reader.choice(entry["kind"], f"{key}.kind", OBJECTIVE_KINDS)
    weight = reader.number(entry.get("weight", 1.0), f"{key}.weight", minimum=0.0)
    order = None
    if "order" in entry:
        if kind != "chassis_response":
            raise reader.error(f"{key}.order", entry["order"], "order applies to chassis_response")
        order = reader.integer(entry["order"], f"{key}.order", minimum=1, maximum=50)
    return Objective(kind=kind, weight=weight, order=order)
