"""Systems whose mounts have a frequency-dependent stiffness K*(ω) per local axis (issue 14).

A mount axis with a dynamic model (``Mount.dynamic``, ``docs/frequency-dependent.md``) adds to
the 12×12 complex stiffness of eq. (10) the rank-one term ``k*(ω) g gᵀ``: ``g`` maps the dofs to
the axis' deflection ``δ = πᵀ (T(e) q(e) − T(c) q(c))`` (eqs. 5–7), π the axis in R. The unit
term ``U = g gᵀ`` is built once per axis by the one assembly (:func:`mount_blocks` on
``Πᵀ diag(e_axis) Π``), so for every frequency

    K̄(ω) = K₀ + jH₀ + jωC₀ + Σ_t k*_t(ω) U_t                               (eq. 10 per ω)

with ``K₀, H₀, C₀`` the vehicle without its dynamic axes (:func:`mountopt.model.systems.
vehicle_matrices`, unchanged). Axes whose model has no internal state (a constant rate with a
loss factor or viscous damping: ``K*(s) = d0 + d1 s``) are folded into ``K₀, H₀, C₀`` exactly,
so that such a vehicle *is* a constant system and every fast path of today applies.

For rational models ``K*(s) = d0 + d1 s + cᵀ(sI − a)⁻¹ b`` (``RationalModel``) the system is a
linear time-invariant one with extra states: :func:`augmented_state_space`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from ..lapack import eigh

from ..errors import ModelError
from ..model.assembly import coupled_matrix, mount_blocks, mount_global_matrix
from ..model.bodies import Vehicle
from ..model.dynamic import ConstantStiffness
from ..model.systems import MechanicalSystem, VehicleMatrices, vehicle_matrices

__all__ = ["AXES", "AxisTerm", "DynamicVehicle", "FrequencyDependentSystem",
           "AugmentedStateSpace", "dynamic_vehicle", "has_dynamic_mounts", "rational_of",
           "rational_at", "SYSTEMS"]

AXES = ("u", "v", "w")
SYSTEMS = ("grounded", "blocked_chassis", "coupled")


def rational_of(model):
    """The model's :class:`~mountopt.model.dynamic.RationalModel`, or None.

    ``K*(s) = d0 + d1 s + cᵀ(sI − a)⁻¹ b``; a raw table or a hysteretic loss factor has none and
    is evaluated per frequency only (``DynamicStiffness.rational``).
    """
    return model.rational()


def _states(r) -> int:
    return int(r.order)


def rational_at(r, s) -> np.ndarray:
    """``K*(s) = d0 + d1 s + cᵀ(sI − a)⁻¹ b`` at complex Laplace values ``s`` [rad/s].

    Parameters
    ----------
    r : RationalModel
        ``a`` (n_z, n_z), ``b`` (n_z,), ``c`` (n_z,) [SI], ``d0`` [N/m], ``d1`` [N·s/m].
    s : complex or (n_s,) complex array [rad/s]

    Returns
    -------
    complex (n_s,) array [N/m]
    """
    s = np.atleast_1d(np.asarray(s, dtype=complex))
    out = complex(r.d0) + complex(r.d1) * s
    n_z = _states(r)
    if n_z:
        a = np.asarray(r.a, dtype=float).reshape(n_z, n_z)
        b = np.asarray(r.b, dtype=float).reshape(n_z)
        c = np.asarray(r.c, dtype=float).reshape(n_z)
        pencil = s[:, None, None] * np.eye(n_z) - a  # a direct solve: exact even if a is defective
        out = out + np.linalg.solve(pencil, np.broadcast_to(b[:, None], (s.size, n_z, 1)))[
            ..., 0] @ c
    return out


@dataclass(frozen=True)
class AxisTerm:
    """One mount axis with a frequency-dependent model.

    Attributes
    ----------
    mount : str
    axis : str
        ``"u"``, ``"v"`` or ``"w"``.
    direction : (3,) array
        The axis π in R (a row of Π).
    model : object
        Has ``complex_stiffness(frequency_hz)`` → complex [N/m] (and ``rational()`` if rational).
    unit : VehicleMatrices-like tuple
        ``(U_e, U_ec, U_c)``: the axis' unit term ``g gᵀ`` in the blocks of eq. (10) (``U_ec``
        and ``U_c`` None without a chassis).
    """

    mount: str
    axis: str
    direction: np.ndarray
    model: object
    unit: tuple

    @property
    def label(self) -> str:
        """``"front w"``: mount and axis."""
        return f"{self.mount} {self.axis}"

    def stiffness(self, frequencies_hz) -> np.ndarray:
        """``K*(f)`` [N/m] at real frequencies [Hz]: (n_f,) complex."""
        f = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
        return np.broadcast_to(np.asarray(self.model.complex_stiffness(f), dtype=complex),
                               f.shape)

    @cached_property
    def rational(self):
        """The :class:`RationalModel` of the axis, or None (see :func:`rational_of`)."""
        return rational_of(self.model)


def _unit_blocks(vehicle: Vehicle, mount, axis: int) -> tuple:
    unit = np.zeros(3)
    unit[axis] = 1.0
    cg_c = None if vehicle.chassis is None else vehicle.chassis.body.cg
    return mount_blocks(vehicle.powerplant.cg, cg_c, [mount.position],
                        [mount_global_matrix(mount.rotation, unit)])


def has_dynamic_mounts(vehicle: Vehicle) -> bool:
    """True when some mount has a frequency-dependent model on some axis."""
    return any(m.is_dynamic for m in vehicle.mounts)


def _constant_form(model):
    """``(k, η, c)`` of a model ``K* = k (1 + jη) + jωc`` that does not depend on ω otherwise
    (a :class:`ConstantStiffness`, a rational model without states), or None."""
    if isinstance(model, ConstantStiffness):
        return float(model.rate), float(model.loss_factor), float(model.damping)
    r = model.rational()
    if r is not None and r.order == 0:
        return float(r.d0), 0.0, float(r.d1)
    return None


def _fold(matrices: VehicleMatrices, unit: tuple, d0: complex, d1: float) -> VehicleMatrices:
    """Add ``(d0 + d1 s) g gᵀ`` to the constant blocks: K += Re d0 U, H += Im d0 U, C += d1 U."""
    changes = {}
    for suffix, U in zip(("e", "ec", "c"), unit):
        if U is None:
            continue
        changes[f"K_{suffix}"] = getattr(matrices, f"K_{suffix}") + d0.real * U
        changes[f"H_{suffix}"] = getattr(matrices, f"H_{suffix}") + d0.imag * U
        changes[f"C_{suffix}"] = getattr(matrices, f"C_{suffix}") + d1 * U
    return dataclasses.replace(matrices, **changes)


@dataclass(frozen=True)
class DynamicVehicle:
    """A vehicle split into its constant part and its frequency-dependent mount axes.

    Build it with :func:`dynamic_vehicle`.

    Attributes
    ----------
    vehicle : Vehicle
        As given (its mounts' ``stiffness`` is not used on the dynamic axes).
    matrices : VehicleMatrices
        The blocks of eq. (10) of everything that does not depend on frequency: the vehicle
        without its dynamic axes, plus the axes whose model is ``d0 + d1 s`` (folded exactly).
    terms : tuple of AxisTerm
        The axes whose stiffness depends on frequency.
    reference_hz : tuple of float [Hz]
        Per term, the frequency at which its K* is frozen for the reference modes (its mount's
        ``reference_frequency_hz``).
    constant_local : dict
        Mount name → ``(k', k'', c)``, each (3,) [N/m, N/m, N·s/m]: the mount's constant local
        complex rate ``k' + j k'' + jω c`` per axis (zero on its frequency-dependent axes).
    """

    vehicle: Vehicle
    matrices: VehicleMatrices
    terms: tuple
    reference_hz: tuple
    constant_local: dict = dataclasses.field(default_factory=dict)

    @property
    def is_constant(self) -> bool:
        """True when no axis depends on frequency (the constant system is exact)."""
        return not self.terms

    @property
    def is_rational(self) -> bool:
        """True when every frequency-dependent axis has a rational model (state space exact)."""
        return all(t.rational is not None for t in self.terms)

    def system(self, name: str) -> "FrequencyDependentSystem":
        """``"grounded"``, ``"blocked_chassis"`` or ``"coupled"`` with K*(ω) on each axis."""
        base = self.matrices.system(name)
        units = []
        for t in self.terms:
            U_e, U_ec, U_c = t.unit
            units.append({"grounded": U_e, "blocked_chassis": U_c}.get(name)
                         if name != "coupled" else coupled_matrix(U_e, U_ec, U_c))
        units = np.array(units, dtype=float).reshape(len(self.terms), base.size, base.size)
        return FrequencyDependentSystem.build(base, units, self.terms, self.reference_hz)

    @property
    def common_reference_hz(self) -> float | None:
        """The reference frequency of every term when they share one, else None."""
        found = set(self.reference_hz)
        return found.pop() if len(found) == 1 else None


def dynamic_vehicle(vehicle, models: dict | None = None,
                    reference_hz: float | None = None) -> DynamicVehicle:
    """Split a vehicle into constant blocks and frequency-dependent axis terms.

    Parameters
    ----------
    vehicle : Vehicle or Problem
    models : dict, optional
        ``{(mount name, axis "u"|"v"|"w"): model}``; replaces ``Mount.dynamic`` (for studies in
        Python, and the tests). Default: each mount's ``dynamic`` per-axis tuple.
    reference_hz : float, optional [Hz]
        Frequency at which every K* is frozen for the reference modes (> 0); default each
        mount's ``reference_frequency_hz``.

    Returns
    -------
    DynamicVehicle

    Raises
    ------
    ModelError
        A model for a mount or axis that does not exist.
    """
    vehicle = getattr(vehicle, "vehicle", vehicle)
    if models is None:
        models = {}
        for m in vehicle.mounts:
            for axis, model in zip(AXES, getattr(m, "dynamic", None) or (None,) * 3):
                if model is not None:
                    models[(m.name, axis)] = model
    names = {m.name: m for m in vehicle.mounts}
    for mount, axis in models:
        if mount not in names or axis not in AXES:
            raise ModelError(f"no mount axis ({mount!r}, {axis!r}): mounts are {list(names)}, "
                             f"axes {list(AXES)}")
    if reference_hz is not None and not reference_hz > 0.0:
        raise ModelError(f"reference_hz must be > 0 Hz, got {reference_hz!r}")
    # Each mount's constant axes (its own and those whose model is d0 + d1 s) become a plain
    # mount, assembled by the one walk as today; only a loss factor that differs between its
    # axes (not expressible as one mount-wide η) is folded in afterwards, H += η k U.
    constant_mounts, folds, terms, references, local = [], [], [], [], {}
    for m in vehicle.mounts:
        k, c = np.array(m.stiffness, dtype=float), np.array(m.damping, dtype=float)
        eta = np.full(3, m.loss_factor)
        dynamic_axes = []
        for i, axis in enumerate(AXES):
            model = models.get((m.name, axis))
            if model is None:
                continue
            constant = _constant_form(model)
            if constant is None:
                dynamic_axes.append(i)
                k[i] = c[i] = eta[i] = 0.0
            else:
                k[i], eta[i], c[i] = constant
        etas = set(eta[k != 0.0].tolist())
        shared = etas.pop() if len(etas) == 1 else 0.0
        for i in range(3):
            if k[i] and eta[i] != shared:
                folds.append((m, i, complex(0.0, (eta[i] - shared) * k[i])))
        local[m.name] = (k.copy(), eta * k, c.copy())
        # dynamic=None: otherwise the mount derives those axes' rates from the models again
        constant_mounts.append(dataclasses.replace(m, stiffness=k, damping=c, loss_factor=shared,
                                                   dynamic=None))
        for i in dynamic_axes:
            axis = AXES[i]
            f_ref = reference_hz if reference_hz is not None else m.reference_frequency_hz
            if f_ref is None:
                raise ModelError(f"mount {m.name!r} axis {axis}: a frequency-dependent model "
                                 "needs a reference frequency (reference_hz)")
            terms.append(AxisTerm(m.name, axis, np.asarray(m.rotation)[i],
                                  models[(m.name, axis)], _unit_blocks(vehicle, m, i)))
            references.append(float(f_ref))
    matrices = vehicle_matrices(dataclasses.replace(vehicle, mounts=tuple(constant_mounts)))
    for m, i, d0 in folds:
        matrices = _fold(matrices, _unit_blocks(vehicle, m, i), d0, 0.0)
    return DynamicVehicle(vehicle, matrices, tuple(terms), tuple(references), local)


@dataclass(frozen=True)
class FrequencyDependentSystem(MechanicalSystem):
    """A :class:`MechanicalSystem` whose complex stiffness depends on frequency.

    ``K``, ``H`` and ``C`` are the **reference** system: every K*(ω) frozen at
    ``reference_hz`` (``K`` its real part, ``H`` its imaginary part, ``C`` the constant viscous
    part), so that the undamped modal analysis of it gives the modes at the reference frequency.
    :meth:`dynamic_stiffness` is the true ``K̄(ω) − ω² M``.

    Attributes
    ----------
    base : MechanicalSystem
        The frequency-independent part ``K₀ + jH₀ + jωC₀``.
    units : (n_t, n, n) array
        ``U_t = g_t g_tᵀ`` of each term, in this system's dofs.
    terms : tuple of AxisTerm
    reference_hz : tuple of float [Hz]
        Per term, where it is frozen for ``K`` and ``H``.
    """

    base: MechanicalSystem = None
    units: np.ndarray = None
    terms: tuple = ()
    reference_hz: tuple = ()
    frequency_dependent = True

    @classmethod
    def build(cls, base: MechanicalSystem, units: np.ndarray, terms: tuple,
              reference_hz: tuple) -> "FrequencyDependentSystem":
        k = np.array([t.stiffness([f])[0] for t, f in zip(terms, reference_hz)], dtype=complex)
        K = base.K + np.tensordot(k.real, units, axes=1)
        H = base.H + np.tensordot(k.imag, units, axes=1)
        return cls(base.name, base.M, K, base.C, H, base.dof_labels, base=base, units=units,
                   terms=terms, reference_hz=tuple(reference_hz))

    @property
    def common_reference_hz(self) -> float | None:
        """The reference frequency of every term when they share one, else None."""
        found = set(self.reference_hz)
        return found.pop() if len(found) == 1 else None

    def axis_stiffness(self, frequencies_hz) -> np.ndarray:
        """``K*_t(f)`` of every term: (n_f, n_t) complex [N/m]."""
        f = np.atleast_1d(np.asarray(frequencies_hz, dtype=float))
        if not self.terms:
            return np.zeros((f.size, 0), dtype=complex)
        return np.stack([t.stiffness(f) for t in self.terms], axis=1)

    def stiffness(self, omegas) -> np.ndarray:
        """``K̄(ω) = K₀ + jH₀ + jωC₀ + Σ K*_t(ω) U_t``: (n_f, n, n) complex [N/m…]."""
        w = np.atleast_1d(np.asarray(omegas, dtype=float))
        k = self.axis_stiffness(w / (2.0 * np.pi))
        b = self.base
        return (b.K + 1j * b.H + 1j * w[:, None, None] * b.C
                + np.tensordot(k, self.units, axes=([1], [0])))

    def stiffness_at(self, s) -> np.ndarray:
        """``K̄(s)`` at complex Laplace values (rational terms only): (n_s, n, n) complex."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        k = np.stack([rational_at(t.rational, s) for t in self.terms], axis=1) if self.terms \
            else np.zeros((s.size, 0), dtype=complex)
        b = self.base
        return (b.K + 1j * b.H + s[:, None, None] * b.C
                + np.tensordot(k, self.units, axes=([1], [0])))

    def dynamic_stiffness(self, omega):
        """``K̄(ω) − ω² M`` for one or many angular frequencies [rad/s]: (n, n) or (n_f, n, n)."""
        scalar = np.ndim(omega) == 0
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        Z = self.stiffness(w) - (w**2)[:, None, None] * self.M
        return Z[0] if scalar else Z

    def reference(self) -> MechanicalSystem:
        """The constant system at ``reference_hz`` (for the reference modes)."""
        return MechanicalSystem(self.name, self.M, self.K, self.C, self.H, self.dof_labels)

    @cached_property
    def is_rational(self) -> bool:
        """True when every term is rational (:meth:`state_space` is exact)."""
        return all(t.rational is not None for t in self.terms)

    def state_space(self) -> "AugmentedStateSpace":
        """The augmented first-order system (rational terms only), see :func:`augmented_state_space`."""
        return augmented_state_space(self)


def _inverse_sqrt(M: np.ndarray) -> np.ndarray:
    d, U = eigh(M)
    return (U / np.sqrt(d)) @ U.T


@dataclass(frozen=True)
class AugmentedStateSpace:
    """``ẏ = A y + B F``, ``q = L y[:n]``: a system with rational mounts in first-order form.

    State ``y = [q̃, q̃'/ω₀, ẑ_1, …]`` with ``q = L q̃``, ``L = M^{-1/2}``, ``ẑ_t = z_t / σ_t`` the
    internal states of each rational axis, scaled (σ_t) so that its coupling columns and rows
    have equal norms. The input is ``B = [0; L/ω₀; 0]``.

    Attributes
    ----------
    A : (2n + n_z, 2n + n_z) complex array [rad/s]
    L : (n, n) array
    w0 : float [rad/s]
        Scale of the velocity half (geometric mean of the extreme undamped frequencies).
    size : int
        n, the mechanical dofs.
    owner : (2n + n_z,) int array
        −1 for the mechanical states, else the index of the term owning the internal state.
    """

    A: np.ndarray
    L: np.ndarray
    w0: float
    size: int
    owner: np.ndarray


def augmented_state_space(system: FrequencyDependentSystem) -> AugmentedStateSpace:
    """Augment a system with rational mounts by the mounts' internal states.

    Each rational axis t (``K*(s) = d0 + d1 s + cᵀ(sI − a)⁻¹ b``) on the deflection
    ``δ_t = g_tᵀ q`` adds ``ż_t = a z_t + b δ_t`` and the force ``g_t (d0 δ_t + d1 δ̇_t + cᵀ z_t)``:

        M q̈ + (C₀ + Σ d1 U) q̇ + (K₀ + jH₀ + Σ d0 U) q + Σ g_t cᵀ z_t = F.

    Eliminating z gives back ``(s² M + K̄(s)) q = F`` exactly, so the transfer of this state
    space is the per-frequency inverse for every s that is not a pole.

    Raises
    ------
    ModelError
        If some term is not rational (a table that was not fitted).
    """
    if not system.is_rational:
        missing = [t.label for t in system.terms if t.rational is None]
        raise ModelError(f"the state-space form needs rational models; {missing} are not "
                         "(fit them: docs/frequency-dependent.md)")
    n = system.size
    L = _inverse_sqrt(system.M)
    S = system.base.K + 1j * system.base.H
    C = np.array(system.base.C, dtype=complex)
    vectors = []
    for t, U in zip(system.terms, system.units):
        r = t.rational
        S = S + complex(r.d0) * U
        C = C + complex(r.d1) * U
        k = int(np.argmax(np.diag(U)))
        g = U[:, k] / np.sqrt(U[k, k]) if U[k, k] > 0.0 else np.zeros(n)
        vectors.append(g)
    undamped = np.linalg.eigvalsh(L @ S.real @ L)
    high = max(float(undamped[-1]), 1e-300)
    low = max(float(undamped[0]), 1e-6 * high)
    w0 = (low * high) ** 0.25
    sizes = [_states(t.rational) for t in system.terms]
    total = 2 * n + sum(sizes)
    A = np.zeros((total, total), dtype=complex)
    A[:n, n:2 * n] = w0 * np.eye(n)
    A[n:2 * n, :n] = -(L @ S @ L) / w0
    A[n:2 * n, n:2 * n] = -(L @ C @ L)
    owner = np.full(total, -1)
    start = 2 * n
    for i, (t, g, n_z) in enumerate(zip(system.terms, vectors, sizes)):
        if not n_z:
            continue
        r = t.rational
        a = np.asarray(r.a, dtype=float).reshape(n_z, n_z)
        b = np.asarray(r.b, dtype=float).reshape(n_z)
        c = np.asarray(r.c, dtype=float).reshape(n_z)
        Lg = L @ g
        scale = np.sqrt(np.linalg.norm(b) * w0 / np.linalg.norm(c)) \
            if np.linalg.norm(b) > 0.0 and np.linalg.norm(c) > 0.0 else 1.0
        z = slice(start, start + n_z)
        A[n:2 * n, z] = -np.outer(Lg, c * scale) / w0
        A[z, z] = a
        A[z, :n] = np.outer(b / scale, Lg)
        owner[z] = i
        start += n_z
    return AugmentedStateSpace(A, L, float(w0), n, owner)
