"""The public load-case API: ``mountopt.analyze_loads(problem)`` (``docs/loads.md``).

Every load case of a problem solved to its static equilibrium on the mounts' rate curves, the
engineer's table, and the modal analysis at the operating point (``[loads] modes_at``).
"""

from __future__ import annotations

from dataclasses import dataclass

from .analysis.run import Analysis, analyze_vehicle
from .io.problem_file import Problem
from .loads.equilibrium import Equilibrium, solve_cases
from .loads.operating import operating_vehicle
from .loads.settings import LoadSettings, default_settings, read_load_settings, select_cases
from .loads.tables import case_rows, loads_document, table_rows
from .model.bodies import Vehicle

__all__ = ["LoadsAnalysis", "analyze_loads"]


@dataclass(frozen=True)
class LoadsAnalysis:
    """The load cases of a problem, solved.

    Attributes
    ----------
    vehicle : Vehicle
        As read (mount stiffnesses at δ = 0).
    settings : LoadSettings
    equilibria : tuple of Equilibrium
        One per case, in order (the ``modes_at`` case included).
    modes_at : str
        The case whose equilibrium gave ``modal`` its rates.
    modal : Analysis or None
        Modes, energy and TRA at that operating point; None when that case failed.
    """

    vehicle: Vehicle
    settings: LoadSettings
    equilibria: tuple
    modes_at: str
    modal: Analysis | None

    @property
    def ok(self) -> bool:
        """Every case has an equilibrium within its curves."""
        return all(eq.ok for eq in self.equilibria)

    def equilibrium(self, name: str) -> Equilibrium:
        """The equilibrium of the case called ``name``."""
        for eq in self.equilibria:
            if eq.case.name == name:
                return eq
        raise KeyError(f"no load case named {name!r}; cases are "
                       f"{[eq.case.name for eq in self.equilibria]}")

    def table_rows(self) -> list[dict]:
        """The engineer's table: one row per case, mount and axis (mm, N, N/mm)."""
        return table_rows(self.equilibria)

    def case_rows(self) -> list[dict]:
        """One row per case: CG displacement and rotation, residual, iterations, status."""
        return case_rows(self.equilibria)

    def to_dict(self) -> dict:
        """The JSON document of ``mountopt loads`` (``docs/loads.md``)."""
        modal = None
        if self.modal is not None:
            modal = {name: [float(f) for f in result.frequencies_hz]
                     for name, result in self.modal.systems.items()}
            modal = {"frequencies_hz": modal,
                     "labels": {name: list(result.labels)
                                for name, result in self.modal.systems.items()},
                     "tra_residual": float(self.modal.tra.residual)}
        return loads_document(self.equilibria, self.vehicle.name, self.modes_at, modal)


def analyze_loads(problem: Problem | Vehicle, cases=None, modes_at: str | None = None
                  ) -> LoadsAnalysis:
    """Solve the load cases of a problem and analyse the modes at the operating point.

    Parameters
    ----------
    problem : Problem or Vehicle
        A problem file with ``[[load_cases]]`` (or none: the presets), or a vehicle (the
        presets that need no drivetrain).
    cases : sequence of str, optional
        Names of the cases to solve (default: all); the ``modes_at`` case is always solved.
    modes_at : str, optional
        Overrides ``[loads] modes_at``.

    Returns
    -------
    LoadsAnalysis
    """
    if isinstance(problem, Problem):
        vehicle, settings = problem.vehicle, read_load_settings(problem)
    else:
        vehicle, settings = problem, default_settings()
    name = modes_at or settings.modes_at
    modes_case = settings.case_or_error(name)
    chosen = list(select_cases(settings, cases))
    if not any(case is modes_case for case in chosen):
        chosen.insert(0, modes_case)
    equilibria = solve_cases(vehicle, chosen)
    at = next(eq for eq in equilibria if eq.case is modes_case)
    modal = analyze_vehicle(operating_vehicle(vehicle, at), name) if at.ok else None
    return LoadsAnalysis(vehicle=vehicle, settings=settings, equilibria=equilibria,
                         modes_at=name, modal=modal)
