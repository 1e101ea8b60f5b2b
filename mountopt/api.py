"""The public API: load a problem, analyse it, inspect the result.

Example
-------
>>> import mountopt
>>> problem = mountopt.load_problem("problems/paper-6cyl.toml")
>>> result = mountopt.analyze(problem)
>>> [round(f, 2) for f in result.grounded.frequencies_hz]
[4.53, 5.32, 7.74, 9.09, 9.52, 12.84]
>>> result.tra.residual < 1.0
True
"""

from __future__ import annotations

from .analysis.run import Analysis, analyze

__all__ = ["Analysis", "analyze"]
