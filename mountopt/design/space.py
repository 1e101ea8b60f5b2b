"""The design space of a layout problem: which field components move, within which bounds.

Each component of a mount field (position, Euler angles, stiffness; see
:mod:`mountopt.model.fields`) is either **fixed** at its baseline value, **free** (it owns a
design variable), or **tied** to a variable by ``value = factor × x_j + offset``:

* a fixed stiffness ratio ``k_v / k_u = r`` ties k_v to k_u's variable with factor r;
* a stiffness shared between mounts ties all their components to one set of variables;
* a symmetric pair ties the second mount's position to the first's, mirrored in a plane
  normal to a global axis (e.g. the plane y = c: y → 2c − y), and its stiffness to the first's.

The map from variables to field values is linear, so it runs unchanged on NumPy arrays and
CasADi symbols.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..io.dynamic import PARAMETER_UNITS
from ..model import backend as bk
from ..model.bodies import Vehicle
from ..model.fields import FIELD_SIZES, field_value, parse_field, with_field_values
from ..units import DEG, MM, N_PER_MM

__all__ = ["Variable", "DesignSpace", "DesignSpaceBuilder", "VARIABLE_UNITS"]

VARIABLE_UNITS = {"position": ("mm", MM), "euler": ("deg", DEG), "stiffness": ("N/mm", N_PER_MM),
                  **PARAMETER_UNITS}  # hydraulic design variables (io/dynamic.py)
"""The last segment of a variable's field → ``(unit, its size in SI)``: the unit in which
problem files, reports and the verifier's bound rows give a design variable."""


@dataclass(frozen=True)
class Variable:
    """One scalar design variable.

    Attributes
    ----------
    name : str
        Readable name, e.g. ``"mounts[RHM].position.z"``.
    field : str
        The field it drives (its own component is ``component``).
    component : int
    lower, upper : float
        Bounds, SI [m, rad or N/m; a hydraulic parameter in its own SI unit].
    baseline : float
        Value in the baseline vehicle, SI.
    """

    name: str
    field: str
    component: int
    lower: float
    upper: float
    baseline: float

    @property
    def unit(self) -> tuple:
        """``(unit, its size in SI)`` in which files and reports give this variable
        (:data:`VARIABLE_UNITS`): ``("mm", 1e-3)`` for a position, ``("N/mm", 1e3)`` for a
        rate, and so on."""
        return VARIABLE_UNITS[self.field.rsplit(".", 1)[1]]


_COMPONENT_NAMES = {"position": "xyz", "euler": ("phi", "theta", "psi"), "stiffness": "uvw"}


@dataclass(frozen=True)
class DesignSpace:
    """Variables and the affine map from variables to vehicle fields.

    Attributes
    ----------
    base : Vehicle
        The baseline vehicle; supplies every fixed component.
    variables : tuple of Variable
    ties : dict
        ``(field, component) → (variable index, factor, offset)`` for every free or tied
        component.
    """

    base: Vehicle
    variables: tuple
    ties: dict

    @property
    def size(self) -> int:
        """Number of design variables."""
        return len(self.variables)

    @property
    def lower(self) -> np.ndarray:
        """Lower bounds [SI]."""
        return np.array([v.lower for v in self.variables])

    @property
    def upper(self) -> np.ndarray:
        """Upper bounds [SI]."""
        return np.array([v.upper for v in self.variables])

    @property
    def baseline(self) -> np.ndarray:
        """The baseline design [SI]."""
        return np.array([v.baseline for v in self.variables])

    @property
    def fields(self) -> tuple:
        """The fields with at least one moving component."""
        return tuple(sorted({field for field, _ in self.ties}))

    def field_values(self, x) -> dict:
        """Field → vector for the design ``x`` (NumPy array or CasADi column)."""
        values = {}
        for field in self.fields:
            current = field_value(self.base, field)
            entries = []
            for i in range(current.size):
                tie = self.ties.get((field, i))
                entries.append(current[i] if tie is None else tie[1] * x[tie[0]] + tie[2])
            values[field] = bk.column(entries)
        return values

    def vehicle(self, x) -> Vehicle:
        """The numeric vehicle of design ``x`` [SI]."""
        x = np.asarray(x, dtype=float)
        return with_field_values(self.base, self.field_values(x))

    def scale(self) -> np.ndarray:
        """Characteristic size of each variable (bound width, else |baseline|, else 1)."""
        width = self.upper - self.lower
        fallback = np.where(np.abs(self.baseline) > 0, np.abs(self.baseline), 1.0)
        return np.where(np.isfinite(width) & (width > 0), width, fallback)

    def describe(self, x) -> list[tuple[str, float]]:
        """``(name, value)`` of each variable, in SI."""
        return [(v.name, float(value)) for v, value in zip(self.variables, np.asarray(x))]


class DesignSpaceBuilder:
    """Build a :class:`DesignSpace` step by step (used by the ``[optimize]`` parser)."""

    def __init__(self, base: Vehicle):
        self.base = base
        self.variables: list[Variable] = []
        self.ties: dict = {}

    def free(self, field: str, component: int, lower: float, upper: float) -> int:
        """Make one component free within ``[lower, upper]``; return its variable index."""
        owner, name, attr = parse_field(field)
        if not 0 <= component < FIELD_SIZES[attr]:
            raise ValueError(f"component {component} out of range for {field!r}")
        if (field, component) in self.ties:
            raise ValueError(f"{field}[{component}] is already a design variable or tied")
        baseline = float(field_value(self.base, field)[component])
        # A one-component field (a hydraulic parameter) is named by the field alone.
        name = field if attr.startswith("dynamic.") else \
            f"{field}.{_COMPONENT_NAMES.get(attr, 'xyz')[component]}"
        self.variables.append(Variable(name, field, component, float(lower),
                                       float(upper), baseline))
        index = len(self.variables) - 1
        self.ties[(field, component)] = (index, 1.0, 0.0)
        return index

    def tie(self, field: str, component: int, source_field: str, source_component: int,
            factor: float, offset: float = 0.0) -> None:
        """Tie ``field[component] = factor × source_field[source_component] + offset``."""
        source = self.ties.get((source_field, source_component))
        if source is None:
            raise ValueError(f"{source_field}[{source_component}] is not a design variable")
        if (field, component) in self.ties:
            index = self.ties[(field, component)][0]
            if self.variables[index].field == field and self.variables[index].component == component:
                # It was free: drop its variable by tying it instead (no other tie uses it yet).
                self._remove_variable(index)
            else:
                raise ValueError(f"{field}[{component}] is tied twice")
        self.ties[(field, component)] = (source[0], source[1] * factor,
                                         source[2] * factor + offset)

    def _remove_variable(self, index: int) -> None:
        users = [key for key, tie in self.ties.items() if tie[0] == index]
        if len(users) > 1:
            raise ValueError(f"variable {self.variables[index].name} is already shared")
        del self.ties[users[0]]
        del self.variables[index]
        self.ties = {key: (j - (j > index), f, o) for key, (j, f, o) in self.ties.items()}

    def build(self) -> DesignSpace:
        """The finished design space."""
        return DesignSpace(self.base, tuple(self.variables), dict(self.ties))
