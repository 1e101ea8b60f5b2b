"""Batched grounded modes over many samples of the tolerance box (docs/robust.md).

Two paths give the same modes (to round-off; tested):

* **NumPy/LAPACK** (always there): the grounded stiffness of every sample is assembled in one
  vectorised pass (eqs. 2, 6, 10: ``K = Σ_i Σ_a k_ia b_ia b_iaᵀ`` with ``b_ia = T_iᵀ π_ia``),
  whitened once by the fixed mass matrix (``K̃ = W K W``, ``W = M^{-1/2}``) and solved by one
  batched :func:`numpy.linalg.eigh` over the ``(n_samples, 6, 6)`` stack; no Python loop runs
  per sample.
* **compiled** (the optional extra ``mountopt[fast]``, numba; :mod:`._compiled`): one fused
  loop per sample, in the *nominal* modal basis ``C = W Q₀`` (``Q₀``: eigenvectors of the
  nominal ``W K₀ W``). Each axis row gives ``c = Cᵀ b`` and the sample's matrix
  ``Cᵀ K C = Σ k c cᵀ`` is assembled directly; being nearly diagonal, it is diagonalised by
  cyclic Jacobi in 3–4 sweeps (``V``); the shapes are ``φ = C V`` and the energy shares
  ``φ ∘ (M φ)`` with ``M φ = (M C) V``. LAPACK's ``syevd`` spends ~3 µs on a 6×6 (reduction to
  tridiagonal form, workspace queries, a call per matrix); the fused loop does assembly,
  eigen-solve and shares in ~2.9 µs, against ~6 µs for the NumPy path. A sample whose Jacobi
  does not converge in :data:`MAX_SWEEPS` sweeps is solved by LAPACK instead.

The blocked-chassis and coupled systems (:class:`SystemRows`, :func:`system_stiffness`) are
assembled the same way from each mount's rows in that system, plus the fixed suspensions, and
solved by :func:`batched_modes` (the geometry worst cases; docs/robust.md, "Every system").

:data:`COMPILED` chooses: by default the compiled path is taken when numba is installed and
there are at least :data:`COMPILED_MIN_SAMPLES` samples (importing numba and loading the cached
kernel costs more than it saves on fewer).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..coupling.kernels import compiled_available
from ..design.robust import rotation_vectors
from ..model.systems import vehicle_matrices

__all__ = ["Nominal", "nominal", "rotation_vectors", "mount_rows", "grounded_stiffness",
           "SYSTEMS", "SystemRows", "system_rows", "system_mount_rows", "system_stiffness",
           "whitening", "batched_modes", "sampled_modes", "BatchedModes", "COMPILED",
           "COMPILED_MIN_SAMPLES", "MAX_SWEEPS"]

COMPILED: bool | None = None
"""Use the compiled kernels (:mod:`._compiled`): None = when numba is installed, the system
has 6 dof and the stack has at least :data:`COMPILED_MIN_SAMPLES` samples; True = whenever
numba is installed and the system has 6 dof; False = never."""

COMPILED_MIN_SAMPLES = 150_000
"""Smallest stack for which ``COMPILED = None`` takes the compiled path: importing numba and
loading the cached kernels costs 0.27–0.39 s CPU once per process against a saving of ~3.1 µs a
sample (NumPy path ~6.0 µs, compiled ~2.9 µs), so it pays from ~1.3×10⁵ samples
(benchmarks/bench_robust.py; docs/robust.md, "Benchmark")."""

MAX_SWEEPS = 30
"""Jacobi sweeps before a sample is declared not converged (then LAPACK solves it)."""


@dataclass(frozen=True)
class Nominal:
    """The nominal data of the grounded system the samples perturb (SI).

    Attributes
    ----------
    cg : (3,) array [m]
    positions : (n, 3) array [m]
    rotations : (n, 3, 3) array
        Π of each mount (rows: local u, v, w in R).
    stiffness : (n, 3) array [N/m]
    M : (6, 6) array
        Grounded mass matrix (eq. 13); no tolerance moves it.
    """

    cg: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    stiffness: np.ndarray
    M: np.ndarray


def nominal(vehicle) -> Nominal:
    """The :class:`Nominal` data of a vehicle."""
    return Nominal(
        cg=np.asarray(vehicle.powerplant.cg, dtype=float),
        positions=np.array([m.position for m in vehicle.mounts], dtype=float),
        rotations=np.array([m.rotation for m in vehicle.mounts], dtype=float),
        stiffness=np.array([m.stiffness for m in vehicle.mounts], dtype=float),
        M=vehicle_matrices(vehicle).M_e,
    )


def mount_rows(r: np.ndarray, rotation: np.ndarray) -> np.ndarray:
    """The rows ``b_aᵀ = π_a T(r)`` of every mount axis, for stacks of lever arms.

    Parameters
    ----------
    r : (..., 3) array [m]
        ``p − G``: lever arm of the elastic centre.
    rotation : (..., 3, 3) array
        Π.

    Returns
    -------
    (..., 3, 6) array
        ``Π T`` with ``T = [I | A(r)]`` of eq. (6), ``A θ = θ × r`` (eq. 5).
    """
    x, y, z = r[..., 0], r[..., 1], r[..., 2]
    zero = np.zeros_like(x)
    A = np.stack([np.stack([zero, z, -y], -1), np.stack([-z, zero, x], -1),
                  np.stack([y, -x, zero], -1)], -2)
    return np.concatenate([rotation, rotation @ A], axis=-1)


SYSTEMS = ("grounded", "blocked_chassis", "coupled")
"""The systems of :meth:`~mountopt.model.systems.VehicleMatrices.system`."""


@dataclass(frozen=True)
class SystemRows:
    """How the mounts enter one system: ``K(u) = K_fixed + Σ_i Σ_a k_ia b_ia b_iaᵀ``.

    A mount's rows in the system stack, per body it connects there, ``s Π [I | A(p − G)]``
    (eqs. 5–6, 10): grounded ``Π T(e)``; blocked chassis ``Π T(c)``; coupled
    ``[Π T(e), −Π T(c)]`` (3×12), whose outer products give eq. (10)'s
    ``[[K_e, −K_ec], [−K_ecᵀ, K_c]]``.

    Attributes
    ----------
    name : str
        One of :data:`SYSTEMS`.
    bodies : tuple of (cg (3,) array [m], sign float)
        The bodies the mounts connect in this system, in dof order (6 dofs each).
    M : (N, N) array
        The system's mass matrix; no tolerance moves it.
    K_fixed : (N, N) array [SI]
        What the mounts do not give (the suspensions of the chassis; zero when grounded).
    """

    name: str
    bodies: tuple
    M: np.ndarray
    K_fixed: np.ndarray

    @property
    def size(self) -> int:
        return self.M.shape[0]

    @property
    def rotation_rows(self) -> np.ndarray:
        """``D`` (3×N): ``Σ_b s_b E_b,rot``, the rotation dofs a lever arm acts on."""
        return np.concatenate([s * np.hstack([np.zeros((3, 3)), np.eye(3)])
                               for _, s in self.bodies], axis=-1)


def system_mount_rows(system: SystemRows, positions: np.ndarray, rotation: np.ndarray,
                      position_delta: np.ndarray | None = None) -> np.ndarray:
    """The rows ``b_aᵀ`` of every mount axis in a system, for stacks of mounts.

    Parameters
    ----------
    system : SystemRows
    positions : (..., 3) array [m]
        Nominal elastic centres ``p``.
    rotation : (..., 3, 3) array
        Π (perturbed or not).
    position_delta : (..., 3) array [m], optional
        Offsets ``δ``: every lever arm is ``p − G_b + δ`` (a mount moves against both bodies).

    Returns
    -------
    (..., 3, N) array
        Per body b, ``s_b Π [I | A(p − G_b + δ)]`` side by side (:func:`mount_rows`).
    """
    parts = []
    for cg, sign in system.bodies:
        r = positions - cg
        if position_delta is not None:
            r = r + position_delta
        shape = np.broadcast_shapes(r.shape[:-1], rotation.shape[:-2])
        B = mount_rows(np.broadcast_to(r, shape + (3,)), np.broadcast_to(rotation, shape + (3, 3)))
        parts.append(B if sign == 1.0 else sign * B)
    return parts[0] if len(parts) == 1 else np.concatenate(parts, axis=-1)


def system_stiffness(nom: Nominal, system: SystemRows | None, rate_factor, position_delta=None,
                     angle=None) -> np.ndarray:
    """Stiffness of one system for every sample, one vectorised pass.

    Parameters
    ----------
    nom : Nominal
    system : SystemRows or None
        None: the grounded system.
    rate_factor, position_delta, angle
        As :func:`grounded_stiffness`.

    Returns
    -------
    (S, N, N) array [SI]
        ``K_fixed + Σ_i Σ_a k_ia b_ia b_iaᵀ``.
    """
    system = system_rows(None, "grounded", nom) if system is None else system
    rate_factor = np.asarray(rate_factor, dtype=float)
    k = nom.stiffness * (1.0 + rate_factor)
    rot = nom.rotations
    if angle is not None:
        rot = rotation_vectors(angle) @ rot
    rot = np.broadcast_to(rot, k.shape + (3,))
    B = system_mount_rows(system, nom.positions, rot, position_delta)  # (S, n, 3, N)
    S, N = B.shape[0], B.shape[-1]
    Bk = (B * k[..., None]).reshape(S, -1, N)
    return system.K_fixed + np.matmul(Bk.transpose(0, 2, 1), B.reshape(S, -1, N))


def system_rows(vehicle, name: str, nom: Nominal | None = None) -> SystemRows:
    """The :class:`SystemRows` of one system of a vehicle.

    ``K_fixed`` is the system's stiffness (:func:`~mountopt.model.systems.vehicle_matrices`)
    minus the nominal mount sum, so ``K(0) = K_system`` to round-off (tested to 1e-12).

    Raises
    ------
    ValueError
        For an unknown system, or a chassis system of a vehicle without a chassis.
    """
    nom = nominal(vehicle) if nom is None else nom
    if name == "grounded":
        return SystemRows(name, ((nom.cg, 1.0),), nom.M, np.zeros((6, 6)))
    mech = vehicle_matrices(vehicle).system(name)  # raises for a vehicle without a chassis
    cg_c = np.asarray(vehicle.chassis.body.cg, dtype=float)
    bodies = ((cg_c, 1.0),) if name == "blocked_chassis" else ((nom.cg, 1.0), (cg_c, -1.0))
    rows = SystemRows(name, bodies, mech.M, np.zeros_like(mech.K))
    K_mounts = system_stiffness(nom, rows, np.zeros((1,) + nom.stiffness.shape))[0]
    return SystemRows(name, bodies, mech.M, mech.K - K_mounts)


def grounded_stiffness(nom: Nominal, rate_factor, position_delta=None, angle=None) -> np.ndarray:
    """Grounded stiffness ``K(e)`` of every sample, one vectorised pass.

    Parameters
    ----------
    nom : Nominal
    rate_factor : (S, n, 3) array [-]
        ``k = k₀ (1 + rate_factor)``.
    position_delta : (S, n, 3) array [m], optional
    angle : (S, n, 3) array [rad], optional
        Rotation of each mount about its own local axes: ``Π' = exp([α]×) Π``.

    Returns
    -------
    (S, 6, 6) array [SI]
    """
    return system_stiffness(nom, None, rate_factor, position_delta, angle)


def whitening(M: np.ndarray) -> np.ndarray:
    """``W = M^{-1/2}`` (symmetric), from the eigen-decomposition of ``M ≻ 0``."""
    d, V = np.linalg.eigh(M)
    return (V / np.sqrt(d)) @ V.T


@dataclass(frozen=True)
class BatchedModes:
    """Grounded modes of every sample.

    Attributes
    ----------
    eigenvalues : (S, 6) array [rad²/s²]
        ``λ = ω²``, ascending per sample.
    shapes : (S, 6, 6) array
        Mass-normalised shapes ``φ = W ψ`` (columns).
    energy : (S, 6, 6) array [-]
        Kinetic-energy share of each dof (row) in each mode (column); columns sum to 1.
    """

    eigenvalues: np.ndarray
    shapes: np.ndarray
    energy: np.ndarray

    @property
    def frequencies_hz(self) -> np.ndarray:
        return np.sqrt(np.clip(self.eigenvalues, 0.0, None)) / (2.0 * np.pi)

    @property
    def dominant_share(self) -> np.ndarray:
        """KED purity of each mode: its largest dof share [-], ``(S, 6)``."""
        return self.energy.max(axis=-2)


def _lapack_modes(K: np.ndarray, M: np.ndarray, W: np.ndarray) -> BatchedModes:
    lam, psi = np.linalg.eigh(W @ K @ W)
    phi = W @ psi
    per_dof = phi * (M @ phi)
    energy = per_dof / per_dof.sum(axis=-2, keepdims=True)
    return BatchedModes(lam, phi, energy)


def _use_compiled(samples: int, dof: int) -> bool:
    if COMPILED is False or dof != 6 or samples == 0 or not compiled_available():
        return False
    return COMPILED is True or samples >= COMPILED_MIN_SAMPLES


def _compiled(run, samples: int, M: np.ndarray, W: np.ndarray, K_reference: np.ndarray,
              lapack) -> BatchedModes:
    """Run a kernel of :mod:`._compiled` in the modal basis of ``K_reference``; the samples
    it did not converge on are solved by ``lapack(mask)`` (a :class:`BatchedModes`)."""
    _, Q0 = np.linalg.eigh(W @ K_reference @ W)
    C = np.ascontiguousarray(W @ Q0)
    lam = np.empty((samples, 6))
    phi = np.empty((samples, 6, 6))
    energy = np.empty((samples, 6, 6))
    ok = np.empty(samples, dtype=np.bool_)
    run(C, np.ascontiguousarray(M @ C), MAX_SWEEPS, lam, phi, energy, ok)
    if not ok.all():
        bad = ~ok
        redo = lapack(bad)
        lam[bad], phi[bad], energy[bad] = redo.eigenvalues, redo.shapes, redo.energy
    return BatchedModes(lam, phi, energy)


def batched_modes(K: np.ndarray, M: np.ndarray, W: np.ndarray | None = None) -> BatchedModes:
    """Modes of ``(K_s, M)`` for a stack of stiffnesses, one batched symmetric eigen-solve.

    Compiled (Jacobi in the modal basis of the stack's mean) when :data:`COMPILED` allows it,
    else one batched :func:`numpy.linalg.eigh` (see the module docstring).

    Parameters
    ----------
    K : (S, n, n) array [N/m, N m/rad]
    M : (n, n) array [kg, kg m²]
        The fixed mass matrix.
    W : (n, n) array, optional
        ``M^{-1/2}`` (:func:`whitening`), computed once when omitted.
    """
    W = whitening(M) if W is None else W
    K = np.asarray(K, dtype=float)
    if _use_compiled(K.shape[0], K.shape[-1]):
        try:
            from ._compiled import modes_from_stiffness
        except ImportError:
            if COMPILED is True:
                raise
        else:
            K = np.ascontiguousarray(K)
            return _compiled(lambda *out: modes_from_stiffness(K, *out), K.shape[0], M, W,
                             K.mean(axis=0), lambda mask: _lapack_modes(K[mask], M, W))
    return _lapack_modes(K, M, W)


def sampled_modes(nom: Nominal, rate_factor, position_delta=None, angle=None,
                  W: np.ndarray | None = None) -> BatchedModes:
    """Grounded modes of every sample of the tolerance box: the Monte Carlo's fast path.

    ``batched_modes(grounded_stiffness(nom, …), nom.M, W)``, or, when :data:`COMPILED` allows
    it, the fused compiled kernel (assembly in the nominal modal basis, Jacobi, shares: the
    module docstring), which never forms the ``(S, 6, 6)`` stiffness stack.

    Parameters
    ----------
    nom : Nominal
    rate_factor : (S, n, 3) array [-]
    position_delta : (S, n, 3) array [m], optional
    angle : (S, n, 3) array [rad], optional
        As :func:`grounded_stiffness`.
    W : (6, 6) array, optional
        ``M^{-1/2}`` (:func:`whitening`), computed once when omitted.
    """
    W = whitening(nom.M) if W is None else W
    rate_factor = np.asarray(rate_factor, dtype=float)
    if _use_compiled(rate_factor.shape[0], 6):
        try:
            from ._compiled import modes_from_samples
        except ImportError:
            if COMPILED is True:
                raise
        else:
            shape = rate_factor.shape
            rates = np.ascontiguousarray(rate_factor)
            none = np.zeros((0,) + shape[1:])
            pos = none if position_delta is None else np.ascontiguousarray(
                np.broadcast_to(np.asarray(position_delta, dtype=float), shape))
            ang = none if angle is None else np.ascontiguousarray(
                np.broadcast_to(np.asarray(angle, dtype=float), shape))

            def lapack(mask):
                return _lapack_modes(grounded_stiffness(
                    nom, rates[mask], None if position_delta is None else pos[mask],
                    None if angle is None else ang[mask]), nom.M, W)

            def run(*out):
                modes_from_samples(nom.stiffness, nom.positions - nom.cg, nom.rotations,
                                   rates, pos, ang, *out)

            K0 = grounded_stiffness(nom, np.zeros((1,) + shape[1:]))[0]
            return _compiled(run, shape[0], nom.M, W, K0, lapack)
    return _lapack_modes(grounded_stiffness(nom, rate_factor, position_delta, angle), nom.M, W)
