"""The ``[identify]`` section of a problem file: free parameters, bounds, targets, solver.

Everything here is read in the engineer's units and converted once to SI and to *scaled*
parameters (each normalised to its bounds, ``s ∈ [0, 1]``). The keys are documented in
``docs/identify.md``; every bad entry raises :class:`~mountopt.errors.ProblemFileError` through
:class:`~mountopt.io.validate.FileReader`, naming the file, the key, the value and what is
allowed.

A *parameter* is one scalar unknown. It sets one component of one or several vehicle fields
(:mod:`mountopt.model.fields`), each multiplied by a factor, so that one number can drive a
symmetric pair (the lateral position of a left and a right wheel: factors ``[1, -1]``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..io.validate import MISSING, FileReader
from ..model.bodies import Vehicle
from ..model.fields import field_value, parse_field
from ..units import DEG, MM, N_PER_MM

__all__ = ["Parameter", "Target", "IdentifySettings", "read_settings", "SYSTEMS", "HESSIANS",
           "COMPONENTS", "UNITS", "read_components"]

SYSTEMS = ("grounded", "blocked_chassis", "coupled")
"""Systems whose natural frequencies can be targets (see :mod:`mountopt.model.systems`)."""

HESSIANS = ("gauss-newton", "limited-memory")
"""Hessian of the NLP: Gauss-Newton ``JᵀJ`` from exact Jacobians, or IPOPT's L-BFGS."""

COMPONENTS = {
    ("mass", None): ("value",),
    ("cg", None): ("x", "y", "z"),
    ("inertia", None): ("xx", "yy", "zz", "xy", "xz", "yz"),
    ("position", "mounts"): ("x", "y", "z"),
    ("position", "suspensions"): ("x", "y", "z"),
    ("euler", "mounts"): ("phi", "theta", "psi"),
    ("stiffness", "mounts"): ("u", "v", "w"),
    ("stiffness", "suspensions"): ("x", "y", "z"),
}
"""Component names of each field attribute (key: attribute, owner of a named item)."""

UNITS = {
    "mass": ("kg", 1.0),
    "cg": ("mm", MM),
    "inertia": ("kg_m2", 1.0),
    "position": ("mm", MM),
    "euler": ("deg", DEG),
    "stiffness": ("N_per_mm", N_PER_MM),
}
"""Engineer's unit of each attribute: suffix of the ``bounds_*`` / ``start_*`` keys, SI factor."""

_TOP_KEYS = ("parameters", "targets", "starts", "seed", "tolerance_percent", "hessian",
             "max_iter", "tol", "notes", "frequency_accuracy_percent", "determined_percent")
_PARAMETER_KEYS = ("name", "field", "fields", "components", "factors")
_TARGET_KEYS = ("system", "frequencies_hz", "modes", "weights", "weight", "source")


@dataclass(frozen=True)
class Parameter:
    """One scalar unknown of the identification.

    Attributes
    ----------
    name : str
        Label in reports, e.g. ``"chassis.inertia.xx"``.
    fields : tuple of str
        The vehicle fields it sets.
    index : int
        Component index within each field.
    factors : tuple of float
        Field component = factor × value (SI) for each field.
    lower, upper : float [SI]
        Bounds.
    start : float or None [SI]
        Value of the vehicle at the first start (the file's own value), clipped into the bounds.
    unit : str
        Engineer's unit used in reports (``"kg"``, ``"mm"``, ...).
    scale : float
        SI per engineer's unit.
    """

    name: str
    fields: tuple
    index: int
    factors: tuple
    lower: float
    upper: float
    start: float
    unit: str
    scale: float

    def to_scaled(self, value):
        """SI value → scaled value in [0, 1] over the bounds."""
        return (value - self.lower) / (self.upper - self.lower)

    def from_scaled(self, scaled):
        """Scaled value → SI value (works on numbers and CasADi expressions)."""
        return self.lower + (self.upper - self.lower) * scaled


@dataclass(frozen=True)
class Target:
    """Measured (or published) natural frequencies of one system.

    Attributes
    ----------
    system : str
        One of :data:`SYSTEMS`.
    frequencies_hz : (n,) array [Hz]
    modes : (n,) int array
        0-based indices, in the ascending list of the system's modes, that the frequencies are
        matched to (sorted matching, see ``docs/identify.md``).
    weights : (n,) array [-]
        Weight of each relative residual.
    source : str
    """

    system: str
    frequencies_hz: np.ndarray
    modes: np.ndarray
    weights: np.ndarray
    source: str = ""


