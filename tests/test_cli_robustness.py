"""The command line under signals, closed pipes, narrow consoles and unwritable outputs.

Signals and pipes are tested on real processes (``subprocess``), not mocks: the behaviour under
test is the interpreter's and the operating system's as much as mountopt's.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
import tomllib
from pathlib import Path

import pytest

from mountopt.cli import main
from mountopt.cli.checks import output_folder
from mountopt.io.atomic import RESULTS_MARKER
from mountopt.io.toml_writer import dumps_toml

TIMEOUT = 300  # s, for a child process on a loaded 2-core machine
posix_only = pytest.mark.skipif(os.name != "posix" or not Path("/proc/self/maps").exists(),
                                reason="needs POSIX signals and /proc")


def _default_sigint() -> None:
    """In the child before exec: SIGINT back to its default. A shell that starts a job in the
    background (``cmd &``, nohup, some CI runners) ignores SIGINT in it, Python then keeps it
    ignored, and the interrupt these tests send would never arrive."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _mountopt(*args, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "mountopt", *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_default_sigint, **kwargs)


def _wait_for(condition, what: str, timeout: float = TIMEOUT) -> None:
    began = time.monotonic()
    while not condition():
        if time.monotonic() - began > timeout:
            pytest.fail(f"timed out waiting for {what}")
        time.sleep(0.002)


def _loaded(pid: int, library: str) -> bool:
    try:
        return library in Path(f"/proc/{pid}/maps").read_text()
    except (FileNotFoundError, ProcessLookupError):
        return True  # the process has ended: stop waiting, its status tells the rest


@pytest.fixture()
def six(repo_root):
    return repo_root / "problems" / "paper-6cyl.toml"


def _one_error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert "Traceback" not in err
    return lines[0]


# --- signals ---------------------------------------------------------------------------------

@posix_only
@pytest.mark.parametrize("delay", [0.0, 0.005, 0.02, 0.05])
def test_sigint_during_start_up_is_one_line_and_status_130(six, delay):
    # Start-up: numpy is being loaded (its C extension is mapped), then the delay [s] moves the
    # interrupt through the imports (numpy's own, which can turn it into an ImportError, and
    # importlib's lock callbacks, where Python would print and drop it).
    child = _mountopt("analyze", six)
    _wait_for(lambda: _loaded(child.pid, "numpy"), "numpy to load")
    time.sleep(delay)
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=TIMEOUT)
    assert child.returncode == 130, err
    assert _one_error_line(err) == "mountopt analyze: interrupted"
    assert out == ""


_STAGING_CHILD = textwrap.dedent("""
    import sys
    from mountopt.cli.console import install_signal_handlers
    from mountopt.io.atomic import write_folder_atomic

    install_signal_handlers()  # what mountopt.cli.main does first
    files = {f"f{i:05d}.bin": b"x" * 4096 for i in range(20000)}  # fsync'd one by one: slow
    try:
        write_folder_atomic(sys.argv[1], files)
    except KeyboardInterrupt:
        sys.exit(130)
    sys.exit(0)
""")


