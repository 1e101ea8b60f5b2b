"""The symbolic model: CasADi expressions of the mount matrices, built by the analysis code.

* :func:`symbolic_matrices` — K(e), K(ec), K(c), M(e), M(c) with any fields as symbols;
* :func:`generalized_eigenvalues` — eigenvalues of symbolic ``(K, M)`` with exact derivatives;
* :mod:`mountopt.analysis.tra` works on these expressions too (eq. 27 residual).

Only this package and :mod:`mountopt.nlp` / :mod:`mountopt.identify` import CasADi.
"""

from .eigen import eigenvalue_function, generalized_eigenvalues
from .matrices import SymbolicMatrices, symbolic_matrices

__all__ = ["SymbolicMatrices", "eigenvalue_function", "generalized_eigenvalues",
           "symbolic_matrices"]
