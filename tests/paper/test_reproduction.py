"""Regression suite of results/paper/REPRODUCTION.md (issue 7).

Each test pins a number that REPRODUCTION.md states, citing the paper's table, figure or
equation, at the tolerance stated there; documented deviations are pinned at their measured
size so that a change in either direction is noticed. Tables 3–4 themselves are pinned by
``tests/paper/test_table3.py`` (grounded rows) and ``tests/test_identify_paper.py`` (chassis
and coupled rows).
"""

from __future__ import annotations

import pytest

from mountopt.reproduce.document import reproduction_document, reproduction_markdown
from mountopt.reproduce.paper_data import CLAIMS
from mountopt.reproduce.run import compute_reproduction


@pytest.fixture(scope="module")
def reproduction(repo_root):
    return compute_reproduction(repo_root / "problems")


@pytest.fixture(scope="module")
def document(reproduction):
    return reproduction_document(reproduction)


def test_committed_reproduction_is_current(repo_root, reproduction, document):
    """results/paper/REPRODUCTION.md is what `mountopt reproduce` writes today."""
    committed = (repo_root / "results/paper/REPRODUCTION.md").read_text(encoding="utf-8")
    assert reproduction_markdown(reproduction, document) == committed


@pytest.mark.parametrize("vehicle", ["3cyl", "4cyl", "6cyl"])
def test_figure4_spectral_radius_peaks_inside_3_16_hz(document, vehicle):
    """Figure 4 / eq. (19): ρ(D) peaks at the blocked resonances, inside 3–16 Hz."""
    peaks = document["claims"][vehicle]["spectral_radius_peaks_hz"]
    assert document["claims"][vehicle]["peaks_inside_3_16_hz"]
    assert 3.0 <= min(peaks) and max(peaks) <= 16.0


# Figure 5: onset of ‖D‖_F < 1 [Hz], measured on the identified chassis (paper: about 30, 22,
# 22 Hz). Pinned to ±0.05 Hz: the grid step is 5 mHz, and the onset moves by tenths of a Hz
# whenever the identified chassis changes (code's own output, re-pinned after the issue-17
# identification: 3-cyl 23.36 → 22.43 Hz, 6-cyl 20.22 → 19.71 Hz).
ONSET_HZ = {"3cyl": 22.43, "4cyl": 22.94, "6cyl": 19.71}


# The paper's Figure 5 (read off the plot, so "about"): ‖D‖_F < 1 from about 30, 22, 22 Hz.
PAPER_ONSET_HZ = {"3cyl": 30.0, "4cyl": 22.0, "6cyl": 22.0}
# The documented deviation from it (REPRODUCTION.md summary, docs/paper-deviations.md
# "Figure 5"): onset − paper [Hz] and 100 (onset / paper − 1) rounded to the percent.
ONSET_DEVIATION = {"3cyl": (-7.57, -25), "4cyl": (+0.94, +4), "6cyl": (-2.29, -10)}


@pytest.mark.parametrize("vehicle", ["3cyl", "4cyl", "6cyl"])
def test_figure5_norm_onset_is_the_documented_value(document, vehicle):
    onset = document["claims"][vehicle]["norm_below_one_from_hz"]["frobenius"]
    assert onset == pytest.approx(ONSET_HZ[vehicle], abs=0.05)  # the code's own value, pinned


@pytest.mark.parametrize("vehicle", ["3cyl", "4cyl", "6cyl"])
def test_figure5_onset_deviates_from_the_paper_by_its_documented_size(document, vehicle):
    claim = document["claims"][vehicle]["norm_below_one_from_hz"]
    assert CLAIMS["norm_below_one_from_hz"][vehicle] == claim["paper"] == PAPER_ONSET_HZ[vehicle]
    hz, percent = ONSET_DEVIATION[vehicle]
    # ±0.05 Hz as the pin above (5 mHz grid; the identified chassis moves it by tenths).
    assert claim["frobenius"] - PAPER_ONSET_HZ[vehicle] == pytest.approx(hz, abs=0.05)
    assert round(100.0 * (claim["frobenius"] / PAPER_ONSET_HZ[vehicle] - 1.0)) == percent
    # Only the 4-cylinder lies within 1 Hz of the paper; the 3- and 6-cylinder are documented
    # deviations (the identified chassis), not agreement.
    assert (abs(claim["frobenius"] - PAPER_ONSET_HZ[vehicle]) <= 1.0) == (vehicle == "4cyl")


