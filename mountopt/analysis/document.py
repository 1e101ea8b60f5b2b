"""The machine-readable analysis document (keys documented in ``docs/json-output.md``).

The keys are a stable interface: add new ones, never rename or remove one without bumping
``schema``. It lives in the analysis layer so that :meth:`Analysis.to_dict
<mountopt.analysis.run.Analysis.to_dict>` needs nothing above it; :mod:`mountopt.report.json_document`
re-exports it beside the JSON writer.
"""

from __future__ import annotations

import numpy as np

from .._version import __version__

__all__ = ["SCHEMA", "analysis_document"]

SCHEMA = "mountopt.analysis/1"


def _list(array, digits: int = 10):
    return [float(f"{v:.{digits}g}") for v in np.asarray(array, dtype=float).ravel()]


def _modal(result) -> dict:
    from .decoupling import coincident_modes

    return {
        "frequencies_hz": _list(result.frequencies_hz),
        "labels": list(result.labels),
        "dofs": list(result.dof_labels),
        "energy_percent": [_list(row, 8) for row in result.energy_percent],
        "dominant_energy_percent": _list(result.dominant_energy_percent, 8),
        "coincident_modes": [[i + 1 for i in g.indices] for g in coincident_modes(result)],
    }


def analysis_document(analysis) -> dict:
    """Build the JSON-ready dict of an :class:`~mountopt.analysis.run.Analysis`."""
    vehicle = analysis.vehicle
    conv = vehicle.conventions
    tra = analysis.tra
    document = {
        "schema": SCHEMA,
        "mountopt_version": __version__,
        "problem": vehicle.name,
        "conventions": {
            "euler_sequence": conv.euler_sequence,
            "product_of_inertia": conv.product_of_inertia,
            "torque_axis": _list(conv.torque_axis),
            "mode_names": dict(conv.mode_names),
            "chassis_mode_names": dict(conv.chassis_mode_names),
        },
        "systems": {name: _modal(result) for name, result in analysis.systems.items()},
        "tra": {
            "direction": _list(tra.direction),
            "axis": _list(tra.axis),
            "residual": float(tra.residual),
            "rayleigh_frequency_hz": float(tra.rayleigh_frequency_hz),
            "mode_index": int(tra.mode_index),
            "mode_frequency_hz": float(tra.mode_frequency_hz),
            "energy_fraction_percent": 100.0 * float(tra.energy_fraction),
        },
        "decoupling": analysis.decoupling.to_dict(),
    }
    if getattr(analysis, "operating_point", None) is not None:
        # The load case whose equilibrium gave the dynamic rates (mounts with rate curves).
        document["operating_point"] = analysis.operating_point
    return document
