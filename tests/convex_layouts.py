"""Hand-checkable layouts for the convex stiffness stage tests (tests/test_convex_*.py).

* :func:`box_problem` — a 100 kg powerplant with diagonal inertia (8, 10, 15 kg·m²) at the origin
  on four mounts at (±0.3, ±0.2, 0) m with local axes = global axes. By symmetry
  ``K(e) = diag(4k_u, 4k_v, 4k_w, 4k_w b², 4k_w a², 4(k_u b² + k_v a²))`` (a = 0.3, b = 0.2), so
  every eigenvalue is a closed form in the shared (k_u, k_v, k_w).
* :func:`plane_problem` — two mounts A, B in the plane y = 0.1 m, for the TRA equations
  (27)/(28): with diagonal inertia and the torque about Y, ``q_TRA = e_5`` and column 5 of K(e)
  is ``[Σk_x z, 0, −Σk_z x, −Σk_z x y, Σ(k_x z² + k_z x²), −Σk_x y z]``. A third mount C on the
  Y axis through G (x = z = 0) holds the powerplant and adds nothing to column 5 (its
  translation under θ_y, ``θ_y (z, 0, −x)``, is zero).

Problems are built through the ``[optimize]`` parser, exactly as from a problem file.
"""

from __future__ import annotations

import math
from pathlib import Path

from mountopt.design import design_problem
from mountopt.io.problem_file import parse_problem

INF = math.inf
MASS, IXX, IYY, IZZ = 100.0, 8.0, 10.0, 15.0
A_X, B_Y = 0.3, 0.2  # box half-sizes [m]
PLANE_Y = 0.1  # [m]
PLANE_MOUNTS = {"A": (0.3, 0.2), "B": (-0.15, -0.1)}  # (x, z) [m]
AXIS_MOUNT_Y = -0.4  # mount C at (0, −0.4, 0) [m]


def omega2(hz: float) -> float:
    """``(2π f)²`` [rad²/s²]."""
    return (2.0 * math.pi * hz) ** 2


def _powerplant(mass=MASS, inertia=(IXX, IYY, IZZ)):
    xx, yy, zz = inertia
    return {"mass_kg": mass, "cg_mm": [0.0, 0.0, 0.0],
            "inertia_kg_m2": {"xx": xx, "yy": yy, "zz": zz, "xy": 0.0, "xz": 0.0, "yz": 0.0}}


def _chassis():
    return {"mass_kg": 1000.0, "cg_mm": [1200.0, 0.0, 250.0],
            "inertia_kg_m2": {"xx": 400.0, "yy": 1600.0, "zz": 1800.0},
            "suspensions": [{"name": f"s{i}", "position_mm": [x, y, 0.0],
                             "stiffness_N_per_mm": [15.0, 18.0, 25.0]}
                            for i, (x, y) in enumerate(((0, 750), (0, -750), (2600, 750),
                                                        (2600, -750)))]}


def box_problem(optimize: dict, stiffness=(100.0, 100.0, 100.0), chassis=False,
                positions=None):
    """The four-mount box layout with an ``[optimize]`` section (stiffness in N/mm)."""
    corners = positions or [(sx * A_X, sy * B_Y, 0.0)
                            for sx, sy in ((1, 1), (1, -1), (-1, 1), (-1, -1))]
    data = {
        "meta": {"name": "box"},
        "powerplant": _powerplant(),
        "mounts": [{"name": f"m{i + 1}", "position_mm": [1e3 * c for c in p],
                    "euler_deg": [0.0, 0.0, 0.0], "stiffness_N_per_mm": list(stiffness)}
                   for i, p in enumerate(corners)],
        "optimize": optimize,
    }
    if chassis:
        data["chassis"] = _chassis()
    return design_problem(parse_problem(data, "<box>"))


def shared_box(constraints, objectives, lower=(1.0, 1.0, 1.0), upper=(300.0, 300.0, 300.0),
               stiffness=(100.0, 100.0, 100.0), links=(), normalize=False, chassis=False):
    """Box layout whose four mounts share one free (k_u, k_v, k_w) [N/mm bounds]."""
    return box_problem({
        "normalize": normalize,
        "variables": [{"mount": "m1", "stiffness_N_per_mm": {"lower": list(lower),
                                                             "upper": list(upper)}}],
        # Extra links (ratios) first: a shared variable can no longer be tied by a ratio.
        "links": [*links, {"kind": "shared_stiffness", "mounts": ["m1", "m2", "m3", "m4"]}],
        "constraints": list(constraints),
        "objectives": list(objectives),
    }, stiffness=stiffness, chassis=chassis)


def plane_problem(variables, constraints, objectives, stiffness=None, normalize=False,
                  chassis=False):
    """Two axis-aligned mounts A, B at y = PLANE_Y, (x, z) = PLANE_MOUNTS [N/mm]."""
    stiffness = stiffness or {"A": [100.0, 50.0, 100.0], "B": [200.0, 50.0, 200.0]}
    data = {
        "meta": {"name": "plane"},
        "powerplant": _powerplant(),
        "mounts": [{"name": name, "position_mm": [1e3 * x, 1e3 * PLANE_Y, 1e3 * z],
                    "euler_deg": [0.0, 0.0, 0.0], "stiffness_N_per_mm": stiffness[name]}
                   for name, (x, z) in PLANE_MOUNTS.items()]
        + [{"name": "C", "position_mm": [0.0, 1e3 * AXIS_MOUNT_Y, 0.0],
            "euler_deg": [0.0, 0.0, 0.0], "stiffness_N_per_mm": [100.0, 100.0, 100.0]}],
        "optimize": {"normalize": normalize, "variables": list(variables),
                     "constraints": list(constraints), "objectives": list(objectives)},
    }
    if chassis:
        data["chassis"] = _chassis()
    return design_problem(parse_problem(data, "<plane>"))


PAPER_4CYL_CONSTRAINTS = (
    {"kind": "tra_residual", "max": 0.3},
    {"kind": "frequency_band", "min_hz": 3.5, "max_hz": 20.0},
    {"kind": "static_deflection", "load": "weight", "max_mm": [math.inf, math.inf, 5.0]},
)
"""Each kind active at the optimum: TRA bound (cone), lowest mode (LMI), sag (compliance LMI)."""


def paper_4cyl_fixed_geometry(path, objective: str = "baseline_distance",
                              constraints=PAPER_4CYL_CONSTRAINTS):
    """The 4-cylinder at the paper's geometry (``problems/paper-4cyl.toml``), seven stiffnesses
    free within engineering bounds: the fixed-geometry problem where SDP and IPOPT must agree
    (``tests/test_convex_paper.py``, ``benchmarks/bench_convex.py``)."""
    import tomllib

    data = tomllib.loads(Path(path).read_text(encoding="utf-8"))
    data.pop("optimize", None)
    data["optimize"] = {
        "starts": 1, "tolerance": 1e-10,
        "variables": [
            {"mount": "1", "stiffness_N_per_mm": {"lower": [50, 50, 20], "upper": [400, 300, 200]}},
            {"mount": "2", "stiffness_N_per_mm": {"lower": [50, 50, 20], "upper": [400, 300, 200]}},
            {"mount": "3 (torque rod)", "stiffness_N_per_mm": {"lower": [20, 0, 0],
                                                               "upper": [400, 0, 0]}},
        ],
        "constraints": [dict(c) for c in constraints],
        "objectives": [{"kind": objective}],
    }
    return design_problem(parse_problem(data, str(path)))
