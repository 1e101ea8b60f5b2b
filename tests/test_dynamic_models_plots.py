"""The figure of the frequency-dependent mounts (report/dynamic_plots.py)."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from mountopt.io import load_problem
from mountopt.model.dynamic import TabulatedStiffness
from mountopt.model.engine import firing_frequency_hz

FIXTURE = Path(__file__).parent / "data" / "dynamic-mounts.toml"


def test_curves_are_the_models_values_and_a_refused_band_is_blank():
    from mountopt.report.dynamic_plots import dynamic_stiffness_curves

    vehicle = load_problem(FIXTURE).vehicle
    table = TabulatedStiffness([5.0, 50.0], [1e5, 2e5], np.radians([3.0, 6.0]))
    mount = vehicle.mount("1")
    vehicle = vehicle.replace_mount("1", dynamic=(table, *mount.dynamic[1:]))
    f = np.array([1.0, 10.0, 100.0])
    curves = dynamic_stiffness_curves(vehicle, f)
    assert [(c.mount, c.axis) for c in curves] == [("1", "u"), ("1", "v"), ("1", "w"),
                                                    ("2", "u"), ("3 (torque rod)", "u")]
    hydro = vehicle.mount("2").dynamic[0]
    K = hydro.complex_stiffness(f)
    assert curves[3].magnitude_N_per_mm == pytest.approx(np.abs(K) / 1e3, rel=1e-15)
    assert curves[3].loss_angle_deg == pytest.approx(np.degrees(np.angle(K)), rel=1e-14)
    # The table refuses extrapolation: blank (NaN) outside 5–50 Hz, its value inside.
    assert np.isnan(curves[0].magnitude_N_per_mm[[0, 2]]).all()
    assert curves[0].magnitude_N_per_mm[1] == pytest.approx(100e3 * 1.0 / 1e3 + 100.0 * 5 / 45,
                                                            rel=1e-14)
    held = dataclasses.replace(table, extrapolation="hold")
    curve = dynamic_stiffness_curves(vehicle.replace_mount("1", dynamic=(held, None, None)), f)[0]
    assert curve.held.tolist() == [True, False, True]
    assert curve.magnitude_N_per_mm[2] == pytest.approx(200.0, rel=1e-14)


def test_figure_marks_modes_and_firing_orders_and_renders():
    from mountopt.report.dynamic_plots import dynamic_stiffness_figure, dynamic_stiffness_png

    vehicle = load_problem(FIXTURE).vehicle
    firing = [("idle 2nd order", firing_frequency_hz(4, 750)), ("far", 1e4)]
    modes = [("bounce", 7.4), ("pitch", 14.5)]
    fig = dynamic_stiffness_figure(vehicle, modes_hz=modes, firing_hz=firing)
    top, bottom = fig.axes
    # 2 modes + 1 firing order inside 0.5–200 Hz, on both axes; one curve per dynamic axis.
    for ax in (top, bottom):
        vertical = [line for line in ax.lines if np.ptp(line.get_xdata()) == 0]
        assert len(vertical) == 3
    assert len(top.get_legend().get_texts()) == 4
    assert dynamic_stiffness_png(vehicle, modes_hz=modes).startswith(b"\x89PNG")


def test_figure_refuses_a_vehicle_without_dynamic_axis_and_a_bad_range():
    from mountopt.report.dynamic_plots import dynamic_stiffness_figure

    vehicle = load_problem(FIXTURE).vehicle
    plain = vehicle.with_mounts(dataclasses.replace(m, dynamic=None, reference_frequency_hz=None)
                                for m in vehicle.mounts)
    with pytest.raises(ValueError, match="no dynamic mount axis"):
        dynamic_stiffness_figure(plain)
    with pytest.raises(ValueError, match="0 < fmin_hz < fmax_hz"):
        dynamic_stiffness_figure(vehicle, fmin_hz=0.0)
