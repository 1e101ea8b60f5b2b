"""Worst cases of mode-shape quantities over the tolerance box (docs/robust.md).

* :func:`tra_worst_case`: the largest TRA decoupling residual (eq. 27) and TRA–eTRA
  misalignment over the box (rates, positions, angles);
* :func:`label_worst_case`: the lowest KED purity of each *labelled* grounded mode, the mode
  followed through the box by its modal assurance criterion against the nominal mode, with the
  samples at which the label is lost.

Both sample the box in one batch, then refine the worst samples by L-BFGS-B with exact
gradients (:mod:`.derivatives`). The results are *attained* (values at points of the box): the
true worst case is at or beyond them; no bound is claimed. The sampled worst is reported beside
the refined one as a check. Grounded system only.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..analysis.decoupling import misalignment_deg
from ..analysis.modal import mode_labels, system_mode_labels
from ..analysis.tra import tra_direction, tra_residual
from .batch import batched_modes, grounded_stiffness, nominal, sampled_modes, whitening
from .certificate import box_samples, unpack
from .derivatives import modal_derivatives, stiffness_derivatives, tra_derivatives
from .search import refine

__all__ = ["MAC_LOST", "TRAWorstCase", "tra_worst_case", "LabelWorstCase", "label_worst_case",
           "track_modes"]

MAC_LOST = 0.5
"""A labelled mode is *lost* at a box point where no mode there has a modal assurance criterion
above this against the nominal mode (for mass-normalised modes the MACs of one nominal mode sum
to 1 over the modes of the point, so above 0.5 the match is unique), or where the matched mode's
dominant dof is no longer the label's."""


@dataclass(frozen=True)
class TRAWorstCase:
    """Largest TRA residual and misalignment over the box, attained.

    Attributes
    ----------
    nominal_residual, sampled_residual, attained_residual : float [-]
        Eq. (27)'s ρ at the nominal point, the worst of the samples and after refinement.
    residual_point : (P,) array
        The box point of the attained residual (:meth:`Tolerances.lower` order, SI).
    nominal_misalignment_deg, sampled_misalignment_deg, attained_misalignment_deg : float [deg]
    misalignment_point : (P,) array
    samples : int
    """

    nominal_residual: float
    sampled_residual: float
    attained_residual: float
    residual_point: np.ndarray
    nominal_misalignment_deg: float
    sampled_misalignment_deg: float
    attained_misalignment_deg: float
    misalignment_point: np.ndarray
    samples: int

    def rows(self) -> list:
        """``(quantity, unit, nominal, sampled, attained)`` per metric."""
        return [("TRA residual", "-", self.nominal_residual, self.sampled_residual,
                 self.attained_residual),
                ("TRA-eTRA misalignment", "deg", self.nominal_misalignment_deg,
                 self.sampled_misalignment_deg, self.attained_misalignment_deg)]

    def to_dict(self, parameter_names) -> dict:
        return {"residual": {"nominal": self.nominal_residual, "sampled": self.sampled_residual,
                             "attained": self.attained_residual,
                             "point": dict(zip(parameter_names, self.residual_point.tolist()))},
                "misalignment_deg": {"nominal": self.nominal_misalignment_deg,
                                     "sampled": self.sampled_misalignment_deg,
                                     "attained": self.attained_misalignment_deg,
                                     "point": dict(zip(parameter_names,
                                                       self.misalignment_point.tolist()))},
                "samples": self.samples, "method": "sampling + L-BFGS-B, exact gradients",
                "point_units": "rate factor [-], position [m], angle [rad]"}


def _tra_data(vehicle, nom):
    q = tra_direction(nom.M, vehicle.conventions.torque_axis)
    return q, q[3:], np.asarray(vehicle.conventions.torque_axis, dtype=float)


