"""The ``[analysis]`` and ``[excitation]`` sections of a problem file, validated.

Keys, units and defaults are documented in ``docs/coupling.md``. Values given on the command
line (``mountopt analyze --coupling --fmin …``) override the file; an invalid one is reported
with the flag's name, a file value with its key path.

.. code-block:: toml

    [analysis]
    fmin_hz = 1.0            # > 0
    fmax_hz = 50.0           # > fmin_hz
    points = 500             # ≥ 2
    spacing = "linear"       # or "log"
    tolerance = 0.01         # relative, coupling order (0 < tolerance < 1)
    max_order = 30           # largest coupling order tried
    norm = "frobenius"       # or "2": the norm of D for bands, onset and tail bound
    vector_norm = "kinetic"  # or "euclidean": error measure of a body's response

    [excitation.idle_torque]
    torque_N_m = 60.0        # amplitude
    cylinders = 4            # with rpm: firing frequency = cylinders/2 · rpm/60 (4-stroke)
    rpm = 750
    strokes = 4              # or 2
    axis = [0.0, 1.0, 0.0]   # default: conventions.torque_axis

    [[excitation.point_loads]]
    body = "powerplant"      # or "chassis"
    point_mm = [0.0, 0.0, 0.0]
    force_N = [0.0, 0.0, 100.0]
    moment_N_m = [0.0, 0.0, 0.0]
    phase_deg = 0.0

    [[excitation.ground_displacements]]
    suspension = "front left"
    displacement_mm = [0.0, 0.0, 1.0]
    phase_deg = 0.0
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..io.validate import MISSING, FileReader
from ..units import DEG, MM
from .coupling_matrix import NORMS
from .excitation import BODIES, Excitation, ground_displacement, idle_torque, point_load
from .order import VECTOR_NORMS

__all__ = [
    "CouplingSettings",
    "DEFAULTS",
    "FLAGS",
    "SPACINGS",
    "read_settings",
    "read_excitation",
    "default_excitation",
]

SPACINGS = ("linear", "log")

DEFAULTS = {
    "fmin_hz": 1.0,
    "fmax_hz": 50.0,
    "points": 500,
    "spacing": "linear",
    "tolerance": 0.01,
    "max_order": 30,
    "norm": "frobenius",
    "vector_norm": "kinetic",
}
"""Defaults of the ``[analysis]`` keys."""

FLAGS = {
    "fmin_hz": "--fmin",
    "fmax_hz": "--fmax",
    "points": "--points",
    "tolerance": "--tolerance",
    "rpm": "--rpm",
    "cylinders": "--cylinders",
    "torque_N_m": "--torque",
}
"""Command-line flag of each key that can be overridden."""

COMMAND_LINE = "command line"

_IDLE_KEYS = ("torque_N_m", "cylinders", "rpm", "strokes", "axis")


@dataclass(frozen=True)
class CouplingSettings:
    """Validated ``[analysis]`` settings of the coupling sweep (see :data:`DEFAULTS`).

    Attributes
    ----------
    fmin_hz, fmax_hz : float [Hz]
    points : int
    spacing : {"linear", "log", "custom"}
        ``"custom"`` for a grid given directly to :func:`~mountopt.coupling.coupling_sweep`.
    tolerance : float [-]
    max_order : int
    norm : {"frobenius", "2"}
    vector_norm : {"kinetic", "euclidean"}
    """

    fmin_hz: float = DEFAULTS["fmin_hz"]
    fmax_hz: float = DEFAULTS["fmax_hz"]
    points: int = DEFAULTS["points"]
    spacing: str = DEFAULTS["spacing"]
    tolerance: float = DEFAULTS["tolerance"]
    max_order: int = DEFAULTS["max_order"]
    norm: str = DEFAULTS["norm"]
    vector_norm: str = DEFAULTS["vector_norm"]

    def frequencies_hz(self) -> np.ndarray:
        """The frequency grid [Hz]."""
        if self.spacing == "log":
            return np.geomspace(self.fmin_hz, self.fmax_hz, self.points)
        return np.linspace(self.fmin_hz, self.fmax_hz, self.points)

    def to_dict(self) -> dict:
        """JSON-ready settings."""
        return dict(self.__dict__)


class _Sources:
    """Look up a key in the command-line overrides first, then in the file's table."""

    def __init__(self, file_reader: FileReader, table: dict, prefix: str, overrides: dict):
        self.file = file_reader
        self.cli = FileReader(COMMAND_LINE)
        self.table = table
        self.prefix = prefix
        self.overrides = {k: v for k, v in (overrides or {}).items() if v is not None}

    def has(self, key: str) -> bool:
        return key in self.overrides or key in self.table

    def get(self, key: str, default=MISSING):
        """(value, reader, label) of ``key``; ``default`` when absent from both."""
        if key in self.overrides:
            return self.overrides[key], self.cli, FLAGS.get(key, key)
        if key in self.table:
            return self.table[key], self.file, f"{self.prefix}.{key}"
        return default, self.file, f"{self.prefix}.{key}"


