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
