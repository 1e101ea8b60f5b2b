"""The ``chassis_coupling`` constraint: ``|f_r| ≤ limit_r`` with ``f = K(ce) q_TRA`` (eq. 36).

Hand-checkable layout: the three mounts of paper section 4.3 (``nlp_cases.TRA_SITES``: RHM and
LHM at x(e) = 0, the torque rod LTR with k_yy = k_zz = 0), elastic axes along R, the powerplant's
principal axes along R and the torque about Y, so ``q_TRA = e₅`` (θ_y). A unit θ_y moves each
mount by ``(z(e), 0, −x(e))``; only k_xx pushes back (x(e) = 0 or k_zz = 0), so the chassis gets
``F_x = k_xx z(e)`` at each mount and (eqs. 33, 36)::

    f_x = Σ k_xx z(e),   f_θy = Σ k_xx z(e) z(c),   f_θz = Σ −k_xx z(e) y(c),
    f_y = f_z = f_θx = 0,

with ``(y, z)(c) = (y, z)(e) − (y, z) of G(c)``. Only the k_xx are design variables, so f is
linear in them, and with the ``baseline_distance`` objective ``Σ ((k − k₀)/w)²`` an active
``a·k = b`` has the closed-form optimum ``k* = k₀ − W² a (a·k₀ − b) / (aᵀ W² a)`` with the
objective ``(a·k₀ − b)² / (aᵀ W² a)`` (W = diag of the bound widths w).

On the paper's 4-cylinder geometry (rotated mounts, products of inertia), the SDP and IPOPT
must agree to 1e-6 with the constraint active (issue 6).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from mountopt import parse_problem
from mountopt.design import ChassisCouplingLimit, design_problem
from mountopt.errors import ProblemFileError
from mountopt.verify import verify
from nlp_cases import TRA_INERTIA, TRA_SITES

INF = math.inf
CG_C = (1.2, 0.10, 0.30)  # chassis G [m]; the powerplant's G is the origin
K0 = (100.0, 600.0, 300.0)  # baseline k_xx of RHM, LHM, LTR [N/mm]
BOUNDS = ((10.0, 1000.0), (50.0, 800.0), (10.0, 600.0))  # k_xx bounds [N/mm]
Y = np.array([s[1] for s in TRA_SITES.values()])
Z = np.array([s[2] for s in TRA_SITES.values()])
WIDTH = np.array([u - lo for lo, u in BOUNDS]) * 1e3  # [N/m]
TOL = 1e-6  # the verifier's default feasibility tolerance (docs/optimize.md)


def _data(constraints, objectives=({"kind": "baseline_distance"},), cg_c=CG_C, chassis=True,
          k0=K0, free_geometry=False):
    fixed = {"RHM": [50.0, 150.0], "LHM": [50.0, 150.0], "LTR": [0.0, 0.0]}  # k_yy, k_zz N/mm
    mounts, variables = [], []
    for (name, site), k, (lo, up) in zip(TRA_SITES.items(), k0, BOUNDS):
        mounts.append({"name": name, "position_mm": [1e3 * c for c in site],
                       "euler_deg": [0.0, 0.0, 0.0], "stiffness_N_per_mm": [k, *fixed[name]]})
        variable = {"mount": name,
                    "stiffness_N_per_mm": {"lower": [lo, *fixed[name]], "upper": [up, *fixed[name]]}}
        if free_geometry:
            variable["position_mm"] = {"delta": [30.0, 30.0, 30.0]}
            variable["euler_deg"] = {"delta": [10.0, 10.0, 10.0]}
            variable["stiffness_N_per_mm"] = {"lower": [lo, 10.0, 10.0], "upper": [up, 300.0, 300.0]}
        variables.append(variable)
    data = {
        "meta": {"name": "chassis-coupling"},
        "powerplant": {"mass_kg": 150.0, "cg_mm": [0.0, 0.0, 0.0],
                       "inertia_kg_m2": dict(zip(("xx", "yy", "zz"), TRA_INERTIA))},
        "mounts": mounts,
        # tolerance 1e-10: the IPOPT/SDP comparison asks 1e-6 of a convex optimum.
        "optimize": {"starts": 1, "tolerance": 1e-10, "variables": variables,
                     "constraints": list(constraints), "objectives": list(objectives)},
    }
    if chassis:
        data["chassis"] = {
            "mass_kg": 1000.0, "cg_mm": [1e3 * c for c in cg_c],
            "inertia_kg_m2": {"xx": 400.0, "yy": 1600.0, "zz": 1800.0},
            "suspensions": [{"name": f"s{i}", "position_mm": [x, y, 0.0],
                             "stiffness_N_per_mm": [15.0, 18.0, 25.0]}
                            for i, (x, y) in enumerate(((0, 750), (0, -750), (2600, 750),
                                                        (2600, -750)))]}
    return data


def _problem(constraints, **kwargs):
    return design_problem(parse_problem(_data(constraints, **kwargs), "<chassis-coupling>"))


def _coupling(max_n=(INF, INF, INF), max_nm=(INF, INF, INF)):
    return {"kind": "chassis_coupling", "max_N_per_rad": list(max_n),
            "max_N_m_per_rad": list(max_nm)}


def _sums(k, cg_c=CG_C):
    """(f_x, f_θy, f_θz) of eq. (36) for k_xx = k [N/m]."""
    y_c, z_c = Y - cg_c[1], Z - cg_c[2]
    return float(k @ Z), float(k @ (Z * z_c)), float(-k @ (Z * y_c))


def _coupling_checks(verification):
    return {c.name.split()[2]: c for c in verification.checks if c.kind == "chassis_coupling"}


# --- the verifier -----------------------------------------------------------------------------

def test_verifier_rows_are_the_sums_of_eq_36():
    problem = _problem([_coupling((7e4, 0.0, 0.0), (0.0, 1e4, 1e3))])
    (limit,) = problem.constraints
    assert limit == ChassisCouplingLimit((7e4, 0.0, 0.0, 0.0, 1e4, 1e3))
    checks = _coupling_checks(verify(problem, problem.space.baseline))
    k = np.array(K0) * 1e3
    f_x, f_ry, f_rz = _sums(k)
    # By hand: f_x = 1e5 (0.15 + 6·0.20 − 3·0.25) = 60000 N/rad;
    # f_θy = 1e5 (0.15·(−0.15) + 6·0.20·(−0.10) + 3·(−0.25)(−0.55)) = 27000 N·m/rad;
    # f_θz = −1e5 (0.15·(−0.50) + 6·0.20·0.35 + 3·(−0.25)(−0.05)) = −38250 N·m/rad.
    assert (f_x, f_ry, f_rz) == pytest.approx((60000.0, 27000.0, -38250.0), rel=1e-12)
    expected = {"x": f_x, "y": 0.0, "z": 0.0, "rx": 0.0, "ry": f_ry, "rz": f_rz}
    assert set(checks) == set(expected)
    for dof, value in expected.items():
        c = checks[dof]
        # Same sums in another order (assembly of K(ec)): round-off only.
        assert c.value == pytest.approx(value, rel=1e-12, abs=1e-9), dof
        assert c.unit == ("N/rad" if dof in ("x", "y", "z") else "N·m/rad")
        assert c.lower == -c.upper
    assert checks["x"].satisfied and checks["x"].margin == pytest.approx(7e4 - f_x)
    assert not checks["ry"].satisfied and checks["ry"].margin == pytest.approx(1e4 - f_ry)
    assert not checks["rz"].satisfied and checks["rz"].margin == pytest.approx(1e3 + f_rz)
    for dof in ("y", "z", "rx"):  # 0 exactly by the layout: an equality that holds
        assert checks[dof].value == 0.0 and checks[dof].satisfied


def test_an_equality_is_checked_relative_to_the_magnitude_of_its_terms():
    # f_θz = a·k with a = −z(e) y(c); at k_LHM = −(a_R k_RHM + a_T k_LTR) / a_L, f_θz = 0. The
    # check's scale is Σ |a_i| k_i, and |f_θz| ≤ 1e-6 of it passes, 1e-5 of it fails, in N·m/rad.
    a = -Z * (Y - CG_C[1])
    k = np.array(K0) * 1e3
    k[1] = -(a[0] * k[0] + a[2] * k[2]) / a[1]
    problem = _problem([_coupling(max_nm=(INF, INF, 0.0))])
    for offset, ok in ((0.0, True), (0.5 * TOL, True), (-0.5 * TOL, True), (10 * TOL, False)):
        trial = k.copy()
        trial[0] += offset * float(np.abs(a) @ k) / a[0]
        magnitude = float(np.abs(a) @ trial)
        (c,) = _coupling_checks(verify(problem, trial)).values()
        assert c.scale == pytest.approx(magnitude, rel=1e-12)  # round-off only
        # f_θz = offset × (the magnitude before the step); the step moves the magnitude by a
        # relative ≤ 1e-5 (rel 1e-3 covers it), the cancellation's round-off is ~1e-16 (abs).
        assert c.value / magnitude == pytest.approx(offset, rel=1e-3, abs=1e-12)
        assert c.satisfied is ok, offset


def test_pitch_excitation_is_the_tra_stiffness_when_the_bodies_share_their_height():
    # With z(c) = z(e), f_θy = Σ k z² = K(e)₅₅ = I_yy ω_TRA² (eqs. 27, 36): a stiffer TRA mode
    # is a stronger chassis pitch excitation.
    problem = _problem([_coupling(max_nm=(INF, 1e9, INF))], cg_c=(1.2, 0.1, 0.0))
    check = verify(problem, problem.space.baseline)
    (c,) = _coupling_checks(check).values()
    omega = 2 * math.pi * check.analysis.tra.rayleigh_frequency_hz
    assert c.value == pytest.approx(TRA_INERTIA[1] * omega**2, rel=1e-12)  # round-off only


@given(data=st.data())
def test_chassis_excitation_is_the_powerplant_restoring_force_moved_to_the_chassis_g(
        data, random_layout):
    # T_i(c) = T_i(e) P with P = [[I, A(G(e) − G(c))], [0, I]] for every mount, so
    # K(ec) = K(e) P and f = Pᵀ K(e) q_TRA; the magnitudes bound |f| term by term.
    from mountopt.analysis.tra import tra_direction
    from mountopt.model.kinematics import transfer_matrix
    from mountopt.model.systems import vehicle_matrices
    from mountopt.verify.quantities import chassis_excitation, chassis_excitation_magnitude

    vehicle = data.draw(random_layout(chassis=True))
    matrices = vehicle_matrices(vehicle)
    P = transfer_matrix(vehicle.powerplant.cg - vehicle.chassis.body.cg)
    P = np.vstack([P, np.hstack([np.zeros((3, 3)), np.eye(3)])])
    q = tra_direction(matrices.M_e, vehicle.conventions.torque_axis)
    f = chassis_excitation(vehicle, matrices)
    magnitude = chassis_excitation_magnitude(vehicle, matrices)
    # Round-off floor: f is summed over products R diag(k) Rᵀ whose entries can cancel to ~0 (a
    # component zero by symmetry comes out as ~1e-14 beside a magnitude of ~1e-14), so the error
    # of every component is some ulps of the problem's largest term, not of its own magnitude:
    # 1e-12 × the largest magnitude (the verifier's EXCITATION_FLOOR idea, verify/quantities.py;
    # the floor mixes N/rad with N·m/rad, i.e. uses 1 m as the lever: mount levers are 0.1–1 m).
    floor = 1e-12 * magnitude.max()
    # The same sums in another order: round-off relative to the magnitudes.
    np.testing.assert_allclose(f, P.T @ matrices.K_e @ q, rtol=0, atol=floor)
    assert np.all(np.abs(f) <= magnitude * (1 + 1e-12) + floor)


# --- IPOPT and the SDP: the closed-form optimum -----------------------------------------------

CASES = {
    # f_θz = Σ −k z y(c) = 0, and f_y = f_z = f_θx = 0 (identically 0 here)
    "equality": (_coupling((INF, 0.0, 0.0), (0.0, INF, 0.0)), -Z * (Y - CG_C[1]), 0.0),
    # f_θy = Σ k z z(c) ≤ 1e4 N·m/rad (27000 at the baseline: active)
    "inequality": (_coupling(max_nm=(INF, 1e4, INF)), Z * (Z - CG_C[2]), 1e4),
}


@pytest.mark.parametrize("case", sorted(CASES))
def test_ipopt_and_the_sdp_reach_the_closed_form_optimum(case):
    pytest.importorskip("casadi")
    pytest.importorskip("cvxpy")
    from mountopt.convex import solve_stiffness
    from mountopt.nlp import solve_layout

    entry, a, b = CASES[case]
    problem = _problem([entry])
    k0 = np.array(K0) * 1e3
    excess = a @ k0 - b
    assert excess != 0.0  # the baseline violates the constraint: it is active at the optimum
    expected = k0 - WIDTH**2 * a * excess / (a @ (WIDTH**2 * a))
    objective = excess**2 / (a @ (WIDTH**2 * a))
    assert np.all(expected > [lo * 1e3 for lo, _ in BOUNDS])  # no bound active: the closed form
    assert np.all(expected < [up * 1e3 for _, up in BOUNDS])  # holds (checked, not assumed)
    ipopt = solve_layout(problem, progress=False)
    sdp = solve_stiffness(problem, problem.space.baseline)
    assert ipopt.status == "optimal", ipopt.message
    assert sdp.status == "optimal", sdp.message
    # IPOPT at tol 1e-10 and Clarabel at its 1e-8 on O(1) scaled data: both well inside 1e-6.
    np.testing.assert_allclose(ipopt.x, expected, rtol=1e-6)
    np.testing.assert_allclose(sdp.x, expected, rtol=1e-6)
    assert ipopt.objective == pytest.approx(objective, rel=1e-6)
    assert sdp.objective == pytest.approx(ipopt.objective, rel=1e-6)  # issue 6: convex, 1e-6
    for result in (ipopt, sdp):
        checks = _coupling_checks(result.verification)
        active = checks["rz" if case == "equality" else "ry"]
        assert active.value == pytest.approx(b, abs=TOL * active.scale)
        assert all(c.satisfied for c in checks.values())


@pytest.mark.parametrize("limits", [(INF,) * 4 + (12500.0, INF), (INF,) * 5 + (0.0,)],
                         ids=["pitch bounded", "yaw zero"])
def test_sdp_equals_ipopt_on_the_paper_4cyl_geometry(paper_problem_path, limits):
    # tests/test_convex_paper.py's problem (Table 1 geometry with its rotated mounts, products of
    # inertia, 7 stiffnesses, ρ ≤ 0.3, modes ≥ 3.5 Hz, sag ≤ 5 mm) plus the chassis coupling:
    # without it the optimum has f_θy = 13573 N·m/rad and f_θz = −13.9 N·m/rad, so both
    # entries are active.
    pytest.importorskip("casadi")
    pytest.importorskip("cvxpy")
    from mountopt.convex import solve_stiffness
    from mountopt.nlp import solve_layout
    from test_convex_paper import REL, _paper_problem

    base = _paper_problem(paper_problem_path, "baseline_distance")
    problem = dataclasses.replace(base, constraints=base.constraints
                                  + (ChassisCouplingLimit(limits),))
    sdp = solve_stiffness(problem, problem.space.baseline)
    ipopt = solve_layout(problem, progress=False)
    assert sdp.status == "optimal", sdp.message
    assert ipopt.status == "optimal", ipopt.message
    assert sdp.objective == pytest.approx(ipopt.objective, rel=REL)  # measured: ~1e-9
    unconstrained = solve_stiffness(base, base.space.baseline)
    assert sdp.objective > unconstrained.objective * (1 + 1e-6)  # the entry is active
    (c,) = [c for c in sdp.verification.checks if c.kind == "chassis_coupling"]
    assert abs(c.margin) <= 1e-6 * c.scale and c.satisfied


@pytest.mark.parametrize("free_geometry", [False, True], ids=["stiffness", "layout"])
def test_equations_implied_by_exact_tra_decoupling_are_not_posed_twice(free_geometry):
    # With eq. (27) exactly and principal axes along R, f = λ_TRA Pᵀ M(e) q_TRA = I_yy λ_TRA e_θy:
    # f_x = 0 and f_θz = 0 follow from eq. (27)'s rows (eq. 35: Σ k z = Σ k z y = 0 here). Posed
    # again they would outnumber the three stiffnesses (IPOPT: Not_Enough_Degrees_Of_Freedom).
    pytest.importorskip("casadi")
    pytest.importorskip("cvxpy")
    from mountopt.convex import solve_stiffness
    from mountopt.nlp import build_layout_nlp, solve_layout

    problem = _problem([{"kind": "tra_residual", "max": 0.0},
                        {"kind": "tra_frequency", "min_hz": 9.0},
                        _coupling((0.0, INF, INF), (INF, INF, 0.0))],
                       objectives=({"kind": "total_stiffness"},), free_geometry=free_geometry)
    nlp = build_layout_nlp(problem)
    assert not [r for r in nlp.builder.rows if r.kind == "chassis_coupling"]
    result = solve_layout(problem, progress=False)
    assert result.status == "optimal", result.message
    checks = _coupling_checks(result.verification)
    assert set(checks) == {"x", "rz"} and all(c.satisfied for c in checks.values())
    if not free_geometry:  # the eq. (35) ray k = t v at f_TRA = 9 Hz (nlp_cases.tra_optimum)
        from nlp_cases import tra_optimum

        np.testing.assert_allclose(result.x, tra_optimum(9.0), rtol=1e-6)  # IPOPT tol 1e-10
        sdp = solve_stiffness(problem, problem.space.baseline)
        assert sdp.status == "optimal", sdp.message
        assert sdp.objective == pytest.approx(result.objective, rel=1e-6)  # issue 6


def test_only_the_rows_a_variable_moves_are_posed():
    # f_y, f_z, f_θx are 0 for every k_xx: IPOPT gets only the f_θz equation, the SDP one zero
    # row; the bounded component is two linear rows 1 ∓ f/L ≥ 0 in the SDP.
    pytest.importorskip("casadi")
    from mountopt.convex import StiffnessStage
    from mountopt.nlp import build_layout_nlp

    problem = _problem([CASES["equality"][0], CASES["inequality"][0]])
    nlp = build_layout_nlp(problem)
    rows = [(r.name.split()[2], r.size, r.lower, r.upper, r.unit)
            for r in nlp.builder.rows if r.kind == "chassis_coupling"]
    assert rows == [("rz", 1, -0.0, 0.0, "N·m/rad"), ("ry", 1, -1e4, 1e4, "N·m/rad")]
    formulation = StiffnessStage(problem).formulate(problem.space.baseline)
    pieces = {(p.group, p.cone): p for p in formulation.pieces if p.label.startswith("chassis")}
    assert set(pieces) == {("constraint #1", "zero"),
                           ("constraint #2", "nonneg")}
    zero, bounded = pieces[("constraint #1", "zero")], \
        pieces[("constraint #2", "nonneg")]
    assert zero.A.shape[0] == 1 and bounded.A.shape[0] == 2
    s0 = problem.space.baseline / formulation.k_ref
    f_ry = _sums(np.array(K0) * 1e3)[1]
    # 1 − f/L and 1 + f/L at the baseline, exactly the verifier's f (round-off only).
    np.testing.assert_allclose(bounded.residual(s0), [1 - f_ry / 1e4, 1 + f_ry / 1e4], rtol=1e-12)
    assert zero.label == "chassis_coupling: f_y = 0, f_z = 0, f_rx = 0, f_rz = 0 " \
                         "(f = K(ce) q_TRA, eq. 36)"


def test_sdp_names_the_chassis_coupling_group_in_a_conflict():
    # z(c) = z(e): f_θy = I_yy ω_TRA², so |f_θy| ≤ L and f_TRA ≥ 9 Hz conflict exactly when
    # L < I_yy (2π·9)² = 15988.6 N·m/rad (the bounds allow Σ k z² up to 125000).
    pytest.importorskip("cvxpy")
    from mountopt.convex import solve_stiffness

    ceiling = TRA_INERTIA[1] * (2 * math.pi * 9.0) ** 2
    for factor, status in ((0.95, "infeasible"), (1.05, "optimal")):
        problem = _problem([{"kind": "tra_frequency", "min_hz": 9.0},
                            _coupling(max_nm=(INF, factor * ceiling, INF))],
                           cg_c=(1.2, 0.1, 0.0))
        result = solve_stiffness(problem, problem.space.baseline)
        assert result.status == status, result.message
    assert result.verification.analysis.tra.rayleigh_frequency_hz >= 9.0 * (1 - TOL)
    problem = _problem([{"kind": "tra_frequency", "min_hz": 9.0},
                        _coupling(max_nm=(INF, 0.95 * ceiling, INF))], cg_c=(1.2, 0.1, 0.0))
    result = solve_stiffness(problem, problem.space.baseline)
    assert result.conflicts == ("constraint #1", "constraint #2")
    label = f"chassis_coupling: |f_ry| ≤ {0.95 * ceiling:g} N·m/rad (f = K(ce) q_TRA, eq. 36)"
    assert f"constraint #2 ({label})" in result.message
    assert "relaxing any one of them alone makes the whole problem feasible" in result.message


def test_an_equality_no_stiffness_moves_is_proven_infeasible_by_itself():
    # Only RHM's k_zz is free, and RHM sits at x(e) = 0: no variable moves f, so f_x = Σ k_xx z
    # = 1e4·0.15 + 5e4·0.20 − 1e4·0.25 = 9000 N/rad ≠ 0 for every design (f_y = 0 always holds).
    pytest.importorskip("casadi")
    pytest.importorskip("cvxpy")
    from mountopt.convex import solve_stiffness
    from mountopt.nlp import solve_layout

    data = _data([_coupling((0.0, 0.0, INF))], k0=[lo for lo, _ in BOUNDS])
    for variable in data["optimize"]["variables"]:  # k_xx fixed at its lower bound = k0
        stiffness = variable["stiffness_N_per_mm"]
        stiffness["upper"][0] = stiffness["lower"][0]
    data["optimize"]["variables"][0]["stiffness_N_per_mm"]["upper"][2] = 300.0  # RHM k_zz
    problem = design_problem(parse_problem(data, "<chassis-coupling>"))
    assert [v.name for v in problem.space.variables] == ["mounts[RHM].stiffness.w"]
    (c,) = [c for c in verify(problem, problem.space.baseline).checks if c.name.split()[2] == "x"]
    assert c.value == pytest.approx(9000.0, rel=1e-12)  # round-off only
    sdp = solve_stiffness(problem, problem.space.baseline)
    assert (sdp.status, sdp.solver_status) == ("infeasible", "PrimalInfeasible"), sdp.message
    assert sdp.conflicts == ("constraint #1",)
    assert "chassis_coupling: f_x = 0, f_y = 0" in sdp.message
    assert "cannot hold by itself" in sdp.message
    ipopt = solve_layout(problem, progress=False)
    assert ipopt.status == "infeasible"
    assert [v.name for v in ipopt.verification.violated] == [c.name]


def test_sdp_refuses_the_constraint_without_a_chassis():
    pytest.importorskip("cvxpy")
    from mountopt.convex import ConvexityError, solve_stiffness

    bare = _problem([], chassis=False)
    problem = dataclasses.replace(bare, constraints=(ChassisCouplingLimit((INF,) * 5 + (0.0,)),))
    with pytest.raises(ConvexityError, match=r"optimize.constraints\[0\] \(chassis_coupling: "
                                             r"needs a \[chassis\]\)"):
        solve_stiffness(problem, problem.space.baseline)


# --- CasADi vs NumPy ----------------------------------------------------------------------------

PARITY = 1e-10  # the same sums in another order (CasADi graph vs NumPy): round-off ~1e-15


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_nlp_rows_match_the_verifier_with_positions_and_angles_free(seed):
    # Positions, Euler angles and all stiffnesses free: f is bilinear, every component moves.
    pytest.importorskip("casadi")
    from mountopt.nlp import build_layout_nlp
    from mountopt.verify.quantities import chassis_excitation_scale

    problem = _problem([_coupling((1e5, 2e4, 3e4), (4e4, 5e4, 6e4)),
                        _coupling((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))], free_geometry=True)
    nlp = build_layout_nlp(problem)
    rows = [r for r in nlp.inequality_rows if r.kind == "chassis_coupling"]
    assert len(rows) == 12
    rng = np.random.default_rng(seed)
    space = problem.space
    x = space.lower + rng.random(space.size) * (space.upper - space.lower)
    w0, p = nlp.start(x)
    values = np.array(nlp.quantities(w0, p)[0]).ravel()  # every inequality row
    g = np.array(nlp.constraints(w0, p)).ravel()
    # The two entries share their row names: match the rows in order.
    checks = [c for c in verify(problem, x).checks if c.kind == "chassis_coupling"]
    values = [v for v, r in zip(values, nlp.inequality_rows) if r.kind == "chassis_coupling"]
    assert len(checks) == len(values) == 12
    for row, value, c in zip(rows, values, checks):
        assert row.name == c.name
        assert value == pytest.approx(c.value, rel=PARITY, abs=PARITY), row.name
        assert (row.lower, row.upper, row.unit) == (c.lower, c.upper, c.unit)
    # The scaled rows IPOPT sees: f/limit for the first entry, f/s (baseline scale) for f = 0.
    baseline = verify(problem, space.baseline).analysis
    scale = chassis_excitation_scale(baseline.vehicle, baseline.matrices)
    divisors = (1e5, 2e4, 3e4, 4e4, 5e4, 6e4, *scale)
    for row, c, divisor in zip(rows, checks, divisors):
        assert g[row.start] == pytest.approx(c.value / divisor, rel=PARITY, abs=PARITY)


# --- the parser ---------------------------------------------------------------------------------

@pytest.mark.parametrize("entry, chassis, key, received, allowed", [
    (_coupling(max_nm=(INF, INF, 0.0)), False, "optimize.constraints[0].kind",
     "'chassis_coupling'", "this constraint needs a [chassis] in the problem file"),
    ({"kind": "chassis_coupling"}, True, "optimize.constraints[0].max_N_per_rad",
     "nothing (the key is missing)",
     "give max_N_per_rad = [x, y, z] and/or max_N_m_per_rad = [rx, ry, rz]"),
    (_coupling(), True, "optimize.constraints[0].max_N_m_per_rad", "[inf, inf, inf]",
     "every limit is inf (free): give at least one finite limit"),
    ({"kind": "chassis_coupling", "max_N_m_per_rad": [1.0, 2.0]}, True,
     "optimize.constraints[0].max_N_m_per_rad", "[1.0, 2.0]", "expected a list of 3 numbers"),
    ({"kind": "chassis_coupling", "max_N_per_rad": [1.0, -2.0, 3.0]}, True,
     "optimize.constraints[0].max_N_per_rad", "[1.0, -2.0, 3.0]", "each ≥ 0.0"),
    ({"kind": "chassis_coupling", "max_N_per_rad": [1.0, -INF, 3.0]}, True,
     "optimize.constraints[0].max_N_per_rad", "[1.0, -inf, 3.0]", "all finite or +inf"),
    ({"kind": "chassis_coupling", "max_N_per_mm": [1.0, 1.0, 1.0]}, True,
     "optimize.constraints[0].max_N_per_mm", "[1.0, 1.0, 1.0]", "did you mean 'max_N_per_rad'?"),
    ({"kind": "chassis_coupling", "max_N_per_rad": [1.0, 1.0, 1.0], "load": "weight"}, True,
     "optimize.constraints[0].load", "'weight'",
     "allowed keys here are ['kind', 'max_N_m_per_rad', 'max_N_per_rad', 'name']"),
])
def test_parser_errors_name_the_key_the_value_and_what_is_allowed(entry, chassis, key, received,
                                                                  allowed):
    with pytest.raises(ProblemFileError) as info:
        _problem([entry], chassis=chassis)
    message = str(info.value)
    assert message.startswith(f"<chassis-coupling>: key '{key}': got {received}; "), message
    assert allowed in message, message


def test_parser_reads_the_limits_in_si_with_inf_free():
    problem = _problem([{"kind": "chassis_coupling", "max_N_m_per_rad": [INF, 250.0, 0.0]}])
    assert problem.constraints == (ChassisCouplingLimit((INF, INF, INF, INF, 250.0, 0.0)),)


# --- the CLI ------------------------------------------------------------------------------------

def test_cli_stiffness_stage_reports_the_rows_and_a_missing_chassis_is_exit_2(write_problem,
                                                                             tmp_path, capsys):
    pytest.importorskip("cvxpy")
    import json

    from mountopt.cli import main

    data = _data([CASES["equality"][0]])
    data["optimize"]["stage"] = "stiffness"
    out = tmp_path / "out"
    assert main(["solve", str(write_problem(data)), "--out", str(out), "--quiet"]) == 0
    report = json.loads((out / "report.json").read_text(encoding="utf-8"))
    rows = {c["name"].split()[2]: c for c in report["optimum"]["constraints"]
            if c["kind"] == "chassis_coupling"}
    assert set(rows) == {"y", "z", "rx", "rz"} and all(c["satisfied"] for c in rows.values())
    assert rows["rz"]["unit"] == "N·m/rad" and rows["rz"]["upper"] == 0.0
    capsys.readouterr()
    bare = _data([CASES["equality"][0]], chassis=False)
    assert main(["solve", str(write_problem(bare)), "--out", str(tmp_path / "bare")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert "optimize.constraints[0].kind" in err and "needs a [chassis]" in err
    assert not (tmp_path / "bare").exists()
