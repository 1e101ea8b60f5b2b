"""Synthetic identification problems for the tests of ``mountopt identify``.

The synthetic vehicle is the paper's 6-cylinder powerplant and mounts (Tables 1–2) on a known,
plausible chassis. Its own frequencies (NumPy analysis) are the targets; the [identify] file
starts from a perturbed chassis.
"""

from __future__ import annotations

import copy
import tomllib
from pathlib import Path

import mountopt

REPO = Path(__file__).resolve().parents[1]

TRUE_CHASSIS = {
    "mass_kg": 1150.0,
    "cg_mm": [-1300.0, 0.0, 250.0],
    "inertia_kg_m2": {"xx": 550.0, "yy": 1800.0, "zz": 2300.0},
    "suspensions": [
        {"name": name, "position_mm": [x, y, 20.0], "stiffness_N_per_mm": k}
        for name, x, y, k in (("FL", 150.0, 770.0, [150.0, 80.0, 110.0]),
                              ("FR", 150.0, -770.0, [150.0, 80.0, 110.0]),
                              ("RL", -2550.0, 780.0, [150.0, 120.0, 180.0]),
                              ("RR", -2550.0, -780.0, [150.0, 120.0, 180.0]))
    ],
}

FREE = [
    {"field": "chassis.mass", "bounds_kg": [700.0, 1600.0]},
    {"field": "chassis.inertia", "components": ["xx", "yy", "zz"],
     "bounds_kg_m2": [[250.0, 900.0], [900.0, 3500.0], [1000.0, 4000.0]]},
    {"name": "front vertical", "fields": ["suspensions[FL].stiffness",
                                          "suspensions[FR].stiffness"],
     "components": ["z"], "bounds_N_per_mm": [15.0, 300.0]},
    {"name": "rear vertical", "fields": ["suspensions[RL].stiffness",
                                         "suspensions[RR].stiffness"],
     "components": ["z"], "bounds_N_per_mm": [15.0, 300.0]},
]
"""Free parameters: mass, the three moments of inertia, front and rear vertical rates."""


def base_data() -> dict:
    """The 6-cylinder problem file with the true chassis, as a dict."""
    data = tomllib.loads((REPO / "problems" / "paper-6cyl.toml").read_text(encoding="utf-8"))
    data = {k: v for k, v in data.items() if k in ("meta", "conventions", "powerplant",
                                                    "mounts")}
    data["meta"] = {"name": "synthetic-6cyl"}
    data["chassis"] = copy.deepcopy(TRUE_CHASSIS)
    return data


def true_frequencies() -> dict:
    """System → the true vehicle's frequencies [Hz] (NumPy analysis)."""
    result = mountopt.analyze(mountopt.parse_problem(base_data()))
    return {name: [float(f) for f in r.frequencies_hz] for name, r in result.systems.items()}


def identify_data(free=None, targets=None, starts: int = 2, **settings) -> dict:
    """An [identify] problem: perturbed start chassis, targets = the true frequencies."""
    data = base_data()
    chassis = data["chassis"]
    chassis["mass_kg"] = 1000.0
    chassis["inertia_kg_m2"] = {"xx": 450.0, "yy": 2200.0, "zz": 2000.0}
    for s in chassis["suspensions"]:
        s["stiffness_N_per_mm"][2] = 140.0
    if targets is None:
        freqs = true_frequencies()
        targets = [{"system": "blocked_chassis", "frequencies_hz": freqs["blocked_chassis"],
                    "source": "synthetic"},
                   {"system": "coupled", "frequencies_hz": freqs["coupled"],
                    "source": "synthetic"}]
    data["identify"] = {"starts": starts, "seed": 3, "parameters": copy.deepcopy(free or FREE),
                        "targets": targets, **settings}
    return data


PAPER_INPUT = REPO / "problems" / "identify" / "paper-6cyl-chassis.toml"

PAPER_6CYL_CHASSIS = {
    "mass_kg": 1179.9349784935616,
    "cg_mm": [-1341.31784365, 11.599311365, 281.672363765],
    "inertia_kg_m2": {"xx": 540.204145281, "yy": 1820.26711271, "zz": 2360.47103714},
    "suspensions": [
        {"name": "FL", "position_mm": [-99.9984675397, 698.779633692, 149.999092389],
         "stiffness_N_per_mm": [20.0001323072, 94.9139219895, 139.582056407]},
        {"name": "FR", "position_mm": [-99.9984675397, -698.779633692, 149.999092389],
         "stiffness_N_per_mm": [20.0001323072, 94.9139219895, 139.582056407]},
        {"name": "RL", "position_mm": [-2899.9871977, 799.999776502, 39.2439790935],
         "stiffness_N_per_mm": [293.821872562, 106.604129591, 151.249594368]},
        {"name": "RR", "position_mm": [-2899.9871977, -799.999776502, 39.2439790935],
         "stiffness_N_per_mm": [293.821872562, 106.604129591, 151.249594368]},
    ],
}
"""The paper-6cyl chassis as identified before issue 17 (largest error 0.92 %), kept here so
that the synthetic case does not move when ``problems/paper-6cyl.toml`` is regenerated."""


def perturbed_paper_case(seed: int = 0, low: float = 0.05, high: float = 0.15):
    """The 19-parameter synthetic case of issue 17: the shipped paper-6cyl identification.

    The truth is the nominal chassis :data:`PAPER_6CYL_CHASSIS` with every one of the 19 identified
    parameters scaled by ``1 ± u``, ``u ~ U(low, high)`` (``numpy.random.default_rng(seed)``;
    the sign is random, flipped where ``1 + u`` would leave the bounds). The targets are the
    truth's 6 blocked-chassis and 12 coupled frequencies (NumPy analysis); the problem starts
    from the nominal chassis with the shipped template's settings (6 starts, seed 1).

    Returns
    -------
    data : dict
        The problem file (nominal chassis, ``[identify]`` with the truth's frequencies).
    truth : dict
        Parameter name → true value in the engineer's unit.
    """
    import numpy as np

    from mountopt.errors import ModelError
    from mountopt.identify.nlp import parameter_values
    from mountopt.identify.run import settings_of
    from mountopt.model.fields import with_field_values

    data = tomllib.loads(PAPER_INPUT.read_text(encoding="utf-8"))
    data["chassis"] = copy.deepcopy(PAPER_6CYL_CHASSIS)
    problem = mountopt.parse_problem(data)
    settings = settings_of(problem)
    rng = np.random.default_rng(seed)
    while True:  # redraw (same generator, so still deterministic) until the body is physical
        truth_si = []
        for p in settings.parameters:
            u = rng.uniform(low, high)
            sign = 1.0 if rng.uniform() < 0.5 else -1.0
            value = p.start * (1.0 + sign * u)
            if not min(p.lower, p.upper) <= value <= max(p.lower, p.upper):
                value = p.start * (1.0 - sign * u)
            truth_si.append(value)
        truth_si = np.array(truth_si)
        try:
            vehicle = with_field_values(problem.vehicle,
                                        parameter_values(problem.vehicle, settings, truth_si))
            break
        except ModelError:
            continue
    systems = mountopt.analyze(vehicle).systems
    for target in data["identify"]["targets"]:
        target["frequencies_hz"] = [float(f) for f in
                                    systems[target["system"]].frequencies_hz]
        target["source"] = f"synthetic: paper-6cyl chassis perturbed 5-15 %, seed {seed}"
    truth = {p.name: float(v / p.scale) for p, v in zip(settings.parameters, truth_si,
                                                          strict=True)}
    return data, truth
