"""Table 3 of Courteille et al. (2005): natural frequencies of the grounded powerplant.

The problem files hold Tables 1–2 exactly as printed (``problems/paper-*.toml``), read with the
paper's z-y-z Euler convention and products of inertia as integrals (``docs/conventions.md``).

* 6-cylinder: reproduces, every mode within 1.5 % (worst measured 1.35 %, mode 1).
* 3- and 4-cylinder: do **not** reproduce (worst 19.6 % and 11.8 %). ``paper-data.md`` records
  that no Euler sequence, sign of the products of inertia or assignment of k_u, k_v, k_w fixes
  them: the printed data look inconsistent (both share the same G). The computed values are
  pinned here, and the deviations pinned at their measured size, so that neither a change of
  the model nor a "fix" that only hides the gap can pass unnoticed
  (``docs/paper-deviations.md``).
"""

from __future__ import annotations

import numpy as np
import pytest

from mountopt import analyze, load_problem
from mountopt.reproduce.paper_data import TABLE3_POWERPLANT_HZ


# Computed from the printed Tables 1–2 (``mountopt analyze problems/paper-Ncyl.toml``).
COMPUTED_HZ = {
    "3cyl": [4.05069, 4.20195, 5.66496, 7.75752, 9.72198, 11.97514],
    "4cyl": [3.61428, 6.55881, 6.95097, 7.79538, 13.68463, 14.16935],
}
# Pinned to 1e-3 Hz: the pins carry 5 decimals and round-off is ~1e-12 Hz, while any change of
# data, units or convention moves these modes by far more (the deviations below are 2–20 %).
PIN_HZ = 1e-3

# Deviation (computed / paper − 1) per mode [%], measured; pinned to 0.05 percentage points
# (the paper's values have 2 decimals, so the deviation itself is only known to ~0.1 %).
DEVIATION_PERCENT = {
    "3cyl": [-1.68, -14.59, -13.51, -15.13, -9.39, -19.58],
    "4cyl": [10.19, 9.50, 5.80, -11.42, 8.78, 11.83],
}
PIN_PERCENT = 0.05


def _grounded_hz(paper_problem_path, vehicle: str) -> np.ndarray:
    return analyze(load_problem(paper_problem_path(vehicle))).grounded.frequencies_hz


def _deviation_percent(computed, paper) -> np.ndarray:
    return 100.0 * (np.asarray(computed) / np.asarray(paper) - 1.0)


def test_6cyl_grounded_frequencies_reproduce_table3_within_1_5_percent(paper_problem_path):
    computed = _grounded_hz(paper_problem_path, "6cyl")
    deviation = _deviation_percent(computed, TABLE3_POWERPLANT_HZ["6cyl"])
    # Issue 2's acceptance tolerance; the measured worst is 1.35 % (mode 1, 4.530 vs 4.47 Hz).
    assert np.abs(deviation).max() < 1.5, deviation
    np.testing.assert_allclose(
        deviation, [1.35, 1.32, 0.68, 0.31, 0.02, -0.49], atol=PIN_PERCENT)


@pytest.mark.parametrize("vehicle", ["3cyl", "4cyl"])
def test_3_and_4cyl_computed_values_are_pinned(vehicle, paper_problem_path):
    computed = _grounded_hz(paper_problem_path, vehicle)
    np.testing.assert_allclose(computed, COMPUTED_HZ[vehicle], rtol=0.0, atol=PIN_HZ)


@pytest.mark.parametrize("vehicle, worst", [("3cyl", 19.58), ("4cyl", 11.83)])
def test_3_and_4cyl_deviation_from_table3_is_documented_size(vehicle, worst, paper_problem_path):
    """The documented deviation (paper-data.md: 19.6 % and 11.8 %), neither more nor less."""
    computed = _grounded_hz(paper_problem_path, vehicle)
    deviation = _deviation_percent(computed, TABLE3_POWERPLANT_HZ[vehicle])
    np.testing.assert_allclose(deviation, DEVIATION_PERCENT[vehicle], atol=PIN_PERCENT)
    assert np.abs(deviation).max() == pytest.approx(worst, abs=PIN_PERCENT)
    assert np.abs(deviation).max() > 1.5  # these rows do not reproduce: see the module docstring