@dataclass(frozen=True)
class IdentifySettings:
    """A validated ``[identify]`` section.

    Attributes
    ----------
    parameters : tuple of Parameter
    targets : tuple of Target
    starts : int
        Number of IPOPT starts: the file's values first, then uniform random points of the
        scaled box drawn by ``numpy.random.default_rng(seed)``.
    seed : int
    tolerance_percent : float [%]
        An identification succeeds when every target's |relative error| is at most this.
    hessian : str
        One of :data:`HESSIANS`.
    max_iter : int
        IPOPT iteration limit per start.
    tol : float
        IPOPT convergence tolerance, on the residuals in units of the measurement accuracy
        (``docs/identify.md``).
    notes : str
    frequency_accuracy_percent : float [%]
        One standard deviation of the relative measurement error of every target frequency
        (independent errors). It scales the residuals of the NLP and sets each parameter's
        uncertainty (:mod:`mountopt.identify.identifiability`).
    determined_percent : float [%]
        A parameter is *determined* when its standard deviation is at most this share of its
        own value.
    """

    parameters: tuple
    targets: tuple
    starts: int = 4
    seed: int = 0
    tolerance_percent: float = 1.0
    hessian: str = "gauss-newton"
    max_iter: int = 200
    tol: float = 1e-8
    notes: str = ""
    frequency_accuracy_percent: float = 0.5
    determined_percent: float = 1.0

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds [SI]."""
        return np.array([p.lower for p in self.parameters])

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds [SI]."""
        return np.array([p.upper for p in self.parameters])

    @property
    def n_targets(self) -> int:
        """Number of target frequencies."""
        return int(sum(t.frequencies_hz.size for t in self.targets))


def read_settings(section, vehicle: Vehicle, reader: FileReader) -> IdentifySettings:
    """Validate an ``[identify]`` section against a vehicle.

    Parameters
    ----------
    section : mapping
        ``problem.sections["identify"]``.
    vehicle : Vehicle
        The model whose fields are freed; its values are the first start.
    reader : FileReader
        Names the file in errors.

    Returns
    -------
    IdentifySettings

    Raises
    ------
    ProblemFileError
    """
    reader.table(section, "identify", _TOP_KEYS, required=("parameters", "targets"))
    curved = [m.name for m in vehicle.mounts
              if m.characteristic is not None and not m.characteristic.is_linear]
    if curved:
        # docs/loads.md: with rate curves the modes are those at the curb equilibrium, which
        # model updating does not pose.
        raise reader.error("identify", f"rate curves on mounts {curved}",
                           "identification of a vehicle with mount rate curves is not "
                           "supported; give linear rates (stiffness_N_per_mm)")
    product_sign = -1.0 if vehicle.conventions.product_of_inertia == "integral" else 1.0
    parameters = []
    for i, entry in enumerate(reader.table_list(section["parameters"], "identify.parameters",
                                                minimum=1)):
        parameters += _read_parameter(reader, entry, f"identify.parameters[{i}]", vehicle,
                                      product_sign)
    _check_unique(reader, parameters)
    targets = tuple(
        _read_target(reader, entry, f"identify.targets[{i}]", vehicle)
        for i, entry in enumerate(reader.table_list(section["targets"], "identify.targets",
                                                    minimum=1))
    )
    kwargs = {}
    if "starts" in section:
        kwargs["starts"] = reader.integer(section["starts"], "identify.starts", minimum=1,
                                          maximum=1000)
    if "seed" in section:
        kwargs["seed"] = reader.integer(section["seed"], "identify.seed", minimum=0)
    if "tolerance_percent" in section:
        kwargs["tolerance_percent"] = reader.number(
            section["tolerance_percent"], "identify.tolerance_percent", exclusive_minimum=0.0)
    if "hessian" in section:
        kwargs["hessian"] = reader.choice(section["hessian"], "identify.hessian", HESSIANS)
    if "max_iter" in section:
        kwargs["max_iter"] = reader.integer(section["max_iter"], "identify.max_iter", minimum=1)
    if "tol" in section:
        kwargs["tol"] = reader.number(section["tol"], "identify.tol", exclusive_minimum=0.0)
    if "notes" in section:
        kwargs["notes"] = reader.string(section["notes"], "identify.notes")
    for key in ("frequency_accuracy_percent", "determined_percent"):
        if key in section:
            kwargs[key] = reader.number(section[key], f"identify.{key}",
                                        exclusive_minimum=0.0, maximum=100.0)
    return IdentifySettings(parameters=tuple(parameters), targets=targets, **kwargs)


