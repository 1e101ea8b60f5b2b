"""Shared strategies of the load-case tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

MM = 1e-3


@st.composite
def monotone_curves(draw):
    """A strictly increasing table through the origin: 3–12 points, steps of 0.2–8 mm."""
    n = draw(st.integers(3, 12))
    steps = np.array(draw(st.lists(st.floats(0.2, 8.0), min_size=n - 1, max_size=n - 1))) * MM
    rates = np.array(draw(st.lists(st.floats(5.0, 5000.0), min_size=n - 1, max_size=n - 1))) * 1e3
    x = np.concatenate([[0.0], np.cumsum(steps)])
    y = np.concatenate([[0.0], np.cumsum(steps * rates)])
    origin = draw(st.integers(0, n - 1))
    return x - x[origin], y - y[origin]
