"""The two blocked bodies and their coupling, ready for frequency sweeps (paper eqs. 14–17).

:class:`CouplingModel` gathers, once per vehicle, what every coupling computation needs:

* the blocks of eq. (10) for stiffness, hysteretic and viscous damping, written as the complex
  stiffness ``K̄(ω) = S + jωC`` with the frequency-independent part ``S = K + jH``;
* the dynamic stiffness of the blocked bodies ``Z(b)(ω) = K̄(b)(ω) − ω² M(b)`` (eq. 16);
* the mounts and suspensions in the global frame R, for transmitted forces and ground inputs;
* one spectral factorisation (:class:`~mountopt.coupling.resolvent.Resolvent`) per system,
  built on first use and reused by every sweep.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import ModelError
from ..model.assembly import mount_global_matrix
from ..model.bodies import Vehicle
from ..model.kinematics import transfer_matrix
from ..model.systems import MechanicalSystem, VehicleMatrices, vehicle_matrices
from .resolvent import Resolvent

__all__ = ["CouplingModel", "ElementData", "coupling_model"]


@dataclass(frozen=True)
class ElementData:
    """A mount or suspension in the global frame R.

    Parameters
    ----------
    name : str
    position : (3,) array [m]
        Elastic centre (mount) or contact point (suspension) in R.
    K, H, C : (3, 3) arrays [N/m, N/m, N·s/m]
        Stiffness, hysteretic (``η K``) and viscous matrices in R.
    """

    name: str
    position: np.ndarray
    K: np.ndarray
    H: np.ndarray
    C: np.ndarray

    def complex_stiffness(self, omegas) -> np.ndarray:
        """``K + jH + jωC`` [N/m] for each angular frequency: (n_f, 3, 3) complex."""
        w = np.asarray(omegas, dtype=float)[:, None, None]
        return self.K + 1j * self.H + 1j * w * self.C


@dataclass(frozen=True)
class CouplingModel:
    """A vehicle with a chassis, prepared for the coupling analysis.

    Build it with :func:`coupling_model`. All quantities are SI.

    Parameters
    ----------
    vehicle : Vehicle
    matrices : VehicleMatrices
        The blocks of eq. (10) (chassis present).
    """

    vehicle: Vehicle
    matrices: VehicleMatrices

    # --- systems ---------------------------------------------------------------------------
    @cached_property
    def powerplant(self) -> MechanicalSystem:
        """The blocked powerplant (chassis held fixed, 6 dof)."""
        return self.matrices.system("grounded")

    @cached_property
    def chassis(self) -> MechanicalSystem:
        """The blocked chassis (powerplant held fixed, 6 dof)."""
        return self.matrices.system("blocked_chassis")

    @cached_property
    def coupled(self) -> MechanicalSystem:
        """Powerplant and chassis together (12 dof, eq. 10)."""
        return self.matrices.system("coupled")

    @cached_property
    def M(self) -> np.ndarray:
        """The 12×12 mass matrix of eq. (13) [kg, kg·m²]."""
        return self.coupled.M

    @cached_property
    def coupling_static(self) -> np.ndarray:
        """``K(ec) + jH(ec)``: frequency-independent part of ``K̄(ec)`` (6×6 complex)."""
        m = self.matrices
        return m.K_ec + 1j * m.H_ec

    @cached_property
    def coupling_viscous(self) -> np.ndarray:
        """``C(ec)`` [N·s/m…]: ``K̄(ec)(ω) = K(ec) + jH(ec) + jω C(ec)``."""
        return np.asarray(self.matrices.C_ec, dtype=float)

    @property
    def has_viscous_coupling(self) -> bool:
        """True when the mounts carry viscous damping (``K̄(ec)`` depends on ω)."""
        return bool(np.any(self.coupling_viscous != 0.0))

    def coupling_stiffness(self, omegas) -> np.ndarray:
        """``K̄(ec)(ω)``: (n_f, 6, 6) complex (``K̄(ce)`` is its transpose)."""
        w = np.asarray(omegas, dtype=float)[:, None, None]
        return self.coupling_static + 1j * w * self.coupling_viscous

    def coupling_terms(self, omegas) -> list:
        """``K̄(ec)(ω) = Σ_k c_k(ω) (R_k + jω R_v,k)``: the right-hand sides of the blocks of D.

        Each term is ``(c_k, R_k, R_v,k)`` with ``R_k`` (6×6) shared by every frequency, so that
        each ``Z(b)⁻¹ R_k`` is one product of the factorised inverse; ``c_k`` is an (n_f,)
        weight or None (1). Here a single term ``(None, K(ec) + jH(ec), C(ec) or None)``; the
        frequency-dependent model of :mod:`.dynamic` adds one per mount axis,
        ``(K*_t(ω), U_t(ec), None)``.
        """
        return [(None, self.coupling_static,
                 self.coupling_viscous if self.has_viscous_coupling else None)]

    def chassis_stiffness(self, omegas) -> np.ndarray:
        """``K̄(c)(ω) = K(c) + jH(c) + jωC(c)`` of the blocked chassis: (n_f, 6, 6) complex."""
        system = self.chassis
        w = np.asarray(omegas, dtype=float)[:, None, None]
        return system.K + 1j * system.H + 1j * w * system.C

    # --- spectral factorisations -------------------------------------------------------------
    @cached_property
    def resolvents(self) -> "_Resolvents":
        """One :class:`Resolvent` per system: ``"powerplant"``, ``"chassis"``, ``"coupled"``.

        Each is factorised on first use only (the exact response needs only ``"coupled"``).
        """
        return _Resolvents(self)

    # --- elements in R -----------------------------------------------------------------------
    @cached_property
    def mounts(self) -> tuple:
        """The mounts as :class:`ElementData` in R, in the vehicle's order."""
        out = []
        for m in self.vehicle.mounts:
            K = mount_global_matrix(m.rotation, m.stiffness)
            out.append(ElementData(m.name, np.asarray(m.position), K, m.loss_factor * K,
                                   mount_global_matrix(m.rotation, m.damping)))
        return tuple(out)

    @cached_property
    def suspensions(self) -> tuple:
        """The suspensions as :class:`ElementData` in R."""
        return tuple(
            ElementData(s.name, np.asarray(s.position), np.asarray(s.stiffness),
                        s.loss_factor * np.asarray(s.stiffness), np.asarray(s.damping))
            for s in self.vehicle.chassis.suspensions
        )

    def transfer(self, body: str, point) -> np.ndarray:
        """``T = [I | A]`` of eq. (6) for a point of ``body`` (``"powerplant"``/``"chassis"``)."""
        cg = self.vehicle.powerplant.cg if body == "powerplant" else self.vehicle.chassis.body.cg
        return np.asarray(transfer_matrix(np.asarray(point, dtype=float) - cg))


