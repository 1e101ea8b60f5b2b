"""``mountopt analyze FILE --coupling``: outputs, flags and one-line errors."""

from __future__ import annotations

import json

import numpy as np
import pytest

from mountopt.cli import main
from mountopt.coupling import analyze_coupling
from mountopt.io.problem_file import load_problem
from mountopt.report.coupling_plots import PLOT_FILES


@pytest.fixture(scope="module")
def demo(repo_root):
    return repo_root / "problems" / "demo-4cyl-chassis.toml"


def test_coupling_writes_json_and_plots(demo, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    status = main(["analyze", str(demo), "--coupling", "--points", "41", "--fmin", "20",
                   "--fmax", "30", "--tolerance", "0.02"])
    out = capsys.readouterr().out
    assert status == 0
    folder = tmp_path / "results" / "demo-4cyl-chassis"
    assert sorted(p.name for p in folder.iterdir()) == sorted(("coupling.json", ".mountopt-results")
                                                              + PLOT_FILES)
    for name in PLOT_FILES:
        assert (folder / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "Coupled powerplant + chassis (12 dof)" in out  # the modal report is still there
    assert "Coupling analysis (eqs. 14–36): 41 frequencies, 20–30 Hz" in out
    document = json.loads((folder / "coupling.json").read_text(encoding="utf-8"))
    assert document["schema"] == "mountopt.coupling/1"
    assert document["settings"]["tolerance"] == 0.02 and document["settings"]["points"] == 41
    assert len(document["frequency_hz"]) == 41
    assert document["excitation"]["frequency_hz"] == 25.0
    # The JSON holds the same numbers as the Python API (10 significant digits).
    sweep = analyze_coupling(load_problem(demo), {"points": 41, "fmin_hz": 20.0,
                                                  "fmax_hz": 30.0, "tolerance": 0.02})
    np.testing.assert_allclose(document["coupling"]["spectral_radius"],
                               sweep.spectrum.spectral_radius, rtol=1e-9)
    np.testing.assert_allclose(document["response"]["exact"]["amplitude"],
                               np.abs(sweep.exact), rtol=1e-9)
    at = document["at_excitation"]
    assert at["frequency_hz"] == [25.0]
    assert at["coupling_order"]["powerplant"] == [1] and at["coupling_order"]["chassis"] == [1]


def test_out_flag_and_json_on_stdout(demo, tmp_path, capsys, monkeypatch):
    import mountopt.cli.analyze as analyze_cli
    import mountopt.coupling.sweep as sweep_module

    # Small batches and no delay: the progress line shows, and the batches are stitched.
    monkeypatch.setattr(sweep_module, "CHUNK", 5)
    monkeypatch.setattr(analyze_cli, "PROGRESS_AFTER_S", 0.0)
    status = main(["analyze", str(demo), "--json", "-", "--coupling", "--points", "12",
                   "--out", str(tmp_path / "elsewhere"), "--rpm", "700", "--cylinders", "3"])
    captured = capsys.readouterr()
    assert status == 0
    json.loads(captured.out)  # stdout holds only the modal JSON
    assert "at 17.5 Hz" in captured.err
    assert "coupling sweep: 5/12 frequencies" in captured.err
    assert "coupling sweep: 12/12 frequencies" in captured.err
    document = json.loads((tmp_path / "elsewhere" / "coupling.json").read_text("utf-8"))
    assert document["excitation"]["frequency_hz"] == pytest.approx(17.5)
    monkeypatch.setattr(sweep_module, "CHUNK", 2000)
    whole = analyze_coupling(load_problem(demo), {"points": 12, "rpm": 700.0, "cylinders": 3})
    # Stitched batches hold the same numbers as one batch (10 digits in the JSON).
    np.testing.assert_allclose(document["coupling"]["norm_2"], whole.spectrum.norm_2, rtol=1e-9)
    assert document["coupling_order"]["chassis"] == [None if n < 0 else int(n)
                                                     for n in whole.order.chassis]


@pytest.mark.parametrize("argv, message", [
    (["--coupling"], "needs a [chassis]"),
    (["--fmin", "3"], "key '--fmin': got 3.0; this flag only applies with --coupling"),
])
def test_one_line_errors(write_problem, argv, message, capsys, tmp_path, monkeypatch):
    import dataclasses

    from mountopt.io.toml_writer import problem_document
    from test_coupling_vehicles import passenger_car

    grounded = dataclasses.replace(passenger_car("none"), chassis=None)
    path = write_problem(problem_document(grounded))
    monkeypatch.chdir(tmp_path)
    status = main(["analyze", str(path)] + argv)
    captured = capsys.readouterr()
    assert status == 2
    assert captured.out == ""  # nothing printed before the error
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and "Traceback" not in captured.err
    assert not (tmp_path / "results").exists()


def test_bad_flag_value_is_one_line(demo, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    status = main(["analyze", str(demo), "--coupling", "--fmin", "30", "--fmax", "20"])
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1
    assert "command line: key '--fmax': got 20.0; expected a number > fmin_hz = 30 Hz" in err[0]
