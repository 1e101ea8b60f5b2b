"""``mountopt reproduce``: regenerate ``results/paper/`` from the shipped problem files."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..executor import ExecutorSettings
from ..io.atomic import check_replaceable_folder, write_folder_atomic
from ..io.problem_file import load_problem
from ..report.json_document import dumps_json
from .claims import coupling_claims
from .document import (FIGURE_FILES, coupling_figures, decoupled_figures, figure7_figures,
                       table_figures)
from .paper_data import IDLE, VEHICLES
from .section43 import TORQUE_N_M, decoupled_study, with_loss_factor
from .tables import frequency_tables

__all__ = ["Reproduction", "compute_reproduction", "reproduce"]


@dataclass(frozen=True)
class Reproduction:
    """Everything ``REPRODUCTION.md`` reports.

    Attributes
    ----------
    tables : list of FrequencyComparison
        Tables 3–4.
    claims : dict
        ``{vehicle: CouplingClaims}`` (Figures 4–5, eq. 32).
    figure7 : dict
        3-cylinder powerplant response at idle: ``frequencies_hz``, ``grounded`` and
        ``in_vehicle`` (n, 6) complex [m, rad].
    decoupled : DecoupledStudy
        Section 4.3 and Figures 6, 8, 9.
    seconds : float
        Wall time of the computation [s].
    figures : dict
        File name → PNG bytes of every figure, when drawn with the numbers
        (``compute_reproduction(draw=True)``); empty otherwise.
    """

    tables: list
    claims: dict
    figure7: dict
    decoupled: object
    seconds: float
    figures: dict = field(default_factory=dict)


INSIDE = ExecutorSettings("serial")
"""Where the multi-start of section 4.3 runs: inside its section's task, in that task's
process (a worker does not start workers of its own)."""


def _figure7(problem) -> dict:
    from ..coupling.excitation import idle_torque
    from ..coupling.sweep import coupling_sweep

    vehicle = with_loss_factor(problem.vehicle)
    idle = IDLE["3cyl"]
    excitation = idle_torque(vehicle, TORQUE_N_M, cylinders=idle["cylinders"], rpm=idle["rpm"])
    grid = np.linspace(0.5, 30.0, 591)
    sweep = coupling_sweep(vehicle, grid, excitation, orders=(1,))
    return {"frequencies_hz": grid, "grounded": sweep.blocked[:, :6],
            "in_vehicle": sweep.exact[:, :6]}


def _decoupled(problems) -> object:
    return decoupled_study(problems["4cyl-tra"], problems["4cyl"], executor=INSIDE)


def _claims(problems) -> dict:
    return {v: coupling_claims(v, p) for v, p in problems.items()}


def _figure7_section(problems) -> dict:
    return _figure7(problems["3cyl"])


# The independent sections of the reproduction, one task each, the longest first (section 4.3
# solves paper-4cyl-tra: about half the work), so that the others fill the second worker.
# Each: (the Reproduction field it fills, its title, the problems it needs, its numbers from
# those problems, its figures from its numbers).
SECTIONS = (
    ("decoupled", "Section 4.3, Figures 6, 8, 9: paper-4cyl-tra solved (IPOPT + SDP), the "
     "decoupled powerplant in the vehicle", ("4cyl-tra", "4cyl"), _decoupled,
     decoupled_figures),
    ("claims", "Figures 4-5: coupling matrix of the three vehicles, 0.5-60 Hz", VEHICLES,
     _claims, coupling_figures),
    ("figure7", "Figure 7: 3-cylinder powerplant at idle, grounded and in the vehicle",
     ("3cyl",), _figure7_section, figure7_figures),
    ("tables", "Tables 3-4: modal analysis of the paper vehicles", VEHICLES, frequency_tables,
     table_figures),
)


def _section_task(task) -> tuple:
    """One section, in whichever process runs it: ``(its numbers, {file: PNG bytes})``."""
    index, problems, draw = task
    _, _, _, compute, drawer = SECTIONS[index]
    numbers = compute(problems)
    return numbers, (drawer(numbers) if draw else {})


def compute_reproduction(problems_dir="problems", progress: bool = False, *, executor=None,
                         draw: bool = False) -> Reproduction:
    """Compute every table, claim and figure of the reproduction (no files written).

    The four sections (Tables 3–4; Figures 4–5; Figure 7; section 4.3 with Figures 6, 8, 9)
    are independent tasks of :func:`mountopt.executor.run_tasks`: the result is the same bit
    for bit on every executor.

    Parameters
    ----------
    problems_dir : str or Path
        Folder holding ``paper-3cyl.toml``, ``paper-4cyl.toml``, ``paper-6cyl.toml`` and
        ``paper-4cyl-tra.toml``.
    progress : bool
        One line per section on stderr, as the sections complete.
    executor : ExecutorSettings, optional
        Where the sections run (default serial: the four take about 2 s together on a 2-core
        machine, less than fresh workers take to import what they need; docs/studies.md). The
        multi-start of section 4.3 runs inside its section's task.
    draw : bool
        Also draw every figure, inside the section's task (``Reproduction.figures``).
    """
    began = time.perf_counter()
    from ..executor import ExecutorSettings, run_tasks
    from ..report.progress import Progress

    folder = Path(problems_dir)
    problems = {v: load_problem(folder / f"paper-{v}.toml") for v in (*VEHICLES, "4cyl-tra")}
    tasks = [(i, {name: problems[name] for name in needs}, draw)
             for i, (_, _, needs, _, _) in enumerate(SECTIONS)]
    titles = [title for _, title, _, _, _ in SECTIONS]
    steps = Progress("reproduce", unit="sections") if progress else None

    def shown(done, total, index, _):
        steps(done, total, f"[{done}/{total}] {titles[index]}: done "
                           f"({time.perf_counter() - began:.1f} s)")

    outcomes = run_tasks(_section_task, tasks, settings=executor or ExecutorSettings("serial"),
                         names=[f"reproduce: {title}" for title in titles],
                         progress=shown if steps is not None else None)
    numbers = {field_name: numbers for (field_name, *_), (numbers, _) in zip(SECTIONS, outcomes)}
    drawn = {name: png for _, pngs in outcomes for name, png in pngs.items()}
    return Reproduction(**numbers, seconds=time.perf_counter() - began,
                        figures={name: drawn[name] for name in FIGURE_FILES.values()}
                        if draw else {})


def reproduce(out_dir="results/paper", problems_dir="problems", progress: bool = True, *,
              executor=None) -> Path:
    """Regenerate the reproduction folder: ``REPRODUCTION.md``, figures and ``reproduction.json``.

    The folder is replaced whole, atomically: a failed run leaves the previous one untouched.

    Parameters
    ----------
    out_dir, problems_dir : str or Path
        The folder written and the folder of the paper's problem files.
    progress : bool
        One line per section on stderr, as the sections complete.
    executor : ExecutorSettings, optional
        Where the sections (and their figures) are computed (:func:`compute_reproduction`);
        the files are the same bit for bit on every executor.

    Returns
    -------
    Path
        ``out_dir``.
    """
    from .document import reproduction_document, reproduction_markdown

    check_replaceable_folder(out_dir)  # before the work: never lose a run to a bad --out
    result = compute_reproduction(problems_dir, progress, executor=executor, draw=True)
    files = dict(result.figures)
    document = reproduction_document(result)
    files["reproduction.json"] = dumps_json(document).encode("utf-8")
    files["REPRODUCTION.md"] = reproduction_markdown(result, document).encode("utf-8")
    if progress:
        print(f"writing {len(files)} files to {out_dir}/", file=sys.stderr, flush=True)
    return write_folder_atomic(out_dir, files)
