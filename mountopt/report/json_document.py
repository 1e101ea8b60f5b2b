"""The machine-readable analysis document (keys documented in ``docs/json-output.md``).

The keys are a stable interface: add new ones, never rename or remove one without bumping
``schema``.
"""

from __future__ import annotations

import json
import math

import numpy as np

__all__ = ["SCHEMA", "analysis_document", "dumps_json"]

SCHEMA = "mountopt.analysis/1"


def _list(array, digits: int = 10):
    return [float(f"{v:.{digits}g}") for v in np.asarray(array, dtype=float).ravel()]


def _modal(result) -> dict:
    return {
        "frequencies_hz": _list(result.frequencies_hz),
        "labels": list(result.labels),
        "dofs": list(result.dof_labels),
        "energy_percent": [_list(row, 8) for row in result.energy_percent],
        "dominant_energy_percent": _list(result.dominant_energy_percent, 8),
    }


def analysis_document(analysis) -> dict:
    """Build the JSON-ready dict of an :class:`~mountopt.api.Analysis`."""
    from .. import __version__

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
    }
    if getattr(analysis, "operating_point", None) is not None:
        # The load case whose equilibrium gave the dynamic rates (mounts with rate curves).
        document["operating_point"] = analysis.operating_point
    return document


def _finite(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_finite(v) for v in value]
    return value


def dumps_json(document: dict) -> str:
    """Serialise a document as strict JSON (NaN and inf become null)."""
    return json.dumps(_finite(document), indent=2, ensure_ascii=False, allow_nan=False) + "\n"
