"""Read the ``[optimize]`` section of a problem file into a :class:`DesignProblem`.

The keys, with units and defaults, are documented in ``docs/optimize.md``. In the file, mode
indices are 1-based (as in reports); inside mountopt they are 0-based.
"""

from __future__ import annotations

import numpy as np

from ..errors import ProblemFileError
from ..io.problem_file import Problem
from ..io.validate import MISSING, FileReader
from ..units import DEG, MM, N_PER_MM
from .kinds import CONSTRAINT_KINDS, OBJECTIVE_KINDS
from .kinds.fields import SYSTEMS, idle_excitation, mount_name
from .robust import ROBUST_SHORTHANDS, ROBUST_TOLERANCES, RobustDesign, RobustSettings
from .space import DesignSpaceBuilder
from .spec import DesignProblem, IdleExcitation, Objective, SolverSettings

__all__ = ["design_problem", "STAGES", "SYSTEMS"]

STAGES = ("layout", "stiffness", "alternate")
_VARIABLE_FIELDS = {  # file key → (field attribute, unit factor to SI)
    "position_mm": ("position", MM),
    "euler_deg": ("euler", DEG),
    "stiffness_N_per_mm": ("stiffness", N_PER_MM),
}
_AXES = ("u", "v", "w")
_RESERVED = ("constraint #", "stiffness bounds", "physical (k ≥ 0)")
"""Prefixes a constraint ``name`` may not have: the labels of unnamed constraints and of the
SDP's own groups."""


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
         "feasibility_tolerance", "idle", "variables", "links", "constraints", "objectives",
         "pareto", "robust"),  # [optimize.pareto]: read by design/pareto.py (docs/pareto.md)
        required=("variables",),
    )
    settings = _settings(reader, section)
    space = _space(reader, problem, section)
    constraints = _constraints(reader, problem, section)
    objectives = tuple(
        _objective(reader, entry, f"optimize.objectives[{i}]", problem)
        for i, entry in enumerate(reader.table_list(section.get("objectives", []),
                                                    "optimize.objectives"))
    )
    idle = _idle(reader, section["idle"]) if "idle" in section else None
    needs_idle = [o.kind for o in objectives if OBJECTIVE_KINDS[o.kind].needs_idle]
    if needs_idle and idle is None:
        raise reader.error("optimize.idle", MISSING,
                           f"objective '{needs_idle[0]}' needs [optimize.idle] "
                           "(cylinders and rpm, or frequency_hz, and torque_N_m)")
    for o in objectives:
        if OBJECTIVE_KINDS[o.kind].needs_chassis and not problem.vehicle.has_chassis:
            raise reader.error("optimize.objectives", o.kind,
                               "this objective needs a [chassis] in the problem file")
    if not objectives:
        objectives = (Objective("baseline_distance"),)
    robust = _robust(reader, problem, section["robust"]) if "robust" in section else None
    return DesignProblem(space=space, constraints=constraints, objectives=objectives, idle=idle,
                         settings=settings, name=problem.name, robust=robust)


_ROBUST_KEYS = ("tolerances", "max_exchanges", "search_samples", "reliability_samples",
                "corner_limit")


