"""Layout optimisation with CasADi and IPOPT (exact derivatives), verified by NumPy.

* :func:`solve_layout` — multi-start IPOPT over positions, angles and stiffnesses;
* :func:`solve_design` — the stage dispatcher (``layout``, ``stiffness``, ``alternate``);
* :func:`build_layout_nlp` — the NLP itself (for inspection, parity tests, benchmarks);
* :data:`IPOPT_STATUS` — the explicit map of IPOPT's return statuses.

The formulation is documented in ``docs/optimize.md``.
"""

from .formulation import LayoutNLP, build_layout_nlp
from .solve import LayoutResult, StartRecord, solve_layout, start_points
from .stages import solve_design
from .status import IPOPT_STATUS, map_status

__all__ = ["IPOPT_STATUS", "LayoutNLP", "LayoutResult", "StartRecord", "build_layout_nlp",
           "map_status", "solve_design", "solve_layout", "start_points"]
