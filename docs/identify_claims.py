"""Check the paper's coupling claims (issue 4, part 3) on the identified paper chassis.

Run from the repository root::

    python docs/identify_claims.py

It prints the figures quoted in ``docs/identify.md``: where ρ(D) peaks, from which frequency
‖D‖ stays below 1 (Frobenius and induced 2-norm, SI units, as the paper's Figure 5), and the
ratio ‖K(c)‖ / ‖ω² M(c)‖ at 25 Hz. It uses :mod:`mountopt.coupling` (issue 3); the paper files
carry no damping, so ρ(D) is infinite exactly at the blocked bodies' natural frequencies and
the grid shows finite peaks next to them.
"""

from __future__ import annotations

import numpy as np

import mountopt
from mountopt.coupling.coupling_matrix import coupling_spectrum, onset_frequency
from mountopt.coupling.model import coupling_model

GRID_HZ = np.linspace(0.5, 60.0, 11901)
"""0.5–60 Hz in 5 mHz steps: fine enough to place the onset of ‖D‖ < 1 to ±0.005 Hz."""

CLAIMS = {"3cyl": 30.0, "4cyl": 22.0, "6cyl": 22.0}
"""The paper's onset of ‖D‖ < 1 [Hz] ("about 22 Hz", "about 30 Hz", section 3.2)."""


def local_peaks(f, v, threshold=1.0):
    """Frequencies [Hz] of the local maxima of ``v`` above ``threshold``."""
    inner = (v[1:-1] > v[:-2]) & (v[1:-1] >= v[2:]) & (v[1:-1] > threshold)
    return f[1:-1][inner]


def main() -> None:
    for vehicle, claim in CLAIMS.items():
        problem = mountopt.load_problem(f"problems/paper-{vehicle}.toml")
        model = coupling_model(problem)
        spectrum = coupling_spectrum(model, 2.0 * np.pi * GRID_HZ)
        rho = spectrum.spectral_radius
        peaks = local_peaks(GRID_HZ, rho)
        onset_f = onset_frequency(GRID_HZ, spectrum.norm_frobenius)
        onset_2 = onset_frequency(GRID_HZ, spectrum.norm_2)
        print(f"paper-{vehicle}:")
        print(f"  rho(D) > 1 peaks at [Hz]: {np.round(peaks, 2).tolist()}")
        print(f"  highest rho(D) on the grid at {GRID_HZ[np.argmax(rho)]:.2f} Hz; all peaks in "
              f"3-16 Hz: {bool(peaks.size and peaks.min() >= 3.0 and peaks.max() <= 16.0)}")
        print(f"  ||D||_F < 1 from {onset_f:.2f} Hz, ||D||_2 < 1 from {onset_2:.2f} Hz "
              f"(paper: about {claim:g} Hz)")
        omega = 2.0 * np.pi * 25.0
        K_c, M_c = model.matrices.K_c, model.matrices.M_c
        for kind, order in (("Frobenius", "fro"), ("2-norm", 2)):
            ratio = np.linalg.norm(K_c, order) / np.linalg.norm(omega**2 * M_c, order)
            print(f"  ||K(c)|| / ||w^2 M(c)|| at 25 Hz ({kind}): {ratio:.4f}")


if __name__ == "__main__":
    main()
