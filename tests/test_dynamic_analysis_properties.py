"""Properties of the analysis with frequency-dependent mounts on random vehicles (issue 14)."""

from __future__ import annotations

import numpy as np
from hypothesis import assume, given
from hypothesis import strategies as st

from dynamic_helpers import as_constant_models, relative_rows
from mountopt.coupling import coupling_blocks, coupling_model, exact_response, naive
from mountopt.model.dynamic import RationalModel
from mountopt.units import rad_s_from_hz


def _standard_solid(k0: float, k1: float, pole: float) -> RationalModel:
    """``K*(s) = k0 + k1 s / (s + p)``: one internal state, stable and passive."""
    return RationalModel(a=[[-pole]], b=[1.0], c=[-k1 * pole], d0=k0 + k1, d1=0.0)


@given(data=st.data())
def test_constant_models_on_random_vehicles_are_todays_analysis(data, random_layout):
    vehicle = data.draw(random_layout(chassis=True))
    old, new = coupling_model(vehicle), coupling_model(as_constant_models(vehicle))
    assert new.is_constant
    f = np.array(sorted(data.draw(st.lists(st.floats(0.5, 60.0), min_size=1, max_size=4,
                                           unique=True))))
    w = rad_s_from_hz(f)
    F = np.linspace(-1.0, 1.0, 12) + 0.5j
    # The constant axes are assembled by the same walk, in the same order: the same numbers.
    assert np.array_equal(exact_response(new, w, F), exact_response(old, w, F))
    for a, b in zip(coupling_blocks(new, w), coupling_blocks(old, w)):
        assert np.array_equal(a, b)


@given(data=st.data())
def test_state_space_equals_direct_solves_on_random_vehicles(data, random_layout):
    vehicle = data.draw(random_layout(chassis=True))
    i = data.draw(st.integers(0, len(vehicle.mounts) - 1))
    axis = data.draw(st.sampled_from("uvw"))
    mount = vehicle.mounts[i]
    k = float(mount.stiffness["uvw".index(axis)])
    model = _standard_solid(k * data.draw(st.floats(0.3, 1.0)), k * data.draw(st.floats(0.1, 2.0)),
                            2 * np.pi * data.draw(st.floats(1.0, 50.0)))
    fast = coupling_model(vehicle, models={(mount.name, axis): model}, reference_hz=10.0)
    direct = coupling_model(vehicle, models={(mount.name, axis): model}, reference_hz=10.0,
                            method="direct")
    f = np.array(sorted(data.draw(st.lists(st.floats(0.5, 60.0), min_size=1, max_size=4,
                                           unique=True))))
    w = rad_s_from_hz(f)
    # The reference is itself only accurate to κ(Z)·eps near an undamped resonance.
    assume(np.linalg.cond(fast.coupled.dynamic_stiffness(w)).max() < 1e6)
    F = np.linspace(-1.0, 1.0, 12) + 0.5j
    reference = naive.exact_response_loop(direct, w, F)
    # 1e-9: the figure; the factorised form is kept only while cond W ≤ 1e6.
    assert relative_rows(exact_response(fast, w, F), reference) <= 1e-9
    assert relative_rows(exact_response(direct, w, F), reference) <= 1e-12  # the same solves
