"""The convex stiffness stage: with the geometry fixed, the stiffnesses by an SDP (eq. 35).

With positions and orientations fixed, K(e), K(ec) and K(c) are linear in the mount stiffnesses,
so TRA decoupling (eqs. 27, 28, 35) is linear, "every frequency ≥ f_lo / ≤ f_hi" and a static
compliance bound are LMIs, and the chassis coupling sums of eq. (36) are linear: the choice of
stiffnesses is a semidefinite program with a global optimum and an infeasibility certificate.
See ``docs/convex.md``.

* :func:`solve_stiffness` — the contract of the layout pipeline: ``(problem, x) → StiffnessResult``;
* :class:`StiffnessStage` — the same, keeping the compiled model for re-solves;
* :class:`ConvexityError` — a constraint or objective the SDP cannot take.

This is the only package that imports cvxpy, and it does so only when a solve is asked for
(:mod:`mountopt.convex.model`), so importing it is cheap.
"""

from .convexity import ConvexityError, convexity_problems
from .stage import StiffnessResult, StiffnessStage, solve_stiffness
from .status import STATUS_TABLE, map_status

__all__ = ["ConvexityError", "STATUS_TABLE", "StiffnessResult", "StiffnessStage",
           "convexity_problems", "map_status", "solve_stiffness"]
