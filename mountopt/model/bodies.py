"""Immutable model objects: rigid bodies, mounts, suspensions and the vehicle.

All values are SI (m, kg, kg·m², N/m, N·s/m, rad). Arrays are copied and made read-only, so a
model object never changes after construction; derive variants with :func:`dataclasses.replace`
or the ``with_*`` helpers.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from ..conventions import (
    DEFAULT_CHASSIS_MODE_NAMES,
    DEFAULT_EULER_SEQUENCE,
    DEFAULT_MODE_NAMES,
    DEFAULT_PRODUCT_OF_INERTIA,
    DEFAULT_TORQUE_AXIS,
    DOF_KEYS,
)
from ..errors import ModelError
from .curves import MountCharacteristic
from .dynamic import TWO_PI, ConstantStiffness, DynamicStiffness
from .kinematics import euler_rotation

__all__ = [
    "Conventions",
    "RigidBody",
    "Mount",
    "Suspension",
    "Chassis",
    "Vehicle",
    "inertia_problem",
    "rotation_problem",
]


def _frozen_array(value, shape, name):
    array = np.array(value, dtype=float)
    if array.shape != shape:
        raise ModelError(f"{name} must have shape {shape}, got {array.shape}.")
    if not np.all(np.isfinite(array)):
        raise ModelError(f"{name} must be finite, got {array.tolist()}.")
    array.setflags(write=False)
    return array


def inertia_problem(inertia: np.ndarray) -> str | None:
    """Describe why an inertia tensor is not physical, or return None if it is.

    A physical tensor is symmetric positive definite and its principal moments satisfy the
    triangle inequality ``I1 + I2 ≥ I3`` (for every permutation).
    """
    J = np.asarray(inertia, dtype=float)
    if not np.allclose(J, J.T, rtol=1e-12, atol=1e-12 * max(1.0, np.abs(J).max())):
        return "the inertia tensor must be symmetric"
    principal = np.linalg.eigvalsh(J)
    if principal[0] <= 0.0:
        return (
            "the inertia tensor must be positive definite; its principal moments are "
            f"{np.round(principal, 6).tolist()} kg·m²"
        )
    # Allow round-off on bodies that are (nearly) flat plates, where I1 + I2 = I3 exactly.
    if principal[0] + principal[1] < principal[2] * (1.0 - 1e-9):
        return (
            "the principal moments must satisfy the triangle inequality I1 + I2 ≥ I3; got "
            f"{np.round(principal, 6).tolist()} kg·m²"
        )
    return None


def rotation_problem(rotation: np.ndarray) -> str | None:
    """Describe why a matrix is not a proper rotation, or return None if it is."""
    R = np.asarray(rotation, dtype=float)
    if not np.allclose(R @ R.T, np.eye(3), atol=1e-6):
        return "the direction-cosine matrix must be orthogonal (Π Πᵀ = I to 1e-6)"
    if np.linalg.det(R) < 0.0:
        return "the direction-cosine matrix must be a proper rotation (det = +1), not a reflection"
    return None


@dataclass(frozen=True)
class Conventions:
    """The conventions a vehicle was described with (see :mod:`mountopt.conventions`).

    Parameters
    ----------
    euler_sequence : str
        Default Euler sequence of the mounts, ``"ZYZ"`` or ``"ZYX"``.
    product_of_inertia : str
        ``"integral"`` (file gives ``∫xy dm``, tensor holds ``−Ixy``) or ``"tensor"``.
    torque_axis : (3,) array
        Unit vector of the crankshaft (torque) axis in R.
    mode_names : dict
        Name of each dof key (``x, y, z, rx, ry, rz``) used for the powerplant's mode labels.
    chassis_mode_names : dict
        The same for the chassis (default: vehicle language, ``conventions.DEFAULT_CHASSIS_MODE_NAMES``).
    """

    euler_sequence: str = DEFAULT_EULER_SEQUENCE
    product_of_inertia: str = DEFAULT_PRODUCT_OF_INERTIA
    torque_axis: np.ndarray = field(default_factory=lambda: np.array(DEFAULT_TORQUE_AXIS))
    mode_names: dict = field(default_factory=lambda: dict(DEFAULT_MODE_NAMES))
    chassis_mode_names: dict = field(default_factory=lambda: dict(DEFAULT_CHASSIS_MODE_NAMES))

    def __post_init__(self):
        axis = _frozen_array(self.torque_axis, (3,), "torque_axis")
        norm = float(np.linalg.norm(axis))
        if norm == 0.0:
            raise ModelError("torque_axis must be a non-zero vector.")
        object.__setattr__(self, "torque_axis", _frozen_array(axis / norm, (3,), "torque_axis"))
        for attr in ("mode_names", "chassis_mode_names"):
            missing = [k for k in DOF_KEYS if k not in getattr(self, attr)]
            if missing:
                raise ModelError(f"{attr} lacks names for {missing}.")


@dataclass(frozen=True)
class RigidBody:
    """A rigid body: mass, centre of gravity and inertia tensor.

    Parameters
    ----------
    mass : float [kg]
    cg : (3,) array [m]
        Centre of gravity G in R.
    inertia : (3, 3) array [kg·m²]
        Inertia tensor about G, in the axes of R (off-diagonal entries are the tensor's,
        i.e. ``−∫xy dm``).
    """

    mass: float
    cg: np.ndarray
    inertia: np.ndarray

    def __post_init__(self):
        if not np.isfinite(self.mass) or self.mass <= 0.0:
            raise ModelError(f"mass must be a positive finite number, got {self.mass!r} kg.")
        object.__setattr__(self, "mass", float(self.mass))
        object.__setattr__(self, "cg", _frozen_array(self.cg, (3,), "cg"))
        inertia = _frozen_array(self.inertia, (3, 3), "inertia")
        problem = inertia_problem(inertia)
        if problem:
            raise ModelError(problem + ".")
        # Accepted asymmetry is round-off (e.g. R J Rᵀ); store the exactly symmetric tensor so
        # that M is symmetric. A symmetric input is kept bit for bit.
        object.__setattr__(self, "inertia",
                           _frozen_array(0.5 * (inertia + inertia.T), (3, 3), "inertia"))


@dataclass(frozen=True)
class Mount:
    """An elastic mount between powerplant and chassis (paper eqs. 1–2).

    Parameters
    ----------
    name : str
    position : (3,) array [m]
        Elastic centre in R.
    rotation : (3, 3) array
        Π: rows are the local u, v, w axes in R.
    stiffness : (3,) array [N/m]
        Local (k_u, k_v, k_w).
    damping : (3,) array [N·s/m]
        Local viscous coefficients (c_u, c_v, c_w); zeros when the mount uses a loss factor.
    loss_factor : float [-]
        Hysteretic loss factor η: the mount's complex stiffness is ``K (1 + jη)``.
    euler_angles : (3,) array [rad] or None
        The Euler angles Π was built from, kept so that files round-trip and the optimiser can
        vary them; None when Π was given as direction cosines.
    euler_sequence : str or None
        Sequence of ``euler_angles``.
    characteristic : MountCharacteristic or None
        Static force–deflection law per local axis (:mod:`mountopt.model.curves`), used by the
        load cases (:mod:`mountopt.loads`). None: linear at ``stiffness``, dynamic = static. On a
        tabulated axis ``stiffness`` holds the dynamic rate at δ = 0.
    dynamic : tuple of 3 (DynamicStiffness or None), or None
        Frequency-dependent model per local axis (u, v, w) (:mod:`mountopt.model.dynamic`);
        None (default) or a None entry keeps the constant complex spring of ``stiffness``,
        ``damping`` and ``loss_factor``.
    reference_frequency_hz : float or None [Hz]
        Needed when an axis is dynamic: the frequency ``f_ref`` at which the dynamic axes are
        represented to every constant-spring path (modes, TRA, energy, the optimisers'
        eigenvalue rows). On a dynamic axis ``stiffness`` is **derived**, ``Re K*(f_ref)``, and
        ``damping`` is ``Im K*(f_ref) / (2π f_ref)``, the viscous damping with the same loss at
        ``f_ref``; values passed for those axes are replaced. So ``K + jωC`` equals ``K*(f_ref)``
        at ``f_ref`` on every axis. A mount with a dynamic axis has ``loss_factor = 0`` (give a
        constant axis's loss factor as ``ConstantStiffness(rate, loss_factor=η)``).
    """

    name: str
    position: np.ndarray
    rotation: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray = field(default_factory=lambda: np.zeros(3))
    loss_factor: float = 0.0
    euler_angles: np.ndarray | None = None
    euler_sequence: str | None = None
    characteristic: MountCharacteristic | None = None
    dynamic: tuple | None = None
    reference_frequency_hz: float | None = None

    def __post_init__(self):
        if self.characteristic is not None and not isinstance(self.characteristic,
                                                              MountCharacteristic):
            raise ModelError(f"mount {self.name!r}: characteristic must be a "
                             "MountCharacteristic or None.")
        object.__setattr__(self, "position", _frozen_array(self.position, (3,), "position"))
        rotation = _frozen_array(self.rotation, (3, 3), "rotation")
        problem = rotation_problem(rotation)
        if problem:
            raise ModelError(f"mount {self.name!r}: {problem}.")
        object.__setattr__(self, "rotation", rotation)
        for attr in ("stiffness", "damping"):
            value = _frozen_array(getattr(self, attr), (3,), attr)
            if np.any(value < 0.0):
                raise ModelError(f"mount {self.name!r}: {attr} must be ≥ 0, got {value.tolist()}.")
            object.__setattr__(self, attr, value)
        if not np.isfinite(self.loss_factor) or self.loss_factor < 0.0:
            raise ModelError(f"mount {self.name!r}: loss_factor must be ≥ 0.")
        object.__setattr__(self, "loss_factor", float(self.loss_factor))
        if self.euler_angles is not None:
            object.__setattr__(
                self, "euler_angles", _frozen_array(self.euler_angles, (3,), "euler_angles")
            )
        self._derive_dynamic_axes()

    def _derive_dynamic_axes(self):
        """Check ``dynamic`` and derive the rate and damping of its axes at ``f_ref``."""
        if self.dynamic is None:
            return
        dynamic = tuple(self.dynamic)
        if len(dynamic) != 3 or not all(d is None or isinstance(d, DynamicStiffness)
                                        for d in dynamic):
            raise ModelError(f"mount {self.name!r}: dynamic must hold 3 entries (u, v, w), each "
                             "a DynamicStiffness or None.")
        if all(d is None for d in dynamic):
            object.__setattr__(self, "dynamic", None)
            return
        object.__setattr__(self, "dynamic", dynamic)
        f_ref = self.reference_frequency_hz
        if f_ref is None or not np.isfinite(f_ref) or f_ref <= 0.0:
            raise ModelError(f"mount {self.name!r}: a dynamic axis needs a reference frequency "
                             f"> 0 Hz, got {f_ref!r}.")
        object.__setattr__(self, "reference_frequency_hz", float(f_ref))
        if self.loss_factor:
            raise ModelError(f"mount {self.name!r}: a mount with a dynamic axis has no mount-wide "
                             "loss factor; give each constant axis its own constant model.")
        stiffness, damping = self.stiffness.copy(), self.damping.copy()
        for axis, model in enumerate(dynamic):
            if model is None:
                continue
            K = complex(model.complex_stiffness(np.array([f_ref]))[0])
            if K.real < 0.0:
                raise ModelError(f"mount {self.name!r}: axis {'uvw'[axis]} has a negative "
                                 f"rate Re K* = {K.real:.6g} N/m at the reference frequency "
                                 f"{f_ref:g} Hz.")
            stiffness[axis], damping[axis] = K.real, K.imag / (TWO_PI * f_ref)
        object.__setattr__(self, "stiffness", _frozen_array(stiffness, (3,), "stiffness"))
        object.__setattr__(self, "damping", _frozen_array(damping, (3,), "damping"))

    @property
    def is_dynamic(self) -> bool:
        """True when at least one local axis has a frequency-dependent model."""
        return self.dynamic is not None

    def axis_model(self, axis: int) -> DynamicStiffness:
        """The model of local axis ``axis`` (0, 1, 2 = u, v, w): its dynamic one, or the
        constant ``ConstantStiffness(k, η, c)`` of ``stiffness``, ``loss_factor``, ``damping``."""
        if self.dynamic is not None and self.dynamic[axis] is not None:
            return self.dynamic[axis]
        return ConstantStiffness(rate=self.stiffness[axis], loss_factor=self.loss_factor,
                                 damping=self.damping[axis])

    def local_complex_stiffness(self, frequency_hz) -> np.ndarray:
        """``K*(f)`` of the three local axes [N/m], shape ``(n, 3)`` for ``n`` frequencies [Hz].

        Without a dynamic axis this is today's ``k (1 + jη) + jωc`` per axis.
        """
        f = np.atleast_1d(np.asarray(frequency_hz, dtype=float))
        return np.stack([self.axis_model(a).complex_stiffness(f) for a in range(3)], axis=1)

    @classmethod
    def from_euler(cls, name, position, sequence, angles, stiffness, **kwargs) -> "Mount":
        """Build a mount whose orientation is given by Euler angles [rad]."""
        rotation = euler_rotation(sequence, np.asarray(angles, dtype=float))
        return cls(
            name=name,
            position=position,
            rotation=rotation,
            stiffness=stiffness,
            euler_angles=np.asarray(angles, dtype=float),
            euler_sequence=sequence,
            **kwargs,
        )

    def with_position(self, position) -> "Mount":
        """A copy at another elastic-centre position [m]."""
        return dataclasses.replace(self, position=position)

    def with_stiffness(self, stiffness) -> "Mount":
        """A copy with other local stiffnesses [N/m]."""
        return dataclasses.replace(self, stiffness=stiffness)

    def with_euler(self, angles, sequence: str | None = None) -> "Mount":
        """A copy with other Euler angles [rad] (same sequence unless one is given)."""
        sequence = sequence or self.euler_sequence or DEFAULT_EULER_SEQUENCE
        return dataclasses.replace(
            self,
            rotation=euler_rotation(sequence, np.asarray(angles, dtype=float)),
            euler_angles=angles,
            euler_sequence=sequence,
        )


@dataclass(frozen=True)
class Suspension:
    """A suspension spring–damper between a chassis point and the ground.

    Parameters
    ----------
    name : str
    position : (3,) array [m]
        Contact point s_k on the chassis, in R.
    stiffness : (3, 3) array [N/m]
        Stiffness matrix in R (diagonal for a suspension given per axis).
    damping : (3, 3) array [N·s/m]
        Viscous damping matrix in R.
    loss_factor : float [-]
        Hysteretic loss factor.
    """

    name: str
    position: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray = field(default_factory=lambda: np.zeros((3, 3)))
    loss_factor: float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "position", _frozen_array(self.position, (3,), "position"))
        for attr in ("stiffness", "damping"):
            value = np.array(getattr(self, attr), dtype=float)
            if value.shape == (3,):
                value = np.diag(value)
            value = _frozen_array(value, (3, 3), attr)
            if np.linalg.eigvalsh(0.5 * (value + value.T))[0] < -1e-9 * max(1.0, np.abs(value).max()):
                raise ModelError(f"suspension {self.name!r}: {attr} must be positive semi-definite.")
            object.__setattr__(self, attr, value)
        if not np.isfinite(self.loss_factor) or self.loss_factor < 0.0:
            raise ModelError(f"suspension {self.name!r}: loss_factor must be ≥ 0.")
        object.__setattr__(self, "loss_factor", float(self.loss_factor))


@dataclass(frozen=True)
class Chassis:
    """The car body as a rigid body on its suspensions.

    Parameters
    ----------
    body : RigidBody
    suspensions : tuple of Suspension
    """

    body: RigidBody
    suspensions: tuple = ()

    def __post_init__(self):
        object.__setattr__(self, "suspensions", tuple(self.suspensions))


@dataclass(frozen=True)
class Vehicle:
    """A powerplant on mounts, optionally on a chassis on suspensions.

    Parameters
    ----------
    name : str
    powerplant : RigidBody
    mounts : tuple of Mount
    chassis : Chassis or None
        None models the powerplant on a rigid, fixed chassis only (6 dof).
    conventions : Conventions
    metadata : dict
        Free-form provenance (source, description), carried into outputs.
    """

    name: str
    powerplant: RigidBody
    mounts: tuple
    chassis: Chassis | None = None
    conventions: Conventions = field(default_factory=Conventions)
    metadata: dict = field(default_factory=dict)

    def __post_init__(self):
        object.__setattr__(self, "mounts", tuple(self.mounts))
        if not self.mounts:
            raise ModelError("a vehicle needs at least one mount.")
        names = [m.name for m in self.mounts]
        if len(set(names)) != len(names):
            raise ModelError(f"mount names must be unique, got {names}.")

    @property
    def has_chassis(self) -> bool:
        """True when the vehicle has a chassis (12-dof coupled model available)."""
        return self.chassis is not None

    def mount(self, name: str) -> Mount:
        """The mount called ``name``."""
        for m in self.mounts:
            if m.name == name:
                return m
        raise KeyError(f"no mount named {name!r}; mounts are {[m.name for m in self.mounts]}")

    def with_mounts(self, mounts) -> "Vehicle":
        """A copy with another set of mounts."""
        return dataclasses.replace(self, mounts=tuple(mounts))

    def replace_mount(self, name: str, **changes) -> "Vehicle":
        """A copy where mount ``name`` has the given fields replaced.

        Π follows the Euler angles: changing ``euler_angles`` or ``euler_sequence`` rebuilds
        ``rotation``, and a new ``rotation`` alone drops the Euler angles it no longer matches.
        """
        mount = self.mount(name)
        if "rotation" not in changes and {"euler_angles", "euler_sequence"} & changes.keys():
            angles = changes.get("euler_angles", mount.euler_angles)
            if angles is None:
                raise ModelError(f"mount {name!r} has direction cosines, no Euler angles; "
                                 "give euler_angles too.")
            sequence = (changes.get("euler_sequence", mount.euler_sequence)
                        or DEFAULT_EULER_SEQUENCE)
            changes = {**changes, "euler_sequence": sequence,
                       "rotation": euler_rotation(sequence, np.asarray(angles, dtype=float))}
        elif "rotation" in changes and "euler_angles" not in changes:
            changes = {"euler_angles": None, "euler_sequence": None, **changes}
        replaced = dataclasses.replace(mount, **changes)
        return self.with_mounts(replaced if m.name == name else m for m in self.mounts)
