"""The constraint and objective kinds of ``[optimize]``: one module per kind, one registry.

Importing this package registers every kind module in it (:mod:`.base` explains the facets of
a kind; ``docs/architecture.md``, "Adding a constraint kind", the steps of a new one).
"""

import importlib as _importlib
import pkgutil as _pkgutil

from .base import (
    CONSTRAINT_KINDS,
    OBJECTIVE_KINDS,
    Cone,
    ConstraintKind,
    ConvexForm,
    ModeSelector,
    NamedConstraint,
    ObjectiveKind,
    Posed,
    Row,
    constraint_table,
    constraint_title,
    kind_of,
    objective_kind,
    objective_table,
    register,
    registered,
    row_label,
    sort_registry,
)
from .chassis_coupling import ChassisCouplingLimit
from .energy_decoupling import EnergyDecoupling
from .frequency_band import FrequencyBand
from .load_deflection import LoadDeflectionLimit
from .load_force import LoadForceLimit
from .load_margin import LoadMargin
from .mode_separation import ModeSeparation
from .mount_deflection import MountDeflectionLimit
from .static_deflection import StaticDeflectionLimit
from .tra_frequency import TRAFrequencyBand
from .tra_misalignment import TRAMisalignmentLimit
from .tra_residual import TRAResidualLimit

__all__ = [
    "CONSTRAINT_KINDS", "OBJECTIVE_KINDS", "Cone", "ConstraintKind", "ConvexForm", "ModeSelector",
    "NamedConstraint", "ObjectiveKind", "Posed", "Row", "constraint_table", "constraint_title",
    "kind_of", "objective_kind", "objective_table", "register", "registered", "row_label",
    "ChassisCouplingLimit", "EnergyDecoupling", "FrequencyBand", "ModeSeparation",
    "MountDeflectionLimit", "StaticDeflectionLimit", "TRAFrequencyBand", "TRAMisalignmentLimit",
    "TRAResidualLimit", "LoadDeflectionLimit", "LoadForceLimit", "LoadMargin",
]

# Every module of this package except the machinery is a kind module: importing it registers its
# kinds. Adding a kind is adding its module; the registry is then ordered by each kind's
# ``doc_order`` (the docs tables', and the choices of error messages).
_MACHINERY = ("base", "fields", "__main__")
for _module in _pkgutil.iter_modules(__path__):
    if _module.name not in _MACHINERY:
        _importlib.import_module(f"{__name__}.{_module.name}")
sort_registry()
