"""Model updating: identify unknown vehicle parameters from measured natural frequencies.

* :func:`identify` — the ``[identify]`` section of a problem file (free parameters with bounds,
  target frequencies of the grounded / blocked-chassis / coupled systems, weights) solved as a
  weighted least-squares NLP in CasADi by IPOPT, from several seeded starts, every end point
  re-checked by the NumPy analysis;
* :class:`IdentificationResult` — the best point, the residual per frequency, and the
  identifiability of each parameter (SVD of the weighted Jacobian);
* :func:`identify_document`, :func:`format_identification`, :func:`identified_problem_text` —
  the JSON and text reports and the identified problem file.

Method and keys: ``docs/identify.md``. CasADi is imported only by :mod:`.nlp`, when a
solve starts.
"""

from .identifiability import Identifiability, ParameterIdentifiability, identifiability
from .report import format_identification, identified_problem_text, identify_document
from .run import IdentificationFailed, IdentificationResult, StartCheck, identify, settings_of
from .settings import IdentifySettings, Parameter, Target, read_settings

__all__ = [
    "Identifiability",
    "IdentificationFailed",
    "IdentificationResult",
    "IdentifySettings",
    "Parameter",
    "ParameterIdentifiability",
    "StartCheck",
    "Target",
    "format_identification",
    "identifiability",
    "identified_problem_text",
    "identify",
    "identify_document",
    "read_settings",
    "settings_of",
]