def _robust(reader: FileReader, problem, value) -> RobustDesign | None:
    """``[optimize] robust``: ``"rates"``, ``"box"``, ``"none"`` or a table
    (docs/robust-design.md)."""
    key = "optimize.robust"
    allowed = ("expected \"rates\", \"box\", \"none\" or a table with keys "
               f"{', '.join(_ROBUST_KEYS)} (docs/robust-design.md)")
    if isinstance(value, str):
        choice = reader.choice(value, key, tuple(ROBUST_SHORTHANDS) + ("none",))
        if choice == "none":
            return None
        value = {"tolerances": list(ROBUST_SHORTHANDS[choice])}
    if not isinstance(value, dict):
        raise reader.error(key, value, allowed)
    reader.table(value, key, _ROBUST_KEYS)
    kwargs = {}
    if "tolerances" in value:
        names = reader.string_list(value["tolerances"], f"{key}.tolerances")
        for name in names:
            reader.choice(name, f"{key}.tolerances", ROBUST_TOLERANCES)
        if not names:
            raise reader.error(f"{key}.tolerances", value["tolerances"],
                               f"name at least one of {list(ROBUST_TOLERANCES)}")
        kwargs["tolerances"] = tuple(dict.fromkeys(names))
    for name, lowest, highest in (("max_exchanges", 0, 50), ("search_samples", 0, 1_000_000),
                                  ("reliability_samples", 0, 10_000_000),
                                  ("corner_limit", 2, 1 << 20)):
        if name in value:
            kwargs[name] = reader.integer(value[name], f"{key}.{name}", minimum=lowest,
                                          maximum=highest)
    if "tolerances" not in problem.sections:
        raise reader.error(key, value.get("tolerances", ["rates"]),
                           "a robust design needs a [tolerances] section with the tolerances "
                           "it names (docs/robust.md; robust design: docs/robust-design.md)")
    for m in problem.vehicle.mounts:
        # A curve's or a frequency-dependent model's rate is derived from the model, so
        # scaling the rate would not scatter the mount (docs/robust-design.md).
        which = "a rate curve" if m.characteristic is not None else \
            "a frequency-dependent model" if m.dynamic is not None else None
        if which:
            raise reader.error(key, "rates", f"mount {m.name!r} has {which}; robust design "
                               "over rate tolerances needs constant-rate mounts (not built)")
    return RobustDesign(RobustSettings(**kwargs))


def _settings(reader: FileReader, section) -> SolverSettings:
    kwargs = {}
    if "stage" in section:
        kwargs["stage"] = reader.choice(section["stage"], "optimize.stage", STAGES)
    for key, maximum in (("starts", 1000), ("max_iter", None)):  # starts as in [identify]
        if key in section:
            kwargs[key] = reader.integer(section[key], f"optimize.{key}", minimum=1,
                                         maximum=maximum)
    if "seed" in section:
        kwargs["seed"] = reader.integer(section["seed"], "optimize.seed", minimum=0)
    for key in ("tolerance", "feasibility_tolerance"):
        if key in section:
            kwargs[key] = reader.number(section[key], f"optimize.{key}", exclusive_minimum=0.0)
    if "normalize" in section:
        kwargs["normalize"] = reader.boolean(section["normalize"], "optimize.normalize")
    return SolverSettings(**kwargs)


def _idle(reader: FileReader, value) -> IdleExcitation:
    return IdleExcitation(*idle_excitation(reader, value))


def _space(reader, problem, section):
    builder = DesignSpaceBuilder(problem.vehicle)
    entries = reader.table_list(section["variables"], "optimize.variables", minimum=1)
    given = {}  # (mount, file key) → index of the entry that frees it
    for i, entry in enumerate(entries):
        key = f"optimize.variables[{i}]"
        reader.table(entry, key, ("mount", "dynamic") + tuple(_VARIABLE_FIELDS),
                     required=("mount",))
        name = mount_name(reader, problem, entry["mount"], f"{key}.mount")
        if "dynamic" in entry:
            if (name, "dynamic") in given:
                raise reader.error(f"{key}.dynamic", entry["dynamic"],
                                   f"mount '{name}' dynamic is already given by "
                                   f"optimize.variables[{given[name, 'dynamic']}]; give each "
                                   "mount field in one entry")
            given[name, "dynamic"] = i
            _free_dynamic(reader, builder, problem, entry["dynamic"], f"{key}.dynamic", name,
                          section)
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
            if field.endswith(".stiffness") and _dynamic_axis(problem, field, i):
                raise reader.error(key, value, f"axis {_AXES[i]} of this mount has a dynamic "
                                   f"model: its rate is Re K*(f_ref) = {baseline[i]:g}, not a "
                                   "variable; give it delta 0 and free the model's parameters "
                                   "under dynamic")
            builder.free(field, i, lower[i] * unit, upper[i] * unit)
        elif not np.isclose(lower[i], baseline[i], rtol=1e-12, atol=1e-12 * max(1.0, abs(baseline[i]))):
            # lower = upper fixes the component: at a value other than the mount's own, the
            # design would silently keep the mount's value.
            raise reader.error(key, value, f"component {i} has lower = upper = {lower[i]:g}, which "
                                           f"fixes it, but the mount gives {baseline[i]:g}; set the "
                                           "value in the mount entry or give lower < upper")


