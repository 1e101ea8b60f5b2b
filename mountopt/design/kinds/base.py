"""The registry of constraint and objective kinds: each kind is declared once, in one module.

A kind module (``mountopt/design/kinds/<kind>.py``) declares, for its ``kind`` key of
``[[optimize.constraints]]`` or ``[[optimize.objectives]]``:

* its **file schema and validation**: the keys it takes and :meth:`ConstraintKind.parse`, which
  reads them with the shared :class:`~mountopt.io.validate.FileReader` (one-line errors naming
  file, key, value and what is allowed);
* its **rows** (:meth:`ConstraintKind.rows`): label, value, bounds and unit of each row, written
  once over an *evaluation context*. The verifier's context (:mod:`mountopt.verify.context`)
  gives NumPy numbers (``scipy.linalg.eigh``, direct solves); the NLP's
  (:mod:`mountopt.nlp.formulation`) gives CasADi expressions of the same quantities (eigenpair
  and response variables). A row may also say how the NLP poses it (:class:`Posed`, built
  lazily: the verifier never asks);
* its **convex form** or its **refusal with the reason** (:meth:`ConstraintKind.convex_refusal`,
  :meth:`ConstraintKind.convex_form`): NumPy pieces ``A s + b ∈ cone`` (:class:`Cone`) over the
  scaled stiffnesses, built from the primitives of the convex context
  (:mod:`mountopt.convex.formulation`), which only turns them into cvxpy;
* what the reports draw of it (:meth:`ConstraintKind.plot_bands`, the frequency figure);
* its **documentation row** (``doc_keys``, ``doc_meaning``): ``docs/optimize.md``'s tables are
  :func:`constraint_table` and :func:`objective_table` (``tests/test_kinds_registry.py``).

Every stage (parser, NLP, SDP, verifier, reports) iterates :data:`CONSTRAINT_KINDS` and
:data:`OBJECTIVE_KINDS`; none names a kind. This module imports neither CasADi nor cvxpy: the
contexts supply the backend (``mountopt.model.backend`` dispatches NumPy or CasADi).
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

__all__ = [
    "ModeSelector", "NamedConstraint", "Row", "Posed", "Cone", "ConvexForm", "ConstraintKind",
    "ObjectiveKind", "CONSTRAINT_KINDS", "OBJECTIVE_KINDS", "register", "registered",
    "kind_of", "objective_kind", "constraint_title", "row_label", "frequency_row",
    "constraint_table", "objective_table", "TWO_PI", "symmetric_axis_rows",
]

TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class ModeSelector:
    """A mode of a system, by label or by index.

    Attributes
    ----------
    system : str
        ``"grounded"``, ``"blocked_chassis"`` or ``"coupled"``.
    label : str or None
        Dominant-energy label (``conventions.mode_names``); the lowest mode with that label.
    index : int or None
        0-based index in ascending frequency. Exactly one of ``label``/``index`` is set.
    """

    system: str = "grounded"
    label: str | None = None
    index: int | None = None

    def __str__(self) -> str:
        which = f"'{self.label}'" if self.label is not None else f"#{self.index + 1}"
        return f"{self.system} mode {which}"


@dataclass(frozen=True)
class NamedConstraint:
    """Base of every constraint dataclass: the optional ``name`` of the file entry.

    ``name`` (keyword only) labels the constraint in every report, verification table and
    infeasibility message; unnamed constraints are ``constraint #i`` (1-based).
    """

    name: str | None = field(default=None, kw_only=True)


@dataclass(frozen=True)
class Posed:
    """How the NLP poses one row group: ``lower ≤ expr ≤ upper`` (``expr`` scaled to O(1)).

    Attributes
    ----------
    expr : casadi expression
    lower, upper : float or array
    design_equation : bool
        An equation in the design alone (eq. 27 exactly, ``f_r = 0``): the NLP records it, so
        that a later equation it implies is not posed twice (IPOPT rejects dependent ones).
    droppable : bool
        An equation that the NLP leaves out when no design variable can move it beyond the
        verifier's tolerance over the box, or when the design equations already posed imply it.
    """

    expr: object
    lower: object
    upper: object
    design_equation: bool = False
    droppable: bool = False


@dataclass(frozen=True)
class Row:
    """One checked quantity: what the verifier tables and the NLP's row carry.

    Attributes
    ----------
    label : str
        Row name (the constraint's ``name`` is prefixed by :func:`row_label`).
    value : float or casadi expression
        In ``unit``; NaN when the quantity does not exist (no mode carries the label).
    lower, upper : float
        Bounds in ``unit``.
    unit : str
    posed : callable or None
        ``() -> Posed``: the NLP's scaled row (default: ``value`` within the bounds).
    zero_scale : float
        The verifier's scale when every finite bound is 0 (``docs/optimize.md``).
    """

    label: str
    value: object
    lower: float
    upper: float
    unit: str
    posed: Callable | None = None
    zero_scale: float = 1.0


@dataclass(frozen=True)
class Cone:
    """One conic piece ``A s + b ∈ cone`` over the scaled stiffnesses (NumPy arrays).

    ``cone`` is ``"zero"``, ``"nonneg"``, ``"soc"`` (the first row bounds the norm of the others)
    or ``"psd"`` (the rows are the column-major entries of a ``side × side`` matrix).
    """

    cone: str
    A: np.ndarray
    b: np.ndarray
    side: int = 0


@dataclass(frozen=True)
class ConvexForm:
    """A constraint's convex pieces and what they mean (for the infeasibility diagnosis)."""

    label: str
    cones: tuple


class ConstraintKind:
    """A constraint kind: subclass, set the class attributes, implement the methods, and
    decorate with :func:`register`.

    Attributes
    ----------
    kind : str
        The file's ``kind`` value.
    spec : type
        The frozen dataclass of one constraint (a :class:`NamedConstraint`).
    keys : tuple of str
        File keys besides ``kind`` and ``name``.
    doc_keys, doc_meaning : str
        The kind's row of the table in ``docs/optimize.md``.
    nlp_order : int
        NLP build order (stable): kinds whose equations are tested against those posed
        earlier come later.
    doc_order : int
        Position in the registry and the docs table (ties: by ``kind``).
    """

    kind: str = ""
    spec: type = object
    keys: tuple = ()
    doc_keys: str = ""
    doc_meaning: str = ""
    nlp_order: int = 0
    doc_order: int = 1000

    def parse(self, reader, problem, entry: dict, key: str):
        """The spec of a validated file entry (``kind`` and ``name`` are handled already)."""
        raise NotImplementedError

    def rows(self, c, ctx) -> list:
        """The :class:`Row` s of constraint ``c`` over an evaluation context (numeric or
        symbolic)."""
        raise NotImplementedError

    def convex_refusal(self, c, problem) -> str | None:
        """Why the stiffness SDP cannot take ``c`` (None: it can, :meth:`convex_form`)."""
        raise NotImplementedError

    def convex_form(self, c, ctx) -> ConvexForm | None:
        """The convex pieces of ``c`` at the geometry of the convex context ``ctx`` (None or
        no cones: nothing to pose, e.g. ρ ≤ 1)."""
        raise NotImplementedError

    def rate_sides(self, c):
        """For a kind whose every row is **non-decreasing in every mount rate**: the constraint
        with only its lower bounds and the constraint with only its upper bounds (either None
        when that side is absent).

        Over a rate box ``k_lo ≤ k ≤ k_hi`` such a row ranges exactly over
        ``[row(k_lo), row(k_hi)]``, so a robust design poses the first at ``k_lo`` and the
        second at ``k_hi`` (docs/robust-design.md). Default None: not monotone; a robust design
        poses the whole constraint at the exchange method's worst points instead.
        """
        return None

    def plot_bands(self, c) -> list:
        """``(system, min_hz, max_hz)`` bands the frequency figure of a solve draws (default
        none)."""
        return []

    def plausibility(self, problem, entry: dict, key: str) -> list:
        """Slips in one raw file entry that are valid but unlikely to be meant.

        Parameters
        ----------
        problem : Problem
            The loaded problem (its vehicle is valid; its extension sections are raw).
        entry : dict
            The raw ``[[optimize.constraints]]`` table of this kind (not validated: its own
            :meth:`parse` reports what is invalid, so read it defensively).
        key : str
            Its key path, e.g. ``"optimize.constraints[2]"``.

        Returns
        -------
        list of (key, received, message)
            Each becomes one plausibility warning (``docs/problem-format.md``); default none.
        """
        return []


class ObjectiveKind:
    """An objective kind (one weighted term): the analogue of :class:`ConstraintKind`.

    Attributes
    ----------
    kind : str
    keys : tuple of str
        File keys besides ``kind`` and ``weight``.
    needs_idle, needs_chassis : bool
        Checked by the parser for every kind.
    unit : str
        The SI unit of the term's value (:meth:`value`), as tables print it.
    doc_term : str
        The kind's row of the objective table in ``docs/optimize.md``.
    doc_order : int
        Position in the registry and the docs table (ties: by ``kind``).
    """

    kind: str = ""
    keys: tuple = ()
    needs_idle: bool = False
    needs_chassis: bool = False
    unit: str = "-"
    doc_term: str = ""
    doc_order: int = 1000

    def parse(self, reader, entry: dict, key: str) -> dict:
        """Extra fields of :class:`~mountopt.design.spec.Objective` from the entry's own keys."""
        return {}

    def parse_in_problem(self, reader, problem, entry: dict, key: str) -> dict:
        """:meth:`parse` for a kind that needs the problem file too (a load case by name);
        the parser calls this, which by default is :meth:`parse`."""
        return self.parse(reader, entry, key)

    def key(self, objective) -> str:
        """The term's key in the verifier's ``terms`` (and the NLP's)."""
        return self.kind

    def value(self, objective, ctx):
        """The exact term (SI) over an evaluation context."""
        raise NotImplementedError

    def minimised(self, objective, ctx):
        """What the NLP minimises for this term when it is not :meth:`value` itself (None: the
        value; e.g. a smoothed form of a term that is not differentiable at its optimum)."""
        return None

    def limit(self, objective, limit: float):
        """A constraint of another kind that poses ``term ≤ limit`` [SI] more smoothly than the
        term's value itself (e.g. the TRA residual's quadratic form), or None: the
        ``objective_limit`` kind then bounds :meth:`value` (the ε-constraints of a Pareto
        sweep, :mod:`mountopt.design.kinds.objective_limit`)."""
        return None

    def convex_refusal(self, objective, problem, active: int) -> str | None:
        """Why the SDP cannot take the term (``active``: number of terms with weight > 0)."""
        raise NotImplementedError

    def convex_term(self, objective, ctx, weight: float) -> None:
        """Add the term, divided by its scale (``weight`` = w / scale), to the convex
        objective accumulator ``ctx.objective`` (sums of squares, linear, constant, ratio)."""
        raise NotImplementedError


CONSTRAINT_KINDS: dict = {}
"""``kind`` → :class:`ConstraintKind` instance, in registration (documentation) order."""

OBJECTIVE_KINDS: dict = {}
"""``kind`` → :class:`ObjectiveKind` instance."""


def register(cls):
    """Class decorator: register one instance of a kind class under its ``kind``."""
    table = CONSTRAINT_KINDS if issubclass(cls, ConstraintKind) else OBJECTIVE_KINDS
    if not cls.kind or cls.kind in table:
        raise ValueError(f"kind {cls.kind!r} is empty or already registered")
    table[cls.kind] = cls()
    return cls


def sort_registry() -> None:
    """Order both registries by ``(doc_order, kind)``."""
    for table in (CONSTRAINT_KINDS, OBJECTIVE_KINDS):
        ordered = sorted(table.values(), key=lambda k: (k.doc_order, k.kind))
        table.clear()
        table.update((k.kind, k) for k in ordered)


@contextmanager
def registered(cls):
    """Register a kind for the duration of a ``with`` block (tests of a new kind)."""
    register(cls)
    table = CONSTRAINT_KINDS if issubclass(cls, ConstraintKind) else OBJECTIVE_KINDS
    try:
        yield table[cls.kind]
    finally:
        del table[cls.kind]


def kind_of(constraint) -> ConstraintKind:
    """The registered kind of a constraint instance (by its dataclass)."""
    for kind in CONSTRAINT_KINDS.values():
        if type(constraint) is kind.spec:
            return kind
    raise TypeError(f"no registered constraint kind for {constraint!r}")


def objective_kind(objective) -> ObjectiveKind:
    """The registered kind of an :class:`~mountopt.design.spec.Objective`."""
    try:
        return OBJECTIVE_KINDS[objective.kind]
    except KeyError:
        raise TypeError(f"no registered objective kind {objective.kind!r}") from None


def constraint_title(constraint, index: int) -> str:
    """The user-facing name of constraint ``index`` (0-based): its ``name``, else
    ``constraint #i`` (1-based, like modes)."""
    return constraint.name if constraint.name else f"constraint #{index + 1}"


def row_label(constraint, label: str) -> str:
    """A row's name in tables: ``label``, prefixed by the constraint's ``name`` when it has one."""
    return f"{constraint.name}: {label}" if constraint.name else label


def rate_band_sides(c):
    """The lower and upper sides of a frequency band ``c`` (fields ``min_hz``, ``max_hz``), for
    :meth:`ConstraintKind.rate_sides`: each side None when the band has no such bound.

    Each sorted eigenvalue of (K, M), and the Rayleigh quotient along the TRA, is
    non-decreasing in every rate (Courant–Fischer; docs/robust.md). A band on a labelled mode
    is exact only while the label stays on one sorted index over the box; the box
    verification checks the rows by label at its sampled points and corners, not that the
    index stays the same (docs/robust-design.md).
    """
    import dataclasses
    import math

    lower = dataclasses.replace(c, max_hz=np.inf) if c.min_hz > 0.0 else None
    upper = dataclasses.replace(c, min_hz=0.0) if math.isfinite(c.max_hz) else None
    return lower, upper


def symmetric_axis_rows(c, label_of, values, limits, unit: str, scale: float = 1.0) -> list:
    """``|value_a| ≤ limit_a`` per local axis a (u, v, w) with a finite limit, in ``unit``.

    Parameters
    ----------
    c : NamedConstraint
        Its ``name`` prefixes each row's label.
    label_of : callable
        ``label_of(a) -> str``: the row name of axis ``a`` (0, 1, 2).
    values : sequence of 3 (float or casadi expression) [SI]
    limits : sequence of 3 floats [SI]
        inf leaves an axis free (no row).
    unit : str
        The unit the rows are shown in; ``scale`` is its size in SI (``MM`` for mm).

    Returns
    -------
    list of Row
        Posed by the NLP as ``value / limit ∈ [−1, 1]``.
    """
    rows = []
    for a, limit in enumerate(limits):
        if np.isfinite(limit):
            rows.append(Row(row_label(c, label_of(a)), values[a] / scale, -limit / scale,
                            limit / scale, unit,
                            lambda a=a, limit=limit: Posed(values[a] / limit, -1.0, 1.0)))
    return rows


def frequency_row(label: str, frequency_hz, lo_hz: float, hi_hz: float, eigenvalue) -> Row:
    """``lo ≤ f ≤ hi`` [Hz], posed by the NLP on λ = (2πf)², which is smooth.

    ``eigenvalue() -> (λ, λ_ref)`` is called only by the NLP (λ_ref: the row's scale).
    """

    def posed():
        lam, lam_ref = eigenvalue()
        lo = (TWO_PI * lo_hz) ** 2 / lam_ref
        hi = (TWO_PI * hi_hz) ** 2 / lam_ref if np.isfinite(hi_hz) else np.inf
        return Posed(lam / lam_ref, lo, hi)

    return Row(label, frequency_hz, lo_hz, hi_hz, "Hz", posed)


def _table(header: str, rows) -> str:
    return "\n".join([header, *[f"| {' | '.join(r)} |" for r in rows]])


def constraint_table() -> str:
    """The constraint table of ``docs/optimize.md``, from the registry."""
    return _table("| `kind` | keys (defaults) | constraint |\n|---|---|---|",
                  ((f'`"{k.kind}"`', k.doc_keys, k.doc_meaning)
                   for k in CONSTRAINT_KINDS.values()))


def objective_table() -> str:
    """The objective table of ``docs/optimize.md``, from the registry."""
    return _table("| `kind` | term (SI) |\n|---|---|",
                  ((f'`"{k.kind}"`', k.doc_term) for k in OBJECTIVE_KINDS.values()))
