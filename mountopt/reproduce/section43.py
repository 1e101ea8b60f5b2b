"""Section 4.3 end to end: the TRA-decoupled 4-cylinder and its chassis (Figures 6, 8, 9).

1. ``problems/paper-4cyl-tra.toml`` is solved (IPOPT layout stage, then the convex stiffness
   stage at IPOPT's geometry when it is installed: ``stage = "alternate"``); the NumPy verifier
   checks the result.
2. The decoupled powerplant sits on the identified chassis of ``problems/paper-4cyl.toml`` (the
   paper publishes none; ``paper-4cyl-tra.toml`` carries a copy, and a file without one gets
   it from ``paper-4cyl.toml``). Damping is the file's: η = 0.1 in the mounts, none in the
   suspensions, whose resonances (3–8 Hz) lie far below the 20–30 Hz of Figures 8–9.
3. Under the idle crank torque, the chassis response is computed three ways: exact (eq. 14),
   order-N (eq. 24) and the closed form (36), and the grounded powerplant response (29).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from ..coupling.closed_forms import chassis_three_mount_response, tra_rotation
from ..coupling.excitation import idle_torque
from ..coupling.model import coupling_model
from ..coupling.sweep import coupling_sweep
from ..units import rad_s_from_hz
from .paper_data import CLAIMS, IDLE

__all__ = ["TORQUE_N_M", "LOSS_FACTOR", "DecoupledStudy", "decoupled_study", "with_loss_factor"]

TORQUE_N_M = 25.0
"""Idle torque amplitude [N·m] of the reproduced FRFs. The paper gives none; responses are
linear in it, so only the magnitudes of Figures 6–9 depend on this choice. 25 N·m puts the
Figure 6 TRA peak inside the paper's axis (0–0.02 rad)."""

LOSS_FACTOR = 0.1
"""Loss factor η of every mount and suspension in the reproduced FRFs: the paper gives no
damping; 0.1 is a usual rubber value (and the value of ``paper-4cyl-tra.toml``)."""


def with_loss_factor(vehicle, eta: float = LOSS_FACTOR):
    """The vehicle with hysteretic loss factor ``eta`` in every undamped mount and suspension."""
    def damp(item):
        undamped = item.loss_factor == 0.0 and not np.any(item.damping)
        return dataclasses.replace(item, loss_factor=eta) if undamped else item

    chassis = vehicle.chassis
    if chassis is not None:
        chassis = dataclasses.replace(chassis, suspensions=tuple(damp(s) for s in
                                                                 chassis.suspensions))
    return dataclasses.replace(vehicle, mounts=tuple(damp(m) for m in vehicle.mounts),
                               chassis=chassis)


@dataclass(frozen=True)
class DecoupledStudy:
    """Results of section 4.3 on the decoupled 4-cylinder.

    Attributes
    ----------
    solution : LayoutResult
        The verified optimum of ``paper-4cyl-tra``.
    vehicle : Vehicle
        The decoupled powerplant on the identified chassis.
    grounded_hz : array [Hz]
        Figure 6 grid, 0.5–30 Hz.
    grounded_response : (n, 6) complex array [m, rad]
        Grounded powerplant under the crank torque (Figure 6).
    closed_form_theta_y : (n,) complex array [rad]
        Eq. (29) on the same grid.
    band_hz : array [Hz]
        Figures 8–9 grid, 20–30 Hz.
    sweep : CouplingSweep
        Exact and order-1/2/3 responses on ``band_hz``.
    chassis_closed_form : (n_band, 6) complex array
        Eq. (36) on ``band_hz``.
    """

    solution: object
    vehicle: object
    grounded_hz: np.ndarray
    grounded_response: np.ndarray
    closed_form_theta_y: np.ndarray
    band_hz: np.ndarray
    sweep: object
    chassis_closed_form: np.ndarray

    @property
    def off_axis_ratio(self) -> float:
        """Largest |other dof| / max |θ_y| of the grounded response [-] (SI: m and rad)."""
        theta_y = np.abs(self.grounded_response[:, 4]).max()
        others = np.abs(np.delete(self.grounded_response, 4, axis=1)).max()
        return float(others / theta_y)

    @property
    def eq29_deviation(self) -> float:
        """Largest relative difference between θ_y of the general solve and eq. (29) [-]."""
        exact = self.grounded_response[:, 4]
        return float(np.max(np.abs(exact - self.closed_form_theta_y) / np.abs(exact)))

    def order_error(self, body: str, order: int) -> np.ndarray:
        """Relative error of the order-N response of ``body`` on ``band_hz`` [-]."""
        return self.sweep.order.error(order, body)

    def closed_form_deviation(self, dof: int = 4) -> np.ndarray:
        """Relative difference of eq. (36) to the exact chassis response, one dof [-]."""
        exact = self.sweep.exact[:, 6 + dof]
        return np.abs(self.chassis_closed_form[:, dof] - exact) / np.abs(exact)


def decoupled_study(tra_problem, chassis_problem, progress: bool = False,
                    executor=None) -> DecoupledStudy:
    """Run section 4.3 (see the module docstring).

    Parameters
    ----------
    tra_problem : Problem
        ``problems/paper-4cyl-tra.toml``.
    chassis_problem : Problem
        ``problems/paper-4cyl.toml`` (its identified chassis is used).
    progress : bool
        Show the solver's per-start lines.
    executor : ExecutorSettings, optional
        Where the solver's starts run (:func:`mountopt.executor.run_tasks`; default ``auto``);
        the result is the same on every executor. ``mountopt reproduce`` runs the whole study
        as one task and its starts serially inside it.
    """
    from ..solve_api import solve

    # IPOPT for the layout, then the SDP for the stiffnesses at IPOPT's geometry.
    solution = solve(tra_problem, stage="alternate", progress=progress, executor=executor)
    vehicle = solution.vehicle
    if vehicle.chassis is None:
        vehicle = dataclasses.replace(vehicle, chassis=chassis_problem.vehicle.chassis)
    model = coupling_model(vehicle)
    idle = IDLE["4cyl"]
    excitation = idle_torque(vehicle, TORQUE_N_M, cylinders=idle["cylinders"], rpm=idle["rpm"])
    grounded_hz = np.linspace(0.5, 30.0, 591)
    low = coupling_sweep(model, grounded_hz, excitation, orders=(1,))
    omegas = rad_s_from_hz(grounded_hz)
    lo, hi = CLAIMS["neumann_band_hz"]
    band_hz = np.linspace(lo, hi, 201)
    sweep = coupling_sweep(model, band_hz, excitation, tolerance=CLAIMS["neumann_tolerance"],
                           orders=(1, 2, 3))
    return DecoupledStudy(
        solution=solution,
        vehicle=vehicle,
        grounded_hz=grounded_hz,
        grounded_response=low.blocked[:, :6],
        closed_form_theta_y=tra_rotation(model, omegas, TORQUE_N_M),
        band_hz=band_hz,
        sweep=sweep,
        chassis_closed_form=chassis_three_mount_response(model, rad_s_from_hz(band_hz),
                                                         TORQUE_N_M),
    )
