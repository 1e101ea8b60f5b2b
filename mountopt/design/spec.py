"""The vocabulary of a design problem: constraints, objectives and solver settings.

These frozen dataclasses are shared by every stage: the IPOPT layout NLP (:mod:`mountopt.nlp`),
the convex stiffness stage (:mod:`mountopt.convex`) and the NumPy verifier
(:mod:`mountopt.verify`). Each constraint and objective kind is declared once, in its module of
:mod:`mountopt.design.kinds` (its dataclass is re-exported here); every stage iterates that
registry. Values are SI; the ``[optimize]`` section of a problem file
(``docs/optimize.md``) is read into these by :mod:`mountopt.design.parse`.

Modes are selected by **label** (the dominant-energy name, e.g. ``"roll about Y"``) or by
**index** (0-based, ascending frequency) of a named system (``"grounded"``, ``"blocked_chassis"``,
``"coupled"``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .robust import RobustDesign
from .space import DesignSpace

__all__ = [
    "GRAVITY",
    "ModeSelector",
    "FrequencyBand",
    "ModeSeparation",
    "EnergyDecoupling",
    "TRAResidualLimit",
    "TRAFrequencyBand",
    "StaticDeflectionLimit",
    "MountDeflectionLimit",
    "ChassisCouplingLimit",
    "IdleExcitation",
    "Objective",
    "OBJECTIVE_KINDS",
    "SolverSettings",
    "DesignProblem",
]

from .kinds import (  # noqa: E402  (the kinds' dataclasses, re-exported)
    OBJECTIVE_KINDS as _OBJECTIVES,
    ChassisCouplingLimit,
    EnergyDecoupling,
    FrequencyBand,
    ModeSelector,
    ModeSeparation,
    MountDeflectionLimit,
    StaticDeflectionLimit,
    TRAFrequencyBand,
    TRAResidualLimit,
)
from .kinds.fields import GRAVITY  # noqa: E402

OBJECTIVE_KINDS = tuple(_OBJECTIVES)
"""Names of the registered objective kinds; their definitions and units are in
``docs/optimize.md`` (generated from :mod:`mountopt.design.kinds`)."""


@dataclass(frozen=True)
class IdleExcitation:
    """The idle firing torque about the crankshaft (eq. 25, §4.2).

    Attributes
    ----------
    frequency_hz : float [Hz]
        Firing frequency (:func:`mountopt.model.engine.firing_frequency_hz`).
    torque_N_m : float [N·m]
        Torque amplitude.
    """

    frequency_hz: float
    torque_N_m: float = 1.0


@dataclass(frozen=True)
class Objective:
    """One weighted term of the objective.

    Attributes
    ----------
    kind : str
        One of :data:`OBJECTIVE_KINDS`.
    weight : float
    order : int or None
        Coupling order N for ``chassis_response`` (None: exact response, eq. 14).
    case : LoadCase or None
        The load case of ``load_travel`` (``docs/loads.md``).
    mounts, axes : tuple
        The mounts (names; empty: all) and local axes (0, 1, 2 for u, v, w) of ``load_travel``.
    """

    kind: str
    weight: float = 1.0
    order: int | None = None
    case: object = field(default=None, compare=False)
    mounts: tuple = ()
    axes: tuple = ()


@dataclass(frozen=True)
class SolverSettings:
    """Settings of the optimisation stages.

    Attributes
    ----------
    stage : {"layout", "stiffness", "alternate"}
        ``layout``: IPOPT over every design variable. ``stiffness``: the convex SDP over the
        stiffness variables only, geometry fixed. ``alternate``: IPOPT, then the SDP at IPOPT's
        geometry, then the verifier.
    starts : int
        Multi-start count (the baseline is always the first start).
    seed : int
        Seed of the random starts (reproducible).
    max_iter : int
        IPOPT iteration limit per start.
    tolerance : float
        IPOPT ``tol``.
    normalize : bool
        Divide each objective term by its baseline value (when non-zero), so weights are
        dimensionless.
    feasibility_tolerance : float
        Relative slack the verifier grants each constraint (see ``docs/optimize.md``).
    """

    stage: str = "layout"
    starts: int = 4
    seed: int = 0
    max_iter: int = 500
    tolerance: float = 1e-8
    normalize: bool = True
    feasibility_tolerance: float = 1e-6


@dataclass(frozen=True)
class DesignProblem:
    """A complete design problem: the space, the constraints, the objective and settings.

    Attributes
    ----------
    space : DesignSpace
    constraints : tuple
        Instances of the constraint classes above.
    objectives : tuple of Objective
    idle : IdleExcitation or None
        Needed by ``chassis_response`` and ``transmitted_force``.
    settings : SolverSettings
    name : str
    robust : RobustDesign or None
        ``[optimize] robust``: the constraints must hold over the rate tolerance box
        (:mod:`mountopt.design.robust`, docs/robust-design.md); None: at the nominal rates.
    """

    space: DesignSpace
    constraints: tuple = ()
    objectives: tuple = ()
    idle: IdleExcitation | None = None
    settings: SolverSettings = field(default_factory=SolverSettings)
    name: str = "design"
    robust: RobustDesign | None = None

    def __post_init__(self):
        names = [c.name for c in self.constraints if getattr(c, "name", None)]
        repeated = sorted({n for n in names if names.count(n) > 1})
        if repeated:  # the titles of reports and of the SDP's diagnosis must be unique
            raise ValueError(f"constraint names must be unique; repeated: {repeated}")