def _dynamic_axis(problem, field: str, axis: int) -> bool:
    mount = problem.vehicle.mount(field[len("mounts["):-len("].stiffness")])
    return mount.dynamic is not None and mount.dynamic[axis] is not None


def _free_dynamic(reader, builder, problem, value, key, name, section):
    """``dynamic = { A = { <hydraulic file key> = { lower, upper } | { delta } } }``."""
    from ..io.dynamic import HYDRAULIC_FILE_KEYS
    from ..model.dynamic import HydraulicMount

    if section.get("stage", "layout") != "layout":
        raise reader.error(key, value, "hydraulic parameters are design variables of the layout "
                           "NLP only (stage = \"layout\"); the stiffness SDP's variables are "
                           "mount rates")
    mount = problem.vehicle.mount(name)
    box = {}
    for axis, entries in reader.table(value, key, _AXES).items():
        axis_key = f"{key}.{axis}"
        model = mount.dynamic[_AXES.index(axis)] if mount.dynamic is not None else None
        if not isinstance(model, HydraulicMount):
            found = "no dynamic model" if model is None else f"a {model.model} model"
            raise reader.error(axis_key, entries, f"axis {axis} of mount '{name}' has {found}; "
                               "only a hydraulic model's parameters can be design variables")
        for file_key, bounds in reader.table(entries, axis_key, tuple(HYDRAULIC_FILE_KEYS)).items():
            attribute, unit, _ = HYDRAULIC_FILE_KEYS[file_key]
            bound_key = f"{axis_key}.{file_key}"
            reader.table(bounds, bound_key, ("lower", "upper", "delta"))
            baseline = getattr(model, attribute) / unit
            if "delta" in bounds:
                if "lower" in bounds or "upper" in bounds:
                    raise reader.error(f"{bound_key}.delta", bounds["delta"],
                                       "give delta or lower/upper, not both")
                delta = reader.number(bounds["delta"], f"{bound_key}.delta", minimum=0.0)
                lower, upper = baseline - delta, baseline + delta
            else:
                for bound in ("lower", "upper"):
                    if bound not in bounds:
                        raise reader.error(f"{bound_key}.{bound}", MISSING,
                                           "give lower and upper, or delta")
                lower = reader.number(bounds["lower"], f"{bound_key}.lower")
                upper = reader.number(bounds["upper"], f"{bound_key}.upper")
            if not 0.0 < lower <= upper:
                raise reader.error(bound_key, bounds, "expected 0 < lower ≤ upper (a hydraulic "
                                   "parameter stays positive)")
            if upper > lower:
                builder.free(f"mounts[{name}].dynamic.{axis}.{attribute}", 0, lower * unit,
                             upper * unit)
            elif not np.isclose(lower, baseline, rtol=1e-12, atol=0.0):
                raise reader.error(bound_key, bounds, f"lower = upper = {lower:g} fixes it, but "
                                   f"the model gives {baseline:g}; set the value in the mount's "
                                   "dynamic table or give lower < upper")
            if upper > lower:
                box[attribute] = (lower * unit, upper * unit)
        _check_positive_rate(reader, axis_key, entries, mount, axis, model, box)
        box = {}


_RATE_GRID_POINTS = 20_000
"""Designs sampled per hydraulic axis by :func:`_check_positive_rate` (a grid over the box)."""


