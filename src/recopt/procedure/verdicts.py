"""The constraints of Sec. IV, written once: their table, their verdicts, their sentences.

:func:`constraint_rows` lists every constraint of a design in the order it is checked;
:func:`design_constraints` makes them :class:`Constraint` objects for one design, and
:mod:`recopt.batch.columns` judges the same rows on arrays over many cases.
"""

from __future__ import annotations

import functools
import math
import operator
from dataclasses import dataclass

from recopt.units import Message, Quantity, with_unit
from recopt.util.finite import is_finite, number

#: relative slack when judging a constraint met (floating-point only); the same for
#: evaluations of the constraints on arrays
CONSTRAINT_RTOL = 1e-9
#: constraints judged with no slack: alpha below 0 by any amount puts the disreef q on the far
#: side of q_start from q_T, which no stage reaches, and where q_T is far from q_start alpha's
#: own scale, q_start / |q_T - q_start|, is so small that a slack of 1e-9 on it admits a
#: stage that lasts a negative time
EXACT_CONSTRAINTS = frozenset({"alpha_min"})

#: the staging constraints: the load, alpha and drag-area rules, the DAR and parachute stages
#: that make a stage sequence a staging (Secs. II-III), without the mission's limits
STAGING_CONSTRAINTS = ("design_limit_load", "alpha", "alpha_min", "increasing_drag_area",
                       "min_drag_area_ratio", "final_q", "parachute_stages")
#: the mission's limits on time and altitude
LIMIT_CONSTRAINTS = ("max_cutter_time", "max_time", "max_altitude_loss", "final_altitude")
#: every constraint name of :attr:`Design.constraints`, in the order they are checked
CONSTRAINT_NAMES = ("operating_stages", "parachute_stages", "design_limit_load", "alpha",
                    "alpha_min", "drag_area", "increasing_drag_area", "min_drag_area_ratio",
                    "final_q", *LIMIT_CONSTRAINTS)

@dataclass
class Constraint:
    """One constraint of the problem, evaluated on a design."""

    name: str  #: machine name, e.g. "design_limit_load"
    description: str  #: what it is, for people
    value: float  #: the design's value
    limit: float  #: the allowed bound
    sense: str  #: "<=", ">=", or ">" (strictly above, e.g. a drag area above 0)
    kind: str  #: unit kind (see recopt.units)
    stage: int | None = None  #: operating (or parachute) stage it belongs to
    #: why the value is not a finite number (e.g. a stage that never disreefs); the
    #: constraint is then violated and this sentence is its verdict
    unbounded: str | None = None

    @property
    def margin(self) -> float:
        """How far inside the bound (positive) or outside it (negative), in its unit."""
        return self.limit - self.value if self.sense == "<=" else self.value - self.limit

    @property
    def met(self) -> bool:
        """True if the design meets the constraint (never for a non-finite value)."""
        value, limit = self.value, self.limit
        # a float minus itself is 0 only when it is finite (the margin written out: this
        # runs for every constraint of every design judged)
        if not (value - value == 0.0 if type(value) is float else is_finite(value)):
            return False
        sense = self.sense
        margin = limit - value if sense == "<=" else value - limit
        if sense == ">":
            return margin > 0.0
        if self.name in EXACT_CONSTRAINTS:
            return margin >= 0.0
        return margin >= -CONSTRAINT_RTOL * max(1.0, abs(limit))

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {
            "name": self.name,
            "description": self.description,
            "value": self.value if is_finite(self.value) else None,
            "limit": self.limit,
            "sense": self.sense,
            "margin": self.margin if is_finite(self.margin) else None,
            "met": self.met,
            "stage": self.stage,
            "unbounded": self.unbounded,
        }

def drag_area_ratio(areas):
    """DAR of one parachute stage: its smallest drag area over its largest."""
    # min and max in one loop (their picks), without their calls: every judged design
    smallest = largest = areas[0]
    for area in areas:
        if area < smallest:
            smallest = area
        if area > largest:
            largest = area
    # no canopy of the stage has a drag area: its ratio is undefined (judged unmet)
    return smallest / largest if largest > 0.0 else math.nan


@functools.lru_cache(maxsize=None)
def _stage_descriptions(stage: int) -> tuple:
    """The descriptions of a stage's four rows (the same for every design: made once)."""
    return (f"opening load, stage {stage}", f"alpha, stage {stage} (must be below 1)",
            f"alpha, stage {stage} (must not be negative)",
            f"drag area, stage {stage} (must be above 0)")


