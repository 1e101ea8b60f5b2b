"""Problem files: TOML in the engineer's units, read into SI model objects.

The format is documented in ``docs/problem-format.md``. Reading converts every quantity once,
here; nothing below this layer sees millimetres or degrees.
"""

from __future__ import annotations

import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..conventions import (
    DEFAULT_CHASSIS_MODE_NAMES,
    DEFAULT_MODE_NAMES,
    DOF_KEYS,
    EULER_SEQUENCES,
    PRODUCT_OF_INERTIA_CONVENTIONS,
)
from ..errors import ModelError, ProblemFileError
from ..model.bodies import (
    Chassis,
    Conventions,
    Mount,
    RigidBody,
    Suspension,
    Vehicle,
    inertia_problem,
    rotation_problem,
)
from ..model.kinematics import euler_rotation
from ..units import DEG, MM, N_PER_MM, N_S_PER_MM
from .characteristics import CHARACTERISTIC_KEYS, read_characteristic
from .dynamic import DYNAMIC_KEYS, read_dynamic
from .validate import MISSING, FileReader

__all__ = ["Problem", "load_problem", "parse_problem", "EXTENSION_SECTIONS"]

CORE_SECTIONS = ("meta", "conventions", "powerplant", "mounts", "chassis")
EXTENSION_SECTIONS = ("analysis", "excitation", "identify", "optimize", "loads", "load_cases",
                      "report", "tolerances", "study", "dynamic_analysis")
"""Sections kept as raw tables here and validated by the layer that uses them."""

INERTIA_KEYS = ("xx", "yy", "zz", "xy", "xz", "yz")
_SAFE_NAME = re.compile(r"[A-Za-z0-9_\-][A-Za-z0-9_. \-]*")


@dataclass(frozen=True)
class Problem:
    """A problem file, read.

    Parameters
    ----------
    vehicle : Vehicle
        The mechanical model, in SI.
    sections : dict
        The raw extension sections (``analysis``, ``excitation``, ``identify``, ``optimize``),
        validated later by the layer that uses each. The convex stage is configured inside
        ``[optimize]`` (``stage = "stiffness"`` or ``"alternate"``).
    source : str
        Path of the file (``"<dict>"`` for in-memory data), used in error messages.
    """

    vehicle: Vehicle
    sections: dict = field(default_factory=dict)
    source: str = "<dict>"

    @property
    def name(self) -> str:
        """The problem's name (``meta.name``, else the file stem)."""
        return self.vehicle.name

    def reader(self) -> FileReader:
        """A :class:`FileReader` whose errors name this problem's file."""
        return FileReader(self.source)