def read_settings(problem, overrides: dict | None = None) -> CouplingSettings:
    """Validate the ``[analysis]`` section, with command-line overrides.

    Parameters
    ----------
    problem : Problem
        A loaded problem file (its raw ``sections``).
    overrides : dict, optional
        Key → value from the command line (None values are ignored).

    Returns
    -------
    CouplingSettings

    Raises
    ------
    ProblemFileError
        Naming the file (or "command line"), the key (or flag), the value and what is allowed.
    """
    reader = problem.reader()
    table = problem.sections.get("analysis", {})
    reader.table(table, "analysis", DEFAULTS)
    src = _Sources(reader, table, "analysis", overrides)
    values = {}

    def number(key, **bounds):
        value, r, label = src.get(key, DEFAULTS[key])
        return r.number(value, label, **bounds)

    def integer(key, **bounds):
        value, r, label = src.get(key, DEFAULTS[key])
        return r.integer(value, label, **bounds)

    def choice(key, options):
        value, r, label = src.get(key, DEFAULTS[key])
        return r.choice(value, label, options)

    values["fmin_hz"] = number("fmin_hz", exclusive_minimum=0.0)
    values["fmax_hz"] = number("fmax_hz", exclusive_minimum=0.0)
    if values["fmax_hz"] <= values["fmin_hz"]:
        value, r, label = src.get("fmax_hz", values["fmax_hz"])
        raise r.error(label, value, f"expected a number > fmin_hz = {values['fmin_hz']:g} Hz")
    values["points"] = integer("points", minimum=2, maximum=1_000_000)
    values["spacing"] = choice("spacing", SPACINGS)
    values["tolerance"] = number("tolerance", exclusive_minimum=0.0)
    if values["tolerance"] >= 1.0:
        value, r, label = src.get("tolerance")
        raise r.error(label, value, "expected a relative tolerance < 1 (e.g. 0.01 for 1 %)")
    values["max_order"] = integer("max_order", minimum=1, maximum=500)
    values["norm"] = choice("norm", NORMS)
    values["vector_norm"] = choice("vector_norm", VECTOR_NORMS)
    return CouplingSettings(**values)


def default_excitation(vehicle) -> Excitation:
    """A unit torque (1 N·m) about the torque axis: used when no excitation is given.

    Responses scale linearly with the amplitude; the coupling order does not depend on it.
    """
    excitation = idle_torque(vehicle, 1.0)
    return Excitation(excitation.static, excitation.viscous,
                      "unit torque 1 N·m about the torque axis (no [excitation] given)",
                      None, excitation.parts)


def read_excitation(problem, overrides: dict | None = None) -> Excitation:
    """Validate the ``[excitation]`` section into an :class:`Excitation`, with overrides.

    Parameters
    ----------
    problem : Problem
    overrides : dict, optional
        ``torque_N_m``, ``rpm``, ``cylinders`` from the command line (they complete or replace
        ``[excitation.idle_torque]``).

    Returns
    -------
    Excitation
        :func:`default_excitation` when neither the file nor the overrides give a source.

    Raises
    ------
    ProblemFileError
    """
    reader = problem.reader()
    vehicle = problem.vehicle
    table = problem.sections.get("excitation", {})
    reader.table(table, "excitation", ("idle_torque", "point_loads", "ground_displacements"))
    overrides = {k: v for k, v in (overrides or {}).items() if v is not None}
    sources = []
    if "idle_torque" in table or overrides:
        idle = reader.table(table.get("idle_torque", {}), "excitation.idle_torque", _IDLE_KEYS)
        sources.append(_read_idle(reader, vehicle, idle, overrides))
    if "point_loads" in table:
        for i, entry in enumerate(reader.table_list(table["point_loads"],
                                                    "excitation.point_loads", minimum=1)):
            sources.append(_read_point_load(reader, vehicle, entry,
                                            f"excitation.point_loads[{i}]"))
    if "ground_displacements" in table:
        entries = reader.table_list(table["ground_displacements"],
                                    "excitation.ground_displacements", minimum=1)
        sources.append(_read_ground(reader, vehicle, entries))
    if "excitation" in problem.sections and not sources:
        raise reader.error("excitation", table, "give at least one source: idle_torque, "
                                                "point_loads or ground_displacements")
    if not sources:
        return default_excitation(vehicle)
    total = sources[0]
    for s in sources[1:]:
        total = total + s
    return total