class _Resolvents(Mapping):
    """The factorisations of a model's three systems, computed on first access by
    ``factorise(system)`` (default :meth:`Resolvent.of`)."""

    _NAMES = ("powerplant", "chassis", "coupled")

    def __init__(self, model: CouplingModel, factorise=None):
        self._model = model
        self._factorise = Resolvent.of if factorise is None else factorise
        self._done: dict = {}

    def __getitem__(self, name: str) -> Resolvent:
        if name not in self._NAMES:
            raise KeyError(f"no system {name!r}; systems are {list(self._NAMES)}")
        if name not in self._done:
            self._done[name] = self._factorise(getattr(self._model, name))
        return self._done[name]

    def __iter__(self):
        return iter(self._NAMES)

    def __len__(self) -> int:
        return len(self._NAMES)


def coupling_model(vehicle, models: dict | None = None, reference_hz: float | None = None,
                   method: str = "auto") -> CouplingModel:
    """Prepare a vehicle (or a loaded problem) for the coupling analysis.

    Parameters
    ----------
    vehicle : Vehicle or Problem or CouplingModel
    models : dict, optional
        ``{(mount, axis): model}`` frequency-dependent models replacing ``Mount.dynamic``
        (:func:`mountopt.analysis.dynamic_system.dynamic_vehicle`).
    reference_hz : float, optional [Hz]
        Frequency of the reference modes of a vehicle with dynamic mounts (default: each
        mount's ``reference_frequency_hz``).
    method : {"auto", "state_space", "direct"}
        How a vehicle with dynamic mounts is inverted (:mod:`mountopt.coupling.dynamic`).

    Returns
    -------
    CouplingModel
        A :class:`~mountopt.coupling.dynamic.DynamicCouplingModel` when some mount axis has a
        frequency-dependent model (K(ω) at every frequency).

    Raises
    ------
    ModelError
        If the vehicle has no chassis: the coupling matrix needs both bodies.
    """
    if isinstance(vehicle, CouplingModel):
        return vehicle
    vehicle = getattr(vehicle, "vehicle", vehicle)
    if not isinstance(vehicle, Vehicle):
        raise TypeError(f"expected a Vehicle or a Problem, got {type(vehicle).__name__}")
    if not vehicle.has_chassis:
        raise ModelError(
            f"the coupling analysis of '{vehicle.name}' needs a [chassis] (with suspensions): "
            "the coupling matrix D of eq. (17) couples the powerplant to a chassis"
        )
    from ..analysis.dynamic_system import dynamic_vehicle, has_dynamic_mounts

    if models is None and not has_dynamic_mounts(vehicle):
        return CouplingModel(vehicle, vehicle_matrices(vehicle))
    from .dynamic import DynamicCouplingModel

    dynamic = dynamic_vehicle(vehicle, models, reference_hz)
    return DynamicCouplingModel(vehicle, dynamic.matrices, dynamic=dynamic, method=method)
