"""Test vehicles of the coupling analysis, and checks that they are what they claim.

Imported by the other ``test_coupling_*`` modules. None of these chassis is the paper's (the
paper publishes none): they are plausible passenger-car values, documented here.

* :func:`passenger_car`: the paper's 4-cylinder powerplant and mounts (Tables 1–2) on a
  1100 kg chassis (inertias 450, 1800, 2000 kg·m², wheelbase 2.6 m, track 1.5 m, suspensions
  15/18/25 N/mm in X/Y/Z per corner), with a choice of damping.
* :func:`decoupled_layout`: a layout that meets the assumptions of eqs. (29), (33) and (36):
  diagonal inertias, three mounts with elastic axes along R (RHM, LHM at x(e) = 0, a torque
  rod acting in X only), stiffnesses chosen so that the TRA (∥ Y) is a mode (eq. 35).
"""

from __future__ import annotations

import numpy as np
import pytest

from mountopt.analysis.tra import tra_direction, tra_residual
from mountopt.coupling import coupling_model
from mountopt.model.bodies import Chassis, Mount, RigidBody, Suspension, Vehicle
from mountopt.units import DEG, MM, N_PER_MM, N_S_PER_MM

DAMPINGS = ("none", "hysteretic", "viscous", "mixed")

# Paper Table 1, 4-cylinder: position [mm], Euler ZYZ [deg], (k_u, k_v, k_w) [N/mm].
_PAPER_4CYL_MOUNTS = (
    ("1", (-184.0, -390.0, 299.0), (0.0, -90.0, -90.0), (216.0, 180.0, 60.0)),
    ("2", (-242.0, 511.0, 493.0), (0.0, -90.0, -90.0), (144.0, 132.0, 30.0)),
    ("3 (torque rod)", (19.0, -53.0, 35.0), (90.0, 10.0, -90.0), (120.0, 0.0, 0.0)),
)


def _tensor(xx, yy, zz, xy=0.0, xz=0.0, yz=0.0):
    # Table 2 gives products of inertia as integrals; the tensor holds their negatives.
    return np.array([[xx, -xy, -xz], [-xy, yy, -yz], [-xz, -yz, zz]])


def _chassis(cg_mm=(1150.0, 0.0, 250.0), viscous=True, loss_factor=0.0) -> Chassis:
    body = RigidBody(1100.0, np.array(cg_mm) * MM, np.diag([450.0, 1800.0, 2000.0]))
    damping = np.array([0.5, 0.5, 1.5]) * N_S_PER_MM if viscous else np.zeros(3)
    suspensions = [
        Suspension(name, np.array(p) * MM, np.array([15.0, 18.0, 25.0]) * N_PER_MM,
                   damping, loss_factor)
        for name, p in (("front left", (0.0, 750.0, 0.0)), ("front right", (0.0, -750.0, 0.0)),
                        ("rear left", (2600.0, 750.0, 0.0)), ("rear right", (2600.0, -750.0, 0.0)))
    ]
    return Chassis(body, tuple(suspensions))


def passenger_car(damping: str = "mixed") -> Vehicle:
    """The paper's 4-cylinder powerplant on an invented chassis.

    ``damping``: ``"none"``; ``"hysteretic"`` (mounts η = 0.1, suspensions η = 0.3: a
    frequency-independent complex stiffness); ``"viscous"`` (mounts 0.15 N·s/mm per axis,
    shock absorbers); ``"mixed"`` (mounts η = 0.1, viscous suspensions, as
    ``problems/demo-4cyl-chassis.toml``).
    """
    if damping not in DAMPINGS:
        raise ValueError(f"Bad value of damping: {damping!r}. Valid options are {DAMPINGS}.")
    mounts = []
    for name, p, angles, k in _PAPER_4CYL_MOUNTS:
        extra = {}
        if damping in ("hysteretic", "mixed"):
            extra["loss_factor"] = 0.1
        elif damping == "viscous":
            extra["damping"] = np.full(3, 0.15 * N_S_PER_MM) * (np.array(k) > 0)
        mounts.append(Mount.from_euler(name, np.array(p) * MM, "ZYZ", np.array(angles) * DEG,
                                       np.array(k) * N_PER_MM, **extra))
    powerplant = RigidBody(173.0, np.array([-222.0, 103.0, 292.0]) * MM,
                           _tensor(10.37, 5.53, 9.77, -1.72, -0.07, 1.84))
    chassis = _chassis(viscous=damping in ("viscous", "mixed"),
                       loss_factor=0.3 if damping == "hysteretic" else 0.0)
    return Vehicle(f"passenger-car-{damping}", powerplant, tuple(mounts), chassis)


