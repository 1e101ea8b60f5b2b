"""The numbers of ``coupling.json``: each value is ``float(format(v, ".<digits>g"))``, or null.

``coupling.document._real`` formats a whole array in one pass and nests it afterwards (for
speed, docs/performance.md); these tests pin it to the per-value definition, exactly (the
same float bits, compared through ``repr``), on every array rank the document uses.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from mountopt.coupling.document import _real


def _by_value(array, digits):
    a = np.asarray(array, dtype=float)
    if a.ndim == 0:
        v = float(a)
        return float(f"{v:.{digits}g}") if math.isfinite(v) else None
    return [_by_value(row, digits) for row in a]


@pytest.mark.parametrize("shape", [(), (0,), (1,), (9,), (7, 3), (4, 0), (0, 3), (6, 4, 3),
                                   (2, 3, 0)])
@pytest.mark.parametrize("digits", [8, 10])
def test_one_pass_equals_the_per_value_definition(shape, digits):
    rng = np.random.default_rng(len(shape) * 10 + digits)
    a = rng.standard_normal(shape) * 10.0 ** rng.uniform(-300, 300, shape)
    if a.size >= 3:
        a.flat[0], a.flat[1], a.flat[2] = np.nan, np.inf, -0.0
    assert repr(_real(a, digits)) == repr(_by_value(a, digits))


def test_rounding_and_nulls():
    assert _real([1.23456789012345, np.nan, -np.inf], 10) == [1.23456789, None, None]
    assert _real(2.0 / 3.0, 8) == 0.66666667
    assert _real(np.ones((2, 0))) == [[], []]
