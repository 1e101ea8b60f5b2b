"""Powerplant–chassis coupling across frequency (paper sections 2.3–4.2).

The coupling matrix ``D(ω)`` of eq. (17) splits the coupled response into the responses of the
blocked bodies and their interaction, ``q = q0 + D q``. This package computes, vectorised over
a frequency grid:

* D, its eigenvalues (18), spectral radius, norms (23), the determinant identity (19) and the
  bands where ‖D‖ < 1 (:mod:`.coupling_matrix`);
* the Neumann series, the coupling order N of eq. (24) for an excitation and the
  excitation-free bound (:mod:`.order`);
* the exact (14), blocked (16), order-N (24) responses and the approximations (31)–(32), mount
  forces and chassis accelerations (:mod:`.response`), the closed forms (29), (33), (36)
  (:mod:`.closed_forms`);
* idle torque, point loads and ground displacements (:mod:`.excitation`) and the problem-file
  sections ``[analysis]`` and ``[excitation]`` (:mod:`.settings`);
* frequency-dependent mounts (issue 14): K*(ω) in every block (:mod:`.dynamic`), idle
  isolation and engine shake (:mod:`.isolation`, ``[dynamic_analysis]`` in
  :mod:`.dynamic_settings`), all of it in one call (:func:`analyze_dynamic`).

Every sweep uses one eigendecomposition per system (:mod:`.resolvent`); :mod:`.naive` holds the
per-frequency reference loops the fast paths are tested and benchmarked against.

Example
-------
>>> import numpy as np, mountopt
>>> from mountopt.coupling import coupling_sweep, idle_torque
>>> problem = mountopt.load_problem("problems/demo-4cyl-chassis.toml")
>>> sweep = coupling_sweep(problem, np.linspace(20.0, 30.0, 101),
...                        idle_torque(problem, 60.0, cylinders=4, rpm=750))
>>> sweep.at_excitation.frequencies_hz.tolist()
[25.0]
>>> bool(sweep.spectrum.spectral_radius.max() < 1.0)
True
"""

from .closed_forms import (
    AssumptionError,
    chassis_three_mount_response,
    chassis_tra_response,
    tra_rotation,
)
from .coupling_matrix import (
    CouplingSpectrum,
    assemble_coupling_matrix,
    bands_below_one,
    coupling_blocks,
    coupling_norms,
    coupling_spectrum,
    determinant_identity,
    onset_frequency,
    spectral_radius,
)
from .dynamic import DynamicCouplingModel
from .dynamic_run import DynamicAnalysis, analyze_dynamic
from .excitation import Excitation, ground_displacement, idle_torque, point_load
from .isolation import EngineShake, IdleIsolation, engine_shake, idle_isolation
from .model import CouplingModel, coupling_model
from .order import (
    NOT_REACHED,
    CouplingOrder,
    bound_order,
    coupling_order,
    neumann_tail_bound,
    partial_sums,
)
from .resolvent import Resolvent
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
from .settings import CouplingSettings, read_excitation, read_settings
from .sweep import CouplingSweep, analyze_coupling, coupling_sweep

__all__ = [
    "AssumptionError",
    "CouplingModel",
    "CouplingOrder",
    "CouplingSettings",
    "CouplingSpectrum",
    "CouplingSweep",
    "DynamicAnalysis",
    "DynamicCouplingModel",
    "EngineShake",
    "Excitation",
    "IdleIsolation",
    "NOT_REACHED",
    "Resolvent",
    "accelerations",
    "analyze_coupling",
    "analyze_dynamic",
    "assemble_coupling_matrix",
    "bands_below_one",
    "blocked_response",
    "bound_order",
    "chassis_first_order",
    "chassis_inertia_approximation",
    "chassis_three_mount_response",
    "chassis_tra_response",
    "coupling_blocks",
    "coupling_model",
    "coupling_norms",
    "coupling_order",
    "coupling_spectrum",
    "coupling_sweep",
    "determinant_identity",
    "engine_shake",
    "exact_response",
    "ground_displacement",
    "idle_isolation",
    "idle_torque",
    "kinetic_energy_distribution",
    "mount_forces",
    "neumann_tail_bound",
    "onset_frequency",
    "partial_sums",
    "point_load",
    "read_excitation",
    "read_settings",
    "spectral_radius",
    "stiffness_inertia_ratio",
    "tra_rotation",
]
