"""Small design problems with closed-form answers, shared by the nlp / verify / cli tests.

* :func:`crossing_problem` — a powerplant on four identical mounts at ``(±a, ±b, 0)`` from G,
  axes along R, principal inertia axes along R: every mode is a pure dof with
  ``f = √(k/m)/2π`` in closed form (bounce: ``4 k_w / m``). One shared variable k_w moves the
  bounce (and the θ_x, θ_y rotation) modes through the fixed longitudinal and lateral ones.
* :func:`tra_problem` — the 3-mount layout of paper section 4.3 (RHM, LHM at x(e) = 0, LTR along
  X only): with diagonal inertia, eq. (27) is eq. (35), linear in the three k_xx, whose
  solutions are a ray ``k = t v``; the TRA frequency fixes t.
"""

from __future__ import annotations

import math

import numpy as np

TWO_PI = 2.0 * math.pi

# Crossing layout: m = 100 kg, a = 0.4 m, b = 0.3 m, I = (4, 4, 6) kg m^2, so that the θ_x
# mode ("pitch about X") is 1.5 × bounce (m b²/Ixx = 2.25) and the θ_y mode ("roll about Y")
# 2 × bounce (m a²/Iyy = 4).
MASS = 100.0
A, B = 0.4, 0.3
INERTIA = (4.0, 4.0, 6.0)


def k_for(f_hz: float, mounts: int = 4) -> float:
    """Per-mount stiffness [N/m] putting a translation mode of the crossing layout at f_hz."""
    return MASS * (TWO_PI * f_hz) ** 2 / mounts


K_U, K_V, K_W = k_for(8.0), k_for(9.0), k_for(5.0)  # longitudinal 8 Hz, lateral 9, bounce 5


def crossing_problem(band=(10.0, 20.0), kw_bounds=(10.0, 200.0), starts=1, extra=()) -> dict:
    """Problem data (file units): bounce moved by the shared k_w into ``band`` [Hz]."""
    mounts = []
    for i, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
        mounts.append({"name": f"m{i + 1}", "position_mm": [1e3 * sx * A, 1e3 * sy * B, 0.0],
                       "euler_deg": [0.0, 0.0, 0.0],
                       "stiffness_N_per_mm": [K_U / 1e3, K_V / 1e3, K_W / 1e3]})
    return {
        "meta": {"name": "crossing"},
        "powerplant": {"mass_kg": MASS, "cg_mm": [0.0, 0.0, 0.0],
                       "inertia_kg_m2": dict(zip(("xx", "yy", "zz"), INERTIA))},
        "mounts": mounts,
        "optimize": {
            "starts": starts,
            "variables": [{"mount": "m1", "stiffness_N_per_mm": {
                "lower": [K_U / 1e3, K_V / 1e3, kw_bounds[0]],
                "upper": [K_U / 1e3, K_V / 1e3, kw_bounds[1]]}}],
            "links": [{"kind": "shared_stiffness", "mounts": ["m1", "m2", "m3", "m4"]}],
            "constraints": [{"kind": "frequency_band", "mode": "bounce", "min_hz": band[0],
                             "max_hz": band[1]}, *extra],
            "objectives": [{"kind": "baseline_distance"}],
        },
    }


# TRA layout (paper section 4.3): positions relative to G = 0 [m]; I = diag(8, 5, 7) kg m^2.
TRA_INERTIA = (8.0, 5.0, 7.0)
TRA_SITES = {"RHM": (0.0, -0.40, 0.15), "LHM": (0.0, 0.45, 0.20), "LTR": (0.25, 0.05, -0.25)}


def tra_ray() -> np.ndarray:
    """Direction v of the k_xx solving Σ k z = 0 and Σ k y z = 0 (eq. 35), v[0] = 1."""
    y = np.array([s[1] for s in TRA_SITES.values()])
    z = np.array([s[2] for s in TRA_SITES.values()])
    null = np.linalg.svd(np.vstack([z, y * z]))[2][-1]
    return null / null[0]


def tra_optimum(f_tra_hz: float) -> np.ndarray:
    """k_xx [N/m] of the least total stiffness with TRA frequency f_tra_hz: Σ k z² = ω² I_yy."""
    z = np.array([s[2] for s in TRA_SITES.values()])
    v = tra_ray()
    return v * (TWO_PI * f_tra_hz) ** 2 * TRA_INERTIA[1] / float(v @ z**2)


def tra_problem(f_tra_hz: float = 9.0, starts: int = 2) -> dict:
    """Least total stiffness with eq. (27) exactly and the TRA frequency ≥ f_tra_hz."""
    fixed = {"RHM": [50.0, 150.0], "LHM": [50.0, 150.0], "LTR": [0.0, 0.0]}  # k_yy, k_zz N/mm
    mounts, variables = [], []
    for name, site in TRA_SITES.items():
        mounts.append({"name": name, "position_mm": [1e3 * c for c in site],
                       "euler_deg": [0.0, 0.0, 0.0],
                       "stiffness_N_per_mm": [200.0, *fixed[name]]})
        variables.append({"mount": name, "stiffness_N_per_mm": {
            "lower": [10.0, *fixed[name]], "upper": [1000.0, *fixed[name]]}})
    return {
        "meta": {"name": "tra-closed-form"},
        "powerplant": {"mass_kg": 150.0, "cg_mm": [0.0, 0.0, 0.0],
                       "inertia_kg_m2": dict(zip(("xx", "yy", "zz"), TRA_INERTIA))},
        "mounts": mounts,
        "optimize": {
            "starts": starts,
            "variables": variables,
            "constraints": [{"kind": "tra_residual", "max": 0.0},
                            {"kind": "tra_frequency", "min_hz": f_tra_hz}],
            "objectives": [{"kind": "total_stiffness"}],
        },
    }


def nlp_and_verifier_at_random_point(design, nlp, seed: int):
    """The NLP's quantities and the verifier's checks at one random point of the design box.

    Returns
    -------
    dict
        ``x``, ``w0`` and ``p`` (the NLP's start there), ``values`` and ``terms`` (the NLP's rows
        and objective terms, in the verifier's units), ``check`` (the verifier's result) and
        ``table`` (its checks by name), ``rows`` (the NLP's inequality rows) and ``g`` (the NLP's
        scaled constraint values at the start).
    """
    from mountopt.verify import verify

    rng = np.random.default_rng(seed)
    x = design.space.lower + rng.random(design.space.size) * (design.space.upper
                                                              - design.space.lower)
    w0, p = nlp.start(x)
    values, terms = (np.array(v).ravel() for v in nlp.quantities(w0, p))
    check = verify(design, x)
    return {"x": x, "w0": w0, "p": p, "values": values, "terms": terms, "check": check,
            "table": {c.name: c for c in check.checks}, "rows": nlp.inequality_rows,
            "g": np.array(nlp.constraints(w0, p)).ravel()}
