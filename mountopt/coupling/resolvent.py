"""The inverse dynamic stiffness over a frequency grid, from one eigendecomposition.

For a system ``Z(ω) = K + jH + jωC − ω² M`` the response ``Z(ω)⁻¹ F`` at many frequencies is

* **modal** when ``C = 0`` (undamped or hysteretic damping: a frequency-independent complex
  stiffness): with ``L = M^{-1/2}`` and ``L (K + jH) L = V Λ V⁻¹`` (real symmetric without H,
  complex symmetric with it), ``Z(ω)⁻¹ = L V diag(1 / (λ_r − ω²)) V⁻¹ L``. This is exact, not a
  truncation: every mode is kept.
* **state space** when ``C ≠ 0`` (viscous damping): the first-order form of
  ``(s² M + s C + K + jH) q = F`` in the scaled state ``y = [q̃, s q̃ / ω₀]``, ``q = L q̃``,
  ``A = [[0, ω₀ I], [−L(K + jH)L / ω₀, −L C L]]``, ``A = W Λ W⁻¹``, gives
  ``Z(jω)⁻¹ = L W_top diag(1 / (jω − μ_r)) (W⁻¹)_{:, n:} L / ω₀``. The scale ω₀ (geometric mean
  of the undamped natural frequencies) balances the two halves of the state so that W is well
  conditioned. With hysteretic damping as well (K + jH), half of the μ_r lie in the right
  half-plane — hysteretic damping is not causal — which does not matter here: the formula is an
  algebraic identity for every ω that is not a pole, not a time integration.
* **solve**: batched ``numpy.linalg.solve`` on ``Z(ω)`` when the eigenvector matrix is too ill
  conditioned for the factorised form to be trusted (a defective or nearly defective system).

Either factorised form is ``Z(ω)⁻¹ = P diag(g(ω)) Q = Σ_r g_r(ω) P[:, r] Q[r, :]``. For a
right-hand side R shared by all frequencies the residues ``P[:, r] (Q R)[r, :]`` are formed once
and the whole sweep is one matrix product of the gains (n_f × m) with them, instead of an LU
factorisation per frequency. Two exact rewritings keep that product minimal:

* a right-hand side ``R + jω R_v`` (viscous parts) needs no second product: in state space
  ``jω g_r = 1 + μ_r g_r``, so ``Z⁻¹(R + jωR_v) = g (ρ(R) + μ ρ(R_v)) + Σ_r ρ_r(R_v)`` with ρ the
  residues;
* undamped (real symmetric, real poles λ_r), the gains ``1/(λ_r − ω²)`` and the residues of a
  real right-hand side are real: the product is a real one (a quarter of the flops).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..lapack import eigh
from ..model.systems import MechanicalSystem

__all__ = ["Resolvent", "METHODS"]

METHODS = ("auto", "modal", "state_space", "solve")

DEFAULT_MAX_CONDITION = 1e6
"""Largest accepted condition number of the eigenvector matrix. The factorised form loses about
``log10(cond)`` digits against a direct solve; 1e6 keeps it within 1e-9 relative of one."""


def _inverse_sqrt(M: np.ndarray) -> np.ndarray:
    d, U = eigh(M)
    return (U / np.sqrt(d)) @ U.T


def _left(matrix: np.ndarray, batch: np.ndarray) -> np.ndarray:
    """``matrix @ batch[f]`` for every f, one BLAS product: (a, b), (n_f, b, k) → (n_f, a, k)."""
    return np.tensordot(batch, matrix, axes=([1], [1])).transpose(0, 2, 1)


@dataclass(frozen=True)
class Resolvent:
    """``Z(ω)⁻¹`` of one system, factorised once for any number of frequencies.

    Build it with :meth:`Resolvent.of`.

    Attributes
    ----------
    system : MechanicalSystem
    method : str
        ``"modal"``, ``"state_space"`` or ``"solve"`` (see the module docstring).
    P, Q : arrays or None
        ``Z(ω)⁻¹ = P diag(g(ω)) Q`` (None for ``"solve"``).
    poles : (m,) array
        ``λ_r`` [rad²/s²] (modal: ``g = 1/(λ − ω²)``; real when the system is undamped) or
        ``μ_r`` [rad/s] (state space: ``g = 1/(jω − μ)``).
    condition : float
        Condition number of the eigenvector matrix (1 for a real symmetric system).
    """

    system: MechanicalSystem
    method: str
    P: np.ndarray | None
    Q: np.ndarray | None
    poles: np.ndarray | None
    condition: float

    @classmethod
    def of(cls, system: MechanicalSystem, method: str = "auto",
           max_condition: float = DEFAULT_MAX_CONDITION) -> "Resolvent":
        """Factorise a system.

        Parameters
        ----------
        system : MechanicalSystem
        method : {"auto", "modal", "state_space", "solve"}
            ``"auto"`` picks modal without viscous damping, else state space, and falls back to
            ``"solve"`` if the eigenvectors are too ill conditioned.
        max_condition : float
            Largest accepted condition number of the eigenvector matrix.
        """
        if method not in METHODS:
            raise ValueError(f"Bad value of method: {method!r}. Valid options are {METHODS}.")
        if method == "solve":
            return cls(system, "solve", None, None, None, np.inf)
        if getattr(system, "frequency_dependent", False):
            # K, H, C of such a system are its values at one reference frequency only.
            raise ValueError("a frequency-dependent system is factorised by "
                             "mountopt.coupling.dynamic.dynamic_resolvent, not Resolvent.of")
        viscous = bool(np.any(system.C != 0.0))
        if method == "modal" and viscous:
            raise ValueError("the modal form needs C = 0; use 'state_space' for viscous damping.")
        if method == "auto":
            method = "state_space" if viscous else "modal"
        factor = cls._modal(system) if method == "modal" else cls._state_space(system)
        if factor.condition > max_condition:
            return cls(system, "solve", None, None, None, factor.condition)
        return factor

    @classmethod
    def _modal(cls, system: MechanicalSystem) -> "Resolvent":
        L = _inverse_sqrt(system.M)
        if not np.any(system.H != 0.0):
            lam, V = eigh(L @ system.K @ L)  # real poles: real gains (see the module docstring)
            return cls(system, "modal", L @ V, V.T @ L, lam, 1.0)
        lam, V = np.linalg.eig(L @ (system.K + 1j * system.H) @ L)
        return cls(system, "modal", L @ V, np.linalg.solve(V, L), lam, float(np.linalg.cond(V)))

    @classmethod
    def _state_space(cls, system: MechanicalSystem) -> "Resolvent":
        n = system.size
        L = _inverse_sqrt(system.M)
        undamped = np.linalg.eigvalsh(L @ system.K @ L)
        high = max(float(undamped[-1]), 1e-300)
        low = max(float(undamped[0]), 1e-6 * high)
        w0 = (low * high) ** 0.25
        state = np.zeros((2 * n, 2 * n), dtype=complex)
        state[:n, n:] = w0 * np.eye(n)
        state[n:, :n] = -(L @ (system.K + 1j * system.H) @ L) / w0
        state[n:, n:] = -(L @ system.C @ L)
        mu, W = np.linalg.eig(state)
        W_inv = np.linalg.inv(W)
        return cls(system, "state_space", L @ W[:n], W_inv[:, n:] @ L / w0, mu,
                   float(np.linalg.cond(W)))

    # --- evaluation --------------------------------------------------------------------------
    def gains(self, omegas) -> np.ndarray:
        """``g_r(ω)``: (n_f, m), real for real modal poles, else complex."""
        w = np.asarray(omegas, dtype=float)[:, None]
        if self.method == "modal":
            return 1.0 / (self.poles[None, :] - w**2)
        return 1.0 / (1j * w - self.poles[None, :])

    def solve(self, omegas, rhs, rhs_viscous=None) -> np.ndarray:
        """``Z(ω)⁻¹ (R + jω R_v)`` for every ω, with matrix right-hand sides.

        Parameters
        ----------
        omegas : (n_f,) array [rad/s]
        rhs : (n, k) or (n_f, n, k) array
            ``R``, shared by all frequencies or one per frequency.
        rhs_viscous : (n, k) or (n_f, n, k) array, optional
            ``R_v``, the part of the right-hand side proportional to jω.

        Returns
        -------
        (n_f, n, k) complex array
        """
        omegas = np.asarray(omegas, dtype=float)
        R = np.asarray(rhs)
        R = R[None] if R.ndim == 2 else R
        Rv = None
        if rhs_viscous is not None:
            Rv = np.asarray(rhs_viscous)
            Rv = Rv[None] if Rv.ndim == 2 else Rv
        jw = 1j * omegas[:, None, None]
        if self.method == "solve":
            total = R if Rv is None else R + jw * Rv
            Z = self.system.dynamic_stiffness(omegas)
            return np.linalg.solve(Z, np.broadcast_to(total, (len(omegas),) + total.shape[1:]))
        gains = self.gains(omegas)
        if R.shape[0] == 1 and (Rv is None or Rv.shape[0] == 1):
            # Shared right-hand side: Z⁻¹R = Σ_r g_r(ω) P[:, r] (QR)[r, :], one GEMM of the
            # gains against the constant residue matrices.
            residues = self._residues(R[0])
            constant = None
            if Rv is not None and self.method == "state_space":
                # jω g_r = 1 + μ_r g_r: the viscous part folds into the same product.
                viscous = self._residues(Rv[0])
                residues = residues + self.poles[:, None] * viscous
                constant = viscous.sum(axis=0)
            out = gains @ residues
            if not np.iscomplexobj(out):
                out = out.astype(complex)
            if constant is not None:
                out += constant
            elif Rv is not None:  # modal with a viscous right-hand side (C = 0 in the system)
                out = out + (1j * omegas[:, None] * gains) @ self._residues(Rv[0])
            return out.reshape(len(omegas), self.system.size, R.shape[2])
        QR = _left(self.Q, R)
        if Rv is not None:
            QR = QR + jw * _left(self.Q, Rv)
        return _left(self.P, gains[:, :, None] * QR)

    def _residues(self, rhs: np.ndarray) -> np.ndarray:
        """``P[:, r] (Q rhs)[r, :]`` for every pole r, flattened: (m, n·k).

        Real when P, Q and ``rhs`` are real (an undamped system and a real right-hand side)."""
        if np.iscomplexobj(rhs) and not np.iscomplexobj(self.Q) and not np.any(rhs.imag):
            rhs = rhs.real
        QR = self.Q @ rhs
        return (self.P.T[:, :, None] * QR[:, None, :]).reshape(self.P.shape[1], -1)

    def solve_vector(self, omegas, force, force_viscous=None) -> np.ndarray:
        """``Z(ω)⁻¹ (F + jω F_v)`` for vector right-hand sides.

        Parameters
        ----------
        omegas : (n_f,) array [rad/s]
        force : (n,) or (n_f, n) array
            ``F``, shared by all frequencies or one per frequency.
        force_viscous : (n,) or (n_f, n) array, optional
            ``F_v``, the part proportional to jω.

        Returns
        -------
        (n_f, n) complex array
        """
        def column(f):
            f = np.asarray(f)
            return f[:, None] if f.ndim == 1 else f[:, :, None]

        viscous = None if force_viscous is None else column(force_viscous)
        return self.solve(omegas, column(force), viscous)[..., 0]

    def inverse(self, omegas) -> np.ndarray:
        """``Z(ω)⁻¹``: (n_f, n, n) complex."""
        return self.solve(omegas, np.eye(self.system.size))
