"""Parameter studies: ``mountopt study FILE`` and its ``[study]`` section (docs/studies.md).

* :func:`read_study` — the ``[study]`` section: a full-factorial, Latin-hypercube or Sobol
  design (:mod:`scipy.stats.qmc`) over vehicle fields (mount rates, positions, angles,
  suspension rates, masses, inertias), in the engineer's units;
* :func:`run_study` — every variant analysed (the modes, energy and labels of every system,
  the TRA metrics) into one table, through :func:`mountopt.executor.run_tasks`; when only mount
  rates vary, one assembly and batched eigen-solves instead of one analysis per variant;
* :func:`write_study` — the table as CSV (and Parquet with pyarrow) and its figures.
"""

from .run import StudyResult, run_study
from .spec import StudySpec, read_study
from .write import write_study

__all__ = ["StudySpec", "read_study", "StudyResult", "run_study", "write_study"]
