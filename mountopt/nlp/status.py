"""IPOPT's ``return_status`` strings, mapped explicitly onto mountopt's solver statuses.

As cvxpy does for its solvers (``STATUS_MAP``), every string IPOPT 3.14 can return is listed;
anything else, including a status added by a future IPOPT, is a failure. A solver status is
never the last word: a point is reported feasible only when the NumPy verifier says so.

================================  ==============  =============================================
IPOPT ``return_status``           mountopt        meaning
================================  ==============  =============================================
Solve_Succeeded                   ``converged``   KKT conditions met to ``tol``
Solved_To_Acceptable_Level        ``acceptable``  met to the looser ``acceptable_tol`` only
Infeasible_Problem_Detected       ``infeasible``  IPOPT's restoration found no feasible point
Feasible_Point_Found              ``failed``      square-problem mode only; not used here
Search_Direction_Becomes_Too_Small ``failed``     stalled
Diverging_Iterates                ``failed``
User_Requested_Stop               ``failed``
Maximum_Iterations_Exceeded       ``failed``      ``max_iter`` reached
Maximum_CpuTime_Exceeded          ``failed``
Maximum_WallTime_Exceeded         ``failed``
Restoration_Failed                ``failed``
Error_In_Step_Computation         ``failed``
Not_Enough_Degrees_Of_Freedom     ``failed``
Invalid_Problem_Definition        ``failed``
Invalid_Option                    ``failed``
Invalid_Number_Detected           ``failed``      NaN/Inf in a function value or derivative
Unrecoverable_Exception           ``failed``
NonIpopt_Exception_Thrown         ``failed``
Insufficient_Memory               ``failed``
Internal_Error                    ``failed``
(anything else)                   ``failed``
================================  ==============  =============================================
"""

from __future__ import annotations

from types import MappingProxyType

__all__ = ["IPOPT_STATUS", "SUCCESS", "map_status"]

IPOPT_STATUS = MappingProxyType({
    "Solve_Succeeded": "converged",
    "Solved_To_Acceptable_Level": "acceptable",
    "Infeasible_Problem_Detected": "infeasible",
    "Feasible_Point_Found": "failed",
    "Search_Direction_Becomes_Too_Small": "failed",
    "Diverging_Iterates": "failed",
    "User_Requested_Stop": "failed",
    "Maximum_Iterations_Exceeded": "failed",
    "Maximum_CpuTime_Exceeded": "failed",
    "Maximum_WallTime_Exceeded": "failed",
    "Restoration_Failed": "failed",
    "Error_In_Step_Computation": "failed",
    "Not_Enough_Degrees_Of_Freedom": "failed",
    "Invalid_Problem_Definition": "failed",
    "Invalid_Option": "failed",
    "Invalid_Number_Detected": "failed",
    "Unrecoverable_Exception": "failed",
    "NonIpopt_Exception_Thrown": "failed",
    "Insufficient_Memory": "failed",
    "Internal_Error": "failed",
})
"""IPOPT ``return_status`` → ``"converged" | "acceptable" | "infeasible" | "failed"``."""

SUCCESS = frozenset({"converged", "acceptable"})
"""mountopt statuses under which IPOPT claims a (local) optimum; the verifier still decides."""


def map_status(return_status: str) -> str:
    """The mountopt status of an IPOPT ``return_status`` (unknown strings → ``"failed"``)."""
    return IPOPT_STATUS.get(str(return_status), "failed")
