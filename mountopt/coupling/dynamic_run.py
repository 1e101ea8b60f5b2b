"""The analysis of a problem with frequency-dependent mounts, in one call.

:func:`analyze_dynamic` is the Python form of ``mountopt analyze FILE --dynamic``: the complex
modes of each system beside its modes at the reference frequency, and, from the
``[dynamic_analysis]`` section, the idle isolation and engine shake sweeps
(``docs/frequency-dependent.md``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.complex_modes import complex_modes
from ..analysis.dynamic_system import dynamic_vehicle
from ..units import MM
from .dynamic_settings import DynamicAnalysisSettings, read_dynamic_settings
from .isolation import EngineShake, IdleIsolation, engine_shake, idle_isolation
from .model import coupling_model

__all__ = ["DynamicAnalysis", "analyze_dynamic", "SCHEMA"]

SCHEMA = "mountopt.dynamic/1"


def _round(x, digits: int = 10):
    a = np.asarray(x, dtype=float)
    if a.ndim == 0:
        return float(f"{float(a):.{digits}g}")
    return [_round(v, digits) for v in a]


@dataclass(frozen=True)
class DynamicAnalysis:
    """Complex modes, idle isolation and engine shake of a vehicle with dynamic mounts.

    Attributes
    ----------
    vehicle_name : str
    terms : tuple of str
        The frequency-dependent mount axes (``"1 u"``), with their model names in ``models``.
    models : tuple of str
    complex_modes : dict
        System name → :class:`~mountopt.analysis.complex_modes.ComplexModes`.
    idle : IdleIsolation or None
    shake : EngineShake or None
    settings : DynamicAnalysisSettings
    """

    vehicle_name: str
    terms: tuple
    models: tuple
    complex_modes: dict
    idle: IdleIsolation | None
    shake: EngineShake | None
    settings: DynamicAnalysisSettings

    def to_dict(self) -> dict:
        """The JSON document ``dynamic.json`` (keys in docs/frequency-dependent.md)."""
        out = {"schema": SCHEMA, "vehicle": self.vehicle_name,
               "dynamic_axes": [{"axis": t, "model": m} for t, m in zip(self.terms,
                                                                         self.models)],
               "complex_modes": {name: modes.to_dict()
                                 for name, modes in self.complex_modes.items()}}
        if self.idle is not None:
            i = self.idle
            out["idle_isolation"] = dict(
                self.settings.idle.to_dict(),
                speeds_rpm=_round(i.speeds_rpm), mounts=list(i.mount_names),
                frequencies_hz=_round(i.frequencies_hz),
                mount_force_N=_round(i.mount_force_N),
                total_force_N=_round(i.total_force_N),
                chassis_vertical_acceleration_m_s2=_round(i.chassis_vertical_acceleration))
        if self.shake is not None:
            s = self.shake
            out["engine_shake"] = dict(
                self.settings.shake.to_dict(),
                frequencies_hz=_round(s.frequencies_hz), mounts=list(s.mount_names),
                peak_hz=s.peak_hz, relative_peak_hz=s.relative_peak_hz,
                powerplant_relative_z_mm=_round(np.abs(s.powerplant_relative_z) / MM),
                chassis_vertical_acceleration_m_s2=_round(s.chassis_vertical_acceleration),
                mount_force_N=_round(s.mount_force_N))
        return out


def analyze_dynamic(problem, method: str = "auto", sweeps: bool = True) -> DynamicAnalysis:
    """Complex modes of every system, idle isolation and engine shake of a problem.

    Parameters
    ----------
    problem : Problem
        A loaded problem file (constant mounts are a special case: their complex modes are the
        damped modes of the constant system).
    method : {"auto", "state space", "iteration"}
        Of the complex modes (:func:`~mountopt.analysis.complex_modes.complex_modes`).
    sweeps : bool
        Also run the idle isolation and engine shake of ``[dynamic_analysis]`` (else only the
        complex modes).

    Returns
    -------
    DynamicAnalysis

    Raises
    ------
    ProblemFileError
        A bad ``[dynamic_analysis]`` key (engine shake without a chassis among them).
    """
    vehicle = problem.vehicle
    # [dynamic_analysis] is read only when its sweeps are asked for, as [analysis] is read only
    # by the coupling sweep.
    settings = read_dynamic_settings(problem) if sweeps else DynamicAnalysisSettings(None, None)
    dynamic = dynamic_vehicle(vehicle)
    systems = ("grounded", "blocked_chassis", "coupled") if vehicle.has_chassis \
        else ("grounded",)
    modes: dict = {}
    for name in systems:
        modes[name] = complex_modes(dynamic.system(name), vehicle.conventions, method=method)
    idle = shake = None
    if settings.idle is not None or settings.shake is not None:
        model = coupling_model(problem)
        if settings.idle is not None:
            s = settings.idle
            idle = idle_isolation(model, s.speeds_rpm, s.cylinders, s.torque_N_m, s.harmonics,
                                  s.strokes)
        if settings.shake is not None:
            s = settings.shake
            shake = engine_shake(model, s.frequencies_hz, s.amplitude_m, s.suspensions)
    return DynamicAnalysis(vehicle.name, tuple(t.label for t in dynamic.terms),
                           tuple(t.model.describe() for t in dynamic.terms), modes, idle, shake,
                           settings)

