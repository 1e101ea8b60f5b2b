"""Pareto fronts of 2 or 3 objective terms: ε-constraint sweeps of the layout NLP (IPOPT),
every point verified, and their exact hypervolume (``docs/pareto.md``)."""

from .front import REFERENCE_MARGIN, ParetoFront, ParetoPoint, pareto_front
from .hypervolume import hypervolume, non_dominated

__all__ = ["REFERENCE_MARGIN", "ParetoFront", "ParetoPoint", "hypervolume", "non_dominated",
           "pareto_front"]
