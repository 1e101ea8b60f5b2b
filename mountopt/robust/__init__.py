"""Robust design against production scatter: tolerance analysis (docs/robust.md).

NumPy/SciPy only (SALib, optional, for the Sobol indices). The entry point is
:func:`mountopt.robust.run.tolerance_analysis`.
"""

from .run import ToleranceReport, tolerance_analysis
from .tolerances import Tolerances, read_tolerances

__all__ = ["tolerance_analysis", "ToleranceReport", "Tolerances", "read_tolerances"]
