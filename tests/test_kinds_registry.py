"""The registry of constraint and objective kinds (mountopt/design/kinds).

* every registered kind has every facet: file schema, rows (numeric and symbolic), convex form
  or refusal, label and unit, documentation row; docs/optimize.md's tables are the registry's;
* a kind registered inside a test reaches the parser, the verifier, IPOPT and the SDP's refusal
  with no stage edited: adding a kind is one module plus its tests;
* a constraint's ``name`` labels its rows, the IPOPT message and the SDP's diagnosis; unnamed
  constraints are ``constraint #i``, 1-based.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from dataclasses import dataclass

import numpy as np
import pytest

from mountopt import load_problem, parse_problem
from mountopt.design import design_problem
from mountopt.design.kinds import (
    CONSTRAINT_KINDS,
    OBJECTIVE_KINDS,
    ConstraintKind,
    NamedConstraint,
    ObjectiveKind,
    Posed,
    Row,
    constraint_table,
    kind_of,
    objective_kind,
    objective_table,
    registered,
    row_label,
)
from mountopt.design.spec import Objective
from mountopt.errors import ProblemFileError
from mountopt.units import N_PER_MM
from mountopt.verify import verify
from mountopt.verify.context import NumericContext

PARITY = 1e-10  # NLP row vs verifier: the same formulas in CasADi and NumPy, round-off only


@pytest.fixture(scope="module")
def every_kind(repo_root):
    """problems/all-constraints.toml: one or more constraints of every kind, every objective."""
    return design_problem(load_problem(repo_root / "problems" / "all-constraints.toml"))


def _overrides(cls, base, name) -> bool:
    return getattr(cls, name) is not getattr(base, name)


@pytest.fixture(scope="module")
def dynamic_kinds(repo_root):
    """tests/data/dynamic-mounts.toml: the frequency-dependent kinds (docs/dynamic-mounts.md)."""
    return design_problem(load_problem(repo_root / "tests" / "data" / "dynamic-mounts.toml"))


def test_the_shipped_problem_uses_every_registered_kind(every_kind, dynamic_kinds, repo_root):
    # The load-case kinds (docs/loads.md) are shown by problems/loads-4cyl-tra.toml instead, the
    # frequency-dependent ones by the dynamic-mounts fixture, objective_limit by
    # problems/pareto-4cyl.toml (docs/pareto.md).
    loads = design_problem(load_problem(repo_root / "problems" / "loads-4cyl-tra.toml"))
    pareto = design_problem(load_problem(repo_root / "problems" / "pareto-4cyl.toml"))
    used = {kind_of(c).kind for c in every_kind.constraints + loads.constraints
            + dynamic_kinds.constraints + pareto.constraints}
    assert used == set(CONSTRAINT_KINDS)
    assert {o.kind for o in every_kind.objectives + loads.objectives} == set(OBJECTIVE_KINDS)


@pytest.mark.parametrize("name", sorted(CONSTRAINT_KINDS))
def test_every_constraint_kind_has_every_facet(every_kind, dynamic_kinds, name):
    kind = CONSTRAINT_KINDS[name]
    cls = type(kind)
    # schema: a named dataclass, its keys, a parser; documentation row; label and unit per row
    assert dataclasses.is_dataclass(kind.spec) and issubclass(kind.spec, NamedConstraint)
    assert kind.doc_keys and kind.doc_meaning and kind.kind == name
    for facet in ("parse", "rows", "convex_refusal"):
        assert _overrides(cls, ConstraintKind, facet), facet
    if not any(kind_of(c) is kind for c in every_kind.constraints):
        every_kind = dynamic_kinds  # a frequency-dependent kind
    x = every_kind.space.baseline
    vehicle = every_kind.space.vehicle(x)
    context = NumericContext(every_kind, x, vehicle, verify(every_kind, x).analysis)
    instances = [c for c in every_kind.constraints if kind_of(c) is kind]
    convex = 0
    for c in instances:
        assert isinstance(kind.plot_bands(c), list)
        rows = kind.rows(c, context)
        assert rows and all(isinstance(r, Row) and r.label and r.unit for r in rows)
        assert all(math.isfinite(float(r.value)) for r in rows)
        why = kind.convex_refusal(c, every_kind)
        assert why is None or (isinstance(why, str) and why.startswith(f"{name}: "))
        convex += why is None
    if convex:  # a kind that the SDP takes somewhere has its convex form
        assert _overrides(cls, ConstraintKind, "convex_form")


@pytest.mark.parametrize("name", sorted(OBJECTIVE_KINDS))
def test_every_objective_kind_has_every_facet(every_kind, name):
    kind = OBJECTIVE_KINDS[name]
    cls = type(kind)
    assert kind.doc_term and kind.kind == name
    assert _overrides(cls, ObjectiveKind, "value") and _overrides(cls, ObjectiveKind,
                                                                  "convex_refusal")
    terms = verify(every_kind, every_kind.space.baseline).terms
    for o in every_kind.objectives:
        if o.kind == name:
            assert math.isfinite(terms[kind.key(o)])
            why = kind.convex_refusal(o, every_kind, active=1)
            assert why is None or isinstance(why, str)
            if why is None:
                assert _overrides(cls, ObjectiveKind, "convex_term")


@pytest.mark.parametrize("name", ["frequency_band", "tra_residual", "tra_frequency",
                                  "static_deflection", "chassis_coupling"])
def test_each_convex_kind_gives_pieces_in_its_own_group(every_kind, name):
    pytest.importorskip("cvxpy")
    from mountopt.convex import StiffnessStage

    (c, *_) = [c for c in every_kind.constraints if kind_of(c).kind == name
               and kind_of(c).convex_refusal(c, every_kind) is None]
    problem = dataclasses.replace(every_kind, constraints=(c,),
                                  objectives=(Objective("total_stiffness"),))
    formulation = StiffnessStage(problem).formulate(problem.space.baseline)
    assert formulation.groups[-1] == "constraint #1"
    assert formulation.label("constraint #1").startswith(f"{name}: ")


def test_the_tables_of_docs_optimize_md_are_the_registry(repo_root):
    page = (repo_root / "docs" / "optimize.md").read_text(encoding="utf-8")
    assert constraint_table() in page
    assert objective_table() in page
    for kind in (*CONSTRAINT_KINDS, *OBJECTIVE_KINDS):
        assert f'| `"{kind}"` |' in page


# --- a new kind, registered in the test only -------------------------------------------------

@dataclass(frozen=True)
class TotalVerticalRate(NamedConstraint):
    """Toy kind: the sum of the mounts' local w stiffnesses at least ``lower`` [N/m]."""

    lower: float