# Decoupled layout: lever arms from G(e) [m] and global stiffness [N/m] of RHM and LHM.
_G_E = np.array([-0.2, 0.1, 0.3])
_RHM = (np.array([0.0, -0.45, 0.2]), np.array([100e3, 60e3, 150e3]))
_LHM = (np.array([0.0, 0.5, 0.2]), np.array([80e3, 50e3, 120e3]))
_ROD_X, _ROD_Z = 0.25, -0.15


def decoupled_layout(damping: str = "none", shared_cg_yz: bool = False) -> Vehicle:
    """A TRA-decoupled three-mount layout meeting the assumptions of (29), (33) and (36).

    The torque rod's stiffness and lateral position solve the two conditions of eq. (35),
    ``Σ k_xx z = 0`` and ``Σ k_xx y z = 0``, with RHM and LHM at ``x(e) = 0`` (eq. 34).

    Parameters
    ----------
    damping : {"none", "hysteretic", "viscous"}
        Hysteretic: η = 0.1 on every mount; viscous: mount damping proportional to stiffness
        (``C = 2e-3 s · K``), which keeps the TRA column of C(e) decoupled too.
    shared_cg_yz : bool
        Put G(c) at the same y and z as G(e) (the paper's simplification before eq. 35).
    """
    (r1, k1), (r2, k2) = _RHM, _LHM
    k_rod = -(k1[0] * r1[2] + k2[0] * r2[2]) / _ROD_Z
    y_rod = -(k1[0] * r1[1] * r1[2] + k2[0] * r2[1] * r2[2]) / (k_rod * _ROD_Z)
    sites = (("RHM", r1, k1), ("LHM", r2, k2),
             ("LTR", np.array([_ROD_X, y_rod, _ROD_Z]), np.array([k_rod, 0.0, 0.0])))
    mounts = []
    for name, r, k in sites:
        extra = {}
        if damping == "hysteretic":
            extra["loss_factor"] = 0.1
        elif damping == "viscous":
            extra["damping"] = 2e-3 * k
        mounts.append(Mount(name, _G_E + r, np.eye(3), k, **extra))
    powerplant = RigidBody(150.0, _G_E, np.diag([8.0, 5.0, 7.0]))
    cg = (1150.0, _G_E[1] / MM, _G_E[2] / MM) if shared_cg_yz else (1150.0, 0.0, 550.0)
    return Vehicle("decoupled", powerplant, tuple(mounts), _chassis(cg, viscous=False))


# --- the vehicles are what they claim --------------------------------------------------------

@pytest.mark.parametrize("damping", DAMPINGS)
def test_passenger_car_has_twelve_modes_in_1_to_20_hz(damping):
    from mountopt.analysis.modal import modal_analysis

    model = coupling_model(passenger_car(damping))
    f = modal_analysis(model.coupled, model.vehicle.conventions.mode_names).frequencies_hz
    assert f.shape == (12,)
    # the claim of the vehicle's docstring: every coupled mode between 1 and 20 Hz (no tolerance:
    # the lowest is 1.046 Hz and the highest 14.39 Hz for every damping, far from either end)
    assert 1.0 <= f[0] and f[-1] <= 20.0, f


@pytest.mark.parametrize("damping", ("none", "hysteretic", "viscous"))
def test_decoupled_layout_is_decoupled(damping):
    model = coupling_model(decoupled_layout(damping))
    q = tra_direction(model.powerplant.M, model.vehicle.conventions.torque_axis)
    # The TRA of a diagonal inertia under a torque about Y is Y itself.
    np.testing.assert_allclose(q, [0, 0, 0, 0, 1, 0], atol=1e-15)
    # Round-off of the constructed stiffnesses only (entries ~1e5 N/m, residual relative).
    assert tra_residual(model.powerplant.K, model.powerplant.M, q) < 1e-13
    for X in (model.powerplant.H, model.powerplant.C):
        column = X[:, 4].copy()
        column[4] = 0.0
        # H = ηK and C ∝ K inherit the decoupling exactly, to round-off.
        assert np.abs(column).max() <= 1e-12 * max(np.abs(X).max(), 1.0)


def test_demo_problem_file_matches_the_python_vehicle(repo_root):
    """problems/demo-4cyl-chassis.toml is the "mixed" passenger car (same matrices)."""
    from mountopt.io.problem_file import load_problem
    from mountopt.model.systems import vehicle_matrices

    demo = load_problem(repo_root / "problems/demo-4cyl-chassis.toml")
    from_file = vehicle_matrices(demo.vehicle)
    built = vehicle_matrices(passenger_car("mixed"))
    for name in ("M_e", "K_e", "H_e", "C_e", "M_c", "K_c", "H_c", "C_c", "K_ec", "H_ec", "C_ec"):
        a, b = getattr(from_file, name), getattr(built, name)
        # Same numbers through two routes (TOML in mm and N/mm, Python in SI): round-off only.
        np.testing.assert_allclose(a, b, rtol=1e-12, atol=1e-9 * max(np.abs(b).max(), 1.0),
                                   err_msg=name)
