"""``loss_peak_frequency``: a hydraulic mount's loss-angle peak within ±Δ Hz of a mode.

The peak is the local maximum of the loss angle next to the fluid resonance,
:func:`mountopt.model.dynamic.hydraulic_loss_peak_omega`: a closed form at zero main-rubber
damping, polished by a fixed number of Newton steps otherwise, written once over the backend, so
the verifier gets a number and the NLP an expression of the hydraulic parameters with exact
derivatives (docs/dynamic-mounts.md, "Designing with it"). The mode is the ordinary modal
analysis's, with the dynamic axes at their reference frequency (``Mount.dynamic``).

Not convex (and not in the SDP's variables): the stiffness stage refuses it by name.
"""

from __future__ import annotations

from dataclasses import dataclass

from ...io.validate import MISSING
from ...model.dynamic import HydraulicMount, hydraulic_loss_peak_omega
from . import fields
from .base import TWO_PI, ConstraintKind, ModeSelector, NamedConstraint, Row, register, row_label

__all__ = ["LossPeakFrequency", "hydraulic_axis_entry"]

AXES = ("u", "v", "w")


@dataclass(frozen=True)
class LossPeakFrequency(NamedConstraint):
    """``|f_peak(mount, axis) − f(mode)| ≤ within_hz``.

    Attributes
    ----------
    mount : str
    axis : int
        Local axis 0, 1, 2 (u, v, w); it has a hydraulic model without decoupler.
    mode : ModeSelector
    within_hz : float [Hz]
    """

    mount: str
    axis: int
    mode: ModeSelector
    within_hz: float


def hydraulic_axis_entry(reader, problem, entry, key, kind: str):
    """``(mount name, axis index, model of that axis)`` of a constraint entry's mount/axis."""
    for name in ("mount", "axis"):
        if name not in entry:
            raise reader.error(f"{key}.{name}", MISSING,
                               f"{kind} needs mount and axis (u, v or w)")
    mount = fields.mount_name(reader, problem, entry["mount"], f"{key}.mount")
    axis = AXES.index(reader.choice(entry["axis"], f"{key}.axis", AXES))
    found = problem.vehicle.mount(mount)
    model = found.dynamic[axis] if found.dynamic is not None else None
    return mount, axis, model


@register
class LossPeakFrequencyKind(ConstraintKind):
    kind = "loss_peak_frequency"
    doc_order = 95
    spec = LossPeakFrequency
    keys = ("mount", "axis", "system", "mode", "mode_index", "within_hz")
    doc_keys = ("`mount`, `axis` (a hydraulic axis), `system`, `mode` or `mode_index`, "
                "`within_hz` (required)")
    doc_meaning = ("the loss-angle peak of the mount axis's hydraulic model within ± `within_hz` "
                   "of the mode's frequency ([dynamic-mounts.md](dynamic-mounts.md))")

    def parse(self, reader, problem, entry, key):
        mount, axis, model = hydraulic_axis_entry(reader, problem, entry, key, self.kind)
        if not isinstance(model, HydraulicMount) or model.decoupler is not None:
            found = ("no dynamic model" if model is None else
                     "a decoupler" if isinstance(model, HydraulicMount) else
                     f"a {model.model} model")
            raise reader.error(f"{key}.axis", entry["axis"],
                               f"axis {AXES[axis]} of mount '{mount}' has {found}; "
                               f"{self.kind} needs a hydraulic model without decoupler (its "
                               "peak has a closed form)")
        _, mode = fields.mode(reader, problem, entry, key, required=True)
        if "within_hz" not in entry:
            raise reader.error(f"{key}.within_hz", MISSING, "give the half-width Δ in Hz")
        within = reader.number(entry["within_hz"], f"{key}.within_hz", exclusive_minimum=0.0)
        return LossPeakFrequency(mount=mount, axis=axis, mode=mode, within_hz=within,
                                 name=entry.get("name"))

    def rows(self, c, ctx):
        peak_hz = hydraulic_loss_peak_omega(ctx.hydraulic_parameters(c.mount, c.axis)) / TWO_PI
        gap = peak_hz - ctx.mode(c.mode, str(c.mode)).frequency_hz
        return [Row(row_label(c, f"loss peak of mount {c.mount} {AXES[c.axis]} − {c.mode}"),
                    gap, -c.within_hz, c.within_hz, "Hz")]

    def convex_refusal(self, c, problem):
        return ("loss_peak_frequency: the peak frequency is a nonlinear function of hydraulic "
                "parameters, which are not variables of the stiffness SDP")
