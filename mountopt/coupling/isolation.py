"""Idle isolation and engine shake of a vehicle, with every mount's K*(ω) at each frequency.

* **Idle isolation**: the idle torque about the torque axis at each harmonic of the firing
  order over an idle speed range. Convention: an engine with ``n`` cylinders and ``strokes``
  strokes fires ``n · 2 / strokes`` times per crankshaft revolution (the firing order, 2 for a
  four-stroke 4-cylinder); harmonic ``h`` is engine order ``h · n · 2 / strokes`` at
  ``f = order · rpm / 60``. Reported: the force each mount transmits to the chassis (the
  modulus of its complex 3-vector in R, ``√Σ|f_k|²``) and the chassis acceleration at its CG.
* **Engine shake**: a vertical ground displacement of amplitude ``d`` under the chosen wheels,
  in phase (a bounce input), over 5–20 Hz by default. Reported: the powerplant's vertical
  motion relative to the chassis at the powerplant CG, the chassis vertical acceleration at
  its CG and the mount forces; the frequency of the chassis acceleration peak.

Both are exact responses (eq. 14) of the coupled system, so they use whatever inverse the
model has: the state space of rational mounts or the batched direct solve.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..units import rad_s_from_hz
from .excitation import ground_displacement, idle_torque
from .model import CouplingModel
from .response import accelerations, exact_response, mount_forces

__all__ = ["IdleIsolation", "EngineShake", "idle_isolation", "engine_shake"]


def _modulus(vectors: np.ndarray) -> np.ndarray:
    """``√Σ|v_k|²`` over the last axis: the amplitude of a harmonic 3-vector."""
    return np.sqrt(np.sum(np.abs(vectors) ** 2, axis=-1))


@dataclass(frozen=True)
class IdleIsolation:
    """Transmitted forces and chassis acceleration at the firing-order harmonics.

    Attributes
    ----------
    speeds_rpm : (n_s,) array [rev/min]
    harmonics : tuple of int
    engine_orders : tuple of float [per revolution]
    frequencies_hz : (n_h, n_s) array [Hz]
    torque_N_m : tuple of float [N·m]
    mount_names : tuple of str
    mount_force_N : (n_h, n_s, n_mounts) array [N]
        Amplitude of each mount's force on the chassis.
    chassis_acceleration : (n_h, n_s, 6) complex array [m/s², rad/s²]
        At the chassis CG.
    """

    speeds_rpm: np.ndarray
    harmonics: tuple
    engine_orders: tuple
    frequencies_hz: np.ndarray
    torque_N_m: tuple
    mount_names: tuple
    mount_force_N: np.ndarray
    chassis_acceleration: np.ndarray

    @property
    def chassis_vertical_acceleration(self) -> np.ndarray:
        """``|a_z|`` of the chassis CG [m/s²]: (n_h, n_s)."""
        return np.abs(self.chassis_acceleration[..., 2])

    @property
    def total_force_N(self) -> np.ndarray:
        """Root-sum-square of the mount force amplitudes [N]: (n_h, n_s)."""
        return np.sqrt(np.sum(self.mount_force_N ** 2, axis=-1))


@dataclass(frozen=True)
class EngineShake:
    """Response to a vertical wheel input (engine shake).

    Attributes
    ----------
    frequencies_hz : (n_f,) array [Hz]
    amplitude_m : float [m]
    suspensions : tuple of str
    powerplant_relative_z : (n_f,) complex array [m]
        Vertical motion of the powerplant CG relative to the chassis point under it.
    chassis_acceleration : (n_f, 6) complex array [m/s², rad/s²]
    mount_names : tuple of str
    mount_force_N : (n_f, n_mounts) array [N]
    """

    frequencies_hz: np.ndarray
    amplitude_m: float
    suspensions: tuple
    powerplant_relative_z: np.ndarray
    chassis_acceleration: np.ndarray
    mount_names: tuple
    mount_force_N: np.ndarray

    @property
    def chassis_vertical_acceleration(self) -> np.ndarray:
        """``|a_z|`` of the chassis CG [m/s²]: (n_f,)."""
        return np.abs(self.chassis_acceleration[:, 2])

    @property
    def peak_hz(self) -> float:
        """Frequency of the largest chassis vertical acceleration on the grid [Hz]."""
        return float(self.frequencies_hz[int(np.argmax(self.chassis_vertical_acceleration))])

    @property
    def relative_peak_hz(self) -> float:
        """Frequency of the largest powerplant motion relative to the chassis [Hz] (the shake
        resonance of the powerplant on its mounts)."""
        return float(self.frequencies_hz[int(np.argmax(np.abs(self.powerplant_relative_z)))])


def idle_isolation(model: CouplingModel, speeds_rpm, cylinders: int, torque_N_m,
                   harmonics=(1,), strokes: int = 4, axis=None) -> IdleIsolation:
    """The idle isolation sweep (module docstring).

    Parameters
    ----------
    model : CouplingModel
    speeds_rpm : (n_s,) array [rev/min]
    cylinders : int
    torque_N_m : float or sequence of float [N·m]
        Torque amplitude, one for all harmonics or one per harmonic.
    harmonics : sequence of int
        Multiples of the firing order.
    strokes : {4, 2}
    axis : (3,) array, optional
        Torque axis (default the vehicle's).

    Returns
    -------
    IdleIsolation
    """
    speeds = np.asarray(speeds_rpm, dtype=float)
    harmonics = tuple(int(h) for h in harmonics)
    torques = tuple(np.broadcast_to(np.asarray(torque_N_m, dtype=float), (len(harmonics),)))
    firing = cylinders * 2.0 / strokes
    orders = tuple(h * firing for h in harmonics)
    frequencies = np.array([o * speeds / 60.0 for o in orders])
    forces, chassis = [], []
    for f, torque in zip(frequencies, torques):
        omegas = rad_s_from_hz(f)
        q = exact_response(model, omegas, idle_torque(model.vehicle, float(torque), axis=axis))
        forces.append(_modulus(mount_forces(model, omegas, q)))
        chassis.append(accelerations(omegas, q[:, 6:]))
    return IdleIsolation(speeds, harmonics, orders, frequencies, torques,
                         tuple(m.name for m in model.mounts), np.array(forces), np.array(chassis))


def engine_shake(model: CouplingModel, frequencies_hz, amplitude_m: float,
                 suspensions=None) -> EngineShake:
    """The engine-shake sweep (module docstring).

    Parameters
    ----------
    model : CouplingModel
    frequencies_hz : (n_f,) array [Hz]
    amplitude_m : float [m]
        Vertical ground displacement under each chosen wheel.
    suspensions : sequence of str, optional
        Default: every suspension.

    Returns
    -------
    EngineShake
    """
    vehicle = model.vehicle
    names = tuple(s.name for s in vehicle.chassis.suspensions) if suspensions is None \
        else tuple(suspensions)
    excitation = ground_displacement(vehicle, {n: [0.0, 0.0, amplitude_m] for n in names})
    f = np.asarray(frequencies_hz, dtype=float)
    omegas = rad_s_from_hz(f)
    q = exact_response(model, omegas, excitation)
    # The chassis point under the powerplant CG moves by T(c)(G(e) − G(c)) q(c).
    T = model.transfer("chassis", vehicle.powerplant.cg)
    relative_z = q[:, 2] - (q[:, 6:] @ T.T)[:, 2]
    return EngineShake(f, float(amplitude_m), names, relative_z, accelerations(omegas, q[:, 6:]),
                       tuple(m.name for m in model.mounts), _modulus(mount_forces(model, omegas,
                                                                                  q)))
