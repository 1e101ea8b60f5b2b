"""Vehicles with frequency-dependent mounts for the analysis tests (issue 14)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

import mountopt
from mountopt.model.dynamic import ConstantStiffness, HydraulicMount, PronyElastomer

ROOT = Path(__file__).resolve().parents[1]
DEMO = ROOT / "problems" / "demo-4cyl-chassis.toml"

# The hydromount of tests/test_dynamic_models.py (fluid resonance near 10 Hz).
HYDRO = dict(main_rate=2.5e5, main_damping=150.0, upper_compliance=2.25e-11,
             lower_compliance=2.25e-9, track_inertia=1.1e7, track_resistance=1.2e9,
             piston_area=3e-3)


def demo_vehicle():
    return mountopt.load_problem(DEMO).vehicle


def _constant_axes(mount, viscous: bool):
    return tuple(ConstantStiffness(rate=mount.stiffness[i],
                                   loss_factor=0.0 if viscous else mount.loss_factor,
                                   damping=mount.damping[i]) for i in range(3))


def as_constant_models(vehicle, viscous: bool = False):
    """Every mount axis as a ConstantStiffness of its own rate, loss factor and damping."""
    mounts = []
    for m in vehicle.mounts:
        mounts.append(dataclasses.replace(m, dynamic=_constant_axes(m, viscous), loss_factor=0.0,
                                          reference_frequency_hz=10.0))
    return dataclasses.replace(vehicle, mounts=tuple(mounts))


def viscous_variant(vehicle):
    """The vehicle with viscous mount damping (c = η k / ω at 10 Hz) instead of a loss factor."""
    w = 2 * np.pi * 10.0
    mounts = tuple(dataclasses.replace(m, damping=m.loss_factor * m.stiffness / w, loss_factor=0.0)
                   for m in vehicle.mounts)
    return dataclasses.replace(vehicle, mounts=mounts)


def hydro_vehicle(prony: bool = True, loss_factor_elsewhere: bool = True):
    """The demo vehicle with a hydromount on mount 1's w axis and a Prony elastomer on mount
    2's u axis; the other axes keep their constant rates."""
    vehicle = demo_vehicle()
    if not loss_factor_elsewhere:
        vehicle = viscous_variant(vehicle)
    mounts = []
    for m in vehicle.mounts:
        axes = list(_constant_axes(m, viscous=not loss_factor_elsewhere))
        if m.name == "1":
            axes[2] = HydraulicMount(**HYDRO)
        elif m.name == "2" and prony:
            k = m.stiffness[0]
            axes[0] = PronyElastomer(equilibrium_rate=0.7 * k, rates=[0.3 * k, 0.2 * k],
                                     relaxation_times=[1e-2, 2e-3])
        mounts.append(dataclasses.replace(m, dynamic=tuple(axes), loss_factor=0.0,
                                          reference_frequency_hz=10.0))
    return dataclasses.replace(vehicle, mounts=tuple(mounts))


def relative_rows(a, b):
    """Largest row-wise relative difference ``‖a_f − b_f‖ / ‖b_f‖``."""
    a, b = np.asarray(a), np.asarray(b)
    a = a.reshape(a.shape[0], -1)
    b = b.reshape(b.shape[0], -1)
    return float(np.max(np.linalg.norm(a - b, axis=1) / np.linalg.norm(b, axis=1)))