class TotalVerticalRateKind(ConstraintKind):
    kind = "total_vertical_rate"
    spec = TotalVerticalRate
    keys = ("min_N_per_mm",)
    doc_keys = "`min_N_per_mm` (required, > 0)"
    doc_meaning = "sum of every mount's local k_w at least `min_N_per_mm`"

    def parse(self, reader, problem, entry, key):
        lo = reader.number(entry.get("min_N_per_mm"), f"{key}.min_N_per_mm",
                           exclusive_minimum=0.0)
        return TotalVerticalRate(lo * N_PER_MM, name=entry.get("name"))

    def rows(self, c, ctx):
        total = ctx.scalar(sum(ctx.mount_stiffness(n)[2] for n in ctx.mount_names()))
        return [Row(row_label(c, "total vertical rate"), total / N_PER_MM, c.lower / N_PER_MM,
                    math.inf, "N/mm", lambda: Posed(total / c.lower, 1.0, math.inf))]

    def convex_refusal(self, c, problem):
        return "total_vertical_rate: no convex form written for this toy kind"


def _paper_tra(repo_root, extra_constraints) -> dict:
    data = tomllib.loads((repo_root / "problems" / "paper-4cyl-tra.toml").read_text("utf-8"))
    data["optimize"]["constraints"] = data["optimize"]["constraints"] + extra_constraints
    data["optimize"]["starts"] = 1
    return data


def _vertical_rate(design, x) -> float:
    return sum(m.stiffness[2] for m in design.space.vehicle(x).mounts) / N_PER_MM


