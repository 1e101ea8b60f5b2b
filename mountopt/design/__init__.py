"""Design problems: the design space, constraints and objectives shared by every stage."""

from .kinds.tra_misalignment import TRAMisalignmentLimit
from .parse import design_problem
from .space import DesignSpace, DesignSpaceBuilder, Variable
from .spec import (
    GRAVITY,
    OBJECTIVE_KINDS,
    ChassisCouplingLimit,
    DesignProblem,
    EnergyDecoupling,
    FrequencyBand,
    IdleExcitation,
    ModeSelector,
    ModeSeparation,
    MountDeflectionLimit,
    Objective,
    SolverSettings,
    StaticDeflectionLimit,
    TRAFrequencyBand,
    TRAResidualLimit,
)

__all__ = [
    "GRAVITY", "OBJECTIVE_KINDS", "ChassisCouplingLimit", "DesignProblem", "DesignSpace",
    "DesignSpaceBuilder", "EnergyDecoupling", "FrequencyBand", "IdleExcitation", "ModeSelector",
    "ModeSeparation", "MountDeflectionLimit", "Objective", "SolverSettings",
    "StaticDeflectionLimit", "TRAFrequencyBand", "TRAMisalignmentLimit", "TRAResidualLimit",
    "Variable", "design_problem",
]
