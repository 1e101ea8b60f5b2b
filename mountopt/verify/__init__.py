"""The NumPy verifier: independent re-evaluation of every solution (no CasADi, no cvxpy)."""

from .verifier import (
    CHASSIS_COUPLING_UNITS,
    ConstraintCheck,
    Verification,
    chassis_coupling_name,
    objective_scales,
    objective_terms,
    verify,
    weighted_objective,
)

__all__ = ["CHASSIS_COUPLING_UNITS", "ConstraintCheck", "Verification", "chassis_coupling_name",
           "objective_scales", "objective_terms", "verify", "weighted_objective"]
