"""Eigenpairs as NLP variables: smooth modal constraints that survive mode crossings.

For a system ``(K(x), M)`` with ``n`` dofs (M numeric: the design moves mounts, not masses), let
``L Lᵀ = M`` (Cholesky) and ``K̃ = L⁻¹ K L⁻ᵀ``. The NLP carries an ``n × n`` matrix ``Ψ`` of
variables with the ``n²`` equations

    Ψᵀ Ψ = I                       (n(n+1)/2 equations: orthonormality)
    offdiag(Ψᵀ K̃ Ψ) = 0            (n(n−1)/2 equations: Ψ diagonalises K̃)

so that the columns of ``Φ = L⁻ᵀ Ψ`` are mass-normalised modes and ``λ_r = ψ_rᵀ K̃ ψ_r = ω_r²``.
Every function here is a polynomial in Ψ and in the entries of K, hence CasADi gives IPOPT exact
first and second derivatives. The square system has a regular Jacobian wherever the eigenvalues
are distinct (its antisymmetric part is scaled by ``λ_r − λ_s``).

**Mode identity.** Slots are *not* sorted: slot r starts, at every start, on the start's r-th
mode, and follows that eigenpair continuously while IPOPT moves the layout. A mode selected by
label keeps its identity through crossings with other modes (the label's slot is chosen at the
start, as the lowest mode carrying the label, exactly as the verifier selects it, and
``dominance`` rows keep the label's dof the largest share of that slot's energy). Only
constraints that are defined by position in the sorted spectrum (a mode index, the separation of
adjacent modes) add the ordering rows ``λ_r ≤ λ_{r+1}`` for their system.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..design.kinds.fields import label_dofs
from ..model.assembly import coupled_matrix
from .builder import NLPBuilder, StartContext

__all__ = ["ModalBlock", "modal_block", "label_selection", "dominant_dof_selector",
           "system_stiffness", "system_label_dofs"]

_TWO_PI = 2.0 * np.pi


def _numeric_mass(matrices, system: str) -> np.ndarray:
    return matrices.system(system).M


def system_stiffness(symbolic, system: str):
    """The symbolic stiffness of a named system (eq. 10)."""
    if system == "grounded":
        return symbolic.K_e
    if system == "blocked_chassis":
        return symbolic.K_c
    return coupled_matrix(symbolic.K_e, symbolic.K_ec, symbolic.K_c)


def system_label_dofs(vehicle, system: str) -> list:
    """Mode label → dof index for a system (``"bounce"`` → 2; coupled: ``"chassis bounce"`` → 8)."""
    return label_dofs(vehicle, system)


@dataclass
class ModalBlock:
    """The eigenpair variables of one system and the smooth quantities built on them.

    Attributes
    ----------
    system : str
    n : int
    lam : casadi.SX (n,)
        ``λ_r = ω_r²`` [rad²/s²] of each slot.
    energy : casadi.SX (n, n)
        Kinetic-energy share [%] of each dof (row) in each slot (column).
    lam_ref : float
        Scale of the eigenvalues (baseline mean) used to normalise rows.
    """

    system: str
    n: int
    lam: ca.SX
    energy: ca.SX
    lam_ref: float
    builder: NLPBuilder
    ordered: bool = False

    def frequency_hz(self, r: int):
        """``f_r = √λ_r / 2π`` [Hz] (for values; rows use λ)."""
        return ca.sqrt(self.lam[r]) / _TWO_PI

    def order(self) -> None:
        """Add ``λ_r ≤ λ_{r+1}`` once: slot r is then the r-th mode in ascending order."""
        if self.ordered:
            return
        self.ordered = True
        diff = (self.lam[1:] - self.lam[:-1]) / self.lam_ref
        self.builder.inequality(f"{self.system} modes in ascending order", "ordering",
                                diff, 0.0, np.inf)

    def selector(self, name: str, choose) -> ca.SX:
        """A one-hot parameter picking a slot at each start: ``choose(context) -> index``."""
        n = self.n

        def value(context):
            onehot = np.zeros(n)
            onehot[choose(context)] = 1.0
            return onehot

        return self.builder.parameter(name, n, value)


def _label_slot(system: str, dof: int):
    """At a start: the lowest mode whose dominant dof is ``dof`` (the verifier's choice), else
    the mode with the largest share in ``dof``."""

    def choose(context: StartContext) -> int:
        modal = context.analysis.systems[system]
        dominant = np.argmax(modal.energy_percent, axis=0)
        hits = np.flatnonzero(dominant == dof)
        return int(hits[0]) if hits.size else int(np.argmax(modal.energy_percent[dof]))

    return choose


def modal_block(builder: NLPBuilder, symbolic, system: str, baseline: StartContext) -> ModalBlock:
    """Add the eigenpair variables and equations of ``system`` to the NLP.

    Parameters
    ----------
    builder : NLPBuilder
    symbolic : SymbolicMatrices
        CasADi matrices of the design (:func:`mountopt.symbolic.symbolic_matrices`).
    system : {"grounded", "blocked_chassis", "coupled"}
    baseline : StartContext
        Supplies M and the eigenvalue scale.
    """
    M = _numeric_mass(baseline.matrices, system)
    n = M.shape[0]
    L = np.linalg.cholesky(M)
    L_inv = np.linalg.inv(L)
    K_tilde = ca.mtimes(ca.mtimes(ca.DM(L_inv), system_stiffness(symbolic, system)),
                        ca.DM(L_inv.T))
    lam_ref = float(np.mean(baseline.analysis.systems[system].omegas ** 2))

    def initial(context: StartContext):
        shapes = context.analysis.systems[system].shapes  # mass-normalised, ascending
        return (L.T @ shapes).ravel(order="F")

    psi = ca.reshape(builder.variable(f"psi_{system}", n * n, initial, 1.0, -1.5, 1.5), n, n)
    gram = ca.mtimes(psi.T, psi) - ca.DM.eye(n)
    projected = ca.mtimes(ca.mtimes(psi.T, K_tilde), psi)
    upper = [(r, s) for r in range(n) for s in range(r, n)]
    strict = [(r, s) for r, s in upper if s > r]
    builder.equation(f"{system} eigenvectors orthonormal",
                     ca.vertcat(*[gram[r, s] for r, s in upper]))
    builder.equation(f"{system} eigenvectors diagonalise K",
                     ca.vertcat(*[projected[r, s] for r, s in strict]) / lam_ref)
    lam = ca.vertcat(*[projected[r, r] for r in range(n)])
    phi = ca.mtimes(ca.DM(L_inv.T), psi)
    m_phi = ca.mtimes(ca.DM(L), psi)
    norms = ca.sum1(psi * psi)
    energy = 100.0 * (phi * m_phi) / ca.repmat(norms, n, 1)
    return ModalBlock(system, n, lam, energy, lam_ref, builder)


def label_selection(block: ModalBlock, vehicle, label: str, name: str):
    """Slot selector and dof of a labelled mode, with the rows keeping the label dominant.

    Returns
    -------
    (onehot parameter, dof index)
    """
    dof = system_label_dofs(vehicle, block.system).index(label)
    onehot = block.selector(f"select {name}", _label_slot(block.system, dof))
    column = ca.mtimes(block.energy, onehot)
    others = [j for j in range(block.n) if j != dof]
    lead = ca.vertcat(*[column[dof] - column[j] for j in others]) / 100.0
    block.builder.inequality(f"{name}: label '{label}' stays dominant", "dominance",
                             lead, 0.0, np.inf)
    return onehot, dof


def dominant_dof_selector(block: ModalBlock, name: str, slot: int):
    """One-hot parameter of the dominant dof of ``slot`` at each start."""
    system = block.system

    def value(context: StartContext):
        share = context.analysis.systems[system].energy_percent[:, slot]
        onehot = np.zeros(block.n)
        onehot[int(np.argmax(share))] = 1.0
        return onehot

    return block.builder.parameter(f"dominant dof of {name}", block.n, value)
