"""The machine-readable analysis document (keys documented in ``docs/json-output.md``).

The keys are a stable interface: add new ones, never rename or remove one without bumping
``schema``.
"""

from __future__ import annotations

import json
import math

from ..analysis.document import SCHEMA, analysis_document

__all__ = ["SCHEMA", "analysis_document", "dumps_json"]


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
