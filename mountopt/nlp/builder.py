"""A small container for a CasADi NLP: scaled variables, parameters, named constraint rows.

Every auxiliary unknown (eigenpairs, responses, static deflections) is a *block* of variables
with a fixed scale, so that IPOPT sees O(1) numbers; its starting value is computed numerically
(:class:`StartContext`) at each start, so every start begins on the constraint manifold of the
auxiliary equations. Each constraint row keeps a name and, for inequalities, the physical value
and bounds in the verifier's units, so the NLP's constraint functions can be compared with the
verifier's table row by row (``tests/test_nlp_parity.py``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
import casadi as ca
import numpy as np

from ..analysis.run import Analysis, analyze

__all__ = ["StartContext", "Row", "NLPBuilder"]


@dataclass(frozen=True)
class StartContext:
    """Numeric state at a design point: the vehicle and its analysis (NumPy/SciPy).

    Attributes
    ----------
    x : (n,) array [SI]
        Design vector.
    analysis : Analysis
        :func:`mountopt.analyze` of the design's vehicle.
    """

    x: np.ndarray
    analysis: Analysis

    @classmethod
    def at(cls, space, x) -> "StartContext":
        """The context of design ``x`` of a :class:`~mountopt.design.DesignSpace`."""
        x = np.asarray(x, dtype=float)
        return cls(x=x, analysis=analyze(space.vehicle(x)))

    @property
    def vehicle(self):
        """The numeric vehicle."""
        return self.analysis.vehicle

    @property
    def matrices(self):
        """Its :class:`~mountopt.model.systems.VehicleMatrices`."""
        return self.analysis.matrices


@dataclass(frozen=True)
class Row:
    """A group of constraint rows ``lower ≤ g ≤ upper`` (``g`` scaled for IPOPT).

    Attributes
    ----------
    name : str
        The verifier's name of the constraint (inequalities), or the auxiliary equation's name.
    kind : str
        Constraint kind (``frequency_band``, …) or ``"equation"`` for auxiliary equations.
    start, size : int
        Position in the stacked ``g``.
    value : casadi.SX or None
        The physical value, in ``unit`` (inequalities only).
    lower, upper : float
        Physical bounds, in ``unit``.
    unit : str
    """

    name: str
    kind: str
    start: int
    size: int
    value: object = None
    lower: float = -np.inf
    upper: float = np.inf
    unit: str = "-"


@dataclass
class _Block:
    name: str
    symbol: ca.SX
    scale: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    initial: object  # StartContext -> physical value (array)


@dataclass
class NLPBuilder:
    """Collects variables, parameters, constraints and objective terms of one NLP."""

    blocks: list = field(default_factory=list)
    params: list = field(default_factory=list)
    g: list = field(default_factory=list)
    lbg: list = field(default_factory=list)
    ubg: list = field(default_factory=list)
    rows: list = field(default_factory=list)
    terms: dict = field(default_factory=dict)
    _size: int = 0

    def variable(self, name: str, size: int, initial, scale=1.0, lower=-np.inf, upper=np.inf):
        """Add a block of ``size`` variables; returns the *physical* expression ``scale × ŵ``.

        Parameters
        ----------
        initial : callable
            ``initial(context) -> (size,) array``: the physical starting value.
        scale : float or (size,) array
            Physical size of one unit of the IPOPT variable ŵ.
        lower, upper : float or (size,) array
            Bounds on the physical value.
        """
        symbol = ca.SX.sym(name, size)
        scale = np.broadcast_to(np.asarray(scale, dtype=float), (size,)).copy()
        self.blocks.append(_Block(name, symbol, scale,
                                  np.broadcast_to(lower, (size,)) / scale,
                                  np.broadcast_to(upper, (size,)) / scale, initial))
        return symbol * ca.DM(scale)

    def parameter(self, name: str, size: int, value):
        """Add a parameter (fixed during one start); ``value(context) -> (size,) array``."""
        symbol = ca.SX.sym(name, size)
        self.params.append((name, symbol, value))
        return symbol

    def _add(self, name, kind, expr, lbg, ubg, **extra) -> Row:
        expr = ca.vec(ca.SX(expr))
        n = expr.numel()
        row = Row(name, kind, self._size, n, **extra)
        self.g.append(expr)
        self.lbg.append(np.broadcast_to(np.asarray(lbg, dtype=float), (n,)))
        self.ubg.append(np.broadcast_to(np.asarray(ubg, dtype=float), (n,)))
        self.rows.append(row)
        self._size += n
        return row

    def equation(self, name: str, expr) -> Row:
        """Auxiliary equations ``expr = 0`` (``expr`` already scaled to O(1))."""
        return self._add(name, "equation", expr, 0.0, 0.0)

    def inequality(self, name: str, kind: str, expr, lower, upper, value=None,
                   bounds=(-np.inf, np.inf), unit: str = "-") -> Row:
        """Constraint rows ``lower ≤ expr ≤ upper`` with their physical value and bounds."""
        return self._add(name, kind, expr, lower, upper, value=value, lower=float(bounds[0]),
                         upper=float(bounds[1]), unit=unit)

    # --- assembled pieces -------------------------------------------------------------------
    @property
    def w(self) -> ca.SX:
        """All IPOPT variables, stacked."""
        return ca.vertcat(*[b.symbol for b in self.blocks])

    @property
    def p(self) -> ca.SX:
        """All parameters, stacked."""
        return ca.vertcat(*[s for _, s, _ in self.params]) if self.params else ca.SX(0, 1)

    @property
    def lbw(self) -> np.ndarray:
        """Variable lower bounds (IPOPT units)."""
        return np.concatenate([b.lower for b in self.blocks])

    @property
    def ubw(self) -> np.ndarray:
        """Variable upper bounds (IPOPT units)."""
        return np.concatenate([b.upper for b in self.blocks])

    def g_expr(self) -> ca.SX:
        """All constraint rows, stacked."""
        return ca.vertcat(*self.g) if self.g else ca.SX(0, 1)

    def bounds_g(self) -> tuple:
        """``(lbg, ubg)`` of the stacked constraints."""
        if not self.g:
            return np.zeros(0), np.zeros(0)
        return np.concatenate(self.lbg), np.concatenate(self.ubg)

    def initial(self, context: StartContext) -> np.ndarray:
        """The IPOPT starting vector of every block at ``context``."""
        return np.concatenate([np.asarray(b.initial(context), dtype=float).ravel() / b.scale
                               for b in self.blocks])

    def parameters(self, context: StartContext) -> np.ndarray:
        """The parameter values at ``context``."""
        if not self.params:
            return np.zeros(0)
        return np.concatenate([np.asarray(v(context), dtype=float).ravel()
                               for _, _, v in self.params])
