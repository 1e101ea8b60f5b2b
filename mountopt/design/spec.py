"""The vocabulary of a design problem: constraints, objectives and solver settings.

These frozen dataclasses are shared by every stage: the IPOPT layout NLP (:mod:`mountopt.nlp`),
the convex stiffness stage (:mod:`mountopt.convex`) and the NumPy verifier
(:mod:`mountopt.verify`). Each stage formulates them its own way; the verifier re-evaluates
them all numerically. Values are SI; the ``[optimize]`` section of a problem file
(``docs/optimize.md``) is read into these by :mod:`mountopt.design.parse`.

Modes are selected by **label** (the dominant-energy name, e.g. ``"roll about Y"``) or by
**index** (0-based, ascending frequency) of a named system (``"grounded"``, ``"blocked_chassis"``,
``"coupled"``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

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

GRAVITY = 9.80665
"""Standard gravity [m/s²]; the weight acts along −Z of R."""


@dataclass(frozen=True)
class ModeSelector:
    """A mode of a system, by label or by index.

    Attributes
    ----------
    system : str
        ``"grounded"``, ``"blocked_chassis"`` or ``"coupled"``.
    label : str or None
        Dominant-energy label (``conventions.mode_names``); the lowest mode with that label.
    index : int or None
        0-based index in ascending frequency. Exactly one of ``label``/``index`` is set.
    """

    system: str = "grounded"
    label: str | None = None
    index: int | None = None

    def __str__(self) -> str:
        which = f"'{self.label}'" if self.label is not None else f"#{self.index + 1}"
        return f"{self.system} mode {which}"


@dataclass(frozen=True)
class FrequencyBand:
    """``min_hz ≤ f ≤ max_hz`` for one mode, or for every mode when ``mode`` is None."""

    mode: ModeSelector | None
    min_hz: float = 0.0
    max_hz: float = np.inf
    system: str = "grounded"


@dataclass(frozen=True)
class ModeSeparation:
    """Adjacent natural frequencies of ``system`` at least ``min_hz`` apart."""

    min_hz: float
    system: str = "grounded"


@dataclass(frozen=True)
class EnergyDecoupling:
    """The mode's dominant dof holds at least ``min_percent`` of its kinetic energy [%]."""

    mode: ModeSelector
    min_percent: float


@dataclass(frozen=True)
class TRAResidualLimit:
    """TRA decoupling residual of eq. (27) at most ``max_residual`` (0 means eq. 27 exactly)."""

    max_residual: float


@dataclass(frozen=True)
class TRAFrequencyBand:
    """``min_hz ≤ f_TRA ≤ max_hz`` for the Rayleigh frequency along the TRA (eq. 27)."""

    min_hz: float = 0.0
    max_hz: float = np.inf


@dataclass(frozen=True)
class StaticDeflectionLimit:
    """Static deflection of the grounded powerplant at its centre of gravity, per dof.

    Attributes
    ----------
    load : {"weight", "torque"}
        ``"weight"``: m g along −Z at G. ``"torque"``: ``torque_N_m`` about the torque axis.
    limits : tuple of 6 floats
        Largest allowed |deflection| per dof (x, y, z [m]; rx, ry, rz [rad]); inf = free.
    torque_N_m : float [N·m]
        Maximum engine torque (used when ``load == "torque"``).
    """

    load: str
    limits: tuple
    torque_N_m: float = 0.0


@dataclass(frozen=True)
class MountDeflectionLimit:
    """Static deflection of each listed mount along its local u, v, w axes [m].

    Attributes
    ----------
    load : {"weight", "torque"}
    mounts : tuple of str
        Mount names (all mounts when empty).
    limits : tuple of 3 floats [m]
        Largest allowed |deflection| along u, v, w.
    torque_N_m : float [N·m]
    """

    load: str
    mounts: tuple
    limits: tuple
    torque_N_m: float = 0.0


@dataclass(frozen=True)
class ChassisCouplingLimit:
    """The chassis excitation per unit TRA rotation of the powerplant, bounded per component.

    ``f = K(ce) q_TRA`` (eqs. 32–33, 36) is the generalized force that the mounts put on the
    chassis, held fixed, when the powerplant turns by 1 rad about its TRA (``q_TRA`` of eq. 26,
    :func:`mountopt.analysis.tra.tra_direction`): forces on G(c) along X, Y, Z [N/rad] and moments
    about G(c) about X, Y, Z [N·m/rad]. It is linear in the mount stiffnesses. Each component is
    bounded by ``|f_r| ≤ limits[r]``: inf leaves it free, 0 is the equality that removes that
    chassis dof from the response of eq. (33), e.g. ``θ_z(c)``: ``Σ −k_xx z(e) y(c) = 0``
    (eq. 36 for the layout of section 4.3).

    Attributes
    ----------
    limits : tuple of 6 floats
        Largest allowed ``|f_r|``: x, y, z [N/rad]; rx, ry, rz [N·m/rad]; inf = free.
    """

    limits: tuple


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


OBJECTIVE_KINDS = (
    "chassis_response",
    "transmitted_force",
    "tra_residual",
    "energy_decoupling",
    "baseline_distance",
    "total_stiffness",
    "chassis_coupling",
)
"""Objective kinds; their definitions and units are in ``docs/optimize.md``:

* ``chassis_response`` — mass-weighted chassis acceleration at idle,
  ``ω² √(q_cᴴ M(c) q_c / m_c)`` [m/s²], exact (``order = None``) or order-N (eq. 24);
* ``transmitted_force`` — ``√(Σ_i ‖K̄_i δ_i‖²)`` over the mounts at idle [N];
* ``tra_residual`` — eq. (27) residual [-];
* ``energy_decoupling`` — mean over grounded modes of ``1 − dominant share`` [-];
* ``baseline_distance`` — ``‖(x − x_0) / scale‖²`` over the design variables [-];
* ``total_stiffness`` — sum of all local mount stiffnesses [N/m];
* ``chassis_coupling`` — ``fᵀ M(c)⁻¹ f / m_c`` with ``f = K(ce) q_TRA``: the square of the
  chassis response of approximation (32)/(33) per unit TRA rotation of the powerplant
  [m²/s⁴ per rad²]; quadratic (convex) in the stiffnesses, the design lever of eq. (36).
"""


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
    """

    kind: str
    weight: float = 1.0
    order: int | None = None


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
    """

    space: DesignSpace
    constraints: tuple = ()
    objectives: tuple = ()
    idle: IdleExcitation | None = None
    settings: SolverSettings = field(default_factory=SolverSettings)
    name: str = "design"