def _check_unique(reader: FileReader, parameters: list) -> None:
    seen = {}
    for p in parameters:
        for field in p.fields:
            slot = (field, p.index)
            if slot in seen:
                raise reader.error("identify.parameters", p.name,
                                   f"component {p.index} of field '{field}' is already set by "
                                   f"parameter '{seen[slot]}'; each component may be freed once")
            seen[slot] = p.name


def _read_fields(reader, entry, key, vehicle) -> list:
    if ("field" in entry) == ("fields" in entry):
        raise reader.error(f"{key}.field", entry.get("field", MISSING),
                           "give exactly one of 'field' (one field) or 'fields' (several fields "
                           "tied to one value)")
    if "field" in entry:
        fields = [reader.string(entry["field"], f"{key}.field")]
        fkey = f"{key}.field"
    else:
        fields = reader.string_list(entry["fields"], f"{key}.fields")
        fkey = f"{key}.fields"
        if not fields:
            raise reader.error(fkey, fields, "expected at least one field name")
    parsed = []
    for name in fields:
        try:
            owner, item, attr = parse_field(name)
            field_value(vehicle, name)
        except ValueError as exc:
            raise reader.error(fkey, name, str(exc).rstrip(".")) from None
        parsed.append((owner, item, attr))
    kinds = {(attr, owner if item is not None else None) for owner, item, attr in parsed}
    if len(kinds) != 1:
        raise reader.error(fkey, fields, "tied fields must all be of one kind (e.g. all "
                                         "'suspensions[NAME].stiffness')")
    return fields, kinds.pop()


def read_components(reader, entry, key: str, names) -> list:
    """The ``components`` of a parameter entry (distinct names out of ``names``; all of them
    when the key is absent), for ``[identify]`` and ``[study]`` alike."""
    if "components" not in entry:
        return list(names)
    components = reader.string_list(entry["components"], f"{key}.components")
    for c in components:
        reader.choice(c, f"{key}.components", names)
    if not components or len(set(components)) != len(components):
        raise reader.error(f"{key}.components", components,
                           f"expected distinct names out of {list(names)}")
    return components


def _read_parameter(reader, entry, key, vehicle, product_sign) -> list:
    fields, kind = _read_fields(reader, entry, key, vehicle)
    attr = kind[0]
    suffix, scale = UNITS[attr]
    allowed = _PARAMETER_KEYS + (f"bounds_{suffix}",)
    reader.table(entry, key, allowed, required=(f"bounds_{suffix}",))
    names = COMPONENTS[kind]
    components = read_components(reader, entry, key, names)
    factors = [1.0] * len(fields)
    if "factors" in entry:
        factors = list(reader.vector(entry["factors"], f"{key}.factors", length=len(fields)))
        if any(f == 0.0 for f in factors):
            raise reader.error(f"{key}.factors", entry["factors"], "factors must be non-zero")
    bounds = _read_bounds(reader, entry[f"bounds_{suffix}"], f"{key}.bounds_{suffix}",
                          len(components))
    label = entry.get("name")
    if label is not None:
        label = reader.string(label, f"{key}.name")
    base = label or (fields[0] if len(fields) == 1 else f"{fields[0]}+{len(fields) - 1}")
    result = []
    for c, (lo, hi) in zip(components, bounds, strict=True):
        index = names.index(c)
        _check_physical_bounds(reader, f"{key}.bounds_{suffix}", entry[f"bounds_{suffix}"],
                               attr, index, lo, hi, factors)
        # Products of inertia: the file's convention ("integral" holds ∫xy dm) vs the field's
        # tensor sign (−∫xy dm); bounds are read in the file's convention.
        sign = product_sign if attr == "inertia" and index >= 3 else 1.0
        lo_si, hi_si = sorted((sign * lo * scale, sign * hi * scale))
        start = float(field_value(vehicle, fields[0])[index]) / factors[0]
        if len(names) == 1 or (label and len(components) == 1):
            name = base
        else:
            name = f"{base}.{c}"
        result.append(Parameter(
            name=name, fields=tuple(fields), index=index, factors=tuple(factors),
            lower=lo_si, upper=hi_si, start=float(np.clip(start, lo_si, hi_si)),
            unit="kg·m²" if suffix == "kg_m2" else suffix.replace("_per_", "/"),
            scale=scale * sign,
        ))
    return result


