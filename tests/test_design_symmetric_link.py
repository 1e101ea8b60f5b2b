"""The ``symmetric`` link of ``[[optimize.links]]`` (docs/optimize.md, design/space.py).

Two mounts A and B and a plane normal to a global axis: B's position is A's mirrored in the
plane (``y → 2c − y`` for ``plane_normal = "y"``, ``plane_mm = c``) and B's stiffness is A's, at
every design. Hand-checkable layout: the powerplant's G lies in the plane y = c = 50 mm, its
inertia is diagonal, A at (300, 250, 100) mm and B at its mirror (300, −150, 100) mm, a third
mount C in the plane, every elastic axis along R. The layout is then mirror-symmetric, so K(e)
does not couple the symmetric dofs (x, z, θy) with the antisymmetric ones (y, θx, θz) — at
every design the link allows, and no longer once A moves alone.
"""

from __future__ import annotations

import numpy as np
import pytest

from mountopt import parse_problem
from mountopt.design import design_problem
from mountopt.errors import ProblemFileError
from mountopt.model.systems import vehicle_matrices

PLANE_MM = 50.0
A_MM = (300.0, 250.0, 100.0)
B_MM = (300.0, 2 * PLANE_MM - A_MM[1], 100.0)  # (300, −150, 100): A mirrored in y = 50 mm
K_A = (400.0, 250.0, 600.0)  # N/mm
SYMMETRIC = (0, 2, 4)  # x, z, θy: even under the mirror in y
ANTISYMMETRIC = (1, 3, 5)  # y, θx, θz: odd


def _data(link=True, normal="y", plane_mm=PLANE_MM, mounts=("A", "B")):
    def mount(name, position, k):
        return {"name": name, "position_mm": list(position), "euler_deg": [0.0, 0.0, 0.0],
                "stiffness_N_per_mm": list(k)}

    optimize = {
        "starts": 1,
        "variables": [{"mount": "A", "position_mm": {"delta": [30.0, 30.0, 30.0]},
                       "stiffness_N_per_mm": {"lower": [200.0, 100.0, 300.0],
                                              "upper": [800.0, 500.0, 900.0]}}],
        "constraints": [{"kind": "frequency_band", "min_hz": 1.0}],
        "objectives": [{"kind": "baseline_distance"}],
    }
    if link:
        optimize["links"] = [{"kind": "symmetric", "mounts": list(mounts), "plane_normal": normal,
                              "plane_mm": plane_mm}]
    return {
        "meta": {"name": "symmetric-link"},
        "powerplant": {"mass_kg": 150.0, "cg_mm": [0.0, PLANE_MM, 0.0],
                       "inertia_kg_m2": {"xx": 5.0, "yy": 4.0, "zz": 6.0}},
        "mounts": [mount("A", A_MM, K_A), mount("B", B_MM, K_A),
                   mount("C", (-350.0, PLANE_MM, -80.0), (300.0, 300.0, 500.0))],
        "optimize": optimize,
    }


def _space(**kwargs):
    return design_problem(parse_problem(_data(**kwargs), "<symmetric-link>")).space


def _design(space, fraction):
    return space.lower + np.asarray(fraction) * (space.upper - space.lower)


def test_b_follows_a_mirrored_in_the_plane_with_a_shared_stiffness():
    space = _space()
    # Only A's 6 components are variables; B's are tied to them, not free.
    assert space.size == 6
    assert all("[B]" not in v.name for v in space.variables)
    # x, y, z of A at fraction 0.8, 0.1, 0.5 of A ± 30 mm; k at 0.25, 0.5, 0.75 of the bounds.
    vehicle = space.vehicle(_design(space, [0.8, 0.1, 0.5, 0.25, 0.5, 0.75]))
    a, b = vehicle.mount("A"), vehicle.mount("B")
    # A = (300 + 18, 250 − 24, 100) mm; B = (318, 2·50 − 226, 100) = (318, −126, 100) mm.
    np.testing.assert_allclose(a.position, [0.318, 0.226, 0.100], rtol=0, atol=1e-15)
    np.testing.assert_allclose(b.position, [0.318, -0.126, 0.100], rtol=0, atol=1e-15)
    # k = 200 + 0.25·600, 100 + 0.5·400, 300 + 0.75·600 N/mm on both mounts.
    np.testing.assert_allclose(a.stiffness, [3.5e5, 3.0e5, 7.5e5], rtol=1e-15)
    np.testing.assert_array_equal(b.stiffness, a.stiffness)
    # C is not in the link: untouched.
    np.testing.assert_array_equal(vehicle.mount("C").position, space.base.mount("C").position)


def test_the_baseline_is_the_mirrored_file_layout():
    space = _space()
    baseline = space.vehicle(space.baseline)
    np.testing.assert_allclose(baseline.mount("B").position, np.array(B_MM) * 1e-3, rtol=0,
                               atol=1e-15)
    np.testing.assert_allclose(baseline.mount("B").stiffness, np.array(K_A) * 1e3, rtol=1e-15)


@pytest.mark.parametrize("normal,plane_mm,axis", [("x", -100.0, 0), ("z", 20.0, 2)])
def test_other_planes_mirror_their_own_axis(normal, plane_mm, axis):
    space = _space(normal=normal, plane_mm=plane_mm)
    vehicle = space.vehicle(_design(space, [0.8, 0.1, 0.5, 0.25, 0.5, 0.75]))
    a, b = vehicle.mount("A").position, vehicle.mount("B").position
    expected = a.copy()
    expected[axis] = 2 * plane_mm * 1e-3 - a[axis]  # e.g. x → 2·(−0.1) − x
    others = [i for i in range(3) if i != axis]
    np.testing.assert_allclose(b, expected, rtol=0, atol=1e-15)
    assert b[axis] == pytest.approx(2 * plane_mm * 1e-3 - a[axis], abs=1e-15)
    np.testing.assert_array_equal(b[others], a[others])


@pytest.mark.parametrize("fraction", [[0.0] * 6, [1.0] * 6, [0.8, 0.1, 0.5, 0.25, 0.5, 0.75],
                                      [0.3, 0.9, 0.05, 1.0, 0.0, 0.6]])
def test_the_link_keeps_the_layout_mirror_symmetric_at_every_design(fraction):
    linked, free = _space(), _space(link=False)
    for space, symmetric in ((linked, True), (free, False)):
        K = vehicle_matrices(space.vehicle(_design(space, fraction))).K_e
        cross = np.abs(K[np.ix_(SYMMETRIC, ANTISYMMETRIC)]).max()
        if symmetric:
            # Zero by the mirror; the round-off of sums of k·(lever) products is ~1e-16 of
            # the largest entry (1e-12 of it is the floor).
            assert cross <= 1e-12 * np.abs(K).max(), fraction
        else:
            # A moved or stiffened alone (B at its file values) breaks the mirror: the coupling
            # is at least 1e-3 of the largest entry at these designs (here 0.0099–0.056).
            assert cross >= 1e-3 * np.abs(K).max(), fraction


def test_a_symmetric_link_names_exactly_two_mounts():
    with pytest.raises(ProblemFileError, match="two mounts"):
        _space(mounts=("A", "B", "C"))
