"""The constraint and objective kinds of ``[optimize]``: one module per kind, one registry.

Importing this package registers every shipped kind (:mod:`.base` explains the facets of a
kind; ``docs/architecture.md``, "Adding a constraint kind", the steps of a new one).
"""

# Each import registers its kinds; the order is the documentation's (and the NLP's, stably
# sorted by ``nlp_order``).
from . import chassis_response, transmitted_force  # noqa: F401, I001
from . import frequency_band, mode_separation, energy_decoupling, tra_residual  # noqa: F401
from . import tra_frequency, static_deflection, mount_deflection  # noqa: F401
from . import baseline_distance, total_stiffness, chassis_coupling  # noqa: F401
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
)
from .chassis_coupling import ChassisCouplingLimit
from .energy_decoupling import EnergyDecoupling
from .frequency_band import FrequencyBand
from .mode_separation import ModeSeparation
from .mount_deflection import MountDeflectionLimit
from .static_deflection import StaticDeflectionLimit
from .tra_frequency import TRAFrequencyBand
from .tra_residual import TRAResidualLimit

__all__ = [
    "CONSTRAINT_KINDS", "OBJECTIVE_KINDS", "Cone", "ConstraintKind", "ConvexForm", "ModeSelector",
    "NamedConstraint", "ObjectiveKind", "Posed", "Row", "constraint_table", "constraint_title",
    "kind_of", "objective_kind", "objective_table", "register", "registered", "row_label",
    "ChassisCouplingLimit", "EnergyDecoupling", "FrequencyBand", "ModeSeparation",
    "MountDeflectionLimit", "StaticDeflectionLimit", "TRAFrequencyBand", "TRAResidualLimit",
]
