"""The verifier's margins on layouts whose values are known by hand.

The crossing layout of ``nlp_cases`` (four mounts at (±a, ±b, 0) from G, axes along R,
principal axes along R) has pure modes: bounce ``√(4 k_w / m)/2π``, longitudinal 8 Hz,
lateral 9 Hz, θ_x 1.5 × bounce, θ_y 2 × bounce; its static sag under weight is
``m g / (4 k_w)``, shared equally by the four mounts along their w axes.
"""

from __future__ import annotations

import math

import pytest

from mountopt import parse_problem
from mountopt.design import GRAVITY, design_problem
from mountopt.verify import verify

from nlp_cases import K_W, MASS, crossing_problem


def _checks(extra, band=(4.0, 6.0)):
    design = design_problem(parse_problem(crossing_problem(band=band, extra=extra)))
    result = verify(design, design.space.baseline)
    return result, {c.name: c for c in result.checks}


def test_band_margin_is_the_distance_to_the_nearest_bound():
    result, checks = _checks([])
    bounce = checks["grounded mode 'bounce' in band"]
    assert bounce.value == pytest.approx(5.0, rel=1e-12)  # √(4 k_w/m)/2π with k_w for 5 Hz
    assert bounce.margin == pytest.approx(1.0, rel=1e-9)   # min(5 − 4, 6 − 5)
    assert bounce.satisfied and result.feasible


def test_violated_band_has_negative_margin():
    result, checks = _checks([], band=(5.5, 7.0))
    bounce = checks["grounded mode 'bounce' in band"]
    assert bounce.margin == pytest.approx(-0.5, rel=1e-9)
    assert not bounce.satisfied and not result.feasible
    assert result.violated == (bounce,)


def test_separation_static_and_mount_deflection_margins():
    extra = [{"kind": "mode_separation", "min_hz": 0.5},
             {"kind": "static_deflection", "load": "weight", "max_mm": [1.0, 1.0, 10.0]},
             {"kind": "mount_deflection", "load": "weight", "mounts": ["m1"],
              "max_mm": [1.0, 1.0, 10.0]},
             {"kind": "energy_decoupling", "mode": "bounce", "min_percent": 99.0}]
    _, checks = _checks(extra)
    # Modes: bounce 5, θ_x 7.5, longitudinal 8, lateral 9, θ_y 10, yaw (17.7) Hz.
    gap = checks["grounded modes #2-#3 separation"]
    assert gap.value == pytest.approx(0.5, rel=1e-9) and gap.margin == pytest.approx(0, abs=1e-8)
    sag_mm = MASS * GRAVITY / (4 * K_W) * 1e3
    z = checks["static z under weight"]
    assert z.value == pytest.approx(-sag_mm, rel=1e-10)
    assert z.margin == pytest.approx(10.0 - sag_mm, rel=1e-10)
    assert checks["static x under weight"].value == pytest.approx(0.0, abs=1e-12)
    w = checks["mount m1 w under weight"]
    assert w.value == pytest.approx(-sag_mm, rel=1e-10)  # pure sag: every mount deflects alike
    assert checks["grounded mode 'bounce' energy share"].value == pytest.approx(100.0, rel=1e-9)


def test_exact_tra_residual_check_grants_only_the_round_off_slack():
    _, checks = _checks([{"kind": "tra_residual", "max": 0.0},
                         {"kind": "tra_frequency", "min_hz": 7.0, "max_hz": 8.0}])
    tra = checks["TRA residual (eq. 27)"]
    # Symmetric layout, principal axes along R: θ_y is a pure mode, ρ = 0 to round-off.
    assert tra.value < 1e-12 and tra.satisfied
    f = checks["TRA frequency"]
    assert f.value == pytest.approx(10.0, rel=1e-9)  # the θ_y mode, 2 × bounce
    assert f.margin == pytest.approx(-2.0, rel=1e-9) and not f.satisfied


def test_tolerance_is_relative_to_the_largest_finite_bound():
    design = design_problem(parse_problem(crossing_problem(band=(5.0 + 4e-6, 6.0))))
    check = {c.name: c for c in verify(design, design.space.baseline).checks}
    bounce = check["grounded mode 'bounce' in band"]
    # Violated by 4e-6 Hz; the slack is 1e-6 × 6 Hz = 6e-6 Hz: satisfied within tolerance.
    assert bounce.margin == pytest.approx(-4e-6, rel=1e-6) and bounce.satisfied
    assert math.isclose(design.settings.feasibility_tolerance, 1e-6)