@posix_only
@pytest.mark.parametrize("signum, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_while_staging_leaves_no_staging_folder(tmp_path, signum, status):
    out = tmp_path / "results"
    out.mkdir()
    (out / RESULTS_MARKER).write_text("")
    (out / "old.txt").write_text("previous run")
    child = subprocess.Popen([sys.executable, "-c", _STAGING_CHILD, str(out)],
                             stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)

    def staging_has_files():
        hidden = [p for p in tmp_path.iterdir() if p.name.startswith(".results.")]
        return child.poll() is not None or any(any(h.iterdir()) for h in hidden if h.is_dir())

    _wait_for(staging_has_files, "the staging folder to fill")
    assert child.poll() is None, "the child finished before the signal: make it slower"
    child.send_signal(signum)
    _, err = child.communicate(timeout=TIMEOUT)
    assert child.returncode == status, err
    assert "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["results"]  # no hidden folder
    assert (out / "old.txt").read_text() == "previous run"  # the previous run is intact


# --- pipes and consoles ----------------------------------------------------------------------

@posix_only
def test_a_closed_stdout_ends_the_run_quietly(six):
    # The reader is gone before mountopt writes (as `| head -1` after its first line).
    child = _mountopt("analyze", six)
    child.stdout.close()
    err = child.stderr.read()
    child.wait(timeout=TIMEOUT)
    assert err == ""  # no "error: Broken pipe", no "Exception ignored"
    assert child.returncode == 141  # 128 + SIGPIPE, as a program killed by it


@posix_only
def test_head_of_the_report_through_a_shell_pipe(six):
    run = subprocess.run(f"'{sys.executable}' -m mountopt analyze '{six}' --json - | head -c 1",
                         shell=True, capture_output=True, text=True, timeout=TIMEOUT)
    assert run.stdout == "{" and run.stderr == ""


def test_a_console_that_cannot_encode_theta_gets_it_transliterated(six):
    run = subprocess.run([sys.executable, "-m", "mountopt", "analyze", str(six)],
                         capture_output=True, timeout=TIMEOUT,
                         env={**os.environ, "PYTHONIOENCODING": "ascii"})
    assert run.returncode == 0, run.stderr
    assert b"Traceback" not in run.stderr and run.stderr == b""
    text = run.stdout.decode("ascii")  # pure ASCII
    assert "powerplant theta_x" in text and "θ" not in text


def test_transliteration_covers_every_character_the_reports_print():
    from mountopt.cli.console import TRANSLITERATIONS

    for char, spelling in TRANSLITERATIONS.items():
        assert spelling.isascii() and not char.isascii(), char


# --- refusals before any computation ------------------------------------------------------------

@pytest.mark.slow  # one coupling run with its six plots
def test_analyze_coupling_refuses_a_folder_mountopt_did_not_write(tmp_path, repo_root, capsys):
    demo = repo_root / "problems" / "demo-4cyl-chassis.toml"
    victim = tmp_path / "victim"
    victim.mkdir()
    (victim / "coupling.json").write_text("my own notes")
    status = main(["analyze", str(demo), "--coupling", "--points", "5", "--out", str(victim)])
    captured = capsys.readouterr()
    assert status == 2 and captured.out == ""  # refused before the modal report
    assert _one_error_line(captured.err) == (
        f"mountopt analyze: error: {victim}: is a folder mountopt did not write (no "
        f"{RESULTS_MARKER}); it is never replaced: choose another output folder or empty it")
    assert (victim / "coupling.json").read_text() == "my own notes"
    # Its own folder carries the marker, so that the next run may write it again.
    mine = tmp_path / "mine"
    assert main(["analyze", str(demo), "--coupling", "--points", "5", "--out", str(mine)]) == 0
    assert (mine / RESULTS_MARKER).is_file() and (mine / "coupling.json").is_file()
    assert output_folder(mine) == mine  # the check a second run makes first: accepted


@pytest.mark.parametrize("command", [
    ["analyze", "{six}", "--json", "{file}/out.json"],
    ["analyze", "{demo}", "--coupling", "--out", "{file}/out"],
    ["solve", "{tra}", "--out", "{file}/out"],
    ["identify", "{ident}", "--out", "{file}/out.toml"],
    ["identify", "{ident}", "--report", "{file}/report.json"],
    ["reproduce", "--out", "{file}/paper", "--problems", "{problems}"],
])
def test_an_unwritable_output_is_refused_before_any_computation(command, tmp_path, repo_root,
                                                                capsys):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    names = {"six": repo_root / "problems/paper-6cyl.toml", "file": blocker,
             "demo": repo_root / "problems/demo-4cyl-chassis.toml",
             "tra": repo_root / "problems/paper-4cyl-tra.toml",
             "ident": repo_root / "problems/identify/paper-3cyl-chassis.toml",
             "problems": repo_root / "problems"}
    argv = [part.format(**names) for part in command]
    status = main(argv)
    captured = capsys.readouterr()
    assert status == 2 and captured.out == ""  # no report: nothing was computed
    line = _one_error_line(captured.err)  # no progress line of a solve either
    assert line.startswith(f"mountopt {command[0]}: error: {blocker}/")
    # a file output names its flag and what it takes; a folder output says it cannot be written
    assert (f"cannot be written (Not a directory in {blocker})" in line
            and (line.endswith(f"(Not a directory in {blocker})")
                 or line.endswith("takes the path of a file in a folder that can be written")))
    assert blocker.read_text() == "not a folder"


def test_alternate_stage_refuses_what_the_sdp_cannot_take_before_ipopt(repo_root, tmp_path,
                                                                      capsys):
    out = tmp_path / "out"
    status = main(["solve", str(repo_root / "problems/all-constraints.toml"), "--stage",
                   "alternate", "--out", str(out)])  # progress on: a start would print a line
    captured = capsys.readouterr()
    assert status == 2 and captured.out == "" and not out.exists()
    line = _one_error_line(captured.err)
    assert line.startswith("mountopt solve: error: the stiffness stage (SDP) cannot take "
                           "optimize.constraints[1] (frequency_band: a band on the mode labelled")
    assert line.endswith('use stage = "layout" (IPOPT) for them')


def test_duplicate_variables_are_one_line_and_exit_2(repo_root, tmp_path):
    data = tomllib.loads((repo_root / "problems/all-constraints.toml").read_text("utf-8"))
    data["optimize"]["variables"].append(dict(data["optimize"]["variables"][0]))
    path = tmp_path / "dup.toml"
    path.write_text(dumps_toml(data), encoding="utf-8")
    run = subprocess.run([sys.executable, "-m", "mountopt", "solve", str(path), "--out",
                          str(tmp_path / "out")], capture_output=True, text=True, timeout=TIMEOUT)
    assert run.returncode == 2
    assert _one_error_line(run.stderr) == (
        f"mountopt solve: error: {path}: key 'optimize.variables[3].position_mm': got "
        "{'delta': [20, 20, 20]}; mount '1' position_mm is already given by "
        "optimize.variables[0]; give each mount field in one entry")


def test_a_huge_stiffness_is_one_line_in_file_units(six, tmp_path):
    text = six.read_text("utf-8").replace("stiffness_N_per_mm = [200.0, 70.0, 70.0]",
                                          "stiffness_N_per_mm = [1e306, 70.0, 70.0]", 1)
    path = tmp_path / "huge.toml"
    path.write_text(text, encoding="utf-8")
    run = subprocess.run([sys.executable, "-m", "mountopt", "analyze", str(path)],
                         capture_output=True, text=True, timeout=TIMEOUT)
    assert run.returncode == 2 and run.stdout == ""
    assert _one_error_line(run.stderr) == (  # one line: no numpy warning either
        f"mountopt analyze: error: {path}: key 'mounts[0].stiffness_N_per_mm': got "
        "[1e+306, 70.0, 70.0]; expected a list of 3 numbers with |value| ≤ 1e+06 N/mm "
        "(a stiffness), see docs/problem-format.md (Ranges)")


# --- plausibility warnings and --strict --------------------------------------------------------

def _slipped(repo_root, name, tmp_path, change) -> Path:
    data = tomllib.loads((repo_root / "problems" / name).read_text("utf-8"))
    change(data)
    path = tmp_path / name.replace("/", "-")
    path.write_text(dumps_toml(data), encoding="utf-8")
    return path


def _radians(data):
    for mount in data["mounts"]:
        if "euler_deg" in mount:
            mount["euler_deg"] = [math.radians(v) for v in mount["euler_deg"]]


def _n_per_m(data):
    for mount in data["mounts"]:
        mount["stiffness_N_per_mm"] = [1000.0 * k for k in mount["stiffness_N_per_mm"]]


def test_analyze_prints_one_warning_line_and_records_it(repo_root, tmp_path, capsys):
    path = _slipped(repo_root, "paper-6cyl.toml", tmp_path, _radians)
    status = main(["analyze", str(path), "--json", "-"])
    captured = capsys.readouterr()
    assert status == 0
    [line] = captured.err.strip().splitlines()
    assert line.startswith(f"mountopt analyze: warning: {path}: key 'mounts[0].euler_deg': got ")
    [recorded] = json.loads(captured.out)["warnings"]
    assert recorded["key"] == "mounts[0].euler_deg" and line.endswith(recorded["text"])


@pytest.mark.parametrize("command", [
    ["analyze", "{path}"],
    ["solve", "{path}", "--out", "{tmp}/out"],
    ["identify", "{ident}", "--out", "{tmp}/out.toml"],
    ["reproduce", "--out", "{tmp}/paper", "--problems", "{tmp}"],
])
def test_strict_makes_warnings_errors_on_every_command(command, repo_root, tmp_path, capsys):
    path = _slipped(repo_root, "paper-4cyl-tra.toml", tmp_path, _n_per_m)
    ident = _slipped(repo_root, "identify/paper-3cyl-chassis.toml", tmp_path, _n_per_m)
    for name in ("paper-3cyl.toml", "paper-4cyl.toml", "paper-6cyl.toml"):
        _slipped(repo_root, name, tmp_path, _n_per_m)
    argv = [p.format(path=path, ident=ident, tmp=tmp_path) for p in command] + ["--strict"]
    status = main(argv)
    captured = capsys.readouterr()
    assert status == 2 and captured.out == ""
    err = captured.err.strip().splitlines()
    assert err[-1].startswith(f"mountopt {command[0]}: error: ")
    assert "stiffness_N_per_mm': got [" in err[-1] and "entered in N/m?" in err[-1]
    assert "(--strict: plausibility warnings are errors)" in err[-1]
    assert not any("warning:" in line for line in err)  # the error replaces the warning


def test_solve_records_warnings_in_report_and_summary(repo_root, tmp_path, capsys):
    def fraction(data):
        data["optimize"]["constraints"].append(
            {"kind": "energy_decoupling", "mode": "roll about Y", "min_percent": 0.85})

    path = _slipped(repo_root, "paper-4cyl-tra.toml", tmp_path, fraction)
    out = tmp_path / "out"
    assert main(["solve", str(path), "--quiet", "--starts", "1", "--out", str(out)]) == 0
    [line] = [x for x in capsys.readouterr().err.splitlines() if "warning:" in x]
    assert "min_percent': got 0.85;" in line and "for 85 % write 85" in line
    [recorded] = json.loads((out / "report.json").read_text("utf-8"))["warnings"]
    assert line.endswith(recorded["text"])
    assert f"- warning: {recorded['text']}" in (out / "summary.md").read_text("utf-8")


@pytest.mark.parametrize("command", ["solve", "identify"])
def test_a_huge_starts_flag_is_one_line_before_loading(command, tmp_path, capsys):
    status = main([command, str(tmp_path / "absent.toml"), "--starts", str(10**30)])
    assert status == 2
    assert _one_error_line(capsys.readouterr().err) == (
        f"mountopt {command}: error: command line: key '--starts': got {10**30}; "
        "expected an integer ≤ 1000")
