"""``mountopt reproduce``: regenerate ``results/paper/`` from the shipped problem files."""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..io.atomic import check_replaceable_folder, write_folder_atomic
from ..io.problem_file import load_problem
from ..report.json_document import dumps_json
from .claims import coupling_claims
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
    """

    tables: list
    claims: dict
    figure7: dict
    decoupled: object
    seconds: float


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


def _step(steps, index: int, total: int, text: str) -> None:
    if steps is not None:  # a bar on a terminal, plain lines otherwise (report/progress.py)
        steps(index - 1, total, f"[{index}/{total}] {text}")


def compute_reproduction(problems_dir="problems", progress: bool = False) -> Reproduction:
    """Compute every table, claim and figure of the reproduction (no files written).

    Parameters
    ----------
    problems_dir : str or Path
        Folder holding ``paper-3cyl.toml``, ``paper-4cyl.toml``, ``paper-6cyl.toml`` and
        ``paper-4cyl-tra.toml``.
    progress : bool
        One line per step on stderr.
    """
    began = time.perf_counter()
    from ..report.progress import Progress

    steps = Progress("reproduce", unit="steps") if progress else None
    folder = Path(problems_dir)
    problems = {v: load_problem(folder / f"paper-{v}.toml") for v in VEHICLES}
    _step(steps, 1, 4, "Tables 3-4: modal analysis of the paper vehicles")
    tables = frequency_tables(problems)
    _step(steps, 2, 4, "Figures 4-5: coupling matrix of the three vehicles, 0.5-60 Hz")
    claims = {v: coupling_claims(v, p) for v, p in problems.items()}
    _step(steps, 3, 4, "Figure 7: 3-cylinder powerplant at idle, grounded and in the vehicle")
    figure7 = _figure7(problems["3cyl"])
    _step(steps, 4, 4, "Section 4.3, Figures 6, 8, 9: solving paper-4cyl-tra (IPOPT + SDP)")
    decoupled = decoupled_study(load_problem(folder / "paper-4cyl-tra.toml"), problems["4cyl"],
                                progress=progress)
    if steps is not None:
        steps(4, 4)
    return Reproduction(tables, claims, figure7, decoupled, time.perf_counter() - began)


def reproduce(out_dir="results/paper", problems_dir="problems", progress: bool = True) -> Path:
    """Regenerate the reproduction folder: ``REPRODUCTION.md``, figures and ``reproduction.json``.

    The folder is replaced whole, atomically: a failed run leaves the previous one untouched.

    Returns
    -------
    Path
        ``out_dir``.
    """
    from .document import figures, reproduction_document, reproduction_markdown

    check_replaceable_folder(out_dir)  # before the work: never lose a run to a bad --out
    result = compute_reproduction(problems_dir, progress)
    files = dict(figures(result))
    document = reproduction_document(result)
    files["reproduction.json"] = dumps_json(document).encode("utf-8")
    files["REPRODUCTION.md"] = reproduction_markdown(result, document).encode("utf-8")
    if progress:
        print(f"writing {len(files)} files to {out_dir}/", file=sys.stderr, flush=True)
    return write_folder_atomic(out_dir, files)


