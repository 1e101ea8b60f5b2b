"""The ``[loads]`` and ``[[load_cases]]`` sections of a problem file (``docs/loads.md``)."""

from __future__ import annotations

from dataclasses import dataclass


from ..errors import ProblemFileError
from ..units import MM
from .cases import PRESETS, Drivetrain, LoadCase, PointLoad, preset_case

__all__ = ["LoadSettings", "read_load_settings", "default_settings", "select_cases"]

_LOADS_KEYS = ("modes_at", "drivetrain")
_DRIVETRAIN_KEYS = ("engine_torque_N_m", "first_gear_ratio", "reverse_gear_ratio",
                    "final_drive_ratio", "efficiency")
_CASE_KEYS = ("name", "preset", "description", "acceleration_g", "gravity", "drive_torque_N_m",
              "engine_torque_N_m", "gear_ratio", "final_drive_ratio", "efficiency",
              "point_loads")
_ENGINE_KEYS = ("engine_torque_N_m", "gear_ratio", "final_drive_ratio")
_POINT_KEYS = ("position_mm", "force_N", "moment_N_m")


@dataclass(frozen=True)
class LoadSettings:
    """The load cases of a problem and where the modes are taken.

    Attributes
    ----------
    cases : tuple of LoadCase
        In file order; without ``[[load_cases]]``, every preset the file has data for.
    modes_at : str
        Name of the case whose equilibrium gives the dynamic rates of the modal analysis.
    drivetrain : Drivetrain or None
    """

    cases: tuple
    modes_at: str = "curb"
    drivetrain: Drivetrain | None = None

    def case(self, name: str) -> LoadCase:
        """The case called ``name``."""
        for case in self.cases:
            if case.name == name:
                return case
        raise KeyError(name)

    def case_or_error(self, name: str, source: str = "command line",
                      key: str = "--modes-at") -> LoadCase:
        """The case called ``name``, or a one-line error listing the names."""
        if name not in self.names:
            raise ProblemFileError(source, key, name, f"expected a load case name: {self.names}")
        return self.case(name)

    @property
    def names(self) -> list:
        """The case names, in order."""
        return [c.name for c in self.cases]


def _drivetrain(reader, value) -> Drivetrain:
    key = "loads.drivetrain"
    reader.table(value, key, _DRIVETRAIN_KEYS, required=_DRIVETRAIN_KEYS[:4])

    def ratio(name):
        return reader.number(value[name], f"{key}.{name}", exclusive_minimum=0.0)

    efficiency = reader.number(value.get("efficiency", 1.0), f"{key}.efficiency",
                               exclusive_minimum=0.0, maximum=1.0)
    return Drivetrain(engine_torque=ratio("engine_torque_N_m"),
                      first_gear_ratio=ratio("first_gear_ratio"),
                      reverse_gear_ratio=ratio("reverse_gear_ratio"),
                      final_drive_ratio=ratio("final_drive_ratio"), efficiency=efficiency)


def _point_load(reader, value, key) -> PointLoad:
    reader.table(value, key, _POINT_KEYS, required=("position_mm",))
    if "force_N" not in value and "moment_N_m" not in value:
        raise reader.error(f"{key}.force_N", None, "a point load needs force_N or moment_N_m")
    return PointLoad(
        point=reader.vector(value["position_mm"], f"{key}.position_mm") * MM,
        force=reader.vector(value.get("force_N", [0.0, 0.0, 0.0]), f"{key}.force_N"),
        moment=reader.vector(value.get("moment_N_m", [0.0, 0.0, 0.0]), f"{key}.moment_N_m"))


