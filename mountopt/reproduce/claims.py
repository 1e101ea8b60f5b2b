"""The paper's quantitative claims on coupling (sections 3.2 and 4.2), checked.

* Figure 4: ρ(D) peaks (its values above 1) lie inside 3–16 Hz;
* Figure 5: ‖D‖ < 1 from about 22 Hz (4- and 6-cylinder) and 30 Hz (3-cylinder);
* eq. (32): ‖K(c)‖ / ‖ω² M(c)‖ ≤ 0.05 at 25 Hz for the 4-cylinder.

The paper files carry no damping (the paper gives none), so ρ(D) is infinite exactly at the
blocked bodies' natural frequencies; on the grid the peaks are finite, next to them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..coupling.coupling_matrix import coupling_spectrum, onset_frequency
from ..coupling.model import coupling_model
from ..units import rad_s_from_hz
from .paper_data import CLAIMS

__all__ = ["CLAIM_GRID_HZ", "CouplingClaims", "coupling_claims", "local_peaks"]

CLAIM_GRID_HZ = np.linspace(0.5, 60.0, 11901)
"""0.5–60 Hz in 5 mHz steps: places the onset of ‖D‖ < 1 to ±0.005 Hz."""


def local_peaks(frequencies_hz, values, threshold: float = 1.0) -> np.ndarray:
    """Frequencies [Hz] of the local maxima of ``values`` above ``threshold``."""
    f, v = np.asarray(frequencies_hz), np.asarray(values)
    inner = (v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:]) & (v[1:-1] > threshold)
    return f[1:-1][inner]


@dataclass(frozen=True)
class CouplingClaims:
    """The claims of sections 3.2 and 4.2 for one vehicle.

    Attributes
    ----------
    vehicle : str
    frequencies_hz : array [Hz]
        The grid (:data:`CLAIM_GRID_HZ`).
    spectral_radius, norm_frobenius, norm_2 : arrays [-]
        ρ(D), ‖D‖_F and ‖D‖₂ on the grid.
    peaks_hz : array [Hz]
        Local maxima of ρ(D) above 1.
    onset_frobenius_hz, onset_2_hz : float or None [Hz]
        Frequency above which ‖D‖ < 1 to the end of the grid.
    paper_onset_hz : float [Hz]
    stiffness_ratio_25hz : dict
        ``{"frobenius": …, "2": …}``: ‖K(c)‖ / ‖ω² M(c)‖ at 25 Hz.
    """

    vehicle: str
    frequencies_hz: np.ndarray
    spectral_radius: np.ndarray
    norm_frobenius: np.ndarray
    norm_2: np.ndarray
    peaks_hz: np.ndarray
    onset_frobenius_hz: float | None
    onset_2_hz: float | None
    paper_onset_hz: float
    stiffness_ratio_25hz: dict

    @property
    def peaks_inside_band(self) -> bool:
        """True when every ρ(D) peak above 1 lies in the paper's 3–16 Hz."""
        lo, hi = CLAIMS["spectral_radius_peak_band_hz"]
        return bool(self.peaks_hz.size and self.peaks_hz.min() >= lo and self.peaks_hz.max() <= hi)

    @property
    def onset_deviation_percent(self) -> float:
        """``100 (onset_F / paper − 1)`` [%] (Frobenius, the norm of the paper's Figure 5)."""
        return 100.0 * (self.onset_frobenius_hz / self.paper_onset_hz - 1.0)


def coupling_claims(vehicle: str, problem, frequencies_hz=CLAIM_GRID_HZ) -> CouplingClaims:
    """Evaluate the claims for one paper vehicle (it needs its chassis)."""
    model = coupling_model(problem)
    spectrum = coupling_spectrum(model, rad_s_from_hz(np.asarray(frequencies_hz)))
    omega = rad_s_from_hz(25.0)
    K_c, M_c = model.matrices.K_c, model.matrices.M_c
    ratios = {
        "frobenius": float(np.linalg.norm(K_c, "fro") / np.linalg.norm(omega**2 * M_c, "fro")),
        "2": float(np.linalg.norm(K_c, 2) / np.linalg.norm(omega**2 * M_c, 2)),
    }
    return CouplingClaims(
        vehicle=vehicle,
        frequencies_hz=np.asarray(frequencies_hz),
        spectral_radius=spectrum.spectral_radius,
        norm_frobenius=spectrum.norm_frobenius,
        norm_2=spectrum.norm_2,
        peaks_hz=local_peaks(frequencies_hz, spectrum.spectral_radius),
        onset_frobenius_hz=onset_frequency(frequencies_hz, spectrum.norm_frobenius),
        onset_2_hz=onset_frequency(frequencies_hz, spectrum.norm_2),
        paper_onset_hz=CLAIMS["norm_below_one_from_hz"][vehicle],
        stiffness_ratio_25hz=ratios,
    )