def constraint_rows(d, limits, area_ratio=drag_area_ratio) -> list:
    """(name, description, value, limit, sense, kind, stage) of every constraint (Sec. IV),
    in the order they are checked (:data:`CONSTRAINT_NAMES`).

    Parameters
    ----------
    d : Design or alike
        The design's values: ``operating_stages``, ``parachute_stages``, ``parachute`` (the
        parachute stage of each operating stage), ``stages.load``, ``stages.alpha`` and
        ``stages.drag_area`` (one entry per stage), ``final_q``, ``cutter_time``,
        ``total_time``, ``altitude_loss`` and ``final_altitude``: the floats of a
        :class:`~recopt.procedure.Design`, or arrays over many cases.
    limits : Problem or alike
        ``max_operating_stages``, ``max_parachute_stages``, ``design_limit_load``,
        ``min_drag_area_ratio``, ``final_q``, ``max_cutter_time``, ``max_time``,
        ``max_altitude_loss`` and ``final_altitude`` (None where there is no such limit).
    area_ratio : callable
        The DAR of a list of drag areas (:func:`drag_area_ratio` on floats).
    """
    s, count = d.stages, d.operating_stages
    out = []
    add = out.append
    if limits.max_operating_stages is not None:
        add(("operating_stages", "operating stages N", count, limits.max_operating_stages,
             "<=", "dimensionless", None))
    if limits.max_parachute_stages is not None:
        add(("parachute_stages", "parachute stages M", d.parachute_stages,
             limits.max_parachute_stages, "<=", "dimensionless", None))
    dll = limits.design_limit_load
    for n in range(count):
        load, below, positive, area = _stage_descriptions(n + 1)
        # alpha = 1 would take infinite time (Eqs. 51, 55): below 1 - 1e-6 (beyond the 1e-9
        # slack of Constraint.met)
        out += (("design_limit_load", load, s.load[n], dll, "<=", "force", n + 1),
                ("alpha", below, s.alpha[n], 1.0 - 1e-6, "<=", "dimensionless", n + 1),
                ("alpha_min", positive, s.alpha[n], 0.0, ">=", "dimensionless", n + 1),
                ("drag_area", area, s.drag_area[n], 0.0, ">", "area", n + 1))
    for m in range(1, d.parachute_stages + 1):
        idx = [i for i, c in enumerate(d.parachute) if c == m]
        if len(idx) > 1:
            for i, j in zip(idx[:-1], idx[1:]):
                add(("increasing_drag_area", f"drag area grows within parachute stage {m} "
                     f"(stage {j + 1} over stage {i + 1})", s.drag_area[j], s.drag_area[i],
                     ">=", "area", j + 1))
            if limits.min_drag_area_ratio is not None:
                add(("min_drag_area_ratio", f"drag area ratio DAR, parachute stage {m}",
                     area_ratio([s.drag_area[i] for i in idx]), limits.min_drag_area_ratio,
                     ">=", "dimensionless", m))
    add(("final_q", "final dynamic pressure q_DRN", d.final_q, limits.final_q, "<=", "pressure",
         None))
    if limits.max_cutter_time is not None and count > 1:
        add(("max_cutter_time", "reefing cutter time t_DR(N-1)", d.cutter_time,
             limits.max_cutter_time, "<=", "time", None))
    if limits.max_time is not None:
        add(("max_time", "total time t_N", d.total_time, limits.max_time, "<=", "time", None))
    if limits.max_altitude_loss is not None:
        add(("max_altitude_loss", "altitude loss z_N", d.altitude_loss, limits.max_altitude_loss,
             "<=", "length", None))
    if limits.final_altitude is not None:
        add(("final_altitude", "final altitude ALT_0 - z_N", d.final_altitude,
             limits.final_altitude, ">=", "length", None))
    return out


def design_constraints(d) -> list:
    """Every constraint of the design ``d`` (Sec. IV) with its value, limit and margin."""
    return Judged(d).constraints()


