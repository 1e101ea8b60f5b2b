"""``mountopt analyze`` on a problem with frequency-dependent mounts: the complex-mode tables,
``--dynamic`` (idle isolation, engine shake), the ``[dynamic_analysis]`` errors."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from mountopt.cli import main
from mountopt.coupling import coupling_model, naive
from mountopt.coupling.dynamic_run import analyze_dynamic
from mountopt.io.problem_file import load_problem
from mountopt.report.dynamic_report import PLOT_FILES
from mountopt.units import rad_s_from_hz


@pytest.fixture(scope="module")
def hydro(repo_root):
    return repo_root / "problems" / "hydro-4cyl.toml"


def _with(hydro, tmp_path, text: str):
    """The shipped problem with ``text`` replacing its [dynamic_analysis] sections."""
    source = hydro.read_text(encoding="utf-8")
    start = source.index("[dynamic_analysis.idle_isolation]")
    end = source.index("[optimize]")
    path = tmp_path / "variant.toml"
    path.write_text(source[:start] + text + "\n" + source[end:], encoding="utf-8")
    return path


def test_analyze_prints_the_complex_modes_beside_the_reference_modes(hydro, capsys, tmp_path):
    json_path = tmp_path / "a.json"
    assert main(["analyze", str(hydro), "--json", str(json_path),
                 "--report", str(tmp_path / "report")]) == 0
    out = capsys.readouterr().out
    assert "Frequency-dependent mounts: 1 u (hydraulic)" in out
    assert "Complex modes of the coupled vehicle (state space; reference modes at 10 Hz)" in out
    document = json.loads(json_path.read_text(encoding="utf-8"))
    coupled = document["complex_modes"]["coupled"]
    assert coupled["method"] == "state space" and coupled["reference_hz"] == 10.0
    result = analyze_dynamic(load_problem(hydro), sweeps=False)
    expected = result.complex_modes["coupled"].modes
    assert [m["label"] for m in coupled["modes"]] == [m.label for m in expected]
    np.testing.assert_allclose([m["frequency_hz"] for m in coupled["modes"]],
                               [m.frequency_hz for m in expected], rtol=1e-9)  # 10 digits
    # The reference modes are those of the analysis (the mounts at K*(10 Hz)).
    reference = [m["reference_frequency_hz"] for m in coupled["modes"] if m["kind"] == "structural"]
    np.testing.assert_allclose(reference, document["systems"]["coupled"]["frequencies_hz"], rtol=1e-9)
    kinds = {m["kind"] for m in coupled["modes"]}
    assert kinds == {"structural", "mount internal"}
    table = list(csv.reader(io.StringIO(
        (tmp_path / "report" / "complex-modes-coupled.csv").read_text(encoding="utf-8"))))
    assert table[0][:5] == ["mode", "kind", "label", "reference frequency [Hz]",
                            "natural frequency [Hz]"]
    assert len(table) == 1 + len(expected)


def test_analyze_of_a_constant_problem_is_unchanged(repo_root, capsys):
    assert main(["analyze", str(repo_root / "problems" / "demo-4cyl-chassis.toml")]) == 0
    assert "Complex modes" not in capsys.readouterr().out


def test_dynamic_flag_writes_idle_isolation_and_engine_shake(hydro, tmp_path, capsys):
    out_dir = tmp_path / "dyn"
    assert main(["analyze", str(hydro), "--dynamic", "--out", str(out_dir)]) == 0
    out = capsys.readouterr().out
    assert "Idle isolation, engine order 2:" in out and "Engine shake:" in out
    names = {p.name for p in out_dir.iterdir()}
    assert {"dynamic.json", "idle-isolation.csv", "engine-shake.csv",
            "complex-modes-coupled.csv"} | set(PLOT_FILES) <= names
    for name in PLOT_FILES:
        assert (out_dir / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    document = json.loads((out_dir / "dynamic.json").read_text(encoding="utf-8"))
    assert document["schema"] == "mountopt.dynamic/1"
    idle = document["idle_isolation"]
    assert idle["engine_orders"] == [2.0, 4.0]
    speeds = np.array(idle["speeds_rpm"])
    assert speeds[0] == 650.0 and speeds[-1] == 1000.0 and speeds.size == 71
    np.testing.assert_allclose(idle["frequencies_hz"][0], 2.0 * speeds / 60.0, rtol=1e-9)
    # The idle forces are exact responses with K*(ω) of the hydromount at each speed.
    problem = load_problem(hydro)
    model = coupling_model(problem, method="direct")
    w = rad_s_from_hz(np.array(idle["frequencies_hz"][0][:5]))
    from mountopt.coupling import idle_torque, mount_forces

    q = naive.exact_response_loop(model, w, idle_torque(problem, 60.0).force(w))
    forces = np.sqrt(np.sum(np.abs(mount_forces(model, w, q)) ** 2, axis=-1))
    np.testing.assert_allclose(np.array(idle["mount_force_N"][0][:5]), forces, rtol=1e-9)
    shake = document["engine_shake"]
    assert shake["fmin_hz"] == 5.0 and shake["fmax_hz"] == 20.0
    assert 5.0 <= shake["relative_peak_hz"] <= 20.0


def test_dynamic_without_sweeps_says_so(hydro, tmp_path, capsys):
    path = _with(hydro, tmp_path, "")
    assert main(["analyze", str(path), "--dynamic", "--out", str(tmp_path / "o"),
                 "--no-plots"]) == 0
    assert "only the complex modes were written" in capsys.readouterr().out
    assert not (tmp_path / "o" / "idle-isolation.csv").exists()


@pytest.mark.parametrize("text, key, allowed", [
    ("[dynamic_analysis.idle_isolation]\ncylinders = 4\n", "torque_N_m", "required"),
    ("[dynamic_analysis.idle_isolation]\ncylinders = 4\ntorque_N_m = 60.0\n"
     "speed_min_rpm = 900.0\nspeed_max_rpm = 800.0\n", "speed_max_rpm",
     "expected a number > speed_min_rpm = 900"),
    ("[dynamic_analysis.idle_isolation]\ncylinders = 4\ntorque_N_m = [60.0]\n"
     "harmonics = [1, 2]\n", "torque_N_m", "one number or 2"),
    ("[dynamic_analysis.idle_isolation]\ncylinders = 4\ntorque_N_m = 60.0\nstrokes = 3\n",
     "strokes", "expected 4 (four-stroke) or 2"),
    ("[dynamic_analysis.engine_shake]\nsuspensions = [\"front lef\"]\n", "suspensions[0]",
     "did you mean 'front left'"),
    ("[dynamic_analysis.engine_shake]\namplitude_mm = -1.0\n", "amplitude_mm",
     "expected a number > 0"),
    ("[dynamic_analysis.engine_shak]\n", "dynamic_analysis", "did you mean 'engine_shake'"),
])
def test_bad_dynamic_analysis_keys_give_one_line(hydro, tmp_path, capsys, text, key, allowed):
    path = _with(hydro, tmp_path, text)
    assert main(["analyze", str(path), "--dynamic", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert str(path) in err and key in err and allowed in err
    assert not (tmp_path / "o").exists()  # refused before any work


def test_idle_isolation_without_a_chassis_is_refused_by_name(hydro, tmp_path, capsys):
    source = hydro.read_text(encoding="utf-8")
    source = source[:source.index("[chassis]")] + source[source.index("[analysis]"):]
    source = source[:source.index("[dynamic_analysis.engine_shake]")]
    path = tmp_path / "no-chassis.toml"
    path.write_text(source, encoding="utf-8")
    assert main(["analyze", str(path), "--dynamic", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "dynamic_analysis.idle_isolation" in err and "needs a [chassis]" in err
    # Without --dynamic the grounded complex modes are still reported.
    assert main(["analyze", str(path)]) == 0
    out = capsys.readouterr().out
    assert "Complex modes of the grounded powerplant" in out
    assert "Complex modes of the coupled vehicle" not in out


def test_out_needs_coupling_or_dynamic(hydro, capsys):
    assert main(["analyze", str(hydro), "--out", "x"]) == 2
    assert "only applies with --coupling or --dynamic" in capsys.readouterr().err