def tra_worst_case(vehicle, tolerances, samples: int = 4000, starts: int = 3,
                   seed: int = 1) -> TRAWorstCase:
    """Largest TRA residual ρ (eq. 27) and TRA–eTRA misalignment over the box, attained.

    The samples (:func:`~mountopt.robust.certificate.box_samples`) are evaluated by the
    analysis' own :func:`~mountopt.analysis.tra.tra_residual` and
    :func:`~mountopt.analysis.decoupling.misalignment_deg`; L-BFGS-B then maximises ρ² and
    minimises ``cos θ`` (both smooth where ρ and θ are not) from the ``starts`` worst samples,
    with the exact gradients of :func:`~mountopt.robust.derivatives.tra_derivatives`.
    """
    nom = nominal(vehicle)
    n = len(vehicle.mounts)
    q, axis, torque = _tra_data(vehicle, nom)
    M_inv = np.linalg.inv(nom.M)
    u = box_samples(tolerances, samples, seed)
    rates, pos, ang = unpack(u, n)
    Ks = grounded_stiffness(nom, rates, pos, ang)
    rho = np.array([float(tra_residual(K, nom.M, q)) for K in Ks])
    mis = np.array([misalignment_deg(K, axis, torque) for K in Ks])

    def evaluate(p):
        K, dK = stiffness_derivatives(nom, p)
        t = tra_derivatives(K, dK, nom.M, q, M_inv, axis, torque)
        return (np.array([t.residual_sq, t.cos_misalignment]),
                np.stack([t.d_residual_sq, t.d_cos_misalignment]))

    lo, hi = tolerances.lower(), tolerances.upper()
    values = np.stack([rho**2, np.cos(np.radians(mis))], axis=1)
    _, where_rho = refine(evaluate, u, values[:, :1], lo, hi, starts, sign=-1.0)
    _, where_mis = refine(lambda p: tuple(a[1:] for a in evaluate(p)), u, values[:, 1:], lo, hi,
                          starts, sign=1.0)

    def at(p):  # the analysis' own values at a box point
        r, d, a = unpack(p[None, :], n)
        K = grounded_stiffness(nom, r, d, a)[0]
        return float(tra_residual(K, nom.M, q)), misalignment_deg(K, axis, torque)

    rho0, mis0 = at(np.zeros_like(lo))
    return TRAWorstCase(rho0, float(rho.max()), max(at(where_rho[0])[0], float(rho.max())),
                        where_rho[0], mis0, float(mis.max()),
                        max(at(where_mis[0])[1], float(mis.max())), where_mis[0], samples)


def track_modes(reference: np.ndarray, M: np.ndarray, shapes: np.ndarray) -> tuple:
    """Match each reference mode to the mode of every sample with the largest MAC.

    Parameters
    ----------
    reference : (6, 6) array
        Mass-normalised nominal shapes (columns).
    M : (6, 6) array
    shapes : (S, 6, 6) array
        Mass-normalised shapes of the samples.

    Returns
    -------
    index : (S, 6) int array
        ``index[s, r]``: the sample's mode matched to reference mode r.
    mac : (S, 6) array [-]
        Its MAC ``(φ_rᵀ M φ_s)²`` (1 for the same shape; the MACs of one r sum to 1).
    """
    mac = np.einsum("ir,ij,sjk->srk", reference, M, shapes) ** 2
    index = mac.argmax(axis=-1)
    return index, np.take_along_axis(mac, index[..., None], -1)[..., 0]


