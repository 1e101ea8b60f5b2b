"""The load-case quantities over the backend: numbers or CasADi expressions of the design.

The layout NLP poses each load case's equilibrium state q as variables with the equations
``R(q; x) − F = 0`` (``mountopt/nlp/loads.py``); this module writes R, the mounts' local
deflections, forces and rates once over :mod:`mountopt.model.backend`, with the mount's
position, Π and ``stiffness`` possibly symbolic. The meaning of ``stiffness`` is that of
:func:`mountopt.loads.equilibrium.characteristic_of`: a linear axis's dynamic rate, or on a
tabulated axis ``scale × table_rate`` (the rate variables scale the whole curve). The NumPy
equilibrium (:mod:`.equilibrium`) is the verifier's own, vectorised arithmetic of the same laws;
``tests/test_loads_nlp.py`` checks the two agree.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..model import backend as bk
from ..model.kinematics import transfer_matrix

__all__ = ["AxisState", "axis_state", "mount_lever", "restoring_terms"]


@dataclass(frozen=True)
class AxisState:
    """One axis at a deflection: force [N], static tangent rate and dynamic rate [N/m]."""

    force: object
    rate: object
    dynamic_rate: object


def axis_state(law, stiffness, deflection) -> AxisState:
    """The law of one axis at ``deflection`` [m], with the mount's ``stiffness`` entry [N/m].

    Parameters
    ----------
    law : AxisLaw
        The file's law of the axis (a tabulated law is used at scale 1 and scaled here).
    stiffness : float or casadi expression [N/m]
        ``Mount.stiffness`` of the axis.
    deflection : float or casadi expression [m]
    """
    if law.is_linear:
        static = stiffness / law.dynamic_to_static
        return AxisState(static * (deflection + law.preload_offset), static + 0.0 * deflection,
                         stiffness + 0.0 * deflection)
    base = law.scaled(1.0)
    scale = stiffness / base.table_rate
    rate = base.rate_at(deflection, scale)
    return AxisState(base.force_at(deflection, scale), rate, law.dynamic_to_static * rate)


def mount_lever(rotation, position, cg):
    """``Π_i T_i(e)`` (3×6): the powerplant displacement at G → the mount's local deflection."""
    return bk.matmul(rotation, transfer_matrix(position - cg))


def restoring_terms(mounts, q):
    """Every mount's deflection and axis states at q, and the restoring force ``R(q)``.

    Parameters
    ----------
    mounts : sequence of (name, characteristic, rotation, position, cg, stiffness)
        Per mount: its characteristic (None: linear), Π, position, the powerplant's G and
        ``stiffness`` (numbers or CasADi).
    q : (6,) array or casadi column [m, rad]

    Returns
    -------
    tuple
        ``(states, R)``: ``states[name] = (δ, [AxisState u, v, w])`` and R [N, N·m].
    """
    from ..model.curves import MountCharacteristic

    states, total = {}, None
    for name, characteristic, rotation, position, cg, stiffness in mounts:
        lever = mount_lever(rotation, position, cg)
        delta = bk.matmul(lever, q)
        laws = characteristic if characteristic is not None else MountCharacteristic.linear(
            [1.0, 1.0, 1.0])
        axes = [axis_state(law, stiffness[a], delta[a]) for a, law in enumerate(laws.axes)]
        term = bk.matmul(bk.transpose(lever), bk.column([s.force for s in axes]))
        total = term if total is None else total + term
        states[name] = (delta, axes)
    return states, total