def load_problem(path) -> Problem:
    """Read and validate a problem file.

    Parameters
    ----------
    path : str or Path
        A TOML problem file (``docs/problem-format.md``).

    Returns
    -------
    Problem

    Raises
    ------
    ProblemFileError
        If the file is missing, is not valid TOML, or holds an invalid value; the message names
        the file, the key, the value and what is allowed.
    """
    path = Path(path)
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise ProblemFileError(str(path), "<file>", str(path), f"cannot read it ({exc.strerror})") from None
    try:
        data = tomllib.loads(raw.decode("utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise ProblemFileError(str(path), "<file>", "invalid TOML", f"a valid TOML file ({exc})") from None
    return parse_problem(data, source=str(path), default_name=path.stem)


def parse_problem(data: dict, source: str = "<dict>", default_name: str = "problem") -> Problem:
    """Validate already-parsed problem data (see :func:`load_problem`)."""
    reader = FileReader(source)
    reader.table(data, "", CORE_SECTIONS + EXTENSION_SECTIONS, required=("powerplant", "mounts"))
    meta = _read_meta(reader, data.get("meta", {}))
    conventions = _read_conventions(reader, data.get("conventions", {}))
    powerplant = _read_body(reader, data["powerplant"], "powerplant", conventions, ())
    mounts = [
        _read_mount(reader, entry, f"mounts[{i}]", conventions, i)
        for i, entry in enumerate(reader.table_list(data["mounts"], "mounts", minimum=1))
    ]
    names = [m.name for m in mounts]
    for i, name in enumerate(names):
        if names.index(name) != i:
            raise reader.error(f"mounts[{i}].name", name, "mount names must be unique")
    chassis = None
    if "chassis" in data:
        chassis = _read_chassis(reader, data["chassis"], conventions)
    vehicle = Vehicle(
        name=meta.get("name", default_name),
        powerplant=powerplant,
        mounts=tuple(mounts),
        chassis=chassis,
        conventions=conventions,
        metadata=meta,
    )
    _check_support(reader, vehicle)
    sections = {name: data[name] for name in EXTENSION_SECTIONS if name in data}
    for name, value in sections.items():
        if name == "load_cases":  # an array of tables, read by mountopt.loads.settings
            reader.table_list(value, name)
            continue
        reader.table(value, name, value.keys() if isinstance(value, dict) else ())
    return Problem(vehicle=vehicle, sections=sections, source=source)


def _read_meta(reader: FileReader, value) -> dict:
    allowed = ("name", "description", "source", "notes", "provenance")
    reader.table(value, "meta", allowed)
    meta = {}
    for key in ("name", "description", "source", "notes"):
        if key in value:
            meta[key] = reader.string(value[key], f"meta.{key}")
    if "name" in meta and not _SAFE_NAME.fullmatch(meta["name"]):
        # The name becomes a folder and file name (results/<name>/<name>.toml).
        raise reader.error("meta.name", meta["name"],
                           "expected a plain name: letters, digits, '.', '_', '-' and spaces, "
                           "not starting with '.' (it names the results folder)")
    if "provenance" in value:
        meta["provenance"] = dict(reader.table(value["provenance"], "meta.provenance",
                                               value["provenance"].keys()
                                               if isinstance(value["provenance"], dict) else ()))
    return meta


def _read_conventions(reader: FileReader, value) -> Conventions:
    allowed = ("euler_sequence", "product_of_inertia", "torque_axis", "mode_names",
               "chassis_mode_names")
    reader.table(value, "conventions", allowed)
    kwargs = {}
    if "euler_sequence" in value:
        kwargs["euler_sequence"] = reader.choice(
            value["euler_sequence"], "conventions.euler_sequence", EULER_SEQUENCES
        )
    if "product_of_inertia" in value:
        kwargs["product_of_inertia"] = reader.choice(
            value["product_of_inertia"], "conventions.product_of_inertia",
            PRODUCT_OF_INERTIA_CONVENTIONS,
        )
    if "torque_axis" in value:
        kwargs["torque_axis"] = read_direction(reader, value["torque_axis"],
                                               "conventions.torque_axis")
    for key, defaults in (("mode_names", DEFAULT_MODE_NAMES),
                          ("chassis_mode_names", DEFAULT_CHASSIS_MODE_NAMES)):
        kwargs[key] = _read_mode_names(reader, value, key, defaults)
    return Conventions(**kwargs)


def _read_mode_names(reader: FileReader, value, key: str, defaults) -> dict:
    names = dict(defaults)
    if key in value:
        table = reader.table(value[key], f"conventions.{key}", DOF_KEYS)
        for dof, name in table.items():
            names[dof] = reader.string(name, f"conventions.{key}.{dof}")
        for dof, name in table.items():
            if list(names.values()).count(name) > 1:
                raise reader.error(f"conventions.{key}.{dof}", name,
                                   "mode names must differ (a label must name one dof); "
                                   f"names are {names}")
    return names


SMALLEST_MASS_KG = 1e-3
"""Smallest body mass accepted [kg] (a gram): with the largest stiffness and lever arm of
:mod:`.ranges`, ω² = k/m stays far inside the float range."""

SMALLEST_PRINCIPAL_INERTIA = 1e-6
"""Smallest principal moment of inertia accepted [kg·m²], for the same reason as
:data:`SMALLEST_MASS_KG` (rotational stiffness k·r² over I)."""


def read_direction(reader: FileReader, value, key: str) -> np.ndarray:
    """A non-zero direction vector, scaled to a largest component of 1 (so that normalising it
    later can neither overflow nor underflow)."""
    axis = reader.vector(value, key)
    largest = float(np.max(np.abs(axis)))
    if largest == 0.0:
        raise reader.error(key, value, "expected a non-zero direction vector")
    return axis / largest


def _read_inertia(reader: FileReader, value, key: str, conventions: Conventions) -> np.ndarray:
    reader.table(value, key, INERTIA_KEYS, required=("xx", "yy", "zz"))
    entries = {
        name: reader.number(value.get(name, 0.0), f"{key}.{name}") for name in INERTIA_KEYS
    }
    # "integral": Table 2 gives Ixy = ∫xy dm and the tensor holds −Ixy (equations.md, eq. 13).
    sign = -1.0 if conventions.product_of_inertia == "integral" else 1.0
    xy, xz, yz = (sign * entries[n] for n in ("xy", "xz", "yz"))
    tensor = np.array(
        [[entries["xx"], xy, xz], [xy, entries["yy"], yz], [xz, yz, entries["zz"]]]
    )
    problem = inertia_problem(tensor)
    if problem:
        raise reader.error(key, dict(value), problem)
    smallest = float(np.linalg.eigvalsh(tensor)[0])
    if smallest < SMALLEST_PRINCIPAL_INERTIA:
        raise reader.error(key, dict(value), f"expected principal moments ≥ "
                           f"{SMALLEST_PRINCIPAL_INERTIA:g} kg·m² (the smallest is {smallest:.3g})")
    return tensor


def _read_body(reader, value, key, conventions, extra_keys) -> RigidBody:
    reader.table(value, key, ("mass_kg", "cg_mm", "inertia_kg_m2") + tuple(extra_keys),
                 required=("mass_kg", "cg_mm", "inertia_kg_m2"))
    mass = reader.number(value["mass_kg"], f"{key}.mass_kg", minimum=SMALLEST_MASS_KG)
    cg = reader.vector(value["cg_mm"], f"{key}.cg_mm") * MM
    inertia = _read_inertia(reader, value["inertia_kg_m2"], f"{key}.inertia_kg_m2", conventions)
    return RigidBody(mass=mass, cg=cg, inertia=inertia)


def _read_damping(reader, value, key):
    """Viscous damping [N·s/m] and loss factor: at most one of the two may be given."""
    if "damping_N_s_per_mm" in value and "loss_factor" in value:
        raise reader.error(f"{key}.loss_factor", value["loss_factor"],
                           "give either damping_N_s_per_mm (viscous) or loss_factor "
                           "(hysteretic), not both")
    damping = np.zeros(3)
    loss = 0.0
    if "damping_N_s_per_mm" in value:
        damping = reader.vector(value["damping_N_s_per_mm"], f"{key}.damping_N_s_per_mm",
                                minimum=0.0) * N_S_PER_MM
    if "loss_factor" in value:
        loss = reader.number(value["loss_factor"], f"{key}.loss_factor", minimum=0.0, maximum=2.0)
    return damping, loss


def _read_mount(reader, value, key, conventions, index) -> Mount:
    allowed = ("name", "position_mm", "euler_deg", "euler_sequence", "direction_cosines",
               "stiffness_N_per_mm", "damping_N_s_per_mm", "loss_factor") + CHARACTERISTIC_KEYS \
        + DYNAMIC_KEYS
    reader.table(value, key, allowed, required=("position_mm",))
    name = reader.string(value.get("name", str(index + 1)), f"{key}.name")
    position = reader.vector(value["position_mm"], f"{key}.position_mm") * MM
    # stiffness_N_per_mm, or the rate curves (io/characteristics.py, docs/loads.md).
    characteristic, stiffness = read_characteristic(reader, value, key, name)
    damping, loss = _read_damping(reader, value, key)
    # reference_frequency_hz and [mounts.dynamic.u|v|w] (io/dynamic.py, docs/dynamic-mounts.md).
    dynamic, f_ref = read_dynamic(reader, value, key)
    if dynamic is not None and loss:
        raise reader.error(f"{key}.loss_factor", value["loss_factor"],
                           "a mount with a dynamic axis takes no mount-wide loss_factor; give "
                           "each constant axis its own [mounts.dynamic.<axis>] model = "
                           "\"constant\" with its loss_factor")
    extra = {"dynamic": dynamic, "reference_frequency_hz": f_ref}
    has_euler, has_dcm = "euler_deg" in value, "direction_cosines" in value
    if has_euler == has_dcm:
        raise reader.error(f"{key}.euler_deg", value.get("euler_deg", MISSING),
                           "give exactly one orientation: euler_deg = [Φ, Θ, Ψ] or "
                           "direction_cosines = [[u], [v], [w]]")
    if has_euler:
        sequence = conventions.euler_sequence
        if "euler_sequence" in value:
            sequence = reader.choice(value["euler_sequence"], f"{key}.euler_sequence",
                                     EULER_SEQUENCES)
        angles = reader.vector(value["euler_deg"], f"{key}.euler_deg") * DEG
        return Mount(name=name, position=position, rotation=euler_rotation(sequence, angles),
                     stiffness=stiffness, damping=damping, loss_factor=loss,
                     euler_angles=angles, euler_sequence=sequence, characteristic=characteristic,
                     **extra)
    if "euler_sequence" in value:
        raise reader.error(f"{key}.euler_sequence", value["euler_sequence"],
                           "euler_sequence only applies with euler_deg")
    rotation = reader.array(value["direction_cosines"], f"{key}.direction_cosines", (3, 3))
    problem = rotation_problem(rotation)
    if problem:
        raise reader.error(f"{key}.direction_cosines", value["direction_cosines"], problem)
    return Mount(name=name, position=position, rotation=rotation, stiffness=stiffness,
                 damping=damping, loss_factor=loss, characteristic=characteristic, **extra)


def _read_chassis(reader, value, conventions) -> Chassis:
    body = _read_body(reader, value, "chassis", conventions, ("suspensions",))
    suspensions = []
    for i, entry in enumerate(reader.table_list(value.get("suspensions", []),
                                                "chassis.suspensions")):
        key = f"chassis.suspensions[{i}]"
        reader.table(entry, key, ("name", "position_mm", "stiffness_N_per_mm",
                                  "damping_N_s_per_mm", "loss_factor"),
                     required=("position_mm", "stiffness_N_per_mm"))
        damping, loss = _read_damping(reader, entry, key)
        suspensions.append(Suspension(
            name=reader.string(entry.get("name", str(i + 1)), f"{key}.name"),
            position=reader.vector(entry["position_mm"], f"{key}.position_mm") * MM,
            stiffness=np.diag(reader.vector(entry["stiffness_N_per_mm"],
                                            f"{key}.stiffness_N_per_mm", minimum=0.0)) * N_PER_MM,
            damping=np.diag(damping),
            loss_factor=loss,
        ))
    names = [s.name for s in suspensions]
    for i, name in enumerate(names):
        if names.index(name) != i:
            raise reader.error(f"chassis.suspensions[{i}].name", name,
                               "suspension names must be unique")
    return Chassis(body=body, suspensions=tuple(suspensions))


def _check_support(reader: FileReader, vehicle: Vehicle) -> None:
    """Raise if the mounts leave a rigid-body motion of the powerplant unrestrained."""
    from ..model.systems import vehicle_matrices

    try:
        matrices = vehicle_matrices(vehicle)
    except ModelError as exc:  # pragma: no cover - bodies are validated above
        raise reader.error("mounts", None, str(exc)) from None
    free = _free_motion(matrices.K_e, matrices.M_e)
    if free is not None:
        raise reader.error(
            "mounts", [m.name for m in vehicle.mounts],
            f"the mounts cannot hold the powerplant: K(e) is singular (the motion "
            f"{free} is unrestrained); add a mount or stiffness in that direction",
        )


def _free_motion(K: np.ndarray, M: np.ndarray, rtol: float = 1e-9) -> str | None:
    """Name the dominant dof of a zero-stiffness mode of ``(K, M)``, or None if there is none."""
    from ..lapack import eigh

    from ..conventions import DOF_SYMBOLS

    values, vectors = eigh(K, M)
    scale = max(abs(values[-1]), 1e-300)
    if values[0] > rtol * scale:
        return None
    shape = vectors[:, 0]
    energy = shape * (M @ shape)
    return DOF_SYMBOLS[int(np.argmax(np.abs(energy)))]
