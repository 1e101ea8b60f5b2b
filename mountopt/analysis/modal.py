"""Modal analysis: natural frequencies, mass-normalised shapes, kinetic energy and labels.

The undamped problem ``K φ = ω² M φ`` is solved with :func:`scipy.linalg.eigh`. The kinetic
energy distribution of mode r over the dofs is ``E_kr = φ_kr (M φ_r)_k / (φ_rᵀ M φ_r)``, in %:
each column sums to 100 exactly. With products of inertia an entry can be slightly negative
(the cross terms of the inertia tensor), as in every energy-distribution table of this kind.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh

from ..conventions import DOF_KEYS
from ..model.systems import MechanicalSystem
from ..units import hz_from_rad_s

__all__ = ["ModalResult", "modal_analysis", "energy_distribution", "mode_labels"]


@dataclass(frozen=True)
class ModalResult:
    """Modes of one system, in ascending frequency.

    Attributes
    ----------
    system : str
        ``"grounded"``, ``"blocked_chassis"`` or ``"coupled"``.
    frequencies_hz : (n,) array [Hz]
    shapes : (n, n) array
        Mass-normalised mode shapes, one per column (``φᵀ M φ = I``).
    energy_percent : (n, n) array [%]
        Kinetic-energy distribution, dofs × modes; each column sums to 100.
    labels : tuple of str
        Name of each mode from its dominant energy (``conventions.mode_names``).
    dof_labels : tuple of str
        Name of each dof (row of ``shapes`` and ``energy_percent``).
    """

    system: str
    frequencies_hz: np.ndarray
    shapes: np.ndarray
    energy_percent: np.ndarray
    labels: tuple
    dof_labels: tuple

    @property
    def omegas(self) -> np.ndarray:
        """Natural angular frequencies [rad/s]."""
        return 2.0 * np.pi * self.frequencies_hz

    @property
    def dominant_energy_percent(self) -> np.ndarray:
        """Largest energy share of each mode [%] (100 for a perfectly decoupled mode)."""
        return self.energy_percent.max(axis=0)

    def index_of(self, label: str) -> int:
        """Index of the (lowest) mode labelled ``label``."""
        try:
            return self.labels.index(label)
        except ValueError:
            raise KeyError(f"no mode labelled {label!r}; labels are {list(self.labels)}") from None


def energy_distribution(M: np.ndarray, shapes: np.ndarray) -> np.ndarray:
    """Kinetic-energy distribution [%] of each mode (column) over the dofs (rows)."""
    per_dof = shapes * (M @ shapes)
    return 100.0 * per_dof / per_dof.sum(axis=0, keepdims=True)


def mode_labels(energy_percent: np.ndarray, mode_names: dict) -> tuple:
    """Label each mode by the dof holding the largest share of its kinetic energy.

    For a 12-dof system the label is prefixed with the body, e.g. ``"chassis bounce"``.
    """
    n = energy_percent.shape[0]
    names = [mode_names[k] for k in DOF_KEYS]
    if n == 12:
        names = [f"powerplant {s}" for s in names] + [f"chassis {s}" for s in names]
    dominant = np.argmax(energy_percent, axis=0)
    return tuple(names[i] for i in dominant)


def modal_analysis(system: MechanicalSystem, mode_names: dict) -> ModalResult:
    """Undamped modal analysis of one system.

    Parameters
    ----------
    system : MechanicalSystem
    mode_names : dict
        Name of each dof key (``Conventions.mode_names``).

    Returns
    -------
    ModalResult
    """
    eigenvalues, shapes = eigh(system.K, system.M)
    # K is positive semi-definite; clip round-off below zero (a free rigid-body mode is 0 Hz).
    omegas = np.sqrt(np.clip(eigenvalues, 0.0, None))
    # Sign convention: the largest-magnitude entry of each shape is positive (reproducible output).
    pivot = np.argmax(np.abs(shapes), axis=0)
    shapes = shapes * np.sign(shapes[pivot, np.arange(shapes.shape[1])])
    energy = energy_distribution(system.M, shapes)
    return ModalResult(
        system=system.name,
        frequencies_hz=hz_from_rad_s(omegas),
        shapes=shapes,
        energy_percent=energy,
        labels=mode_labels(energy, mode_names),
        dof_labels=system.dof_labels,
    )

