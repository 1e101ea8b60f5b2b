"""Modal analysis: natural frequencies, mass-normalised shapes, kinetic energy and labels.

The undamped problem ``K φ = ω² M φ`` is solved by LAPACK ``dsygvd``, the driver of
:func:`scipy.linalg.eigh` (called through :func:`mountopt.lapack.eigh`: the same digits, without
the 0.3 s import of ``scipy.linalg``). The kinetic energy distribution of mode r over the dofs
is ``E_kr = φ_kr (M φ_r)_k / (φ_rᵀ M φ_r)``, in %: each column sums to 100 exactly. With
products of inertia an entry can be slightly negative (the cross terms of the inertia tensor),
as in every energy-distribution table of this kind.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..conventions import DOF_KEYS
from ..lapack import eigh
from ..model.systems import MechanicalSystem
from ..units import hz_from_rad_s

__all__ = ["ModalResult", "modal_analysis", "energy_distribution", "mode_labels",
           "system_mode_labels"]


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


def system_mode_labels(conventions, system: str) -> list:
    """The label of each dof of a system: the one vocabulary of mode labels.

    ``grounded`` (and the coupling analysis' ``blocked_powerplant``) use the powerplant's
    ``mode_names``, ``blocked_chassis`` the chassis' ``chassis_mode_names``; the 12-dof
    ``coupled`` system prefixes each with its body: ``"powerplant roll about Y"``,
    ``"chassis bounce"``.

    Parameters
    ----------
    conventions : Conventions
    system : str

    Returns
    -------
    list of str
    """
    powerplant = [conventions.mode_names[k] for k in DOF_KEYS]
    chassis = [conventions.chassis_mode_names[k] for k in DOF_KEYS]
    if system == "coupled":
        return [f"powerplant {s}" for s in powerplant] + [f"chassis {s}" for s in chassis]
    return chassis if system == "blocked_chassis" else powerplant


def mode_labels(energy_percent: np.ndarray, names) -> tuple:
    """Label each mode by the dof holding the largest share of its kinetic energy.

    Parameters
    ----------
    energy_percent : (n, n) array [%]
    names : sequence of str or dict
        One label per dof (:func:`system_mode_labels`), or a dict of dof key → name used for
        every body (a 12-dof system then gets the ``powerplant `` / ``chassis `` prefixes).
    """
    if isinstance(names, dict) or hasattr(names, "keys"):
        names = [names[k] for k in DOF_KEYS]
        if energy_percent.shape[0] == 12:
            names = [f"powerplant {s}" for s in names] + [f"chassis {s}" for s in names]
    dominant = np.argmax(energy_percent, axis=0)
    return tuple(names[i] for i in dominant)


def modal_analysis(system: MechanicalSystem, mode_names) -> ModalResult:
    """Undamped modal analysis of one system.

    Parameters
    ----------
    system : MechanicalSystem
    mode_names : Conventions, dict or sequence of str
        The vehicle's conventions (labels from :func:`system_mode_labels` for ``system.name``),
        or what :func:`mode_labels` accepts.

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
        labels=mode_labels(energy, system_mode_labels(mode_names, system.name)
                           if hasattr(mode_names, "chassis_mode_names") else mode_names),
        dof_labels=system.dof_labels,
    )

