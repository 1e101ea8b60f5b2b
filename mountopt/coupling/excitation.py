"""Harmonic excitations of the 12-dof vehicle: ``F(ω) = F_s + jω F_v`` at the two CGs.

Three sources, which add up (:meth:`Excitation.__add__`):

* :func:`idle_torque`: the engine's pulsating torque about the crankshaft (eq. 25),
  ``F(e) = [0, 0, 0, T a]`` with ``a`` the torque axis (Y for a transverse engine). From engine
  data, the firing frequency of a four-stroke engine is ``(cylinders / 2) · rpm / 60``
  (:func:`mountopt.model.engine.firing_frequency_hz`).
* :func:`point_load`: a harmonic force f and moment m applied at a point p of either body; at
  the CG it is ``Tᵀ f + [0; m] = [f; r × f + m]`` with ``r = p − G`` (eqs. 5–6).
* :func:`ground_displacement`: imposed displacements d_k of the ground under suspension k
  (road input). The suspension force on the chassis is ``−K̄_k (T_k q(c) − d_k)``, so the
  excitation is ``F(c) = Σ_k T_kᵀ K̄_k d_k`` with ``K̄_k = K_k (1 + jη) + jω C_k``: a stiffness
  part and a viscous part.

Amplitudes are complex (phase ``φ`` as ``e^{jφ}``), SI throughout.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..model.engine import firing_frequency_hz
from ..model.kinematics import transfer_matrix

__all__ = ["Excitation", "idle_torque", "point_load", "ground_displacement", "BODIES"]

BODIES = ("powerplant", "chassis")


def _vehicle(vehicle):
    # Accept a Vehicle, a Problem or a CouplingModel.
    return getattr(vehicle, "vehicle", vehicle)


@dataclass(frozen=True)
class Excitation:
    """Generalized harmonic force on ``[powerplant; chassis]`` at their CGs.

    Parameters
    ----------
    static : (12,) complex array [N, N·m]
        ``F_s``, the frequency-independent part.
    viscous : (12,) complex array [N·s, N·m·s]
        ``F_v``, the part multiplied by jω (viscous suspensions under a ground input).
    description : str
        One line for reports.
    frequency_hz : float or None [Hz]
        The excitation's own frequency when it has one (the firing frequency at idle).
    parts : tuple of dict
        A JSON-ready record of each source.
    """

    static: np.ndarray
    viscous: np.ndarray = field(default_factory=lambda: np.zeros(12, dtype=complex))
    description: str = ""
    frequency_hz: float | None = None
    parts: tuple = ()

    def __post_init__(self):
        for name in ("static", "viscous"):
            value = np.array(getattr(self, name), dtype=complex)
            if value.shape != (12,):
                raise ValueError(f"{name} must have shape (12,), got {value.shape}.")
            value.setflags(write=False)
            object.__setattr__(self, name, value)

    def force(self, omegas) -> np.ndarray:
        """``F(ω) = F_s + jω F_v``: (n_f, 12) complex [N, N·m]."""
        w = np.asarray(omegas, dtype=float)[:, None]
        return self.static[None, :] + 1j * w * self.viscous[None, :]

    @property
    def loads_chassis(self) -> bool:
        """True when the chassis is excited directly (``F(c) ≠ 0``, so ``q0(c) ≠ 0``)."""
        return bool(np.any(self.static[6:] != 0.0) or np.any(self.viscous[6:] != 0.0))

    def __add__(self, other: "Excitation") -> "Excitation":
        if not isinstance(other, Excitation):
            return NotImplemented
        frequencies = {f for f in (self.frequency_hz, other.frequency_hz) if f is not None}
        if len(frequencies) > 1:
            raise ValueError(
                f"cannot add excitations with different own frequencies {sorted(frequencies)} Hz"
            )
        return Excitation(
            self.static + other.static,
            self.viscous + other.viscous,
            " + ".join(d for d in (self.description, other.description) if d),
            frequencies.pop() if frequencies else None,
            self.parts + other.parts,
        )


def idle_torque(vehicle, torque_N_m: float, cylinders: int | None = None,
                rpm: float | None = None, strokes: int = 4, axis=None) -> Excitation:
    """The idle torque about the crankshaft (eq. 25).

    Parameters
    ----------
    vehicle : Vehicle, Problem or CouplingModel
        Gives the default torque axis (``conventions.torque_axis``).
    torque_N_m : float [N·m]
        Amplitude of the pulsating torque.
    cylinders : int, optional
        Number of cylinders; with ``rpm``, sets the firing frequency.
    rpm : float, optional [rev/min]
        Idle speed.
    strokes : {4, 2}
        Engine cycle.
    axis : (3,) array, optional
        Torque axis in R (normalised); default the vehicle's torque axis.

    Returns
    -------
    Excitation
    """
    if (cylinders is None) != (rpm is None):
        raise ValueError("give both cylinders and rpm (for the firing frequency), or neither.")
    a = np.asarray(_vehicle(vehicle).conventions.torque_axis if axis is None else axis, float)
    a = a / np.linalg.norm(a)
    force = np.zeros(12, dtype=complex)
    force[3:6] = torque_N_m * a
    frequency = None if cylinders is None else firing_frequency_hz(cylinders, rpm, strokes)
    description = f"idle torque {torque_N_m:g} N·m about {np.round(a, 4).tolist()}"
    if frequency is not None:
        description += (f", {cylinders} cylinders at {rpm:g} rpm "
                        f"(firing frequency {frequency:g} Hz)")
    part = {"kind": "idle_torque", "torque_N_m": float(torque_N_m), "axis": a.tolist(),
            "cylinders": cylinders, "rpm": None if rpm is None else float(rpm),
            "strokes": int(strokes), "frequency_hz": frequency}
    return Excitation(force, description=description, frequency_hz=frequency, parts=(part,))


def point_load(vehicle, body: str, point, force=(0.0, 0.0, 0.0), moment=(0.0, 0.0, 0.0),
               phase_rad: float = 0.0) -> Excitation:
    """A harmonic force and moment applied at a point of one body.

    Parameters
    ----------
    vehicle : Vehicle, Problem or CouplingModel
    body : {"powerplant", "chassis"}
    point : (3,) array [m]
        Point of application in R.
    force : (3,) array [N]
    moment : (3,) array [N·m]
    phase_rad : float [rad]
        Common phase of the force and moment.

    Returns
    -------
    Excitation
    """
    if body not in BODIES:
        raise ValueError(f"Bad value of body: {body!r}. Valid options are {BODIES}.")
    v = _vehicle(vehicle)
    if body == "chassis" and v.chassis is None:
        raise ValueError("a load on the chassis needs a vehicle with a chassis.")
    cg = v.powerplant.cg if body == "powerplant" else v.chassis.body.cg
    point = np.asarray(point, dtype=float)
    f = np.asarray(force, dtype=float)
    m = np.asarray(moment, dtype=float)
    generalized = np.asarray(transfer_matrix(point - cg)).T @ f + np.concatenate([np.zeros(3), m])
    full = np.zeros(12, dtype=complex)
    offset = 0 if body == "powerplant" else 6
    full[offset:offset + 6] = generalized * np.exp(1j * phase_rad)
    description = f"load on the {body} at {np.round(point, 4).tolist()} m"
    part = {"kind": "point_load", "body": body, "point_m": point.tolist(), "force_N": f.tolist(),
            "moment_N_m": m.tolist(), "phase_rad": float(phase_rad)}
    return Excitation(full, description=description, parts=(part,))


def ground_displacement(vehicle, displacements: dict) -> Excitation:
    """Imposed ground displacements under the suspensions (road input).

    Parameters
    ----------
    vehicle : Vehicle, Problem or CouplingModel
        Must have a chassis with suspensions.
    displacements : dict
        Suspension name → (3,) complex displacement amplitude in R [m].

    Returns
    -------
    Excitation
    """
    v = _vehicle(vehicle)
    if v.chassis is None:
        raise ValueError("a ground displacement needs a vehicle with a chassis.")
    by_name = {s.name: s for s in v.chassis.suspensions}
    static = np.zeros(12, dtype=complex)
    viscous = np.zeros(12, dtype=complex)
    parts = []
    for name, d in displacements.items():
        if name not in by_name:
            raise ValueError(f"Bad suspension name {name!r}. Valid options are {list(by_name)}.")
        s = by_name[name]
        d = np.asarray(d, dtype=complex)
        T = np.asarray(transfer_matrix(np.asarray(s.position) - v.chassis.body.cg))
        static[6:] += T.T @ ((1.0 + 1j * s.loss_factor) * (np.asarray(s.stiffness) @ d))
        viscous[6:] += T.T @ (np.asarray(s.damping) @ d)
        parts.append({"kind": "ground_displacement", "suspension": name,
                      "amplitude_m": np.abs(d).tolist(), "phase_rad": np.angle(d).tolist()})
    description = f"ground displacement under {', '.join(displacements)}"
    return Excitation(static, viscous, description, None, tuple(parts))