@dataclass(frozen=True)
class LabelWorstCase:
    """The lowest KED purity of one labelled grounded mode over the box, attained.

    Attributes
    ----------
    label : str
        The nominal mode's label (its dominant dof).
    mode : int
        Its nominal sorted index (0-based).
    nominal_percent, sampled_percent, attained_percent : float [%]
        The label dof's share of the tracked mode's kinetic energy: nominal, the lowest of the
        samples, after refinement.
    point : (P,) array
        The box point of the attained value (:meth:`Tolerances.lower` order, SI).
    min_mac : float [-]
        The lowest MAC of the tracked mode against the nominal one over the samples.
    lost_fraction : float [-]
        Share of the samples at which the label is lost (:data:`MAC_LOST`).
    lost_to : tuple of str
        The labels the tracked mode carries where it is lost (most frequent first).
    indices : tuple of int
        The sorted indices (0-based) the tracked mode takes over the samples.
    lost_along : float [-] or None
        Where the label is lost: the first ``t`` of ``0, 0.01, …, 1`` at which it is lost on the
        straight line ``t · point`` from the nominal point to the attained worst point (None if
        it is kept all along).
    """

    label: str
    mode: int
    nominal_percent: float
    sampled_percent: float
    attained_percent: float
    point: np.ndarray
    min_mac: float
    lost_fraction: float
    lost_to: tuple
    indices: tuple
    lost_along: float | None = None

    @property
    def lost(self) -> bool:
        """Lost at a sample or on the line to the worst point."""
        return self.lost_fraction > 0.0 or self.lost_along is not None

    def to_dict(self, parameter_names) -> dict:
        return {"label": self.label, "nominal_mode": self.mode + 1,
                "nominal_percent": self.nominal_percent, "sampled_percent": self.sampled_percent,
                "attained_percent": self.attained_percent, "min_mac": self.min_mac,
                "lost_fraction": self.lost_fraction, "lost_to": list(self.lost_to),
                "sorted_modes_taken": [i + 1 for i in self.indices],
                "point": dict(zip(parameter_names, self.point.tolist())),
                "lost_along_line_to_worst": self.lost_along}


def label_worst_case(vehicle, tolerances, samples: int = 4000, starts: int = 2,
                     seed: int = 1) -> list:
    """Lowest KED purity of every labelled grounded mode over the box, following each mode.

    Each nominal mode is followed through the samples by its MAC (:func:`track_modes`); its
    purity at a point is the share of its label's dof in the matched mode. The worst samples
    are refined by L-BFGS-B on that share, with the exact gradient of
    :func:`~mountopt.robust.derivatives.modal_derivatives` (the match re-made at every step).

    Returns
    -------
    list of LabelWorstCase
        One per nominal mode, in the nominal order.
    """
    nom = nominal(vehicle)
    W = whitening(nom.M)
    n = len(vehicle.mounts)
    names = system_mode_labels(vehicle.conventions, "grounded")
    base = batched_modes(grounded_stiffness(nom, np.zeros((1, n, 3))), nom.M, W)
    phi0, dof = base.shapes[0], base.energy[0].argmax(axis=0)
    labels = mode_labels(100.0 * base.energy[0], names)
    modes = np.arange(dof.size)
    u = box_samples(tolerances, samples, seed)
    rates, pos, ang = unpack(u, n)
    sampled = sampled_modes(nom, rates, pos, ang, W)

    def follow(modes_at):
        """Matched mode, its label dof's share and whether the label is lost, per point."""
        index, mac = track_modes(phi0, nom.M, modes_at.shapes)
        tracked = np.take_along_axis(modes_at.energy, index[:, None, :], -1)  # (S, dof, r)
        return index, mac, tracked, (mac < MAC_LOST) | (tracked.argmax(axis=1) != dof)

    index, mac, tracked, lost = follow(sampled)
    share = tracked[:, dof, modes]

    def evaluate(p):
        md = modal_derivatives(*stiffness_derivatives(nom, p), nom.M, W)
        k, _ = track_modes(phi0, nom.M, md.shapes[None])
        return md.energy[dof, k[0]], md.d_energy[:, dof, k[0]].T

    best, where = refine(evaluate, u, share, tolerances.lower(), tolerances.upper(), starts,
                         sign=1.0)
    t = np.linspace(0.0, 1.0, 101)
    out = []
    for r in modes:
        became = [names[d] for d in tracked[lost[:, r], :, r].argmax(axis=1)]
        lost_to = tuple(sorted(set(became), key=lambda x: -became.count(x)))
        line = t[:, None] * where[r]
        rl, pl, al = unpack(line, n)
        on_line = follow(batched_modes(grounded_stiffness(nom, rl, pl, al), nom.M, W))[3][:, r]
        along = float(t[on_line.argmax()]) if on_line.any() else None
        out.append(LabelWorstCase(labels[r], int(r), 100.0 * float(base.energy[0][dof[r], r]),
                                  100.0 * float(share[:, r].min()), 100.0 * float(best[r]),
                                  where[r], float(mac[:, r].min()), float(lost[:, r].mean()),
                                  lost_to, tuple(sorted(set(index[:, r].tolist()))),
                                  along))
    return out
