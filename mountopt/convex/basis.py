"""The stiffness matrices as affine functions of the stiffness design variables (geometry fixed).

With every position and orientation fixed, each block of eq. (10) is linear in the local mount
stiffnesses (eqs. 2 and 10):

    K(e) = Σ_i Σ_a k_ia · T_i(e)ᵀ (π_ia π_iaᵀ) T_i(e),     π_ia = row a of Π_i,

and likewise K(ec), K(c). The design space ties every local stiffness to the design vector by
``k_ia = factor × x_j + offset`` (ratios, shared stiffnesses) or fixes it at its baseline, so each
block is ``K_0 + Σ_j x_j K_j`` over the stiffness variables x_j. The unit matrices
``T_iᵀ π_ia π_iaᵀ T_i`` come from the shared assembly (:mod:`mountopt.model.assembly`) called with a
unit local stiffness: no kinematics is repeated here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..design.robust import Perturbation, perturbed
from ..design.space import DesignSpace
from ..model.assembly import coupled_matrix, mass_matrix, mount_blocks, mount_global_matrix, suspension_block
from ..model.fields import field_value

__all__ = ["AffineMatrix", "StiffnessBasis", "stiffness_basis", "stiffness_variables"]


@dataclass(frozen=True)
class AffineMatrix:
    """``A(x_s) = constant + Σ_j x_s[j] · coefficients[j]``.

    Attributes
    ----------
    constant : (n, n) array [N/m, N/rad, N·m/rad]
    coefficients : (n_s, n, n) array [-]
        Derivative with respect to each stiffness variable (per N/m of the variable).
    """

    constant: np.ndarray
    coefficients: np.ndarray

    def __call__(self, x_s) -> np.ndarray:
        """Evaluate at the stiffness variables ``x_s`` [N/m]."""
        return self.constant + np.tensordot(np.asarray(x_s, dtype=float), self.coefficients, 1)

    def map(self, function) -> "AffineMatrix":
        """Apply a linear map (e.g. a congruence) to the constant and every coefficient."""
        return AffineMatrix(function(self.constant),
                            np.array([function(c) for c in self.coefficients]))


@dataclass(frozen=True)
class StiffnessBasis:
    """The blocks of eq. (10) at a fixed geometry, affine in the stiffness variables.

    Attributes
    ----------
    variables : tuple of int
        Indices, in the design vector, of the stiffness variables (in this order in ``x_s``).
    local_constant : (3 n_mounts,) array [N/m]
        Constant part of every local stiffness ``(k_u, k_v, k_w)`` of every mount, in mount order.
    local_factors : (3 n_mounts, n_s) array [-]
        ``∂k_ia / ∂x_s[j]`` (the tie factors).
    K_e, K_ec, K_c : AffineMatrix
        The blocks; ``K_ec`` and ``K_c`` are None without a chassis. ``K_c`` includes the
        (constant) suspensions.
    M_e, M_c : (6, 6) arrays [kg, kg·m²]
        Mass matrices (eq. 13); ``M_c`` is None without a chassis.
    torque_axis : (3,) array
        Crankshaft direction in R.
    """

    variables: tuple
    local_constant: np.ndarray
    local_factors: np.ndarray
    K_e: AffineMatrix
    K_ec: AffineMatrix | None
    K_c: AffineMatrix | None
    M_e: np.ndarray
    M_c: np.ndarray | None
    torque_axis: np.ndarray

    @property
    def size(self) -> int:
        """Number of stiffness variables."""
        return len(self.variables)

    def system(self, name: str) -> tuple[AffineMatrix, np.ndarray]:
        """``(K, M)`` of ``"grounded"``, ``"blocked_chassis"`` or ``"coupled"``."""
        if name == "grounded":
            return self.K_e, self.M_e
        if self.K_c is None:
            raise ValueError(f"system {name!r} needs a chassis; this vehicle has none.")
        if name == "blocked_chassis":
            return self.K_c, self.M_c
        if name == "coupled":
            K = AffineMatrix(
                coupled_matrix(self.K_e.constant, self.K_ec.constant, self.K_c.constant),
                np.array([coupled_matrix(e, ec, c) for e, ec, c in zip(
                    self.K_e.coefficients, self.K_ec.coefficients, self.K_c.coefficients)]),
            )
            zero = np.zeros((6, 6))
            return K, np.block([[self.M_e, zero], [zero, self.M_c]])
        raise ValueError(f"Bad value of system: {name!r}. Valid options are 'grounded', "
                         "'blocked_chassis', 'coupled'.")

    def local_stiffness(self, x_s) -> np.ndarray:
        """Every local stiffness (3 per mount, mount order) at ``x_s`` [N/m]."""
        return self.local_constant + self.local_factors @ np.asarray(x_s, dtype=float)

    def design_vector(self, x, x_s) -> np.ndarray:
        """The full design vector ``x`` with its stiffness components replaced by ``x_s``."""
        out = np.array(x, dtype=float, copy=True)
        out[list(self.variables)] = x_s
        return out


def stiffness_variables(space: DesignSpace) -> tuple:
    """Indices of the design variables that are mount stiffnesses."""
    return tuple(j for j, v in enumerate(space.variables) if v.field.endswith(".stiffness"))


def _unit_blocks(vehicle):
    """Per local stiffness component: the blocks of a unit stiffness (eq. 10)."""
    cg_e = vehicle.powerplant.cg
    cg_c = vehicle.chassis.body.cg if vehicle.chassis is not None else None
    blocks = []
    for m in vehicle.mounts:
        for a in range(3):
            unit = np.zeros(3)
            unit[a] = 1.0
            blocks.append(mount_blocks(cg_e, cg_c, [m.position],
                                       [mount_global_matrix(m.rotation, unit)]))
    return blocks


def stiffness_basis(space: DesignSpace, x, rate_factor=None) -> StiffnessBasis:
    """The affine stiffness model at the geometry of design ``x``.

    Parameters
    ----------
    space : DesignSpace
    x : (n,) array
        Full design vector, SI; its geometry components (positions, Euler angles) fix the
        geometry, its stiffness components are ignored.
    rate_factor : (n_mounts, 3) array [-] or Perturbation, optional
        A robust scenario's box point (:mod:`mountopt.design.robust`): every local stiffness
        is ``(1 + factor) × k(x_s)``, still affine in the variables (each tie row scaled); a
        :class:`~mountopt.design.robust.Perturbation` also moves and turns the mounts, one
        more fixed geometry.

    Returns
    -------
    StiffnessBasis

    Raises
    ------
    ValueError
        When a stiffness component is tied to a geometry variable (not affine in stiffness).
    """
    variables = stiffness_variables(space)
    column = {j: c for c, j in enumerate(variables)}
    vehicle = space.vehicle(x)
    if isinstance(rate_factor, Perturbation):
        vehicle = perturbed(vehicle, Perturbation(np.zeros_like(rate_factor.rate),
                                                  rate_factor.position, rate_factor.angle))
        rate_factor = rate_factor.rate
    n_k = 3 * len(vehicle.mounts)
    constant = np.zeros(n_k)
    factors = np.zeros((n_k, len(variables)))
    for i, m in enumerate(vehicle.mounts):
        field = f"mounts[{m.name}].stiffness"
        base = field_value(space.base, field)
        for a in range(3):
            tie = space.ties.get((field, a))
            if tie is None:
                constant[3 * i + a] = base[a]
                continue
            j, factor, offset = tie
            if j not in column:
                raise ValueError(f"{field}[{a}] is tied to {space.variables[j].name}, which is "
                                 "not a stiffness: the stiffness stage needs stiffness ties only")
            factors[3 * i + a, column[j]] = factor
            constant[3 * i + a] = offset
    if rate_factor is not None:
        scale = 1.0 + np.asarray(rate_factor, dtype=float).ravel()
        constant, factors = constant * scale, factors * scale[:, None]
    units = _unit_blocks(vehicle)

    def affine(which):
        unit = np.array([b[which] for b in units])  # (n_k, 6, 6)
        return AffineMatrix(np.tensordot(constant, unit, 1), np.tensordot(factors.T, unit, 1))

    K_e = affine(0)
    K_ec = K_c = M_c = None
    if vehicle.chassis is not None:
        K_ec, K_c = affine(1), affine(2)
        suspensions = vehicle.chassis.suspensions
        if suspensions:
            extra = suspension_block(vehicle.chassis.body.cg, [s.position for s in suspensions],
                                     [s.stiffness for s in suspensions])
            K_c = AffineMatrix(K_c.constant + extra, K_c.coefficients)
        M_c = mass_matrix(vehicle.chassis.body.mass, vehicle.chassis.body.inertia)
    return StiffnessBasis(
        variables=variables,
        local_constant=constant,
        local_factors=factors,
        K_e=K_e,
        K_ec=K_ec,
        K_c=K_c,
        M_e=mass_matrix(vehicle.powerplant.mass, vehicle.powerplant.inertia),
        M_c=M_c,
        torque_axis=np.array(vehicle.conventions.torque_axis),
    )
