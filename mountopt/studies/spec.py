"""The ``[study]`` section: the design of experiments and its factors (docs/studies.md).

A factor is one scalar component of one or several vehicle fields (:mod:`mountopt.model.fields`),
written exactly as an ``[identify]`` parameter (``field`` or ``fields``, ``components``,
``factors``) with its range in the engineer's units, ``bounds_<unit>`` (``bounds_N_per_mm``,
``bounds_mm``, ``bounds_deg``, ``bounds_kg``, ``bounds_kg_m2``): the one reader of
:mod:`mountopt.identify.settings` reads both, so the two sections cannot drift apart. Two more
kinds are a study's own (:mod:`.factors`): a mount axis's curve scale
(``mounts[NAME].curve_scale``) and a load-case parameter (``load_cases[NAME].acceleration``,
``load_cases[NAME].drive_torque``).
"""

from __future__ import annotations

from dataclasses import dataclass

from ..io.validate import MISSING, FileReader

__all__ = ["DESIGNS", "StudySpec", "read_study", "MAX_VARIANTS"]

DESIGNS = ("full-factorial", "latin-hypercube", "sobol")
"""The designs of experiments ``[study] design`` accepts."""

MAX_VARIANTS = 1_000_000
"""Most variants one study may hold (``count``, or the product of the factorial levels)."""

_KEYS = ("design", "count", "levels", "seed", "factors", "notes")


@dataclass(frozen=True)
class StudySpec:
    """A validated ``[study]`` section.

    Attributes
    ----------
    design : {"full-factorial", "latin-hypercube", "sobol"}
    factors : tuple of Parameter or LoadFactor
        One per scalar factor (:class:`mountopt.identify.settings.Parameter`: its fields,
        component, ``lower`` and ``upper`` [SI], unit and scale for the table; a curve scale is
        one on the mount's stiffness; :class:`.factors.LoadFactor` for a load-case parameter).
    count : int
        Variants of a Latin hypercube or a Sobol design.
    levels : tuple of int
        Levels of each factor of a full factorial (equally spaced over the bounds, both ends
        included).
    seed : int
        Seed of the sampler (Latin hypercube, scrambled Sobol).
    """

    design: str
    factors: tuple
    count: int = 0
    levels: tuple = ()
    seed: int = 0

    @property
    def variants(self) -> int:
        """Number of variants of the design."""
        if self.design == "full-factorial":
            n = 1
            for level in self.levels:
                n *= level
            return n
        return self.count

    @property
    def rates_only(self) -> bool:
        """True when every factor is a mount rate (the batched path of :mod:`.run`)."""
        return all(p.fields and all(f.startswith("mounts[") and f.endswith("].stiffness")
                                    for f in p.fields) for p in self.factors)


def read_study(problem) -> StudySpec:
    """The validated ``[study]`` section of a loaded problem.

    Raises
    ------
    ProblemFileError
        Naming the file, the key, the value and what is allowed.
    """
    from ..identify.settings import _read_parameter
    from ..loads.settings import read_load_settings
    from .factors import is_curve_scale, is_load_factor, read_curve_scale, read_load_factor

    reader: FileReader = problem.reader()
    if "study" not in problem.sections:
        raise reader.error("study", MISSING, "a [study] section is required by mountopt study "
                                             "(the design and its factors, see docs/studies.md)")
    section = problem.sections["study"]
    reader.table(section, "study", _KEYS, required=("design", "factors"))
    vehicle = problem.vehicle
    design = reader.choice(section["design"], "study.design", DESIGNS)
    product_sign = -1.0 if vehicle.conventions.product_of_inertia == "integral" else 1.0
    factors = []
    settings = None
    for i, entry in enumerate(reader.table_list(section["factors"], "study.factors",
                                                minimum=1)):
        key = f"study.factors[{i}]"
        if is_load_factor(entry):
            settings = settings or read_load_settings(problem)
            factors += read_load_factor(reader, entry, key, settings,
                                        "load_cases" in problem.sections)
        elif is_curve_scale(entry):
            factors += read_curve_scale(reader, entry, key, vehicle)
        else:
            factors += _read_parameter(reader, entry, key, vehicle, product_sign)
    seen = {}
    for p in factors:
        slots = [(f, p.index) for f in p.fields] or [(f"load_cases[{p.case}].{p.quantity}",
                                                      p.index)]
        for field, index in slots:
            if (field, index) in seen:
                raise reader.error("study.factors", p.name, f"this component of '{field}' "
                                   f"is already varied by factor '{seen[field, index]}'; "
                                   "each component may vary once")
            seen[field, index] = p.name
    seed = reader.integer(section.get("seed", 0), "study.seed", minimum=0)
    if design == "full-factorial":
        if "count" in section:
            raise reader.error("study.count", section["count"], "a full-factorial design has "
                               "no count: give levels (per factor, or one for all)")
        levels = section.get("levels", MISSING)
        if levels is MISSING:
            raise reader.error("study.levels", MISSING, "a full-factorial design needs levels: "
                               "an integer ≥ 2, or one per factor")
        if isinstance(levels, list):
            if len(levels) != len(factors):
                raise reader.error("study.levels", levels, f"expected one level count per "
                                   f"scalar factor ({len(factors)}), or one integer for all")
            levels = tuple(reader.integer(v, f"study.levels[{i}]", minimum=2, maximum=10_000)
                           for i, v in enumerate(levels))
        else:
            levels = (reader.integer(levels, "study.levels", minimum=2, maximum=10_000),) \
                * len(factors)
        spec = StudySpec(design, tuple(factors), levels=levels, seed=seed)
        if spec.variants > MAX_VARIANTS:
            raise reader.error("study.levels", list(levels), f"the factorial has "
                               f"{spec.variants} variants; at most {MAX_VARIANTS} are allowed")
        return spec
    if "levels" in section:
        raise reader.error("study.levels", section["levels"], f"a {design} design has no "
                           "levels: give count")
    if "count" not in section:
        raise reader.error("study.count", MISSING, f"a {design} design needs count (the number "
                           "of variants)")
    count = reader.integer(section["count"], "study.count", minimum=1, maximum=MAX_VARIANTS)
    return StudySpec(design, tuple(factors), count=count, seed=seed)
