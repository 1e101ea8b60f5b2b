"""Which constraint groups conflict, when Clarabel proves the stiffness SDP infeasible.

A *deletion filter* over constraint groups (one group per ``[[optimize.constraints]]`` entry,
plus the stiffness bounds; the non-negativity of every local stiffness always stays): starting
from all groups, each group in turn is dropped for good if the rest is still proven infeasible,
and kept if dropping it makes the rest feasible. What remains is an *irreducible* infeasible set:
together infeasible, and feasible as soon as any one of them is relaxed. The bounds are tried
first, so that a conflict between user constraints is reported without them when one exists.
Then each conflicting group is relaxed alone in the *whole* problem, to say which single
relaxation (if any) makes the problem feasible.

Every test is a feasibility SDP solved by Clarabel with the same status table; a test that ends
neither "optimal" nor "infeasible" (including Clarabel's "AlmostSolved") keeps its group and is
reported as unresolved: the set stays infeasible, it may just not be minimal.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

from .formulation import BOUNDS, Formulation
from .model import ConicModel
from .status import map_status

__all__ = ["Diagnosis", "diagnose"]


@dataclass(frozen=True)
class Diagnosis:
    """The result of the deletion filter.

    Attributes
    ----------
    conflicts : tuple of str
        The groups of the irreducible infeasible set: a constraint's ``name``, else
        ``"constraint #i"`` (1-based), or ``"stiffness bounds"``.
    labels : tuple of str
        What each conflicting group means.
    fixes : tuple of str
        The conflicting groups whose relaxation *alone* makes the whole problem feasible (an
        irreducible set says only that the *set* becomes feasible; another conflict may remain).
    unresolved : tuple of str
        Groups whose test neither proved feasibility nor infeasibility (kept in ``conflicts``).
    solves : int
        Number of feasibility SDPs solved.
    seconds : float [s]
    """

    conflicts: tuple
    labels: tuple
    fixes: tuple
    unresolved: tuple
    solves: int
    seconds: float

    @property
    def message(self) -> str:
        """One line naming the conflicting groups."""
        named = [f"{g} ({label})" for g, label in zip(self.conflicts, self.labels)]
        if not named:
            return ("Clarabel proved the stiffness problem infeasible, but no single group could "
                    "be isolated (every relaxation test failed to resolve)")
        if len(named) == 1:
            text = (f"infeasible: {named[0]} cannot hold by itself (with every local stiffness "
                    "≥ 0)")
        else:
            text = ("infeasible: these constraints cannot hold together: " + "; ".join(named)
                    + " (without any one of them the rest of this set can hold)")
        if self.fixes and set(self.fixes) == set(self.conflicts) and len(named) > 1:
            text += "; relaxing any one of them alone makes the whole problem feasible"
        elif self.fixes:
            text += ("; relaxing " + " or ".join(self.fixes)
                     + " alone makes the whole problem feasible")
        else:
            text += "; relaxing one of them alone is not enough: another conflict remains"
        if self.unresolved:
            text += (f" (the relaxation tests of {list(self.unresolved)} did not resolve, so those "
                     "are kept in the set)")
        return text


def _feasibility(formulation: Formulation, groups) -> str:
    solution = ConicModel(formulation.restricted(groups), with_objective=False).solve()
    return map_status(solution.clarabel_status, solution.cvxpy_status)


def diagnose(formulation: Formulation) -> Diagnosis:
    """Find an irreducible set of conflicting constraint groups (deletion filter).

    Parameters
    ----------
    formulation : Formulation
        A formulation that Clarabel has proved infeasible.
    """
    start = time.perf_counter()
    groups = list(formulation.groups)
    order = [g for g in groups if g == BOUNDS] + [g for g in groups if g != BOUNDS]
    active = list(groups)
    unresolved = []
    solves = 0
    for group in order:
        trial = [g for g in active if g != group]
        status = _feasibility(formulation, trial)
        solves += 1
        if status == "infeasible":
            active = trial
        elif status != "optimal":
            unresolved.append(group)
    fixes = []
    for group in active:
        solves += 1
        if _feasibility(formulation, [g for g in groups if g != group]) == "optimal":
            fixes.append(group)
    return Diagnosis(
        conflicts=tuple(active),
        labels=tuple(formulation.label(g) for g in active),
        fixes=tuple(fixes),
        unresolved=tuple(unresolved),
        solves=solves,
        seconds=time.perf_counter() - start,
    )