def _read_idle(reader, vehicle, table, overrides) -> Excitation:
    src = _Sources(reader, table, "excitation.idle_torque", overrides)
    value, r, label = src.get("torque_N_m")
    if value is MISSING:
        raise r.error(label, MISSING, "this key is required for an idle torque "
                                      "(or give --torque on the command line)")
    torque = r.number(value, label, exclusive_minimum=0.0)
    value, r, label = src.get("strokes", 4)
    strokes = r.integer(value, label)
    if strokes not in (2, 4):
        raise r.error(label, value, "expected 4 (four-stroke) or 2 (two-stroke)")
    cylinders = rpm = None
    if src.has("cylinders") or src.has("rpm"):
        for key, other in (("cylinders", "rpm"), ("rpm", "cylinders")):
            if not src.has(key):
                _, r, label = src.get(key)
                given = FLAGS[other] if other in src.overrides else f"{other}"
                raise r.error(label, MISSING, f"this key is required with {given}: the firing "
                                              "frequency is cylinders/2 · rpm/60 (4-stroke)")
        value, r, label = src.get("cylinders")
        cylinders = r.integer(value, label, minimum=1, maximum=24)
        value, r, label = src.get("rpm")
        rpm = r.number(value, label, exclusive_minimum=0.0)
    axis = None
    if "axis" in table:
        from ..io.problem_file import read_direction

        axis = read_direction(reader, table["axis"], "excitation.idle_torque.axis")
    return idle_torque(vehicle, torque, cylinders, rpm, strokes, axis)


def _read_point_load(reader, vehicle, entry, key) -> Excitation:
    reader.table(entry, key, ("body", "point_mm", "force_N", "moment_N_m", "phase_deg"),
                 required=("body", "point_mm"))
    body = reader.choice(entry["body"], f"{key}.body", BODIES)
    if body == "chassis" and vehicle.chassis is None:
        raise reader.error(f"{key}.body", body, "a load on the chassis needs a [chassis]")
    point = reader.vector(entry["point_mm"], f"{key}.point_mm") * MM
    force = reader.vector(entry.get("force_N", [0.0, 0.0, 0.0]), f"{key}.force_N")
    moment = reader.vector(entry.get("moment_N_m", [0.0, 0.0, 0.0]), f"{key}.moment_N_m")
    if not np.any(force) and not np.any(moment):
        raise reader.error(f"{key}.force_N", entry.get("force_N", MISSING),
                           "give a non-zero force_N or moment_N_m")
    phase = reader.number(entry.get("phase_deg", 0.0), f"{key}.phase_deg") * DEG
    return point_load(vehicle, body, point, force, moment, phase)


def _read_ground(reader, vehicle, entries) -> Excitation:
    if vehicle.chassis is None:
        raise reader.error("excitation.ground_displacements", entries,
                           "a ground displacement needs a [chassis] with suspensions")
    names = [s.name for s in vehicle.chassis.suspensions]
    displacements = {}
    for i, entry in enumerate(entries):
        key = f"excitation.ground_displacements[{i}]"
        reader.table(entry, key, ("suspension", "displacement_mm", "phase_deg"),
                     required=("suspension", "displacement_mm"))
        name = reader.choice(entry["suspension"], f"{key}.suspension", names)
        if name in displacements:
            raise reader.error(f"{key}.suspension", name, "each suspension at most once")
        d = reader.vector(entry["displacement_mm"], f"{key}.displacement_mm") * MM
        phase = reader.number(entry.get("phase_deg", 0.0), f"{key}.phase_deg") * DEG
        displacements[name] = d * np.exp(1j * phase)
    return ground_displacement(vehicle, displacements)
