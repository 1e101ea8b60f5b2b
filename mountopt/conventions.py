"""Conventions, stated as data.

The paper leaves several conventions implicit. mountopt names each one, stores it with the
model, and prints it in reports:

* **Euler sequence** of a mount's orientation (Φ, Θ, Ψ). ``"ZYZ"`` (the default, which reproduces
  the paper's Table 3) means ``Π = Rz(Φ) · Ry(Θ) · Rz(Ψ)``; ``"ZYX"`` (Cardan) means
  ``Π = Rz(Φ) · Ry(Θ) · Rx(Ψ)``. In both, the **rows** of Π are the mount's local u, v, w axes
  written in the global frame R, and ``K_i = Πᵀ diag(k_u, k_v, k_w) Π`` (paper eqs. 1–2).
* **Products of inertia.** ``"integral"`` (default, the paper's Table 2): the file gives
  ``Ixy = ∫ x y dm`` and the tensor holds ``−Ixy`` off the diagonal. ``"tensor"``: the file gives
  the tensor's off-diagonal entries themselves.
* **Torque axis**: the crankshaft direction in R, Y by default (a transverse engine).
* **Mode names**: the name of each rigid-body dof, used to label modes by dominant kinetic energy.
  The powerplant's defaults are the paper's names for a transverse engine, where roll is about
  Y; the chassis has its own, in vehicle language (bounce, pitch about Y, roll about X).
"""

from __future__ import annotations

from types import MappingProxyType

EULER_SEQUENCES = ("ZYZ", "ZYX")
"""Supported Euler sequences (intrinsic, in the order the angles are given)."""

DEFAULT_EULER_SEQUENCE = "ZYZ"

PRODUCT_OF_INERTIA_CONVENTIONS = ("integral", "tensor")
DEFAULT_PRODUCT_OF_INERTIA = "integral"

DEFAULT_TORQUE_AXIS = (0.0, 1.0, 0.0)

DOF_KEYS = ("x", "y", "z", "rx", "ry", "rz")
"""Keys of the six rigid-body dofs: translations along X, Y, Z and rotations about X, Y, Z."""

DOF_SYMBOLS = ("u_x", "u_y", "u_z", "θ_x", "θ_y", "θ_z")

DEFAULT_MODE_NAMES = MappingProxyType(
    {
        "x": "longitudinal",
        "y": "lateral",
        "z": "bounce",
        "rx": "pitch about X",
        "ry": "roll about Y",
        "rz": "yaw about Z",
    }
)
"""The paper's mode names for a transverse engine (crankshaft along Y, so roll is about Y)."""

DEFAULT_CHASSIS_MODE_NAMES = MappingProxyType(
    {
        "x": "fore-aft",
        "y": "lateral",
        "z": "bounce",
        "rx": "roll",
        "ry": "pitch",
        "rz": "yaw",
    }
)
"""The chassis' mode names, in vehicle language (X forward, so the body rolls about X and
pitches about Y): labels ``"chassis bounce"``, ``"chassis pitch"``, ``"chassis roll"``."""
