"""The NumPy verifier: independent re-evaluation of every solution (no CasADi, no cvxpy)."""

from .verifier import (
    ConstraintCheck,
    Verification,
    objective_scales,
    objective_terms,
    verify,
    weighted_objective,
)

__all__ = ["ConstraintCheck", "Verification", "objective_scales", "objective_terms", "verify",
           "weighted_objective"]