def test_a_kind_registered_in_a_test_reaches_every_stage(repo_root):
    pytest.importorskip("casadi")
    from mountopt.convex.convexity import ConvexityError, check_convex
    from mountopt.nlp import build_layout_nlp, solve_layout

    with registered(TotalVerticalRateKind):
        assert "| `\"total_vertical_rate\"` |" in constraint_table()
        baseline_design = design_problem(parse_problem(_paper_tra(repo_root, []), "p.toml"))
        start = _vertical_rate(baseline_design, baseline_design.space.baseline)
        floor = 1.1 * start  # binding: the baseline layout is 10 % too soft vertically
        data = _paper_tra(repo_root, [{"kind": "total_vertical_rate", "name": "stiff",
                                       "min_N_per_mm": floor}])
        design = design_problem(parse_problem(data, "p.toml"))  # parser
        (toy,) = [c for c in design.constraints if isinstance(c, TotalVerticalRate)]
        assert toy.name == "stiff" and toy.lower == pytest.approx(floor * N_PER_MM, rel=1e-15)
        # rel=1e-15 above and below: a unit conversion and a sum of 7 numbers, round-off only
        # verifier: the row, its name, its value from the vehicle itself
        check = {c.name: c for c in verify(design, design.space.baseline).checks}
        row = check["stiff: total vertical rate"]
        assert (row.kind, row.unit, row.constraint) == ("total_vertical_rate", "N/mm", "stiff")
        assert row.value == pytest.approx(start, rel=1e-15) and not row.satisfied
        # NLP: the same row, the same value at a random design
        nlp = build_layout_nlp(design)
        rows = [r for r in nlp.inequality_rows if r.kind == "total_vertical_rate"]
        assert [r.name for r in rows] == ["stiff: total vertical rate"]
        x = design.space.lower + np.random.default_rng(3).random(design.space.size) * (
            design.space.upper - design.space.lower)
        values = np.array(nlp.quantities(*nlp.start(x))[0]).ravel()
        index = nlp.inequality_rows.index(rows[0])
        assert values[index] == pytest.approx(_vertical_rate(design, x), rel=PARITY)
        # IPOPT enforces it, and the verifier agrees
        result = solve_layout(design, progress=False)
        assert result.status == "optimal", result.message
        assert _vertical_rate(design, result.x) >= floor * (1 - 1e-6)  # verifier's slack
        # the SDP refuses it by its reason, with the file key and the name
        with pytest.raises(ConvexityError) as refused:
            check_convex(dataclasses.replace(design, constraints=(toy,)))
        assert ("optimize.constraints[0] ('stiff': total_vertical_rate: no convex form"
                in str(refused.value))
        # a bad value: one line naming the key, the value and what is allowed
        bad = _paper_tra(repo_root, [{"kind": "total_vertical_rate", "min_N_per_mm": "x"}])
        with pytest.raises(ProblemFileError) as error:
            design_problem(parse_problem(bad, "p.toml"))
        assert "optimize.constraints[4].min_N_per_mm" in str(error.value)
        assert "\n" not in str(error.value)
    assert "total_vertical_rate" not in CONSTRAINT_KINDS  # unregistered again


# --- names ---------------------------------------------------------------------------------

def test_names_label_rows_and_unnamed_constraints_count_from_one(repo_root):
    data = _paper_tra(repo_root, [])
    data["optimize"]["constraints"][3]["name"] = "sag"
    design = design_problem(parse_problem(data, "p.toml"))
    checks = [c for c in verify(design, design.space.baseline).checks if c.kind != "bounds"]
    titles = {c.constraint for c in checks}
    assert titles == {"constraint #1", "constraint #2", "constraint #3", "sag"}
    (sag,) = [c for c in checks if c.constraint == "sag"]
    assert sag.name == "sag: static z under weight" and sag.title == sag.name
    first = next(c for c in checks if c.constraint == "constraint #1")
    assert first.title == f"constraint #1: {first.name}"
    # the NLP's rows carry the same names (the parity tests match rows by name)
    pytest.importorskip("casadi")
    from mountopt.nlp import build_layout_nlp

    names = {r.name for r in build_layout_nlp(design).inequality_rows}
    assert "sag: static z under weight" in names


def test_the_ipopt_message_names_the_violated_constraint(repo_root):
    pytest.importorskip("casadi")
    from mountopt.nlp import solve_layout

    # A sag of 0.1 mm would need K(e) far beyond the stiffness bounds (about 50x).
    data = _paper_tra(repo_root, [{"kind": "static_deflection", "name": "tiny sag",
                                   "load": "weight", "max_mm": [math.inf, math.inf, 0.1]}])
    design = design_problem(parse_problem(data, "p.toml"))
    result = solve_layout(design, progress=False)
    assert result.status == "infeasible"
    assert "tiny sag: static z under weight" in result.message
    assert "tiny sag: static z under weight" in result.verification.table()


def test_the_cli_prints_the_named_violated_rows(repo_root, write_problem, tmp_path, capsys):
    pytest.importorskip("casadi")
    from mountopt.cli import main

    data = _paper_tra(repo_root, [{"kind": "static_deflection", "name": "tiny sag",
                                   "load": "weight", "max_mm": [math.inf, math.inf, 0.1]}])
    assert main(["solve", str(write_problem(data)), "--out", str(tmp_path / "out"),
                 "--quiet"]) == 1
    out = capsys.readouterr().out
    message = out.splitlines()[0]
    assert message.startswith("infeasible:") and "tiny sag: static z under weight" in message
    assert "\n  tiny sag: static z under weight: " in out  # the list of violated rows
    report = (tmp_path / "out" / "summary.md").read_text(encoding="utf-8")
    assert "| tiny sag: static z under weight |" in report


class _UnposedKind(TotalVerticalRateKind):
    """The toy kind without a ``posed`` form: IPOPT gets the value within the bounds."""

    kind = "total_vertical_rate_unposed"

    def rows(self, c, ctx):
        (row,) = super().rows(c, ctx)
        return [dataclasses.replace(row, posed=None)]


