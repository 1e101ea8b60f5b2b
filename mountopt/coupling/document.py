"""The coupling document ``coupling.json`` (keys in ``docs/coupling.md``) and terminal summary.

The keys are a stable interface: add new ones, never rename or remove one without bumping
:data:`SCHEMA`. Complex quantities are written as an amplitude and a phase [deg]; SI units.
"""

from __future__ import annotations

import json
import math

import numpy as np

from .order import NOT_REACHED

__all__ = ["SCHEMA", "sweep_document", "dumps_document", "format_summary"]

SCHEMA = "mountopt.coupling/1"


def _real(array, digits: int = 10):
    """``array`` as (nested) lists of floats rounded to ``digits`` significant digits.

    Each value is ``float(format(v, ".<digits>g"))``, formatted in one pass over the flattened
    array and nested afterwards (a coupling document holds about 10⁵ values; a call per row
    cost more than the formatting). Strict JSON has no NaN or inf: a non-finite value (e.g. an
    infinite relative error where the exact response is zero) is written as null.
    """
    a = np.asarray(array, dtype=float)
    spec = f".{digits}g"
    flat = a.ravel().tolist()
    if np.isfinite(a).all():
        values = [float(format(v, spec)) for v in flat]
    else:
        values = [float(format(v, spec)) if math.isfinite(v) else None for v in flat]
    return values[0] if a.ndim == 0 else _nest(values, a.shape)


def _nest(values: list, shape: tuple) -> list:
    """The flat row-major ``values`` as nested lists of ``shape``."""
    if len(shape) == 1:
        return values
    if shape[0] == 0:
        return []
    step = len(values) // shape[0]
    return [_nest(values[i * step:(i + 1) * step], shape[1:]) for i in range(shape[0])]


def _complex(array) -> dict:
    a = np.asarray(array)
    return {"amplitude": _real(np.abs(a)), "phase_deg": _real(np.degrees(np.angle(a)), 8)}


def _orders(values) -> list:
    return [None if int(n) == NOT_REACHED else int(n) for n in values]


def _body_curves(sweep) -> dict:
    response = {
        "exact": _complex(sweep.exact),
        "blocked": _complex(sweep.blocked),
    }
    for n, q in sorted(sweep.orders.items()):
        response[f"order_{n}"] = _complex(q)
    response["chassis_eq31"] = _complex(sweep.chassis_first_order)
    response["chassis_eq32"] = _complex(sweep.chassis_inertia)
    response["chassis_acceleration"] = _complex(sweep.chassis_acceleration)
    response["mount_forces_N"] = {"mounts": list(sweep.mount_names),
                                  **_complex(sweep.mount_forces)}
    response["energy_percent"] = _real(sweep.energy_percent, 8)
    return response


def _curves(sweep) -> dict:
    spectrum = sweep.spectrum
    return {
        "frequency_hz": _real(sweep.frequencies_hz),
        "coupling": {
            "spectral_radius": _real(spectrum.spectral_radius),
            "norm_frobenius": _real(spectrum.norm_frobenius),
            "norm_2": _real(spectrum.norm_2),
            "eigenvalue_moduli": _real(spectrum.eigenvalue_moduli),
            "stiffness_inertia_ratio": _real(sweep.stiffness_ratio),
        },
        "coupling_order": {
            "powerplant": _orders(sweep.order.powerplant),
            "chassis": _orders(sweep.order.chassis),
            "bound": _orders(sweep.bound_order),
            **{f"error_order_{n}": _real(sweep.order.errors[n - 1], 8)
               for n in (1, 2) if n <= sweep.order.max_order},
        },
        "response": _body_curves(sweep),
    }


def sweep_document(sweep) -> dict:
    """Build the JSON-ready dict of a :class:`~mountopt.coupling.sweep.CouplingSweep`."""
    from .._version import __version__

    modes = sweep.modes
    document = {
        "schema": SCHEMA,
        "mountopt_version": __version__,
        "problem": sweep.vehicle_name,
        "settings": sweep.settings.to_dict(),
        "excitation": {
            "description": sweep.excitation.description,
            "frequency_hz": sweep.excitation.frequency_hz,
            "sources": list(sweep.excitation.parts),
        },
        "dofs": list(sweep.dof_labels),
        "mounts": list(sweep.mount_names),
        "bands_norm_below_one_hz": [list(b) for b in sweep.bands_hz],
        "onset_frequency_hz": sweep.onset_hz,
        "modes": {
            "blocked_powerplant_hz": _real(modes["blocked_powerplant"].frequencies_hz),
            "blocked_chassis_hz": _real(modes["blocked_chassis"].frequencies_hz),
            "coupled_hz": _real(modes["coupled"].frequencies_hz),
            "coupled_labels": list(modes["coupled"].labels),
            "coupled_energy_percent": _real(modes["coupled"].energy_percent, 8),
        },
        **_curves(sweep),
        "at_excitation": None,
    }
    if sweep.at_excitation is not None:
        document["at_excitation"] = _curves(sweep.at_excitation)
    return document


def dumps_document(document: dict) -> str:
    """Serialise a coupling document as compact, strict JSON (one line per top-level key)."""
    lines = [f"  {json.dumps(key)}: {json.dumps(value, ensure_ascii=False, allow_nan=False)}"
             for key, value in document.items()]
    return "{\n" + ",\n".join(lines) + "\n}\n"


def _fmt_order(n: int) -> str:
    return "not reached" if int(n) == NOT_REACHED else f"N = {int(n)}"


def format_summary(sweep) -> str:
    """A few lines for the terminal: ρ(D), the Neumann bands and the values at the excitation."""
    s = sweep.settings
    f = sweep.frequencies_hz
    rho = sweep.spectrum.spectral_radius
    peak = int(np.argmax(rho))
    norm_name = "‖D‖_F" if s.norm == "frobenius" else "‖D‖₂"
    bands = ", ".join(f"{a:.2f}–{b:.2f} Hz" for a, b in sweep.bands_hz) or "none"
    onset = "never in the grid" if sweep.onset_hz is None else f"from {sweep.onset_hz:.2f} Hz"
    lines = [
        f"Coupling analysis (eqs. 14–36): {f.size} frequencies, {f[0]:g}–{f[-1]:g} Hz",
        f"  excitation: {sweep.excitation.description}",
        f"  ρ(D) peaks at {rho[peak]:.4g} ({f[peak]:.2f} Hz); {norm_name} < 1 {onset} "
        f"(bands: {bands})",
    ]
    at = sweep.at_excitation
    if at is not None:
        lines += [
            f"  at {at.frequencies_hz[0]:g} Hz: ρ(D) = {at.spectrum.spectral_radius[0]:.4g}, "
            f"‖D‖_F = {at.spectrum.norm_frobenius[0]:.4g}, ‖D‖₂ = {at.spectrum.norm_2[0]:.4g}, "
            f"‖K(c)‖/‖ω²M(c)‖ = {at.stiffness_ratio[0]:.4g}",
            f"    coupling order for {100 * s.tolerance:g} % ({s.vector_norm} norm): powerplant "
            f"{_fmt_order(at.order.powerplant[0])}, chassis {_fmt_order(at.order.chassis[0])}; "
            f"excitation-free bound {_fmt_order(at.bound_order[0])}",
        ]
    return "\n".join(lines) + "\n"
