"""The ``[dynamic_analysis]`` section: idle isolation and engine shake with K*(ω) mounts.

Keys, units, defaults and ranges are documented in ``docs/frequency-dependent.md``.

.. code-block:: toml

    [dynamic_analysis.idle_isolation]
    speed_min_rpm = 600.0          # idle speed range (> 0)
    speed_max_rpm = 1000.0         # > speed_min_rpm
    points = 81                    # ≥ 2 speeds
    cylinders = 4                  # firing order = cylinders · 2 / strokes per revolution
    strokes = 4                    # 4 or 2
    harmonics = [1, 2]             # multiples of the firing order analysed (≥ 1 each)
    torque_N_m = 60.0              # torque amplitude at each harmonic (one value or one per harmonic)

    [dynamic_analysis.engine_shake]
    fmin_hz = 5.0                  # band of the vertical wheel input
    fmax_hz = 20.0
    points = 301
    amplitude_mm = 1.0             # vertical ground displacement under each wheel, in phase
    suspensions = ["front left", "front right"]   # default: every suspension
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..io.validate import FileReader
from ..units import MM

__all__ = ["IdleSettings", "ShakeSettings", "DynamicAnalysisSettings", "read_dynamic_settings",
           "SECTION"]

SECTION = "dynamic_analysis"
_TOP = ("idle_isolation", "engine_shake")
_IDLE = ("speed_min_rpm", "speed_max_rpm", "points", "cylinders", "strokes", "harmonics",
         "torque_N_m")
_SHAKE = ("fmin_hz", "fmax_hz", "points", "amplitude_mm", "suspensions")


@dataclass(frozen=True)
class IdleSettings:
    """Idle isolation: firing-order harmonics of the idle torque over a speed range.

    Attributes
    ----------
    speeds_rpm : (n,) array [rev/min]
    cylinders, strokes : int
    harmonics : tuple of int
        Multiples of the firing order (1 = the firing order itself).
    torque_N_m : tuple of float [N·m]
        Torque amplitude at each harmonic.
    """

    speeds_rpm: np.ndarray
    cylinders: int
    strokes: int
    harmonics: tuple
    torque_N_m: tuple

    @property
    def firing_order(self) -> float:
        """Firing events per crankshaft revolution, ``cylinders · 2 / strokes``."""
        return self.cylinders * 2.0 / self.strokes

    def engine_orders(self) -> tuple:
        """Engine order of each harmonic [per revolution]: ``harmonic · firing order``."""
        return tuple(h * self.firing_order for h in self.harmonics)

    def to_dict(self) -> dict:
        return {"speed_min_rpm": float(self.speeds_rpm[0]),
                "speed_max_rpm": float(self.speeds_rpm[-1]), "points": int(self.speeds_rpm.size),
                "cylinders": self.cylinders, "strokes": self.strokes,
                "harmonics": list(self.harmonics), "engine_orders": list(self.engine_orders()),
                "torque_N_m": list(self.torque_N_m)}


@dataclass(frozen=True)
class ShakeSettings:
    """Engine shake: a vertical ground displacement under the wheels, in phase.

    Attributes
    ----------
    frequencies_hz : (n,) array [Hz]
    amplitude_m : float [m]
    suspensions : tuple of str
    """

    frequencies_hz: np.ndarray
    amplitude_m: float
    suspensions: tuple

    def to_dict(self) -> dict:
        return {"fmin_hz": float(self.frequencies_hz[0]),
                "fmax_hz": float(self.frequencies_hz[-1]),
                "points": int(self.frequencies_hz.size), "amplitude_mm": self.amplitude_m / MM,
                "suspensions": list(self.suspensions)}


@dataclass(frozen=True)
class DynamicAnalysisSettings:
    """The validated ``[dynamic_analysis]`` section (the sub-sections None when absent)."""

    idle: IdleSettings | None
    shake: ShakeSettings | None


def _section(problem) -> dict:
    return getattr(problem, "sections", {}).get(SECTION, {})


def _range(reader: FileReader, table, key, low_key, high_key, low_default, high_default):
    low = reader.number(table.get(low_key, low_default), f"{key}.{low_key}",
                        exclusive_minimum=0.0)
    high = reader.number(table.get(high_key, high_default), f"{key}.{high_key}",
                         exclusive_minimum=0.0)
    if high <= low:
        raise reader.error(f"{key}.{high_key}", table.get(high_key, high_default),
                           f"expected a number > {low_key} = {low:g}")
    return low, high


def _read_idle(reader: FileReader, table, key: str) -> IdleSettings:
    reader.table(table, key, _IDLE, required=("cylinders", "torque_N_m"))
    low, high = _range(reader, table, key, "speed_min_rpm", "speed_max_rpm", 600.0, 1000.0)
    points = reader.integer(table.get("points", 81), f"{key}.points", minimum=2, maximum=100_000)
    cylinders = reader.integer(table["cylinders"], f"{key}.cylinders", minimum=1, maximum=24)
    strokes = reader.integer(table.get("strokes", 4), f"{key}.strokes")
    if strokes not in (2, 4):
        raise reader.error(f"{key}.strokes", strokes, "expected 4 (four-stroke) or 2 (two-stroke)")
    raw = table.get("harmonics", [1])
    if not isinstance(raw, list) or not raw:
        raise reader.error(f"{key}.harmonics", raw, "expected a non-empty list of integers ≥ 1")
    harmonics = tuple(reader.integer(h, f"{key}.harmonics[{i}]", minimum=1, maximum=20)
                      for i, h in enumerate(raw))
    if len(set(harmonics)) != len(harmonics):
        raise reader.error(f"{key}.harmonics", raw, "expected distinct harmonics")
    torque = table["torque_N_m"]
    if isinstance(torque, list):
        if len(torque) != len(harmonics):
            raise reader.error(f"{key}.torque_N_m", torque,
                               f"expected one number or {len(harmonics)} (one per harmonic)")
        torques = tuple(reader.number(t, f"{key}.torque_N_m[{i}]", exclusive_minimum=0.0)
                        for i, t in enumerate(torque))
    else:
        torques = (reader.number(torque, f"{key}.torque_N_m", exclusive_minimum=0.0),) \
            * len(harmonics)
    return IdleSettings(np.linspace(low, high, points), cylinders, strokes, harmonics, torques)


def _read_shake(reader: FileReader, table, key: str, vehicle) -> ShakeSettings:
    reader.table(table, key, _SHAKE)
    if vehicle.chassis is None or not vehicle.chassis.suspensions:
        raise reader.error(key, table, "engine shake needs a [chassis] with suspensions")
    low, high = _range(reader, table, key, "fmin_hz", "fmax_hz", 5.0, 20.0)
    points = reader.integer(table.get("points", 301), f"{key}.points", minimum=2,
                            maximum=1_000_000)
    amplitude = reader.number(table.get("amplitude_mm", 1.0), f"{key}.amplitude_mm",
                              exclusive_minimum=0.0)
    names = [s.name for s in vehicle.chassis.suspensions]
    chosen = names
    if "suspensions" in table:
        chosen = reader.string_list(table["suspensions"], f"{key}.suspensions")
        if not chosen:
            raise reader.error(f"{key}.suspensions", chosen, f"expected some of {names}")
        for i, name in enumerate(chosen):
            reader.choice(name, f"{key}.suspensions[{i}]", names)
        if len(set(chosen)) != len(chosen):
            raise reader.error(f"{key}.suspensions", chosen, "expected each suspension once")
    return ShakeSettings(np.linspace(low, high, points), amplitude * MM, tuple(chosen))


def read_dynamic_settings(problem) -> DynamicAnalysisSettings:
    """Validate ``[dynamic_analysis]`` (docs/frequency-dependent.md).

    Raises
    ------
    ProblemFileError
        Naming the file, the key, the value received and what is allowed.
    """
    reader = problem.reader()
    table = reader.table(_section(problem), SECTION, _TOP)
    idle = shake = None
    if "idle_isolation" in table:
        if problem.vehicle.chassis is None:
            raise reader.error(f"{SECTION}.idle_isolation", table["idle_isolation"],
                               "idle isolation (forces on the chassis, its acceleration) needs "
                               "a [chassis] with suspensions")
        idle = _read_idle(reader, table["idle_isolation"], f"{SECTION}.idle_isolation")
    if "engine_shake" in table:
        shake = _read_shake(reader, table["engine_shake"], f"{SECTION}.engine_shake",
                            problem.vehicle)
    return DynamicAnalysisSettings(idle, shake)
