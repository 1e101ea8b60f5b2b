"""Progress of long runs (mountopt/report/progress.py): a bar on a terminal, lines otherwise."""

from __future__ import annotations

import io

from mountopt.report.progress import Progress


class _Terminal(io.StringIO):
    def isatty(self):
        return True


def test_plain_lines_when_not_a_terminal():
    stream = io.StringIO()
    report = Progress("multi-start", stream=stream, unit="starts")
    report(1, 2, "start 1/2 (baseline): done")
    report(2, 2)
    assert stream.getvalue() == "start 1/2 (baseline): done\nmulti-start: 2/2 starts\n"
    assert "\r" not in stream.getvalue()  # logs and CI get whole lines


def test_bar_on_a_terminal_with_each_line_above_it():
    stream = _Terminal()
    report = Progress("identification", stream=stream, unit="starts")
    report(1, 3, "start 1/3: IPOPT Solve_Succeeded")
    report(3, 3, "start 3/3: IPOPT Solve_Succeeded")
    text = stream.getvalue()
    assert "identification" in text and "3/3" in text and "\r" in text  # tqdm redraws in place
    assert "start 1/3: IPOPT Solve_Succeeded\n" in text and "start 3/3" in text


def test_a_fast_run_stays_silent():
    stream = io.StringIO()
    report = Progress("coupling sweep", stream=stream, delay_s=3600.0, unit="frequencies")
    for done in range(1, 6):
        report(done, 5)
    assert stream.getvalue() == ""
