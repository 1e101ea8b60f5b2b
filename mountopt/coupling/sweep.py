"""One call for the whole coupling analysis of a vehicle over a frequency grid.

:func:`coupling_sweep` evaluates, for every frequency of the grid, the coupling matrix
(eqs. 17–19, 23), the blocked, exact and order-N responses (eqs. 14, 16, 24), the coupling
order for the given excitation and the excitation-free bound, the approximations (31)–(32)
with the check of (32), the mount forces on the chassis and the chassis accelerations.
:func:`analyze_coupling` does the same from a problem file's ``[analysis]`` and
``[excitation]`` sections: it is the Python form of ``mountopt analyze FILE --coupling``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..analysis.modal import modal_analysis
from ..units import rad_s_from_hz
from .coupling_matrix import (
    CouplingSpectrum,
    bands_below_one,
    coupling_blocks,
    coupling_spectrum,
    onset_frequency,
)
from .excitation import Excitation
from .model import CouplingModel, coupling_model
from .order import CouplingOrder, bound_order, coupling_order, partial_sums
from .response import (
    accelerations,
    blocked_response,
    chassis_first_order,
    chassis_inertia_approximation,
    exact_response,
    kinetic_energy_distribution,
    mount_forces,
    stiffness_inertia_ratio,
)
from .settings import CouplingSettings, default_excitation, read_excitation, read_settings

__all__ = ["CouplingSweep", "coupling_sweep", "analyze_coupling", "CHUNK"]

CHUNK = 2000
"""Frequencies per batch: bounds the memory of a sweep and paces its progress reports."""


@dataclass(frozen=True)
class CouplingSweep:
    """Every coupling quantity of a vehicle over a frequency grid.

    Complex responses are ``q = [u(e), θ(e), u(c), θ(c)]`` [m, rad] at the CGs, (n_f, 12).

    Attributes
    ----------
    vehicle_name : str
    frequencies_hz : (n_f,) array [Hz]
    settings : CouplingSettings
        Tolerance, maximum order and norms used.
    excitation : Excitation
    spectrum : CouplingSpectrum
        Coupling eigenvalues, ρ(D), ‖D‖_F and ‖D‖₂.
    bands_hz : tuple of (float, float)
        Bands where ‖D‖ < 1 in ``settings.norm`` (Neumann series valid).
    onset_hz : float or None
        Frequency above which ‖D‖ < 1 to the end of the grid.
    blocked, exact : (n_f, 12) complex arrays
        ``q0`` (eq. 16) and ``q`` (eq. 14).
    orders : dict
        ``{N: (n_f, 12) complex}``, the order-N responses of eq. (24).
    order : CouplingOrder
        Coupling order per body and frequency for this excitation.
    bound_order : (n_f,) int array
        Excitation-free order from ``‖D‖^{N+1}/(1 − ‖D‖) ≤ tolerance`` (−1 where ‖D‖ ≥ 1).
    chassis_first_order, chassis_inertia : (n_f, 6) complex arrays
        Eqs. (31) and (32).
    stiffness_ratio : (n_f,) array [-]
        ``‖K̄(c)‖_F / ‖ω² M(c)‖_F``, the check of eq. (32).
    mount_forces : (n_f, n_mounts, 3) complex array [N]
        Forces of the mounts on the chassis, in R (exact response).
    chassis_acceleration : (n_f, 6) complex array [m/s², rad/s²]
        ``−ω² q(c)`` of the exact response.
    energy_percent : (n_f, 12) array [%]
        Time-averaged kinetic energy per dof of the exact response.
    mount_names : tuple of str
    modes : dict
        :class:`~mountopt.analysis.modal.ModalResult` of ``"blocked_powerplant"``,
        ``"blocked_chassis"`` and ``"coupled"`` (undamped), for reference.
    at_excitation : CouplingSweep or None
        The same quantities at the excitation's own frequency (one point), if it has one.
    """

    vehicle_name: str
    frequencies_hz: np.ndarray
    settings: CouplingSettings
    excitation: Excitation
    spectrum: CouplingSpectrum
    bands_hz: tuple
    onset_hz: float | None
    blocked: np.ndarray
    exact: np.ndarray
    orders: dict
    order: CouplingOrder
    bound_order: np.ndarray
    chassis_first_order: np.ndarray
    chassis_inertia: np.ndarray
    stiffness_ratio: np.ndarray
    mount_forces: np.ndarray
    chassis_acceleration: np.ndarray
    energy_percent: np.ndarray
    mount_names: tuple
    modes: dict
    at_excitation: "CouplingSweep | None" = None

    @property
    def norm(self) -> np.ndarray:
        """‖D‖ in the norm of ``settings.norm``: (n_f,)."""
        return self.spectrum.norm(self.settings.norm)

    @property
    def dof_labels(self) -> tuple:
        """Labels of the 12 dofs."""
        return self.modes["coupled"].dof_labels

    def to_dict(self) -> dict:
        """The JSON document of ``docs/coupling.md`` (``coupling.json``)."""
        from .document import sweep_document

        return sweep_document(self)


def _evaluate(model: CouplingModel, omegas, excitation: Excitation, settings: CouplingSettings,
              orders) -> dict:
    """All per-frequency arrays of one batch of frequencies."""
    A, B = coupling_blocks(model, omegas)
    spectrum = coupling_spectrum(model, omegas, (A, B))
    q0 = blocked_response(model, omegas, excitation)
    q = exact_response(model, omegas, excitation)
    found = coupling_order(A, B, q0, q, model.powerplant.M, model.chassis.M,
                           settings.tolerance, settings.max_order, settings.vector_norm)
    force_c = excitation.force(omegas)[:, 6:] if excitation.loads_chassis else None
    return {
        "spectrum": spectrum,
        "blocked": q0,
        "exact": q,
        "orders": partial_sums(A, B, q0, orders),
        "order": found,
        "bound_order": bound_order(spectrum.norm(settings.norm), settings.tolerance,
                                   settings.max_order),
        "chassis_first_order": chassis_first_order(B, q0),
        "chassis_inertia": chassis_inertia_approximation(model, omegas, q0[:, :6], force_c),
        "stiffness_ratio": stiffness_inertia_ratio(model, omegas, "paper"),
        "mount_forces": mount_forces(model, omegas, q),
        "chassis_acceleration": accelerations(omegas, q[:, 6:]),
        "energy_percent": kinetic_energy_distribution(model.M, q),
    }


def _concatenate(batches: list) -> dict:
    first = batches[0]
    out = {}
    for key, value in first.items():
        items = [b[key] for b in batches]
        if key == "spectrum":
            out[key] = CouplingSpectrum(*(np.concatenate([getattr(s, f) for s in items])
                                          for f in ("omegas", "product_eigenvalues",
                                                    "spectral_radius", "norm_frobenius",
                                                    "norm_2")))
        elif key == "order":
            out[key] = CouplingOrder(
                value.tolerance, value.max_order, value.vector_norm,
                np.concatenate([o.powerplant for o in items]),
                np.concatenate([o.chassis for o in items]),
                np.concatenate([o.errors for o in items], axis=1))
        elif key == "orders":
            out[key] = {n: np.concatenate([o[n] for o in items]) for n in value}
        else:
            out[key] = np.concatenate(items)
    return out


def _modes(model: CouplingModel) -> dict:
    names = model.vehicle.conventions
    return {
        "blocked_powerplant": modal_analysis(model.powerplant, names),
        "blocked_chassis": modal_analysis(model.chassis, names),
        "coupled": modal_analysis(model.coupled, names),
    }


def coupling_sweep(vehicle, frequencies_hz, excitation: Excitation | None = None, *,
                   tolerance: float = 0.01, max_order: int = 30, norm: str = "frobenius",
                   vector_norm: str = "kinetic", orders=(1, 2), progress=None) -> CouplingSweep:
    """The coupling analysis of a vehicle over a frequency grid.

    Parameters
    ----------
    vehicle : Vehicle, Problem or CouplingModel
        Must have a chassis.
    frequencies_hz : (n_f,) array [Hz]
        Increasing, > 0.
    excitation : Excitation, optional
        Default: a unit torque about the torque axis (:func:`default_excitation`).
    tolerance : float [-]
        Relative tolerance of the coupling order (the paper's 1 % is 0.01).
    max_order : int
        Largest coupling order tried.
    norm : {"frobenius", "2"}
        Norm of D for the bands, the onset and the tail bound.
    vector_norm : {"kinetic", "euclidean"}
        Error measure of a body's response (:mod:`mountopt.coupling.order`).
    orders : iterable of int
        Orders N whose full responses are kept (the paper's Figures 8–9 show 1 and 2).
    progress : callable, optional
        ``progress(done, total)`` after each batch of :data:`CHUNK` frequencies.

    Returns
    -------
    CouplingSweep

    Raises
    ------
    ModelError
        If the vehicle has no chassis.
    """
    model = coupling_model(vehicle)
    f = np.asarray(frequencies_hz, dtype=float)
    if f.ndim != 1 or f.size < 1 or np.any(f <= 0.0) or np.any(np.diff(f) <= 0.0):
        raise ValueError("frequencies_hz must be a non-empty, increasing array of values > 0.")
    settings = CouplingSettings(fmin_hz=float(f[0]), fmax_hz=float(f[-1]), points=int(f.size),
                                spacing="custom", tolerance=float(tolerance),
                                max_order=int(max_order), norm=norm, vector_norm=vector_norm)
    excitation = default_excitation(model.vehicle) if excitation is None else excitation
    omegas = rad_s_from_hz(f)
    batches = []
    for start in range(0, f.size, CHUNK):
        batches.append(_evaluate(model, omegas[start:start + CHUNK], excitation, settings, orders))
        if progress is not None:
            progress(min(start + CHUNK, f.size), f.size)
    data = _concatenate(batches)
    norm_values = data["spectrum"].norm(norm)
    at = None
    if excitation.frequency_hz is not None and f.size > 1:
        at = coupling_sweep(model, [excitation.frequency_hz], excitation, tolerance=tolerance,
                            max_order=max_order, norm=norm, vector_norm=vector_norm,
                            orders=orders)
    return CouplingSweep(
        vehicle_name=model.vehicle.name,
        frequencies_hz=f,
        settings=settings,
        excitation=excitation,
        bands_hz=bands_below_one(f, norm_values),
        onset_hz=onset_frequency(f, norm_values),
        mount_names=tuple(m.name for m in model.mounts),
        modes=_modes(model),
        at_excitation=at,
        **data,
    )


def analyze_coupling(problem, overrides: dict | None = None, progress=None) -> CouplingSweep:
    """The coupling sweep of a problem file, as ``mountopt analyze FILE --coupling`` runs it.

    Parameters
    ----------
    problem : Problem
        A loaded problem file (:func:`mountopt.load_problem`) with a chassis.
    overrides : dict, optional
        Values replacing the file's: ``fmin_hz``, ``fmax_hz``, ``points``, ``tolerance``
        (``[analysis]``) and ``rpm``, ``cylinders``, ``torque_N_m``
        (``[excitation.idle_torque]``).
    progress : callable, optional
        ``progress(done, total)``.

    Returns
    -------
    CouplingSweep
    """
    overrides = overrides or {}
    model = coupling_model(problem)
    analysis_keys = ("fmin_hz", "fmax_hz", "points", "tolerance")
    settings = read_settings(problem, {k: overrides.get(k) for k in analysis_keys})
    excitation = read_excitation(
        problem, {k: overrides.get(k) for k in ("rpm", "cylinders", "torque_N_m")})
    sweep = coupling_sweep(model, settings.frequencies_hz(), excitation,
                           tolerance=settings.tolerance, max_order=settings.max_order,
                           norm=settings.norm, vector_norm=settings.vector_norm,
                           progress=progress)
    return _with_settings(sweep, settings)


def _with_settings(sweep: CouplingSweep, settings: CouplingSettings) -> CouplingSweep:
    return dataclasses.replace(sweep, settings=settings)