def _case(reader, entry, key, drivetrain) -> LoadCase:
    reader.table(entry, key, _CASE_KEYS)
    if "preset" in entry:
        extra = [k for k in entry if k not in ("preset", "name", "description")]
        if extra:
            raise reader.error(f"{key}.{extra[0]}", entry[extra[0]],
                               "a preset case takes only name and description besides preset; "
                               "write a case of your own to change its loads")
        name = reader.string(entry["preset"], f"{key}.preset")
        case = preset_case(name, drivetrain, reader.file, f"{key}.preset")
        return LoadCase(name=reader.string(entry.get("name", case.name), f"{key}.name"),
                        acceleration_g=case.acceleration_g, gravity=case.gravity,
                        drive_torque=case.drive_torque,
                        description=reader.string(entry.get("description", case.description),
                                                  f"{key}.description"))
    if "name" not in entry:
        raise reader.error(f"{key}.name", None, "a load case needs a name (or a preset)")
    name = reader.string(entry["name"], f"{key}.name")
    torque = 0.0
    engine = [k for k in _ENGINE_KEYS + ("efficiency",) if k in entry]
    if "drive_torque_N_m" in entry and engine:
        raise reader.error(f"{key}.{engine[0]}", entry[engine[0]],
                           "give drive_torque_N_m or the engine torque and ratios, not both")
    if "drive_torque_N_m" in entry:
        torque = reader.number(entry["drive_torque_N_m"], f"{key}.drive_torque_N_m")
    elif engine:
        missing = [k for k in _ENGINE_KEYS if k not in entry]
        if missing:
            raise reader.error(f"{key}.{missing[0]}", None,
                               "a drive torque from the engine needs engine_torque_N_m, "
                               "gear_ratio (negative in reverse) and final_drive_ratio")
        torque = (reader.number(entry["engine_torque_N_m"], f"{key}.engine_torque_N_m")
                  * reader.number(entry["gear_ratio"], f"{key}.gear_ratio")
                  * reader.number(entry["final_drive_ratio"], f"{key}.final_drive_ratio",
                                  exclusive_minimum=0.0)
                  * reader.number(entry.get("efficiency", 1.0), f"{key}.efficiency",
                                  exclusive_minimum=0.0, maximum=1.0))
    points = tuple(_point_load(reader, p, f"{key}.point_loads[{i}]") for i, p in
                   enumerate(reader.table_list(entry.get("point_loads", []),
                                               f"{key}.point_loads")))
    return LoadCase(
        name=name,
        acceleration_g=reader.vector(entry.get("acceleration_g", [0.0, 0.0, 0.0]),
                                     f"{key}.acceleration_g"),
        gravity=reader.boolean(entry.get("gravity", True), f"{key}.gravity"),
        drive_torque=torque, point_loads=points,
        description=reader.string(entry.get("description", ""), f"{key}.description"))


def read_load_settings(problem) -> LoadSettings:
    """Read ``[loads]`` and ``[[load_cases]]`` of a problem (defaults when absent).

    Parameters
    ----------
    problem : Problem

    Returns
    -------
    LoadSettings

    Raises
    ------
    ProblemFileError
        On any invalid entry, naming the key.
    """
    reader = problem.reader()
    loads = problem.sections.get("loads", {})
    reader.table(loads, "loads", _LOADS_KEYS)
    drivetrain = _drivetrain(reader, loads["drivetrain"]) if "drivetrain" in loads else None
    if "load_cases" in problem.sections:
        entries = reader.table_list(problem.sections["load_cases"], "load_cases", minimum=1)
        cases = tuple(_case(reader, e, f"load_cases[{i}]", drivetrain)
                      for i, e in enumerate(entries))
    else:
        cases = tuple(preset_case(name, drivetrain) for name, (_, gear, _) in PRESETS.items()
                      if gear is None or drivetrain is not None)
    names = [c.name for c in cases]
    for i, name in enumerate(names):
        if names.index(name) != i:
            raise reader.error(f"load_cases[{i}].name", name, "load case names must be unique")
    modes_at = reader.string(loads.get("modes_at", "curb"), "loads.modes_at")
    if modes_at not in names:
        if modes_at == "curb":
            cases = (preset_case("curb"),) + cases
        else:
            raise reader.error("loads.modes_at", modes_at,
                               f"expected the name of a load case: {names}")
    return LoadSettings(cases=cases, modes_at=modes_at, drivetrain=drivetrain)


def default_settings() -> LoadSettings:
    """The settings of a problem without ``[loads]`` or ``[[load_cases]]`` nor a drivetrain."""
    return LoadSettings(cases=tuple(preset_case(name) for name, (_, gear, _) in PRESETS.items()
                                    if gear is None))


def select_cases(settings: LoadSettings, names, source="command line") -> tuple:
    """The cases called ``names`` (every case when None), for ``--cases``."""
    if names is None:
        return settings.cases
    chosen = []
    for name in names:
        if name not in settings.names:
            raise ProblemFileError(source, "--cases", name,
                                   f"expected load case names of the file: {settings.names}")
        chosen.append(settings.case(name))
    return tuple(chosen)