class Judged:
    """The constraint rows of one design (:func:`constraint_rows`), their values read once:
    judged at once (:meth:`meets`), made :class:`Constraint` objects only when asked
    (:meth:`constraints`), with the same values either way.

    The rows' names, descriptions, senses and limits depend only on the structure (the
    problem's limits, N, the parachute assignment) and are made once for it
    (:class:`_Rows`); a design adds its values.
    """

    __slots__ = ("rows", "values", "limits", "unbounded")

    def __init__(self, d):
        s = d.stages
        self.rows = rows = _rows_of(_limits_of(d.problem), d.operating_stages,
                                    tuple(d.parachute))
        area = s.drag_area
        pool = [*rows.constants, *s.load, *s.alpha, *area, *rows.design_values(d),
                *[drag_area_ratio(pick(area)) for pick in rows.ratio_areas]]
        self.values, self.limits = rows.values(pool), rows.limits(pool)
        self.unbounded = None  # the sentence of the values that are not finite numbers
        # a sum is finite only where every term is (one that overflows only costs the
        # check of each value)
        if not math.isfinite(sum(self.values)) and not all(
                math.isfinite(v) if type(v) is float else is_finite(v) for v in self.values):
            self.unbounded = unbounded_verdict(undefined_stage(s.alpha, s.q_terminal,
                                                               s.q_disreef, area))

    def constraints(self) -> list:
        """The rows as :class:`Constraint` objects (new ones on every call)."""
        out = []
        new = object.__new__
        for fields, value, limit in zip(self.rows.fields, self.values, self.limits):
            # a Constraint made as its __init__ would, without the call (warm optimize calls)
            c = new(Constraint)
            c.__dict__ = own = fields.copy()
            own["value"], own["limit"] = value, limit
            if self.unbounded is not None and not (
                    math.isfinite(value) if type(value) is float else is_finite(value)):
                own["unbounded"] = self.unbounded
            out.append(c)
        return out

    def meets(self, rtol: float) -> bool:
        """Every row met within ``rtol`` relative to its limit (floored at 1); a strict
        bound (a drag area above 0) and a value that is not a finite number get no slack:
        as :attr:`Constraint.met` with ``rtol`` for :data:`CONSTRAINT_RTOL`."""
        if self.unbounded is not None:
            return False
        for sense, value, limit in zip(self.rows.senses, self.values, self.limits):
            if sense == ">":
                if not value - limit > 0.0:
                    return False
                continue
            margin = limit - value if sense == "<=" else value - limit
            if not margin >= -rtol * (limit if limit > 1.0 else -limit if limit < -1.0
                                      else 1.0):
                return False
        return True


#: the limits :func:`constraint_rows` reads
_LIMITS = ("max_operating_stages", "max_parachute_stages", "design_limit_load",
           "min_drag_area_ratio", "final_q", "max_cutter_time", "max_time",
           "max_altitude_loss", "final_altitude")
#: the design's own values :func:`constraint_rows` reads (besides the stage table)
_DESIGN_VALUES = ("final_q", "cutter_time", "total_time", "altitude_loss", "final_altitude")
#: a problem's :data:`_LIMITS`, as a tuple
_limits_of = operator.attrgetter(*_LIMITS)


class _Rows:
    """The rows of :func:`constraint_rows` for the designs of one structure: each row's
    :class:`Constraint` fields, and where its value and its limit are read from a design.

    A design's numbers are laid out in one list, the pool: the rows' constants, the stage
    table's load, alpha and drag area columns, the design's values the rows read (by
    name), the DARs of some stages' drag areas; ``values`` and ``limits`` pick each row's
    from it (``operator.itemgetter``).
    """

    def __init__(self, limits: tuple, count: int, parachute: tuple):
        rows = _probe_rows(limits, count, parachute)
        self.constants, picks = _placed(rows)
        places = [p for pair in picks for p in pair]
        self.attributes = _first_seen(where for kind, where in places if kind == "design")
        self.ratios = _first_seen(where for kind, where in places if kind == "ratio")
        pool = ([("constant", k) for k in range(len(self.constants))]
                + [(name, n) for name in ("load", "alpha", "drag_area") for n in range(count)]
                + [("design", a) for a in self.attributes]
                + [("ratio", r) for r in self.ratios])
        at = {p: i for i, p in enumerate(pool)}
        self.design_values = _getter(self.attributes)
        self.ratio_areas = [_picker(list(idx)) for idx in self.ratios]
        self.values = _picker([at[v] for v, _ in picks])
        self.limits = _picker([at[lim] for _, lim in picks])
        self.senses = tuple(row[4] for row in rows)
        self.fields = tuple({"name": name, "description": description, "value": None,
                             "limit": None, "sense": sense, "kind": kind, "stage": stage,
                             "unbounded": None}
                            for name, description, _, _, sense, kind, stage in rows)


def _placed(rows: list) -> tuple:
    """(constants, picks) of :func:`_probe_rows`: each row's (value, limit) as places, a
    number that is no place (a constant) given one, ("constant", its index in constants).
    """
    constants = []

    def place(x):
        if isinstance(x, tuple) and len(x) == 2 and isinstance(x[0], str):
            return x
        constants.append(x)
        return ("constant", len(constants) - 1)

    return constants, [(place(value), place(limit)) for _, _, value, limit, _, _, _ in rows]


def _first_seen(items) -> list:
    """``items`` without repeats, each where it first comes."""
    return list(dict.fromkeys(items))


