"""The coupling analysis with frequency-dependent mounts: K(ω) in every block of eq. (10).

:class:`DynamicCouplingModel` is a :class:`~mountopt.coupling.model.CouplingModel` whose three
systems are :class:`~mountopt.analysis.dynamic_system.FrequencyDependentSystem`: the stiffness
and damping blocks, ``K̄(ec)(ω)``, the blocked bodies' ``Z(b)(ω)`` and each mount's ``K̄_i(ω)``
are evaluated at every frequency of a sweep. Every function of :mod:`mountopt.coupling`
(D(ω), ρ(D), norms, the coupling order, the responses, the mount forces) then takes it
unchanged. The inverse of each system is

* ``"state_space"`` (rational models, the default when all are): the augmented state space of
  :func:`~mountopt.analysis.dynamic_system.augmented_state_space`, factorised once
  (``A = W Λ W⁻¹``) and evaluated for all frequencies as one product of gains and residues, the
  machinery of :class:`~mountopt.coupling.resolvent.Resolvent`; exact, not a truncation;
* ``"direct"``: ``K̄(ω)`` assembled for all frequencies at once and a batched
  :func:`numpy.linalg.solve` (tables, or the state space too ill conditioned to be trusted).

The reference ("naive") computation is :mod:`mountopt.coupling.naive`, one frequency at a time.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..analysis.dynamic_system import DynamicVehicle, FrequencyDependentSystem
from ..model.assembly import mount_global_matrix
from .model import CouplingModel, ElementData, _Resolvents
from .resolvent import DEFAULT_MAX_CONDITION, Resolvent

__all__ = ["DynamicCouplingModel", "DynamicElement", "DYNAMIC_METHODS", "dynamic_resolvent"]

DYNAMIC_METHODS = ("auto", "state_space", "direct")


def dynamic_resolvent(system: FrequencyDependentSystem, method: str = "auto",
                      max_condition: float = DEFAULT_MAX_CONDITION) -> Resolvent:
    """``Z(ω)⁻¹`` of a frequency-dependent system, for any number of frequencies.

    Parameters
    ----------
    system : FrequencyDependentSystem
    method : {"auto", "state_space", "direct"}
        ``"auto"``: the state space when every term is rational, else direct.
    max_condition : float
        Largest accepted condition number of the augmented eigenvector matrix; above it the
        direct solve is used (the factorised form would lose ``log10(cond)`` digits).

    Returns
    -------
    Resolvent
        ``method`` ``"state_space"`` (``Z(jω)⁻¹ = P diag(1/(jω − μ)) Q``) or ``"solve"``.
    """
    if method not in DYNAMIC_METHODS:
        raise ValueError(f"Bad value of method: {method!r}. Valid options are {DYNAMIC_METHODS}.")
    if method == "direct" or (method == "auto" and not system.is_rational):
        return Resolvent(system, "solve", None, None, None, np.inf)
    ss = system.state_space()
    n = ss.size
    mu, W = np.linalg.eig(ss.A)
    condition = float(np.linalg.cond(W))
    if condition > max_condition:
        return Resolvent(system, "solve", None, None, None, condition)
    W_inv = np.linalg.inv(W)
    return Resolvent(system, "state_space", ss.L @ W[:n], W_inv[:, n:2 * n] @ ss.L / ss.w0, mu,
                     condition)


@dataclass(frozen=True)
class DynamicElement(ElementData):
    """A mount in R whose axes may carry frequency-dependent models.

    ``K``, ``H``, ``C`` are the mount's constant part (its dynamic axes removed); ``axes`` the
    dynamic ones as ``(direction π in R, AxisTerm)``.
    """

    axes: tuple = ()

    def complex_stiffness(self, omegas) -> np.ndarray:
        """``K̄_i(ω) = K + jH + jωC + Σ K*_j(ω) π_j π_jᵀ`` [N/m]: (n_f, 3, 3) complex."""
        w = np.asarray(omegas, dtype=float)
        out = super().complex_stiffness(w)
        for direction, term in self.axes:
            out = out + term.stiffness(w / (2.0 * np.pi))[:, None, None] * np.outer(direction,
                                                                                    direction)
        return out


@dataclass(frozen=True)
class DynamicCouplingModel(CouplingModel):
    """A coupling model with frequency-dependent mount axes (see the module docstring).

    Build it with :func:`mountopt.coupling.coupling_model` on a vehicle with dynamic mounts.

    Parameters
    ----------
    vehicle : Vehicle
    matrices : VehicleMatrices
        The frequency-independent blocks (``dynamic.matrices``).
    dynamic : DynamicVehicle
    method : {"auto", "state_space", "direct"}
        How each system is inverted (:func:`dynamic_resolvent`).
    """

    dynamic: DynamicVehicle = None
    method: str = "auto"

    # With no frequency-dependent term left (every model d0 + d1 s, folded into the constant
    # blocks) the vehicle is a constant system: the parent's systems and fast paths, unchanged.
    @property
    def is_constant(self) -> bool:
        """True when every mount model was folded into the constant blocks."""
        return self.dynamic.is_constant

    def _system(self, name: str):
        return self.matrices.system(name) if self.is_constant else self.dynamic.system(name)

    @cached_property
    def powerplant(self) -> FrequencyDependentSystem:
        return self._system("grounded")

    @cached_property
    def chassis(self) -> FrequencyDependentSystem:
        return self._system("blocked_chassis")

    @cached_property
    def coupled(self) -> FrequencyDependentSystem:
        return self._system("coupled")

    @property
    def has_viscous_coupling(self) -> bool:
        return True if not self.is_constant else super().has_viscous_coupling

    def coupling_stiffness(self, omegas) -> np.ndarray:
        """``K̄(ec)(ω)`` with every K*(ω): (n_f, 6, 6) complex."""
        if self.is_constant:
            return super().coupling_stiffness(omegas)
        return -self.coupled.stiffness(omegas)[:, :6, 6:]

    def coupling_terms(self, omegas) -> list:
        """The constant part of ``K̄(ec)`` and one term ``(K*_t(ω), U_t(ec), None)`` per axis."""
        terms = super().coupling_terms(omegas)
        if self.is_constant:
            return terms
        k = self.coupled.axis_stiffness(np.asarray(omegas, dtype=float) / (2.0 * np.pi))
        return terms + [(k[:, i], t.unit[1], None) for i, t in enumerate(self.dynamic.terms)]

    def chassis_stiffness(self, omegas) -> np.ndarray:
        """``K̄(c)(ω)`` of the blocked chassis: (n_f, 6, 6) complex."""
        if self.is_constant:
            return super().chassis_stiffness(omegas)
        return self.chassis.stiffness(omegas)

    @cached_property
    def resolvents(self) -> Mapping:
        if self.is_constant:
            return super().resolvents
        return _Resolvents(self, lambda system: dynamic_resolvent(system, self.method))

    @cached_property
    def mounts(self) -> tuple:
        """The mounts in R: constant part and dynamic axes (:class:`DynamicElement`)."""
        out = []
        by_mount: dict = {}
        for t in self.dynamic.terms:
            by_mount.setdefault(t.mount, []).append((np.asarray(t.direction), t))
        for m in self.vehicle.mounts:
            k_re, k_im, c = self.dynamic.constant_local[m.name]
            out.append(DynamicElement(
                m.name, np.asarray(m.position), mount_global_matrix(m.rotation, k_re),
                mount_global_matrix(m.rotation, k_im), mount_global_matrix(m.rotation, c),
                axes=tuple(by_mount.get(m.name, ()))))
        return tuple(out)