def test_a_row_without_a_posed_form_is_its_value_within_its_bounds(repo_root):
    pytest.importorskip("casadi")
    from mountopt.nlp import build_layout_nlp

    with registered(_UnposedKind):
        data = _paper_tra(repo_root, [{"kind": "total_vertical_rate_unposed",
                                       "min_N_per_mm": 100.0}])
        design = design_problem(parse_problem(data, "p.toml"))
        nlp = build_layout_nlp(design)
        (row,) = [r for r in nlp.builder.rows if r.kind == "total_vertical_rate_unposed"]
        lbg, ubg = nlp.builder.bounds_g()
        assert (lbg[row.start], ubg[row.start]) == (100.0, math.inf) == (row.lower, row.upper)
        x = design.space.baseline
        g = np.array(nlp.constraints(*nlp.start(x))).ravel()[row.start]
        assert g == pytest.approx(_vertical_rate(design, x), rel=PARITY)


def test_the_sdp_diagnosis_names_the_constraints():
    pytest.importorskip("cvxpy")
    from convex_layouts import INF, shared_box
    from mountopt.convex import solve_stiffness

    # The closed-form conflict of tests/test_convex_infeasible.py, with names on both.
    problem = shared_box([{"kind": "frequency_band", "max_hz": 8.0, "name": "ceiling"},
                          {"kind": "static_deflection", "load": "weight",
                           "max_mm": [INF, INF, 3.0], "name": "sag"}],
                         [{"kind": "total_stiffness"}])
    result = solve_stiffness(problem, problem.space.baseline)
    assert result.status == "infeasible"
    assert result.conflicts == ("ceiling", "sag")
    assert "ceiling (frequency_band: every grounded mode ≤ 8 Hz)" in result.message
    assert "sag (static_deflection: |z| ≤ 3 mm under weight)" in result.message


@pytest.mark.parametrize("names, key, words", [
    (["sag", "sag"], "optimize.constraints[1].name", "(optimize.constraints[0] has it)"),
    (["constraint #2", None], "optimize.constraints[0].name", "not starting with"),
    (["  ", None], "optimize.constraints[0].name", "non-empty"),
])
def test_bad_names_are_one_line_errors(repo_root, names, key, words):
    data = _paper_tra(repo_root, [])
    for entry, name in zip(data["optimize"]["constraints"], names):
        if name is not None:
            entry["name"] = name
    with pytest.raises(ProblemFileError) as error:
        design_problem(parse_problem(data, "p.toml"))
    message = str(error.value)
    assert key in message and words in message and "\n" not in message


def test_a_design_problem_refuses_repeated_names(repo_root):
    design = design_problem(parse_problem(_paper_tra(repo_root, []), "p.toml"))
    named = tuple(dataclasses.replace(c, name="same") for c in design.constraints[:2])
    with pytest.raises(ValueError, match=r"repeated: \['same'\]"):
        dataclasses.replace(design, constraints=named)


def test_objective_kinds_are_found_by_name():
    assert objective_kind(Objective("total_stiffness")) is OBJECTIVE_KINDS["total_stiffness"]
    with pytest.raises(TypeError):
        objective_kind(Objective("no_such_kind"))


def test_no_stage_names_a_kind(repo_root):
    """Outside mountopt/design/kinds, no module matches a kind by its string or its class:
    ``git grep`` finds each kind's definition in one module (spec.py and the package
    ``__init__`` only re-export the dataclasses)."""
    import re

    classes = [k.spec.__name__ for k in CONSTRAINT_KINDS.values()]
    by_class = re.compile(r"isinstance\([^)]*\b(" + "|".join(classes) + r")\b")
    names = "|".join(sorted({*CONSTRAINT_KINDS, *OBJECTIVE_KINDS}))
    by_string = re.compile(r"(==|!=|\bin [(\[{]).*[\"'](" + names + r")[\"']")
    package = repo_root / "mountopt"
    # Plausibility slips of an entry are the kinds' own facet (design/plausibility.py asks it).
    offenders = []
    for path in sorted(package.rglob("*.py")):
        if (package / "design" / "kinds") in path.parents:
            continue
        for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
            if by_class.search(line) or by_string.search(line):
                offenders.append(f"{path.relative_to(repo_root)}:{number}: {line.strip()}")
    assert offenders == []


def test_every_module_of_the_package_registers_a_kind():
    import pkgutil

    import mountopt.design.kinds as package

    modules = {m.name for m in pkgutil.iter_modules(package.__path__)} - {"base", "fields",
                                                                           "__main__"}
    owners = {type(k).__module__.rsplit(".", 1)[1]
              for k in (*CONSTRAINT_KINDS.values(), *OBJECTIVE_KINDS.values())}
    assert modules == owners
    assert list(CONSTRAINT_KINDS)[0] == "frequency_band"  # ordered by doc_order, not by name