def _probe_rows(limits: tuple, count: int, parachute: tuple) -> list:
    """:func:`constraint_rows` of a probe design whose numbers are their places, (kind,
    where): ("load" / "alpha" / "drag_area", stage index), ("design", property name),
    ("ratio", the stages whose DAR it is)."""
    from types import SimpleNamespace

    columns = {name: [(name, n) for n in range(count)] for name in ("load", "alpha",
                                                                   "drag_area")}
    probe = SimpleNamespace(
        stages=SimpleNamespace(**columns), operating_stages=count,
        parachute_stages=max(parachute) if parachute else 0, parachute=list(parachute),
        **{name: ("design", name) for name in _DESIGN_VALUES})
    return constraint_rows(probe, SimpleNamespace(**dict(zip(_LIMITS, limits))),
                           lambda places: ("ratio", tuple(n for _, n in places)))


def _getter(names):
    """A function of an object giving its attributes ``names`` (one at least), as a tuple."""
    if len(names) == 1:
        return lambda obj: (getattr(obj, names[0]),)
    return operator.attrgetter(*names)


def _picker(positions):
    """A function of a list giving its items at ``positions``, as a tuple."""
    if len(positions) == 1:
        return lambda pool: (pool[positions[0]],)
    return operator.itemgetter(*positions)


@functools.lru_cache(maxsize=256)
def _rows_of(limits: tuple, count: int, parachute: tuple) -> _Rows:
    return _Rows(limits, count, parachute)


def undefined_stage(alpha, q_terminal, q_disreef, drag_area) -> str | None:
    """Why a stage table stops being numbers: the first stage that never disreefs.

    Parameters
    ----------
    alpha, q_terminal, q_disreef, drag_area : sequence of float
        The stage table's columns, one entry per stage [-, psf, psf, ft^2].
    """
    for n in range(len(alpha)):
        a = alpha[n]
        if is_finite(a) and a >= 1.0:
            qt = q_terminal[n]
            towards = f" (it only approaches q_T = {number(qt, ',.1f', 'psf')})" \
                if is_finite(qt) and a == 1.0 else ""
            return (f"stage {n + 1} has alpha = {number(a, '.4g')} >= 1 and never reaches "
                    f"its disreef q{towards}")
        if not (is_finite(q_disreef[n]) and q_disreef[n] > 0.0):
            return (f"stage {n + 1} never reaches a positive disreef q (its drag area "
                    f"{number(drag_area[n], '.4g', 'ft^2')} cannot carry the load)"
                    if is_finite(drag_area[n]) else f"stage {n + 1} has no finite drag area")
    return None

def violation_text(c: Constraint) -> Message | str:
    if not is_finite(c.value):
        return unbounded_sentence(c.description, c.unbounded)
    return violation_message(c.description, c.value, c.limit, c.sense, c.kind, c.margin)

#: the sign a violated constraint's value stands in to its limit, by the constraint's sense
VIOLATED_SIGN = {"<=": ">", ">=": "<", ">": "<="}
#: the sentence of a violated constraint whose value is a number
VIOLATION = "{description}: {value:.6g} {sign} {limit:.6g} (by {by:.4g})"


def violation_message(description, value, limit, sense, kind, margin) -> Message:
    """:data:`VIOLATION` of a constraint (report units, renderable in SI).

    Parameters
    ----------
    description : str
        :attr:`Constraint.description`.
    value, limit, margin : float
        The design's value, the bound and the margin (negative), in the report's unit of
        ``kind``.
    sense : {"<=", ">=", ">"}
    kind : str
        Unit kind (see :mod:`recopt.units`).
    """
    return Message(VIOLATION, description=description, sign=VIOLATED_SIGN[sense],
                   value=Quantity(value, kind), limit=Quantity(limit, kind),
                   by=Quantity(abs(margin), kind))

def violation_format(description, sense, kind) -> str:
    """:data:`VIOLATION` of one constraint in report units as a ``str.format`` template of
    its value, limit and the margin's size (fields 0, 1, 2), to fill row by row on arrays:
    ``violation_format(d, s, k).format(v, l, abs(m)) == violation_message(d, v, l, s, k, m)``.
    """
    return VIOLATION.format(description=description.replace("{", "{{").replace("}", "}}"),
                            sign=VIOLATED_SIGN[sense], value=_Slot(0, kind),
                            limit=_Slot(1, kind), by=_Slot(2, kind))

class _Slot:
    """A quantity's place in :func:`violation_format`: its field, then its unit."""

    def __init__(self, index, kind):
        self.index, self.kind = index, kind

    def __format__(self, spec):
        return with_unit(f"{{{self.index}:{spec}}}", self.kind)

def unbounded_verdict(reason) -> str:
    """:attr:`Constraint.unbounded` of a value that is not a finite number: ``reason``
    (:func:`undefined_stage`), or an overflow."""
    return f"unbounded: {reason}" if reason else "not a finite number (overflow)"

def unbounded_sentence(description, unbounded) -> str:
    """The sentence of a violated constraint whose value is not a finite number."""
    return f"{description}: {unbounded or 'cannot be evaluated (not a finite number)'}"
