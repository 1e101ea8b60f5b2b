"""``dynamic_stiffness``: ``|K*(f)|`` of one mount axis at a frequency below a limit.

At the idle firing frequency, for example, a low dynamic stiffness isolates. The axis is
either a hydraulic one, ``|K*|`` from :func:`mountopt.model.dynamic.hydraulic_parts` of its
(possibly free) parameters, or a constant-spring axis without a dynamic model,
``|k (1 + jη) + jωc|`` with its (possibly free) rate k. Both are written once over the backend:
numbers in the verifier, CasADi expressions with exact derivatives in the NLP. A table, Prony
or fitted axis is fixed data (no design variable moves it) and is refused by name.

On a constant-spring axis the stiffness SDP takes it as the second-order cone
``‖(k, ηk + ωc)‖ ≤ limit`` (k is affine in its variables); on a hydraulic axis it refuses it by
name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...io.validate import MISSING
from ...model import backend as bk
from ...model.dynamic import HydraulicMount, hydraulic_parts
from ...model.engine import firing_frequency_hz
from ...units import N_PER_MM
from .base import TWO_PI, ConstraintKind, ConvexForm, NamedConstraint, Posed, Row, register, \
    row_label
from .loss_peak_frequency import AXES, hydraulic_axis_entry

__all__ = ["DynamicStiffnessLimit"]


@dataclass(frozen=True)
class DynamicStiffnessLimit(NamedConstraint):
    """``|K*(frequency_hz)| ≤ max_N_per_m`` on one mount axis.

    Attributes
    ----------
    mount : str
    axis : int
        Local axis 0, 1, 2 (u, v, w).
    frequency_hz : float [Hz]
    max_N_per_m : float [N/m]
    hydraulic : bool
        True for a hydraulic axis, False for a constant-spring axis.
    decoupler : tuple or None
        The hydraulic axis's decoupler (fixed data).
    loss_factor, damping : float [-, N·s/m]
        The constant-spring axis's fixed loss (its mount's η and the axis's c).
    """

    mount: str
    axis: int
    frequency_hz: float
    max_N_per_m: float
    hydraulic: bool = False
    decoupler: tuple | None = None
    loss_factor: float = 0.0
    damping: float = 0.0


def _idle_frequency(reader, problem, key) -> float:
    """The idle firing frequency of ``[optimize.idle]`` [Hz] (validated as the parser does)."""
    idle = problem.sections.get("optimize", {}).get("idle")
    if not isinstance(idle, dict):
        raise reader.error(f"{key}.frequency_hz", MISSING,
                           "give frequency_hz, or at_idle = true with an [optimize.idle] table")
    if "frequency_hz" in idle:
        return reader.number(idle["frequency_hz"], "optimize.idle.frequency_hz",
                             exclusive_minimum=0.0)
    for name in ("cylinders", "rpm"):
        if name not in idle:
            raise reader.error(f"optimize.idle.{name}", MISSING,
                               "give cylinders and rpm (or frequency_hz) for the idle excitation")
    return firing_frequency_hz(
        reader.integer(idle["cylinders"], "optimize.idle.cylinders", minimum=1, maximum=16),
        reader.number(idle["rpm"], "optimize.idle.rpm", exclusive_minimum=0.0))


@register
class DynamicStiffnessKind(ConstraintKind):
    kind = "dynamic_stiffness"
    doc_order = 96
    spec = DynamicStiffnessLimit
    keys = ("mount", "axis", "frequency_hz", "at_idle", "max_N_per_mm")
    doc_keys = ("`mount`, `axis`, `frequency_hz` or `at_idle = true` (the `[optimize.idle]` "
                "firing frequency), `max_N_per_mm` (required)")
    doc_meaning = ("the magnitude of `K*(f)` of a hydraulic or constant-spring mount axis at most "
                   "`max_N_per_mm` ([dynamic-mounts.md](dynamic-mounts.md))")

    def parse(self, reader, problem, entry, key):
        mount, axis, model = hydraulic_axis_entry(reader, problem, entry, key, self.kind)
        if model is not None and not isinstance(model, HydraulicMount):
            raise reader.error(f"{key}.axis", entry["axis"],
                               f"axis {AXES[axis]} of mount '{mount}' has a {model.model} "
                               "model, which is fixed data: no design variable moves its |K*| "
                               "(give a hydraulic axis or a constant-spring axis)")
        at_idle = reader.boolean(entry.get("at_idle", False), f"{key}.at_idle")
        if at_idle == ("frequency_hz" in entry):
            raise reader.error(f"{key}.frequency_hz", entry.get("frequency_hz", MISSING),
                               "give exactly one of frequency_hz and at_idle = true")
        frequency = (_idle_frequency(reader, problem, key) if at_idle else
                     reader.number(entry["frequency_hz"], f"{key}.frequency_hz", minimum=0.0))
        if "max_N_per_mm" not in entry:
            raise reader.error(f"{key}.max_N_per_mm", MISSING, "give the limit of |K*| in N/mm")
        limit = reader.number(entry["max_N_per_mm"], f"{key}.max_N_per_mm",
                              exclusive_minimum=0.0) * N_PER_MM
        found = problem.vehicle.mount(mount)
        extra = (dict(hydraulic=True, decoupler=model.decoupler) if model is not None else
                 dict(loss_factor=found.loss_factor, damping=float(found.damping[axis])))
        return DynamicStiffnessLimit(mount=mount, axis=axis, frequency_hz=frequency,
                                     max_N_per_m=limit, name=entry.get("name"), **extra)

    def rows(self, c, ctx):
        omega = TWO_PI * c.frequency_hz
        if c.hydraulic:
            re, im = hydraulic_parts(ctx.hydraulic_parameters(c.mount, c.axis), omega,
                                     c.decoupler)
        else:
            k = ctx.mount_stiffness(c.mount)[c.axis]
            re, im = k, c.loss_factor * k + omega * c.damping
        squared = re * re + im * im
        label = row_label(c, f"dynamic stiffness of mount {c.mount} {AXES[c.axis]} at "
                          f"{c.frequency_hz:g} Hz")
        # Posed on |K*|²/limit² ≤ 1, smooth where |K*| = 0 too.
        return [Row(label, bk.sqrt(squared) / N_PER_MM, 0.0, c.max_N_per_m / N_PER_MM, "N/mm",
                    lambda: Posed(squared / c.max_N_per_m ** 2, -np.inf, 1.0))]

    def plausibility(self, problem, entry, key):
        limit = entry.get("max_N_per_mm")
        if isinstance(limit, (int, float)) and not isinstance(limit, bool) and \
                math.isfinite(limit) and 0.0 < limit < 1.0:
            return [(f"{key}.max_N_per_mm", limit,
                     "a limit below 1 N/mm is unusual for a powerplant mount; is it in N/mm?")]
        return []

    def convex_refusal(self, c, problem):
        if c.hydraulic:
            return ("dynamic_stiffness: |K*| of a hydraulic axis is not convex in its "
                    "parameters, which are not variables of the stiffness SDP")
        return None

    def convex_form(self, c, ctx):
        # A constant-spring axis: ‖(k, ηk + ωc)‖ ≤ L, a second-order cone in k, which is affine
        # in the SDP's scaled stiffnesses s: k = k0 + (factors · k_ref) s (convex/basis.py).
        index = 3 * [m.name for m in ctx.problem.space.base.mounts].index(c.mount) + c.axis
        a = ctx.basis.local_factors[index] * ctx.k_ref
        k0 = float(ctx.basis.local_constant[index])
        eta, wc = c.loss_factor, TWO_PI * c.frequency_hz * c.damping
        L = c.max_N_per_m
        A = np.vstack([np.zeros_like(a), a, eta * a]) / L
        b = np.array([L, k0, eta * k0 + wc]) / L
        label = (f"dynamic_stiffness: |K*| of mount {c.mount} {AXES[c.axis]} at "
                 f"{c.frequency_hz:g} Hz ≤ {L / N_PER_MM:g} N/mm")
        return ConvexForm(label, (ctx.linear_cone("soc", A, b),))