def test_figure7_is_drawn_on_the_papers_axes_and_its_curves_fit_them(reproduction):
    """Figure 7's axes are the paper's (10–25 Hz, 0–3.5e-3 m, 0–0.04 rad); the in-vehicle peaks
    inside them, 0.64 mm and 6.8 mrad at 25 N·m, are the code's own values (±0.01 mm, ±0.1 mrad:
    the rounding REPRODUCTION.md prints)."""
    from mountopt.reproduce.document import FIGURE7_AXES, _figure7_peaks

    assert FIGURE7_AXES == ((10.0, 25.0), (0.0, 3.5e-3), (0.0, 0.04))
    peak_m, peak_rad = _figure7_peaks(reproduction.figure7)
    assert peak_m == pytest.approx(0.64e-3, abs=0.01e-3)
    assert peak_rad == pytest.approx(6.8e-3, abs=0.1e-3)


def test_eq32_stiffness_inertia_ratio_of_the_4cyl_at_25_hz(document):
    """Eq. (32): ‖K(c)‖/‖ω²M(c)‖ ≤ 0.05 at 25 Hz; Frobenius 0.047, 2-norm 0.054 (±0.001)."""
    ratio = document["claims"]["4cyl"]["stiffness_ratio_25hz"]
    assert ratio["frobenius"] <= CLAIMS["stiffness_inertia_ratio_4cyl_25hz"]
    assert ratio["frobenius"] == pytest.approx(0.0474, abs=1e-3)
    assert ratio["2"] == pytest.approx(0.0535, abs=1e-3)


def test_section43_layout_is_verified_and_tra_decoupled(document):
    """Eq. (27) to 1e-6 relative (issue 5) on the verified layout + SDP solution."""
    s = document["section_4_3"]
    assert s["solution_status"] == "optimal"
    assert s["tra_residual"] < 1e-6


def test_figure6_and_eq29_grounded_response_is_theta_y_only(document):
    """Figure 6: only θ_y responds; eq. (29) equals the general solve. 1e-9: round-off is 1e-14."""
    s = document["section_4_3"]
    assert s["grounded_off_axis_ratio"] < 1e-9
    assert s["eq29_max_relative_difference"] < 1e-9


def test_figure8_powerplant_order_2_within_1_percent(document):
    """Figure 8: powerplant N = 2 within 1 % of N → ∞ over 20–30 Hz (measured 0.03 %)."""
    assert document["section_4_3"]["powerplant_order2_max_error"] <= CLAIMS["neumann_tolerance"]


def test_figure9_chassis_order_1_deviation_is_the_documented_one(document):
    """Figure 9: chassis N = 1 is *not* within 1 % below ~24 Hz; measured max 3.71 % (±0.05)."""
    s = document["section_4_3"]
    assert s["chassis_order1_max_error"] == pytest.approx(0.0371, abs=5e-4)
    low, high = s["chassis_order1_above_tolerance_hz"]
    assert low == pytest.approx(20.0) and high == pytest.approx(23.8, abs=0.1)


def test_eq36_closed_form_matches_exact_to_the_order_of_eq32(document):
    """Eq. (36) neglects K(c) (approximation 32): its θ_y(c) error tracks the ratio of (32).

    Measured 2.9–7.5 % (4.3 % at 25 Hz) with a ratio of 0.034–0.078: pinned to ±0.2 %.
    """
    d = document["section_4_3"]["eq36_theta_y_relative_difference"]
    low, high = document["section_4_3"]["stiffness_ratio_band"]
    assert d["at_25_hz"] == pytest.approx(0.043, abs=2e-3)
    assert d["min"] == pytest.approx(0.029, abs=2e-3)
    assert d["max"] == pytest.approx(0.075, abs=2e-3)
    assert low < d["max"] and d["min"] < high


def test_reproduce_writes_the_folder_atomically(tmp_path, repo_root):
    from mountopt.cli import main

    out = tmp_path / "paper"
    assert main(["reproduce", "--out", str(out), "--problems", str(repo_root / "problems"),
                 "--quiet"]) == 0
    names = sorted(p.name for p in out.iterdir())
    assert "REPRODUCTION.md" in names and "reproduction.json" in names
    assert sum(name.endswith(".png") for name in names) == 7
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no staging left


def test_reproduce_bad_problems_folder_is_one_line_exit_2(tmp_path, capsys):
    from mountopt.cli import main

    assert main(["reproduce", "--out", str(tmp_path / "x"), "--problems",
                 str(tmp_path / "missing"), "--quiet"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "paper-3cyl.toml" in err[0]
    assert not (tmp_path / "x").exists()
