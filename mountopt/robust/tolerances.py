"""The ``[tolerances]`` section: production scatter of every mount's rates, position and angles.

Read with the shared :class:`~mountopt.io.validate.FileReader` (one-line errors naming file,
key, value and what is allowed); engineer's units in the file (``rate_percent``,
``position_mm``, ``angle_deg``), SI in :class:`Tolerances`. See docs/robust.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..units import DEG, MM

__all__ = ["Tolerances", "read_tolerances", "DISTRIBUTIONS", "SECTION"]

SECTION = "tolerances"
DISTRIBUTIONS = ("uniform", "normal")
_GLOBAL_KEYS = ("rate_percent", "position_mm", "angle_deg", "distribution", "sigma_fraction",
                "samples", "seed", "mounts")
_MOUNT_KEYS = ("rate_percent", "rate_range_percent", "position_mm", "angle_deg")


@dataclass(frozen=True)
class Tolerances:
    """The tolerance box of every mount (n mounts, in the vehicle's order).

    Attributes
    ----------
    rate_lo, rate_hi : (n, 3) arrays [-]
        Relative rate range: ``k ∈ [k₀ (1 + rate_lo), k₀ (1 + rate_hi)]`` per local axis,
        ``-1 < rate_lo ≤ 0 ≤ rate_hi``.
    position : (n, 3) array [m]
        ± tolerance of each global component of each elastic centre.
    angle : (n, 3) array [rad]
        ± rotation of each mount about each of its local axes u, v, w.
    distribution : str
        Monte Carlo law: ``"uniform"`` over the box or ``"normal"`` (centred on the middle of
        the box, σ = ``sigma_fraction`` × half-width).
    sigma_fraction : float [-]
    samples : int
        Monte Carlo samples of the reliability.
    seed : int
    """

    rate_lo: np.ndarray
    rate_hi: np.ndarray
    position: np.ndarray
    angle: np.ndarray
    distribution: str = "uniform"
    sigma_fraction: float = 1.0 / 3.0
    samples: int = 1000
    seed: int = 1

    @classmethod
    def uniform(cls, n_mounts: int, rate_percent=0.0, position_mm=0.0, angle_deg=0.0, **kw):
        """The same tolerance on every mount (engineer's units), for the API and tests."""
        rate = np.full((n_mounts, 3), rate_percent / 100.0)
        return cls(-rate, rate.copy(), np.full((n_mounts, 3), position_mm * MM),
                   np.full((n_mounts, 3), angle_deg * DEG), **kw)

    @property
    def n_mounts(self) -> int:
        return self.rate_lo.shape[0]

    @property
    def has_rates(self) -> bool:
        return bool(np.any(self.rate_lo != 0.0) or np.any(self.rate_hi != 0.0))

    @property
    def has_geometry(self) -> bool:
        return bool(np.any(self.position > 0.0) or np.any(self.angle > 0.0))

    def lower(self) -> np.ndarray:
        """Lower corner of the parameter box, flat (per mount: 3 rates, 3 positions, 3 angles)."""
        return np.concatenate([self.rate_lo, -self.position, -self.angle], axis=1).ravel()

    def upper(self) -> np.ndarray:
        """Upper corner of the parameter box (same order as :meth:`lower`)."""
        return np.concatenate([self.rate_hi, self.position, self.angle], axis=1).ravel()

    @staticmethod
    def parameter_names(mount_names) -> list:
        """One name per parameter of the box, e.g. ``"1 k_u"``, ``"1 y"``, ``"1 angle v"``."""
        names = []
        for m in mount_names:
            names += [f"{m} k_{a}" for a in "uvw"] + [f"{m} {a}" for a in "xyz"] + \
                     [f"{m} angle {a}" for a in "uvw"]
        return names


def _per_axis(reader, value, key, minimum=None, maximum=None) -> np.ndarray:
    """A scalar (same on every axis) or a [a, b, c] list."""
    if isinstance(value, list):
        out = reader.vector(value, key, minimum=minimum)
    else:
        out = np.full(3, reader.number(value, key, minimum=minimum))
    if maximum is not None and np.any(out > maximum):
        raise reader.error(key, value, f"expected values ≤ {maximum:g}")
    return out


def read_tolerances(problem, vehicle=None) -> Tolerances | None:
    """The validated ``[tolerances]`` section of a problem (None when the file has none).

    Parameters
    ----------
    problem : Problem
        A loaded problem file (:func:`mountopt.load_problem`).
    vehicle : Vehicle, optional
        The vehicle the tolerances apply to (default ``problem.vehicle``); its mount names are
        the keys of ``[tolerances.mounts.NAME]``.

    Raises
    ------
    ProblemFileError
        One line naming file, key, value and what is allowed.
    """
    section = problem.sections.get(SECTION)
    if section is None:
        return None
    reader = problem.reader()
    vehicle = vehicle or problem.vehicle
    names = [m.name for m in vehicle.mounts]
    reader.table(section, SECTION, _GLOBAL_KEYS)
    rate = _per_axis(reader, section.get("rate_percent", 0.0), f"{SECTION}.rate_percent",
                     minimum=0.0, maximum=99.0) / 100.0
    pos = _per_axis(reader, section.get("position_mm", 0.0), f"{SECTION}.position_mm",
                    minimum=0.0) * MM
    ang = _per_axis(reader, section.get("angle_deg", 0.0), f"{SECTION}.angle_deg",
                    minimum=0.0, maximum=30.0) * DEG
    n = len(names)
    lo, hi = np.tile(-rate, (n, 1)), np.tile(rate, (n, 1))
    position, angle = np.tile(pos, (n, 1)), np.tile(ang, (n, 1))
    mounts = section.get("mounts", {})
    reader.table(mounts, f"{SECTION}.mounts", names)
    for name, entry in mounts.items():
        i, key = names.index(name), f"{SECTION}.mounts.{name}"
        reader.table(entry, key, _MOUNT_KEYS)
        if "rate_percent" in entry and "rate_range_percent" in entry:
            raise reader.error(f"{key}.rate_range_percent", entry["rate_range_percent"],
                               "give rate_percent or rate_range_percent, not both")
        if "rate_percent" in entry:
            r = _per_axis(reader, entry["rate_percent"], f"{key}.rate_percent", minimum=0.0,
                          maximum=99.0) / 100.0
            lo[i], hi[i] = -r, r
        if "rate_range_percent" in entry:
            k = f"{key}.rate_range_percent"
            ranges = reader.array(entry["rate_range_percent"], k, (3, 2))
            if np.any(ranges[:, 0] > 0.0) or np.any(ranges[:, 1] < 0.0) or \
                    np.any(ranges[:, 0] <= -100.0):
                raise reader.error(k, entry["rate_range_percent"],
                                   "expected [[lo, hi]] × 3 with -100 < lo ≤ 0 ≤ hi (percent)")
            lo[i], hi[i] = ranges[:, 0] / 100.0, ranges[:, 1] / 100.0
        if "position_mm" in entry:
            position[i] = _per_axis(reader, entry["position_mm"], f"{key}.position_mm",
                                    minimum=0.0) * MM
        if "angle_deg" in entry:
            angle[i] = _per_axis(reader, entry["angle_deg"], f"{key}.angle_deg", minimum=0.0,
                                 maximum=30.0) * DEG
    distribution = reader.choice(section.get("distribution", "uniform"),
                                 f"{SECTION}.distribution", DISTRIBUTIONS)
    sigma = reader.number(section.get("sigma_fraction", 1.0 / 3.0), f"{SECTION}.sigma_fraction",
                          exclusive_minimum=0.0, maximum=10.0)
    samples = reader.integer(section.get("samples", 1000), f"{SECTION}.samples", minimum=1,
                             maximum=10_000_000)
    seed = reader.integer(section.get("seed", 1), f"{SECTION}.seed", minimum=0)
    return Tolerances(lo, hi, position, angle, distribution, sigma, samples, seed)
