"""Check the paper's coupling claims (issue 4, part 3) on the identified paper chassis.

Run from the repository root::

    python docs/identify_claims.py

It prints the figures quoted in ``docs/identify.md``, computed by
:mod:`mountopt.reproduce.claims` (the same code as ``results/paper/REPRODUCTION.md``): where ρ(D)
peaks, from which frequency ‖D‖ stays below 1 (Frobenius and induced 2-norm, SI units, as the
paper's Figure 5), and the ratio ‖K(c)‖ / ‖ω² M(c)‖ at 25 Hz. The paper files carry no damping,
so ρ(D) is infinite exactly at the blocked bodies' natural frequencies and the grid shows finite
peaks next to them.
"""

from __future__ import annotations

import numpy as np

import mountopt
from mountopt.reproduce.claims import coupling_claims
from mountopt.reproduce.paper_data import VEHICLES


def main() -> None:
    for vehicle in VEHICLES:
        c = coupling_claims(vehicle, mountopt.load_problem(f"problems/paper-{vehicle}.toml"))
        print(f"paper-{vehicle}:")
        print(f"  rho(D) > 1 peaks at [Hz]: {np.round(c.peaks_hz, 2).tolist()}")
        print(f"  highest rho(D) on the grid at {c.frequencies_hz[np.argmax(c.spectral_radius)]:.2f}"
              f" Hz; all peaks in 3-16 Hz: {c.peaks_inside_band}")
        print(f"  ||D||_F < 1 from {c.onset_frobenius_hz:.2f} Hz, ||D||_2 < 1 from "
              f"{c.onset_2_hz:.2f} Hz (paper: about {c.paper_onset_hz:g} Hz)")
        for kind, label in (("frobenius", "Frobenius"), ("2", "2-norm")):
            print(f"  ||K(c)|| / ||w^2 M(c)|| at 25 Hz ({label}): "
                  f"{c.stiffness_ratio_25hz[kind]:.4f}")


if __name__ == "__main__":
    main()