def _check_positive_rate(reader, key, entries, mount, axis, model, box):
    """Refuse a box in which the axis's rate Re K*(f_ref) can turn negative.

    Every design of the box must make a valid mount (``Mount`` refuses a negative rate), or a
    start of the NLP would stop the solve. Sampled, not proven: a grid over the free parameters
    (:data:`_RATE_GRID_POINTS` points) and, at each, the track inertia that minimises the rate
    (``κ − Iω² = Rω``, where ``−β b/(b² + R²ω²)`` is least) when it lies in the box.
    """
    from ..model.dynamic import HYDRAULIC_PARAMETERS, TWO_PI, hydraulic_parts

    if not box:
        return
    per_axis = max(2, int(_RATE_GRID_POINTS ** (1.0 / len(box))))
    grids = np.meshgrid(*[np.linspace(lo, hi, per_axis) for lo, hi in box.values()],
                        indexing="ij")
    values = dict(zip(box, (g.ravel() for g in grids)))
    p = [values.get(name, np.full(grids[0].size, getattr(model, name)))
         for name in HYDRAULIC_PARAMETERS]
    omega = TWO_PI * mount.reference_frequency_hz
    samples = [p]
    if "track_inertia" in box and model.decoupler is None:
        kappa = 1.0 / p[2] + 1.0 / p[3]
        critical = np.clip((kappa - p[5] * omega) / omega ** 2, *box["track_inertia"])
        samples.append(p[:4] + [critical] + p[5:])
    for q in samples:
        rate = hydraulic_parts(q, omega, model.decoupler)[0]
        worst = int(np.argmin(rate))
        if rate[worst] < 0.0:
            at = ", ".join(f"{name} = {q[HYDRAULIC_PARAMETERS.index(name)][worst]:.4g}"
                           for name in box)
            raise reader.error(key, entries, f"in this box the rate Re K*(f_ref) of mount "
                               f"'{mount.name}' axis {axis} turns negative "
                               f"({rate[worst] / 1e3:.4g} N/mm at {at}, SI, "
                               f"f_ref = {mount.reference_frequency_hz:g} Hz); narrow the box "
                               "(more track resistance, a resonance away from f_ref)")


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
            mount = mount_name(reader, problem, entry["mount"], f"{key}.mount")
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
        mount_name(reader, problem, name, f"{key}.mounts[{j}]")
    return names


def _constraints(reader, problem, section) -> tuple:
    """Every ``[[optimize.constraints]]`` entry, read by its registered kind."""
    entries = reader.table_list(section.get("constraints", []), "optimize.constraints")
    constraints, names = [], {}
    allowed = ("kind", "name") + tuple(sorted({k for kind in CONSTRAINT_KINDS.values()
                                               for k in kind.keys}))
    for i, entry in enumerate(entries):
        key = f"optimize.constraints[{i}]"
        reader.table(entry, key, allowed, required=("kind",))
        kind = CONSTRAINT_KINDS[reader.choice(entry["kind"], f"{key}.kind",
                                              tuple(CONSTRAINT_KINDS))]
        reader.table(entry, key, ("kind", "name") + tuple(kind.keys))
        if "name" in entry:
            name = reader.string(entry["name"], f"{key}.name")
            if not name.strip() or name in names or name.startswith(_RESERVED):
                raise reader.error(f"{key}.name", name,
                                   "expected a non-empty name, unique among the constraints, not "
                                   "starting with 'constraint #' or 'stiffness bounds'"
                                   + (f" (optimize.constraints[{names[name]}] has it)"
                                      if name in names else ""))
            names[name] = i
        constraints.append(kind.parse(reader, problem, entry, key))
    return tuple(constraints)


def _objective(reader, entry, key, problem) -> Objective:
    extra = tuple(sorted({k for kind in OBJECTIVE_KINDS.values() for k in kind.keys}))
    reader.table(entry, key, ("kind", "weight") + extra, required=("kind",))
    kind = OBJECTIVE_KINDS[reader.choice(entry["kind"], f"{key}.kind", tuple(OBJECTIVE_KINDS))]
    weight = reader.number(entry.get("weight", 1.0), f"{key}.weight", minimum=0.0)
    for name in extra:
        if name in entry and name not in kind.keys:
            takes = [k.kind for k in OBJECTIVE_KINDS.values() if name in k.keys]
            raise reader.error(f"{key}.{name}", entry[name],
                               f"{name} applies to {' and '.join(takes)}")
    return Objective(kind=kind.kind, weight=weight,
                     **kind.parse_in_problem(reader, problem, entry, key))
