"""The identified paper chassis (issue 4, part 2): Tables 3 (chassis row) and 4 reproduced.

The chassis of ``problems/paper-*.toml`` are produced by ``mountopt identify
problems/identify/paper-*-chassis.toml`` (docs/identify.md); they are identified, not published.
"""

import tomllib
from pathlib import Path

import numpy as np
import pytest

import mountopt
from mountopt.identify import identify

# Courteille et al. (2005), Table 3 (chassis rows) and Table 4.
from mountopt.reproduce.paper_data import TABLE3_CHASSIS_HZ as TABLE3_CHASSIS
from mountopt.reproduce.paper_data import TABLE4_COUPLED_HZ as TABLE4

# Largest |error| [%] over the 18 frequencies, as documented in docs/identify.md. The 3- and
# 4-cylinder printed powerplants do not reproduce Table 3 (grounded), so no chassis reaches
# their powerplant-dominated coupled modes: these are documented deviations, pinned to ±0.01 %
# (code's own output; the issue-17 identification moved the 3-cylinder from 20.63 to 20.77 %).
DOCUMENTED_MAX_ERROR = {"3cyl": 20.77, "4cyl": 10.74}


REPO = Path(__file__).resolve().parents[1]


def _errors(vehicle: str):
    # From the repository, whatever the working directory (issue 10 §1).
    analysis = mountopt.analyze(mountopt.load_problem(REPO / f"problems/paper-{vehicle}.toml"))
    blocked = analysis.blocked_chassis.frequencies_hz
    coupled = analysis.coupled.frequencies_hz
    return (100 * (blocked / np.array(TABLE3_CHASSIS[vehicle]) - 1),
            100 * (coupled / np.array(TABLE4[vehicle]) - 1))


def test_6cyl_reproduces_table3_chassis_and_table4_within_1_percent():
    blocked, coupled = _errors("6cyl")
    # Issue 4: "the identified chassis reproduces Table 3 (chassis) and Table 4 within 1 %".
    assert np.max(np.abs(blocked)) < 1.0
    assert np.max(np.abs(coupled)) < 1.0


@pytest.mark.parametrize("vehicle", ["3cyl", "4cyl"])
def test_3_4cyl_best_achievable_is_the_documented_deviation(vehicle):
    blocked, coupled = _errors(vehicle)
    worst = np.max(np.abs(np.concatenate([blocked, coupled])))
    assert worst == pytest.approx(DOCUMENTED_MAX_ERROR[vehicle], abs=0.01)


@pytest.mark.parametrize("vehicle", ["3cyl", "4cyl", "6cyl"])
def test_files_say_the_chassis_is_identified_and_keep_tables_1_2(repo_root, vehicle):
    paper = tomllib.loads((repo_root / f"problems/paper-{vehicle}.toml").read_text("utf-8"))
    source = tomllib.loads(
        (repo_root / f"problems/identify/paper-{vehicle}-chassis.toml").read_text("utf-8"))
    text = (repo_root / f"problems/paper-{vehicle}.toml").read_text("utf-8")
    assert "identified, not published" in paper["meta"]["notes"]
    assert "Identified, not published" in text.split("[meta]")[0]  # the header comment
    provenance = paper["meta"]["provenance"]
    assert provenance["command"].startswith(
        f"mountopt identify problems/identify/paper-{vehicle}-chassis.toml")
    assert [t["source"] for t in provenance["targets"]] == [
        t["source"] for t in source["identify"]["targets"]]
    # The powerplant and mounts are the paper's, untouched by the identification.
    assert paper["powerplant"] == source["powerplant"]
    for written, given in zip(paper["mounts"], source["mounts"], strict=True):
        for key in ("name", "position_mm", "euler_deg", "stiffness_N_per_mm"):
            assert written[key] == given[key]
    assert len(paper["chassis"]["suspensions"]) == 4


def test_6cyl_chassis_is_a_converged_point_of_the_documented_nlp(repo_root):
    """Started from the committed chassis, IPOPT stays there: it is the identified optimum."""
    source = tomllib.loads(
        (repo_root / "problems/identify/paper-6cyl-chassis.toml").read_text("utf-8"))
    paper = tomllib.loads((repo_root / "problems/paper-6cyl.toml").read_text("utf-8"))
    source["chassis"] = paper["chassis"]
    source["identify"]["starts"] = 1
    result = identify(mountopt.parse_problem(source))
    assert result.success
    assert result.best.start.status == "converged"
    start = result.checks[0].start
    # The file stores 12 significant digits; IPOPT (tol 1e-10) moves the scaled point little.
    assert np.max(np.abs(start.scaled - start.scaled_start)) < 1e-3
