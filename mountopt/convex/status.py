"""Clarabel's statuses mapped explicitly onto mountopt's: optimal, infeasible or failed.

The table is keyed on Clarabel's own status (what ``clarabel.DefaultSolver.solve`` returns);
the cvxpy status it must come with is listed too (cvxpy's ``clarabel_conif.STATUS_MAP``), and a
pair that disagrees is a failure. Anything not in the table is a failure.

=========================  =========================  ==============  ===========================
Clarabel                   cvxpy                      mountopt        why
=========================  =========================  ==============  ===========================
Solved                     optimal                    optimal*        converged at full tolerance
AlmostSolved               optimal_inaccurate         optimal* / failed  see below
PrimalInfeasible           infeasible                 infeasible      certificate of
                                                                      infeasibility (Farkas)
AlmostPrimalInfeasible     infeasible_inaccurate      failed          certificate not accurate
DualInfeasible             unbounded                  failed          impossible with finite
                                                                      bounds: a modelling error
AlmostDualInfeasible       unbounded_inaccurate       failed
MaxIterations, MaxTime     user_limit                 failed
NumericalError,            solver_error               failed
InsufficientProgress,
Unsolved
CallbackTerminated         (not mapped by cvxpy)      failed
(anything else)            —                          failed
=========================  =========================  ==============  ===========================

``*`` "optimal" is only a candidate until the NumPy verifier re-checks every constraint at the
returned design (:func:`mountopt.verify.verify`); a candidate the verifier rejects is "failed".
``AlmostSolved`` (Clarabel met only its reduced tolerances, 5e-5) is accepted as optimal only
when the verifier finds the design feasible **and** Clarabel's relative duality gap is at most
:data:`INACCURATE_GAP` (the 1e-6 agreement this stage promises); otherwise it is "failed" and
the message says why.
"""

from __future__ import annotations

__all__ = ["STATUS_TABLE", "INACCURATE_GAP", "map_status"]

STATUS_TABLE = {
    # Clarabel status: (cvxpy status expected, mountopt status)
    "Solved": ("optimal", "optimal"),
    "AlmostSolved": ("optimal_inaccurate", "inaccurate"),
    "PrimalInfeasible": ("infeasible", "infeasible"),
    "AlmostPrimalInfeasible": ("infeasible_inaccurate", "failed"),
    "DualInfeasible": ("unbounded", "failed"),
    "AlmostDualInfeasible": ("unbounded_inaccurate", "failed"),
    "MaxIterations": ("user_limit", "failed"),
    "MaxTime": ("user_limit", "failed"),
    "NumericalError": ("solver_error", "failed"),
    "InsufficientProgress": ("solver_error", "failed"),
    "Unsolved": ("solver_error", "failed"),
    "CallbackTerminated": ("solver_error", "failed"),
}
"""Clarabel status → (cvxpy status it comes with, mountopt status before verification).

``"inaccurate"`` is resolved by :func:`mountopt.convex.stage` with the verifier and the gap."""

INACCURATE_GAP = 1e-6
"""Largest relative duality gap for which an ``AlmostSolved`` result may count as optimal."""


def map_status(clarabel_status: str, cvxpy_status: str) -> str:
    """``"optimal"``, ``"inaccurate"``, ``"infeasible"`` or ``"failed"`` (unknown → failed).

    A known Clarabel status that arrives with another cvxpy status than the table's is failed:
    the two layers disagree about what happened.
    """
    entry = STATUS_TABLE.get(str(clarabel_status))
    if entry is None or entry[0] != str(cvxpy_status):
        return "failed"
    return entry[1]
