"""Variance-based (Sobol) indices of the grounded frequencies w.r.t. every tolerance, by SALib
(Saltelli sampling, ``pip install "mountopt[robust]"``); evaluations batched (docs/robust.md).

The inputs are the box's parameters with a tolerance > 0, uniform over their intervals.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import MountoptError
from .batch import batched_modes, grounded_stiffness, nominal, whitening
from .certificate import unpack

__all__ = ["SobolIndices", "sobol_indices"]


@dataclass(frozen=True)
class SobolIndices:
    """First-order ``S1`` and total ``ST`` indices, ``(n_params, 6)``, one column per mode."""

    names: list
    S1: np.ndarray
    ST: np.ndarray
    S1_conf: np.ndarray
    ST_conf: np.ndarray
    evaluations: int

    def to_dict(self) -> dict:
        return {"parameters": self.names, "S1": self.S1.tolist(), "ST": self.ST.tolist(),
                "S1_conf_95": self.S1_conf.tolist(), "ST_conf_95": self.ST_conf.tolist(),
                "evaluations": self.evaluations, "method": "SALib Saltelli/Sobol"}

    def table(self) -> str:
        lines = ["parameter".ljust(18) + "".join(f"  S1/ST m{r + 1}" for r in range(6))]
        for name, s1, st in zip(self.names, self.S1, self.ST):
            lines.append(name.ljust(18) + "".join(f"  {a:4.2f}/{b:4.2f}" for a, b in zip(s1, st)))
        return "\n".join(lines)


def sobol_indices(vehicle, tolerances, base_samples: int = 1024, seed: int = 1) -> SobolIndices:
    """Sobol indices of the 6 grounded frequencies, ``base_samples × (2D + 2)`` evaluations.

    Raises
    ------
    MountoptError
        When SALib is not installed, or the box has no tolerance > 0.
    """
    try:
        from SALib.analyze import sobol as sobol_analyze
        from SALib.sample import sobol as sobol_sample
    except ImportError:
        raise MountoptError("Sobol indices need SALib: pip install 'mountopt[robust]'") from None
    lo, hi = tolerances.lower(), tolerances.upper()
    free = np.flatnonzero(hi > lo)
    if free.size == 0:
        raise MountoptError("Sobol indices need at least one tolerance > 0")
    names = [tolerances.parameter_names([m.name for m in vehicle.mounts])[j] for j in free]
    spec = {"num_vars": free.size, "names": names,
            "bounds": [[lo[j], hi[j]] for j in free]}
    X = sobol_sample.sample(spec, base_samples, calc_second_order=False, seed=seed)
    u = np.zeros((X.shape[0], lo.size))
    u[:, free] = X
    nom = nominal(vehicle)
    rates, pos, ang = unpack(u, len(vehicle.mounts))
    f = batched_modes(grounded_stiffness(nom, rates, pos, ang), nom.M,
                      whitening(nom.M)).frequencies_hz
    res = [sobol_analyze.analyze(spec, f[:, r], calc_second_order=False, seed=seed)
           for r in range(f.shape[1])]
    col = lambda key: np.array([r[key] for r in res]).T  # noqa: E731
    return SobolIndices(names, col("S1"), col("ST"), col("S1_conf"), col("ST_conf"), X.shape[0])
