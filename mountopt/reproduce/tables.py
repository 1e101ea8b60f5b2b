"""Tables 3 and 4 of the paper beside mountopt's frequencies."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.run import analyze
from .paper_data import TABLE3_CHASSIS_HZ, TABLE3_POWERPLANT_HZ, TABLE4_COUPLED_HZ

__all__ = ["FrequencyComparison", "frequency_tables"]

_SOURCES = {
    "grounded": ("Table 3, powerplant", TABLE3_POWERPLANT_HZ),
    "blocked_chassis": ("Table 3, chassis", TABLE3_CHASSIS_HZ),
    "coupled": ("Table 4", TABLE4_COUPLED_HZ),
}


@dataclass(frozen=True)
class FrequencyComparison:
    """One row of Table 3 or 4: the paper's frequencies and mountopt's.

    Attributes
    ----------
    vehicle : str
        ``"3cyl"``, ``"4cyl"`` or ``"6cyl"``.
    system : str
        ``"grounded"``, ``"blocked_chassis"`` or ``"coupled"``.
    source : str
        The table it comes from.
    paper_hz, computed_hz : arrays [Hz]
    """

    vehicle: str
    system: str
    source: str
    paper_hz: np.ndarray
    computed_hz: np.ndarray

    @property
    def deviation_percent(self) -> np.ndarray:
        """``100 (computed / paper − 1)`` per mode [%]."""
        return 100.0 * (self.computed_hz / self.paper_hz - 1.0)

    @property
    def worst_percent(self) -> float:
        """Largest |deviation| [%]."""
        return float(np.max(np.abs(self.deviation_percent)))


def frequency_tables(problems: dict) -> list:
    """Every row of Tables 3–4 for the paper vehicles.

    Parameters
    ----------
    problems : dict
        ``{"3cyl": Problem, …}``; vehicles without a chassis give the grounded rows only.
    """
    rows = []
    for system, (source, table) in _SOURCES.items():
        for vehicle, problem in problems.items():
            result = analyze(problem).systems.get(system)
            if result is not None:
                rows.append(FrequencyComparison(vehicle, system, source,
                                                np.asarray(table[vehicle], dtype=float),
                                                result.frequencies_hz.copy()))
    return rows