def _check_physical_bounds(reader, key, value, attr, index, lo, hi, factors) -> None:
    """Masses and principal inertias must stay > 0, stiffnesses ≥ 0, over the whole box."""
    lowest = min(f * b for f in factors for b in (lo, hi))
    if (attr == "mass" or (attr == "inertia" and index < 3)) and lowest <= 0.0:
        raise reader.error(key, value, "bounds must keep masses and principal moments of "
                                       "inertia > 0 (with the factors applied)")
    if attr == "stiffness" and lowest < 0.0:
        raise reader.error(key, value, "bounds must keep stiffnesses ≥ 0 (with the factors "
                                       "applied)")


def _read_bounds(reader, value, key, count) -> list:
    """``[lo, hi]`` for every component, or one ``[lo, hi]`` per component."""
    pairs = None
    if isinstance(value, list) and len(value) == 2 and not any(isinstance(v, list) for v in value):
        pairs = [reader.vector(value, key, length=2)] * count
    elif isinstance(value, list) and len(value) == count:
        pairs = [reader.vector(v, f"{key}[{i}]", length=2) for i, v in enumerate(value)]
    if pairs is None:
        raise reader.error(key, value, f"expected [lower, upper], or one [lower, upper] per "
                                       f"component ({count})")
    for i, (lo, hi) in enumerate(pairs):
        if not lo < hi:
            raise reader.error(key, value, f"expected lower < upper (entry {i})")
    return [(float(lo), float(hi)) for lo, hi in pairs]


def _read_target(reader, entry, key, vehicle) -> Target:
    reader.table(entry, key, _TARGET_KEYS, required=("system", "frequencies_hz"))
    system = reader.choice(entry["system"], f"{key}.system", SYSTEMS)
    size = 6 if system != "coupled" else 12
    if system != "grounded" and not vehicle.has_chassis:
        raise reader.error(f"{key}.system", system,
                           "this system needs a [chassis] (give a starting chassis to identify)")
    raw = entry["frequencies_hz"]
    if not isinstance(raw, list) or not 1 <= len(raw) <= size:
        raise reader.error(f"{key}.frequencies_hz", raw,
                           f"expected a list of 1 to {size} frequencies for system '{system}'")
    freqs = reader.vector(raw, f"{key}.frequencies_hz", length=len(raw))
    if np.any(freqs <= 0.0):
        raise reader.error(f"{key}.frequencies_hz", raw, "expected frequencies > 0 Hz")
    n = freqs.size
    modes = np.arange(n)
    if "modes" in entry:
        given = entry["modes"]
        if (not isinstance(given, list) or len(given) != n
                or not all(isinstance(m, int) and not isinstance(m, bool) for m in given)):
            raise reader.error(f"{key}.modes", given, f"expected {n} mode numbers (1-based)")
        if any(not 1 <= m <= size for m in given) or sorted(set(given)) != list(given):
            raise reader.error(f"{key}.modes", given,
                               f"expected strictly increasing mode numbers in 1..{size}")
        modes = np.array(given) - 1
    if np.any(np.diff(freqs) < 0.0):
        raise reader.error(f"{key}.frequencies_hz", raw,
                           "expected ascending frequencies (they are matched to the sorted "
                           "modes, see docs/identify.md)")
    if "weights" in entry and "weight" in entry:
        raise reader.error(f"{key}.weight", entry["weight"], "give 'weight' or 'weights', not both")
    weights = np.ones(n)
    if "weight" in entry:
        weights = weights * reader.number(entry["weight"], f"{key}.weight", exclusive_minimum=0.0)
    if "weights" in entry:
        weights = reader.vector(entry["weights"], f"{key}.weights", length=n, minimum=0.0)
        if not np.any(weights > 0.0):
            raise reader.error(f"{key}.weights", entry["weights"], "expected a positive weight")
    source = reader.string(entry.get("source", ""), f"{key}.source")
    return Target(system=system, frequencies_hz=freqs, modes=modes, weights=weights,
                  source=source)
