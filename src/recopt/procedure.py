"""The design procedure of Section IV, on a :class:`~recopt.problem.Problem`.

Order of the report's flow chart: feasibility of N against the staging constraints,
then alpha, then time and altitude against their constraints, every constraint with
its margin, the parachute stages, and the designer's relaxations (q0 backed off for a
chosen alpha, a different last alpha, q0 from an existing final canopy, a DAR-limited
last stage). All physics comes from :mod:`recopt.core.staging`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from recopt.core import staging
from recopt.core.bisection import bisect
from recopt.problem import Problem, ProblemError
from recopt.units import Message, Quantity, with_unit
from recopt.util.finite import is_finite, number, say

__all__ = [
    "Constraint",
    "Design",
    "VIOLATED_SIGN",
    "VIOLATION",
    "violation_message",
    "violation_format",
    "unbounded_verdict",
    "unbounded_sentence",
    "undefined_stage",
    "design",
    "evaluate",
    "minimum_operating_stages",
    "stage_count_table",
    "assign_parachute_stages",
    "STAGE_COLUMNS",
    "MAX_OPERATING_STAGES",
    "STAGING_CONSTRAINTS",
    "LIMIT_CONSTRAINTS",
    "CONSTRAINT_NAMES",
]

#: Most operating stages recopt builds a design for. A problem that needs more (Eq. 20
#: asks for 1e8 stages when DLL is barely above W_T X_S) is answered "needs N = ..."
#: without building its stage table; every loop over N stops here.
MAX_OPERATING_STAGES = 200

_RTOL = 1e-9  # relative slack when judging a constraint met (floating-point only)
CONSTRAINT_RTOL = _RTOL  #: the same slack, for evaluations of the constraints on arrays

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

#: stage-table column -> (kind of unit, header)
STAGE_COLUMNS = {
    "stage": ("dimensionless", "stage"),
    "parachute": ("dimensionless", "chute"),
    "alpha": ("dimensionless", "alpha"),
    "drag_area": ("area", "CDS"),
    "q_start": ("pressure", "q start"),
    "q_terminal": ("pressure", "q term"),
    "q_disreef": ("pressure", "q disreef"),
    "load": ("force", "load"),
    "dt": ("time", "dt"),
    "t": ("time", "t"),
    "dz": ("length", "dz"),
    "z": ("length", "z"),
}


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
        if not is_finite(self.value):
            return False
        if self.sense == ">":
            return self.margin > 0.0
        return self.margin >= -_RTOL * max(1.0, abs(self.limit))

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


@dataclass
class Design:
    """A preliminary design and its verdicts, in the report's units.

    Attributes
    ----------
    problem : Problem
        The problem it answers.
    q0 : float
        Deployment dynamic pressure used. [psf]
    stages : staging.StageSequence
        The stage table (floats).
    parachute : list of int
        Parachute stage (1-based) of each operating stage.
    constraints : list of Constraint
        Every constraint of the problem, with its margin.
    notes : list of str
        What the procedure did, step by step, with equation numbers.
    diagnosis : list of str
        For an infeasible design: what would have to change.
    required_stages : float
        Real N from Eq. (20) with alpha = 1 (Appendix iteration with payload drag).
    minimum_stages : int
        The fewest whole operating stages that can reach q_F.
    """

    problem: Problem
    q0: float
    stages: staging.StageSequence
    parachute: list
    constraints: list = field(default_factory=list)
    notes: list = field(default_factory=list)
    diagnosis: list = field(default_factory=list)
    required_stages: float = float("nan")
    minimum_stages: int = 0
    method: str = "equal alpha"
    #: opening loads from the inflation (recopt.inflation.InflationLoads), when modelled
    inflation: object = None

    # -- derived quantities -------------------------------------------------
    @property
    def operating_stages(self) -> int:
        """N."""
        return self.stages.stages

    @property
    def parachute_stages(self) -> int:
        """M."""
        return max(self.parachute) if self.parachute else 0

    @property
    def stages_per_parachute(self) -> list:
        """N_m of each parachute stage."""
        return [self.parachute.count(m) for m in range(1, self.parachute_stages + 1)]

    @property
    def density(self) -> float:
        """Design density rho. [slug/ft^3]"""
        return self.problem.density

    @property
    def total_time(self) -> float:
        """t_N (NaN for a design without stages). [s]"""
        return float(self.stages.t[-1]) if self.stages.t else math.nan

    @property
    def altitude_loss(self) -> float:
        """z_N (NaN for a design without stages). [ft]"""
        return float(self.stages.z[-1]) if self.stages.z else math.nan

    @property
    def final_q(self) -> float:
        """q_DRN (NaN for a design without stages). [psf]"""
        return float(self.stages.q_disreef[-1]) if self.stages.q_disreef else math.nan

    @property
    def final_altitude(self) -> float:
        """ALT_0 - z_N. [ft]"""
        return self.problem.deployment_altitude - self.altitude_loss

    @property
    def cutter_delays(self) -> list:
        """Reefing cutter delay of each reefed stage, from its parachute's deployment [s].

        None for the last operating stage of each parachute stage (no cutter).
        """
        out, start = [], 0.0
        for n in range(self.operating_stages):
            m = self.parachute[n]
            last_of_chute = n == self.operating_stages - 1 or self.parachute[n + 1] != m
            out.append(None if last_of_chute else float(self.stages.t[n]) - start)
            if last_of_chute:
                start = float(self.stages.t[n])
        return out

    @property
    def cutter_time(self) -> float:
        """Longest reefing cutter delay; t_DR(N-1) for one parachute stage. [s]"""
        delays = [d for d in self.cutter_delays if d is not None]
        return max(delays) if delays else 0.0

    @property
    def ideal_time(self) -> float:
        """t_min, the N -> infinity limit (Sec. IV.B). [s]"""
        return self._ideal(staging.ideal_time)

    @property
    def ideal_altitude_loss(self) -> float:
        """z_min, the N -> infinity limit (Sec. IV.B). [ft]"""
        return self._ideal(staging.ideal_altitude_loss)

    def _ideal(self, fn):
        p = self.problem
        xs = max(p.shock_factors(self.operating_stages)) if self.operating_stages \
            else p.max_shock_factor
        with np.errstate(all="ignore"):  # out of reach: NaN, which the output words
                return float(fn(self.q0, p.final_q, p.weight, p.design_limit_load, xs, p.density,
                            p.gravity, p.payload_drag_area))

    @property
    def feasible(self) -> bool:
        """True if every constraint is met."""
        return all(c.met for c in self.constraints)

    @property
    def staging_met(self) -> bool:
        """True if every staging constraint (:data:`STAGING_CONSTRAINTS`) is met."""
        return all(c.met for c in self.constraints if c.name in STAGING_CONSTRAINTS)

    @property
    def violations(self) -> list:
        """One sentence per violated constraint."""
        return [_violation_text(c) for c in self.constraints if not c.met]

    # -- tables -------------------------------------------------------------
    def rows(self) -> list:
        """The stage table as a list of dicts (report units)."""
        s = self.stages
        rows = []
        for n in range(self.operating_stages):
            rows.append({
                "stage": n + 1,
                "parachute": self.parachute[n],
                "alpha": float(s.alpha[n]),
                "drag_area": float(s.drag_area[n]),
                "q_start": float(s.q_start[n]),
                "q_terminal": float(s.q_terminal[n]),
                "q_disreef": float(s.q_disreef[n]),
                "load": float(s.load[n]),
                "dt": float(s.dt[n]),
                "t": float(s.t[n]),
                "dz": float(s.dz[n]),
                "z": float(s.z[n]),
                "cutter_delay": self.cutter_delays[n],
            })
        return rows

    @property
    def table(self):
        """The stage table as a pandas DataFrame (report units; see STAGE_COLUMNS)."""
        import pandas as pd

        return pd.DataFrame(self.rows()).set_index("stage")

    def to_dict(self, units: str = "report") -> dict:
        """The JSON object of ``recopt design --json``."""
        from recopt.records import design_to_dict

        return design_to_dict(self, units)


def _violation_text(c: Constraint) -> Message | str:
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


# ---------------------------------------------------------------------------
# Staging feasibility (Sec. IV, first step)
# ---------------------------------------------------------------------------


def _uniform_xs(problem: Problem, stages: int | None = None):
    if stages is not None:
        xs = problem.shock_factors(stages)
        return xs[0] if all(x == xs[0] for x in xs) else None
    return problem.uniform_shock_factor


def minimum_operating_stages(problem: Problem) -> tuple:
    """Real and whole minimum N for the problem, with alpha = 1.

    Returns
    -------
    (float, int, str)
        N from Eq. (20) (with payload drag the closed form of the Appendix's
        recursion, :func:`recopt.core.staging.load_limited_stage_count`; inf when no number
        of stages reaches q_F), the fewest whole stages whose alpha can be below 1 (0
        when none), and a note. The whole N may exceed :data:`MAX_OPERATING_STAGES`.
    """
    p = problem
    xs = p.max_shock_factor
    if not is_finite(staging.stall_q(p.weight, p.design_limit_load, xs, p.payload_drag_area)):
        return math.inf, 0, "W_T X_S >= DLL: no load-limited stage decelerates"
    n_real = float(staging.load_limited_stage_count(p.deployment_q, p.final_q, p.weight,
                                                    p.design_limit_load, xs,
                                                    p.payload_drag_area))
    if not is_finite(n_real):
        q_stall = staging.stall_q(p.weight, p.design_limit_load, xs, p.payload_drag_area)
        return math.inf, 0, (
            f"with payload drag {number(p.payload_drag_area, 'g', 'ft^2')}, load-limited "
            f"stages (alpha -> 1) approach q = {number(q_stall, ',.4g', 'psf')} and never "
            f"reach q_F = {number(p.final_q, 'g', 'psf')} (their opening load grows with the "
            "payload's drag faster than they decelerate)")
    n_min = math.floor(n_real) + 1 if n_real.is_integer() else math.ceil(n_real)
    if p.payload_drag_area == 0.0:
        note = (f"Eq. (20) with alpha = 1: N = ln(q_F/q0) / ln(W_T X_S/DLL) = "
                f"{_count_text(n_real)}; at least {_count_text(n_min)} operating stages")
    else:
        note = Message("Appendix recursion with alpha = 1 (payload drag {area:g}) in closed "
                       "form: N = {n_real}; q_F/q0 = {ratio:.4g}; at least {n_min} operating "
                       "stages", area=Quantity(p.payload_drag_area, "area"),
                       n_real=_count_text(n_real), ratio=p.final_q / p.deployment_q,
                       n_min=_count_text(n_min))
    return n_real, n_min, note


def _count_text(n) -> str:
    """A stage count as people read it: 6.53, 7, or 1.2e8 beyond the cap."""
    if n > MAX_OPERATING_STAGES:
        return number(n, ".2g")
    return str(n) if isinstance(n, int) else number(n, ".2f")


def _unreachable(p: Problem, n_real: float, n_min: int) -> list:
    """Why no design of at most MAX_OPERATING_STAGES stages can reach q_F (or [])."""
    if n_min == 0 and p.payload_drag_area > 0.0:
        xs = p.max_shock_factor
        q_stall = staging.stall_q(p.weight, p.design_limit_load, xs, p.payload_drag_area)
        dll_min = p.weight * xs - p.final_q * p.payload_drag_area * (xs - 1.0)
        return [Message("no number of load-limited stages reaches q_F = {q_f:g}: with the "
                        "payload's drag they stall at q = {q_stall:,.4g} ((W_T X_S - DLL) / "
                        "((C_D S)_M/S (X_S - 1))); q_F above that, or DLL above {dll:,.0f}, is "
                        "needed", q_f=Quantity(p.final_q, "pressure"),
                        q_stall=Quantity(q_stall, "pressure"),
                        dll=Quantity(dll_min, "force"))]
    if n_min > MAX_OPERATING_STAGES:
        return [f"needs N = {_count_text(n_min)} operating stages (Eq. 20 with alpha = 1), "
                f"beyond recopt's {MAX_OPERATING_STAGES}: DLL is too close to W_T X_S for the "
                "ratio q_F/q0; raise DLL or q_F, or lower q0"]
    return []


def _no_stage_design(p: Problem, n_real: float, n_min: int, notes, lines) -> Design:
    """The answer for a problem no design of at most MAX_OPERATING_STAGES stages meets."""
    if n_min == 0:
        xs = p.max_shock_factor
        q_stall = staging.stall_q(p.weight, p.design_limit_load, xs, p.payload_drag_area)
        con = Constraint("final_q", "lowest q load-limited stages reach (alpha -> 1)",
                         q_stall, p.final_q, "<=", "pressure")
    else:
        con = Constraint("operating_stages", "operating stages N needed (Eq. 20, alpha -> 1)",
                         float(n_min), float(MAX_OPERATING_STAGES if p.max_operating_stages
                                             is None else min(p.max_operating_stages,
                                                              MAX_OPERATING_STAGES)),
                         "<=", "dimensionless")
    d = Design(problem=p, q0=p.deployment_q, stages=staging.StageSequence(), parachute=[],
               constraints=[con], notes=list(notes), diagnosis=list(lines),
               required_stages=n_real, minimum_stages=n_min, method="none")
    return d


# ---------------------------------------------------------------------------
# Evaluation of a fully specified design
# ---------------------------------------------------------------------------


def assign_parachute_stages(drag_areas, min_drag_area_ratio, stages_per_parachute=None,
                            max_parachute_stages=None) -> list:
    """Parachute stage (1-based) of each operating stage.

    With ``stages_per_parachute`` given, stages are assigned in order; otherwise as many
    consecutive stages as the DAR allows share a parachute (greedy, which gives the
    fewest parachute stages for increasing drag areas; Eqs. 25-33). If that needs more
    than ``max_parachute_stages``, the last allowed parachute stage takes all remaining
    operating stages (and the DAR check then reports the violation, as the report's
    single-parachute examples do).
    """
    n = len(drag_areas)
    if stages_per_parachute is not None:
        out = []
        for m, count in enumerate(stages_per_parachute, start=1):
            out += [m] * count
        return out
    if min_drag_area_ratio is None:
        return [1] * n
    out, m, first = [], 1, None
    for area in drag_areas:
        if first is None:
            first = area
        elif area <= 0 or first / area < min_drag_area_ratio * (1 - _RTOL) or area < first:
            m += 1
            first = area
        out.append(m)
    if max_parachute_stages is not None and m > max_parachute_stages:
        out = [min(c, max_parachute_stages) for c in out]
    return out


def evaluate(problem: Problem, q0, alphas, drag_areas=None, stages_per_parachute=None,
             notes=(), method="design", *, checked=True) -> Design:
    """Evaluate a fully specified design and check every constraint.

    Parameters
    ----------
    problem : Problem
    q0 : float
        Deployment dynamic pressure. [psf]
    alphas : sequence of float
        alpha of each stage.
    drag_areas : sequence, optional
        Drag area of each stage [ft^2]; None entries take the load-limited maximum.
    stages_per_parachute : sequence of int, optional
        N_m of each parachute stage; default by the DAR (greedy).
    checked : bool
        False: the stages only, without the constraints (for an iteration that evaluates
        designs only to size the next one).
    """
    p = problem
    n = len(alphas)
    with np.errstate(all="ignore"):  # a stage that never disreefs: NaN, judged below
        seq = staging.stage_sequence(
            np.float64(q0), [float(a) for a in alphas], p.weight, p.design_limit_load,
            p.shock_factors(n), p.density, p.gravity, p.payload_drag_area,
            None if drag_areas is None else list(drag_areas),
        )
    for name in ("alpha", "drag_area", "q_start", "q_terminal", "q_disreef", "load",
                 "load_limited_drag_area", "dt", "t", "dz", "z"):
        setattr(seq, name, [float(v) for v in getattr(seq, name)])
    if stages_per_parachute is not None and sum(stages_per_parachute) != n:
        raise ProblemError("[design] stages_per_parachute", list(stages_per_parachute),
                           f"must add up to the {n} operating stages", p.source)
    chute = assign_parachute_stages(seq.drag_area, p.min_drag_area_ratio, stages_per_parachute,
                                    p.max_parachute_stages)
    d = Design(problem=p, q0=float(q0), stages=seq, parachute=chute, notes=list(notes),
               method=method)
    if checked:
        d.constraints = design_constraints(d)
    return d


def design_constraints(d: Design) -> list:
    """Every constraint of the design ``d`` (Sec. IV) with its value, limit and margin."""
    p, s = d.problem, d.stages
    out = []
    add = out.append
    if p.max_operating_stages is not None:
        add(Constraint("operating_stages", "operating stages N", d.operating_stages,
                       p.max_operating_stages, "<=", "dimensionless"))
    if p.max_parachute_stages is not None:
        add(Constraint("parachute_stages", "parachute stages M", d.parachute_stages,
                       p.max_parachute_stages, "<=", "dimensionless"))
    for n in range(d.operating_stages):
        add(Constraint("design_limit_load", f"opening load, stage {n + 1}", s.load[n],
                       p.design_limit_load, "<=", "force", n + 1))
        # alpha = 1 would take infinite time (Eqs. 51, 55): below 1 - 1e-6 (beyond the 1e-9
        # slack of Constraint.met)
        add(Constraint("alpha", f"alpha, stage {n + 1} (must be below 1)", s.alpha[n],
                       1.0 - 1e-6, "<=", "dimensionless", n + 1))
        add(Constraint("alpha_min", f"alpha, stage {n + 1} (must not be negative)", s.alpha[n],
                       0.0, ">=", "dimensionless", n + 1))
        add(Constraint("drag_area", f"drag area, stage {n + 1} (must be above 0)",
                       s.drag_area[n], 0.0, ">", "area", n + 1))
    for m in range(1, d.parachute_stages + 1):
        idx = [i for i, c in enumerate(d.parachute) if c == m]
        areas = [s.drag_area[i] for i in idx]
        if len(areas) > 1:
            for i, j in zip(idx[:-1], idx[1:]):
                add(Constraint("increasing_drag_area",
                               f"drag area grows within parachute stage {m} (stage {j + 1} "
                               f"over stage {i + 1})", s.drag_area[j], s.drag_area[i], ">=",
                               "area", j + 1))
            if p.min_drag_area_ratio is not None:
                add(Constraint("min_drag_area_ratio", f"drag area ratio DAR, parachute stage {m}",
                               min(areas) / max(areas), p.min_drag_area_ratio, ">=",
                               "dimensionless", m))
    add(Constraint("final_q", "final dynamic pressure q_DRN", d.final_q, p.final_q, "<=",
                   "pressure"))
    if p.max_cutter_time is not None and d.operating_stages > 1:
        add(Constraint("max_cutter_time", "reefing cutter time t_DR(N-1)", d.cutter_time,
                       p.max_cutter_time, "<=", "time"))
    if p.max_time is not None:
        add(Constraint("max_time", "total time t_N", d.total_time, p.max_time, "<=", "time"))
    if p.max_altitude_loss is not None:
        add(Constraint("max_altitude_loss", "altitude loss z_N", d.altitude_loss,
                       p.max_altitude_loss, "<=", "length"))
    if p.final_altitude is not None:
        add(Constraint("final_altitude", "final altitude ALT_0 - z_N", d.final_altitude,
                       p.final_altitude, ">=", "length"))
    reason = undefined_stage(s.alpha, s.q_terminal, s.q_disreef, s.drag_area)
    for c in out:
        if not is_finite(c.value):
            c.unbounded = unbounded_verdict(reason)
    return out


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


# ---------------------------------------------------------------------------
# The procedure
# ---------------------------------------------------------------------------


#: |fn| beyond which the sign of a root's function is taken as settled: rounding moves
#: the logarithms _root is given by about 1e-15
_SETTLED = 1e-12


def _root(fn, lo, hi, tol=1e-13):
    """Root of a monotone function on [lo, hi] (fn(lo), fn(hi) of opposite sign).

    The bisection's answer, found with fewer evaluations of ``fn``: a few steps of the
    Illinois method first bracket the root between points where ``fn`` is evaluated and
    clearly nonzero, and the bisection then decides every trial outside that bracket by
    monotonicity, without evaluating ``fn`` there. The trials, and so the result, are
    those of the plain bisection.
    """
    f_lo = fn(lo)
    lo_positive = f_lo > 0
    known_lo, known_hi = _settled_bracket(fn, lo, hi, f_lo)

    def lo_side(x):
        if x <= known_lo:
            return True
        if x >= known_hi:
            return False
        return (fn(x) > 0) == lo_positive

    return bisect(lo_side, lo, hi, xtol=tol, rtol=tol).middle


def _settled_bracket(fn, lo, hi, f_lo, steps=12):
    """(a, b): fn has lo's sign at and below a, hi's at and above b (lo, hi at worst).

    Illinois steps from [lo, hi] to a point where |fn| <= _SETTLED, then one trial each
    side of it, a few times that far by the secant's slope; a point counts only where
    |fn| > _SETTLED, so that its sign is not rounding's. Where ``fn`` fails or is not
    finite (the bisection itself may never try that point) the bracket stays as it is.
    """

    def value(x):
        try:
            fx = fn(x)
        except (ArithmeticError, ValueError):
            return None
        return fx if math.isfinite(fx) else None

    f_hi = value(hi)
    if f_hi is None or not math.isfinite(f_lo) or (f_lo > 0) == (f_hi > 0):
        return lo, hi
    known = [lo, hi]
    a, fa, b, fb, last = lo, f_lo, hi, f_hi, 0
    slope = (f_hi - f_lo) / (hi - lo)

    def classify(x, fx):
        if abs(fx) > _SETTLED:
            side = 0 if (fx > 0) == (f_lo > 0) else 1
            known[side] = max(known[0], x) if side == 0 else min(known[1], x)

    for _ in range(steps):
        c = (a * fb - b * fa) / (fb - fa)
        if not a < c < b:
            return known[0], known[1]
        fc = value(c)
        if fc is None:
            return known[0], known[1]
        classify(c, fc)
        if abs(fc) <= _SETTLED:
            width = 8.0 * _SETTLED / abs(slope)
            for x in (c - width, c + width):
                fx = value(x) if known[0] < x < known[1] else None
                if fx is not None:
                    classify(x, fx)
            break
        slope = (fc - fa) / (c - a) if (fc > 0) == (f_lo > 0) else (fb - fc) / (b - c)
        if (fc > 0) == (f_lo > 0):
            a, fa = c, fc
            if last == 1:
                fb *= 0.5
            last = 1
        else:
            b, fb = c, fc
            if last == -1:
                fa *= 0.5
            last = -1
    return known[0], known[1]


def final_q_load_limited(problem, q0, alphas, shock_factors=None):
    """q_DRN of load-limited stages (Appendix product q0 K1...KN).

    ``shock_factors``: X_S of these stages when they are the first ones of a longer
    design (default the problem's, one per alpha).
    """
    p = problem
    q = q0
    xs_all = p.shock_factors(len(alphas)) if shock_factors is None else shock_factors
    for a, xs in zip(alphas, xs_all):
        q = q * staging.decay_factor(a, q, p.weight, p.design_limit_load, xs, p.payload_drag_area)
    return q


def _solve_equal_alpha(problem, q0, stages):
    """Equal alpha that takes load-limited stages from q0 exactly to q_F."""
    p = problem
    xs = _uniform_xs(p, stages)
    if p.payload_drag_area == 0.0 and xs is not None:
        return float(staging.equal_alpha(q0, p.final_q, stages, p.weight, xs, p.design_limit_load))
    target = math.log(p.final_q)
    return _root(lambda a: math.log(final_q_load_limited(p, q0, [a] * stages)) - target,
                   0.0, 1.0 - 1e-15)


def _solve_reefed_alpha(problem, q0, stages, last_alpha):
    """Equal alpha of the first N-1 load-limited stages that, followed by ``last_alpha``,
    ends exactly at q_F (alpha -> 1, or 0, where q_F is out of reach either way: the
    constraints then say so)."""
    target = math.log(problem.final_q)
    return _root(lambda a: math.log(final_q_load_limited(
        problem, q0, [a] * (stages - 1) + [last_alpha])) - target, 0.0, 1.0 - 1e-15)


def _alphas_from_options(problem, stages):
    """The designer's alpha list, with None where it is still to be solved."""
    opt = problem.design
    a = opt.alpha
    if a is None:
        alphas = [None] * stages
    elif isinstance(a, tuple):
        expected = (stages - 1, stages) if opt.last_alpha is not None else (stages,)
        if len(a) not in expected:
            raise ProblemError("[design] alpha", list(a),
                               f"give one alpha or one per stage ({stages} stages"
                               + (", or one per reefed stage when last_alpha is set)"
                                  if opt.last_alpha is not None else ")"), problem.source)
        alphas = list(a) + ([None] if len(a) == stages - 1 else [])
    else:
        alphas = [a] * stages
    if opt.last_alpha == "final":
        alphas[-1] = "final"
    elif opt.last_alpha is not None:
        alphas[-1] = opt.last_alpha
    return alphas


def design(problem: Problem, stages: int | None = None, *, checked: bool = True) -> Design:
    """Carry out the report's design procedure (Section IV) on ``problem``.

    Parameters
    ----------
    problem : Problem
    stages : int, optional
        Operating stages N (at most :data:`MAX_OPERATING_STAGES`); overrides ``[design]
        operating_stages``, and the file's ``stages_per_parachute`` when that does not
        add up to it (the stages are then assigned by the DAR, as the optimizer does).
        Default: the fewest that reach q_F (Eq. 20, or its payload-drag form).
    checked : bool
        False: the stages only, without constraints or diagnosis (the computed-load
        iteration designs many times and checks the last design only).

    Returns
    -------
    Design
        Feasible or not; never raises for an infeasible problem (that is an answer).
        A problem that needs more than :data:`MAX_OPERATING_STAGES` stages, or that no
        number of stages can take to q_F, gives a design without stages whose verdict
        says so.
    """
    if problem.computed_shock_factor or problem.inflation is not None:
        from recopt import inflation

        if problem.computed_shock_factor:
            return inflation.computed_design(problem, stages)
        plain = design(problem.with_values(inflation=None), stages)
        return inflation.attach(plain, inflation.opening_loads(plain, problem.inflation), problem)
    p = problem
    n_real, n_min, note = minimum_operating_stages(p)
    notes = [note]
    if n_min == 0 and not is_finite(staging.stall_q(p.weight, p.design_limit_load,
                                                    p.max_shock_factor, p.payload_drag_area)):
        raise ProblemError("[limits] design_limit_load", p.design_limit_load,
                           f"W_T X_S = {p.weight * p.max_shock_factor:g} lbf is not below DLL:"
                           " no load-limited stage can decelerate; DLL must exceed W_T X_S",
                           p.source)
    n, spp = _chosen_stages(p, stages, notes)
    lines = _unreachable(p, n_real, n_min)
    if n is None:
        if lines:
            return _no_stage_design(p, n_real, n_min, notes, lines)
        n = n_min
    diagnosis = lines + _stage_count_diagnosis(p, n, n_real, n_min)
    alphas = _alphas_from_options(p, n)
    if p.design.drag_areas == "load":
        q0, alphas, areas = _load_limited(p, n, alphas, notes)
        method = "equal alpha" if p.design.alpha is None else "designer's alpha"
    else:
        q0 = p.deployment_q
        alphas, areas, method = _given_areas(p, q0, n, alphas, notes)
    d = evaluate(p, q0, alphas, areas, spp, notes, method, checked=checked)
    d.required_stages, d.minimum_stages = n_real, n_min
    if checked:
        d.diagnosis = diagnosis + _diagnose(d)
    return d


def _chosen_stages(p, stages, notes):
    """(N or None, stages_per_parachute) from ``--stages`` and ``[design]``, checked."""
    opt = p.design
    for key, value in (("--stages", stages), ("[design] operating_stages",
                                              opt.operating_stages)):
        if value is not None and value > MAX_OPERATING_STAGES:
            raise ProblemError(key, value, f"at most {MAX_OPERATING_STAGES} operating stages",
                               p.source)
    n = stages or opt.operating_stages
    if opt.operating_stages and not stages:
        notes.append(f"N = {n} chosen by the designer ([design] operating_stages)")
    spp = opt.stages_per_parachute
    if spp is not None and n is None:
        n = sum(spp)
    elif spp is not None and stages and sum(spp) != stages:
        notes.append(f"stages_per_parachute = {list(spp)} of the file replaced (N = {stages}): "
                     "parachute stages assigned by the DAR")
        spp = None
    if isinstance(opt.drag_areas, tuple) and len(opt.drag_areas) != (n or len(opt.drag_areas)):
        raise ProblemError("[design] drag_areas", list(opt.drag_areas),
                           f"give one drag area per operating stage ({n})", p.source)
    if n is None and isinstance(opt.drag_areas, tuple):
        n = len(opt.drag_areas)
    return n, spp


def _stage_count_diagnosis(p, n, n_real, n_min) -> list:
    """What the stage count N lacks: more than max_operating_stages needed, or too few."""
    if p.max_operating_stages is not None and 0 < n_min <= MAX_OPERATING_STAGES \
            and n_min > p.max_operating_stages:
        return too_many_stages(p, n_real, n_min)
    if 0 < n_min <= MAX_OPERATING_STAGES and n < n_min:
        return [f"N = {n} operating stages cannot reach q_F = "
                f"{number(p.final_q, 'g', 'psf')}: at least {n_min} are needed "
                "(Eq. 20 with alpha = 1)"]
    return []


def _load_limited(p, n, alphas, notes):
    """(q0, alphas, areas) of load-limited stages: q0 as [design] deployment_q asks, the
    alphas still to be solved (None, "final") solved so that the stages reach q_F."""
    q0, areas = _deployment_q(p, n, alphas, notes)
    if n > 1 and alphas[-1] == "final" and all(a is None for a in alphas[:-1]):
        alphas = [None] * n  # the equal alpha ends at q_F exactly: the last is "final"
    if all(a is None for a in alphas):
        a = _solve_equal_alpha(p, q0, n)
        alphas = [a] * n
        notes.append(f"equal alpha = {a:.4f} from Eq. (19) with N = {n}")
    elif n > 1 and all(a is None for a in alphas[:-1]) and isinstance(alphas[-1], float):
        a = _solve_reefed_alpha(p, q0, n, alphas[-1])
        alphas = [a] * (n - 1) + [alphas[-1]]
        notes.append(f"equal alpha = {a:.4f} of the {n - 1} reefed stages, solved so that "
                     f"with the last alpha_N = {alphas[-1]:g} q_DRN = q_F (Eq. 19)")
    if alphas[-1] in ("final", None):
        seq = staging.stage_sequence(q0, [a if isinstance(a, float) else 0.5 for a in alphas],
                                     p.weight, p.design_limit_load, p.shock_factors(n),
                                     p.density, p.gravity, p.payload_drag_area, areas)
        q_s, q_t = float(seq.q_start[-1]), float(seq.q_terminal[-1])
        # a last stage whose terminal q is its opening q cannot change q: no alpha ends it
        # at q_F, and alpha 1 (it never disreefs, q_DRN = q_T) is the verdict's infeasible
        a_n = 1.0 if q_s == q_t else float(staging.alpha_for_final_q(q_s, q_t, p.final_q))
        alphas[-1] = a_n
        notes.append(f"last alpha_N = {a_n:.5f}, solved so that q_DRN = q_F "
                     "(Eqs. 12 and 18 solved for the last alpha)")
    return q0, alphas, areas


def _deployment_q(p, n, alphas, notes):
    """(q0, areas): the q0 of [design] deployment_q, and the existing canopy's area last
    when q0 is backed off to it (None: every area load-limited)."""
    opt = p.design
    q0, areas = p.deployment_q, None
    if opt.deployment_q == "alpha":
        numeric = [a for a in alphas if isinstance(a, float)]
        if len(numeric) != n:
            raise ProblemError("[design] last_alpha", opt.last_alpha,
                               'deployment_q = "alpha" needs a number for every alpha '
                               '(last_alpha cannot be "final")', p.source)
        q0 = _q0_for_final(p, alphas)
        notes.append(Message("q0 backed off to {q0:.2f} so that alphas {alphas} reach "
                             "q_F = {q_f:g} (Eq. 19 solved for q0)",
                             q0=Quantity(q0, "pressure"),
                             alphas=", ".join(f"{a:g}" for a in alphas),
                             q_f=Quantity(p.final_q, "pressure")))
    elif opt.deployment_q == "final_drag_area":
        reefed = alphas[:-1]
        if any(not isinstance(a, float) for a in reefed):
            raise ProblemError("[design] alpha", opt.alpha,
                               'deployment_q = "final_drag_area" needs the alphas of the '
                               "reefed stages", p.source)
        q0 = _q0_for_last_area(p, reefed, p.final_drag_area)
        areas = [None] * (n - 1) + [p.final_drag_area]
        notes.append(Message("q0 backed off to {q0:.2f} so that the last stage is the "
                             "existing {area:g} canopy (Eq. 16 solved for q0)",
                             q0=Quantity(q0, "pressure"),
                             area=Quantity(p.final_drag_area, "area")))
    return q0, areas


def _given_areas(p, q0, n, alphas, notes):
    """(alphas, areas, method) of drag areas fixed by [design] drag_areas ("dar" or a list),
    flown by their cutter times when the design is given by its hardware."""
    opt = p.design
    if opt.drag_areas == "dar":
        areas = _dar_limited_areas(p, q0, n)
        notes.append(Message(
            "DAR-limited drag areas: stage 1 load-limited {first:.3f}, last stage "
            "{first:.3f~}/{dar:g} = {last:.3f} (Sec. IV.C)",
            first=Quantity(areas[0], "area"), dar=p.min_drag_area_ratio,
            last=Quantity(areas[-1], "area")))
    else:
        areas = list(opt.drag_areas)
        notes.append("drag areas chosen by the designer ([design] drag_areas)")
    if opt.hardware:
        return _alphas_for_cutter_times(p, q0, areas, opt.cutter_times, notes), areas, "hardware"
    method = "DAR-limited" if opt.drag_areas == "dar" else "designer's drag areas"
    return _alphas_for_areas(p, q0, areas, alphas, notes), areas, method


def _q0_for_final(p, alphas):
    """q0 that load-limited stages with ``alphas`` take exactly to q_F."""
    xs = _uniform_xs(p, len(alphas))
    if p.payload_drag_area == 0.0 and xs is not None:
        return float(staging.deployment_q_for_alphas(p.final_q, alphas, p.weight, xs,
                                                     p.design_limit_load))
    target = math.log(p.final_q)
    return math.exp(_root(
        lambda lq: math.log(final_q_load_limited(p, math.exp(lq), alphas)) - target,
        math.log(p.final_q), math.log(p.final_q) + 60.0))


def _q0_for_last_area(p, reefed_alphas, area):
    """q0 whose reefed stages open the last stage with load-limited area ``area``."""
    n = len(reefed_alphas) + 1
    xs_last = p.shock_factors(n)[-1]
    q_open = p.design_limit_load / (xs_last * area + p.payload_drag_area)  # Eq. (16)/(Appendix)
    if not reefed_alphas:
        return q_open
    target = math.log(q_open)
    return math.exp(_root(
        lambda lq: math.log(final_q_load_limited(p, math.exp(lq), reefed_alphas,
                                                  p.shock_factors(n)[:-1])) - target,
        math.log(q_open), math.log(q_open) + 60.0))


def _dar_limited_areas(p, q0, n):
    if p.min_drag_area_ratio is None:
        raise ProblemError('[design] drag_areas', "dar",
                           "needs [limits] min_drag_area_ratio", p.source)
    first = float(staging.load_limited_drag_area(q0, p.design_limit_load, p.shock_factors(n)[0],
                                                 p.payload_drag_area))
    last = first / p.min_drag_area_ratio
    if p.final_drag_area is not None:
        last = min(last, p.final_drag_area)
    if n == 1:
        return [first]
    return [first * (last / first) ** (k / (n - 1)) for k in range(n)]


def _alphas_for_areas(p, q0, areas, alphas, notes):
    """Alphas when drag areas are fixed: disreef at the next stage's load limit."""
    n = len(areas)
    xs = p.shock_factors(n)
    out, q = [], q0
    for k in range(n):
        qt = float(staging.terminal_q(p.weight, areas[k], p.payload_drag_area))
        given = alphas[k]
        if isinstance(given, float):
            a = given
        elif k < n - 1:
            q_next = p.design_limit_load / (xs[k + 1] * areas[k + 1] + p.payload_drag_area)
            with np.errstate(all="ignore"):  # q_T = q: no alpha disreefs there (NaN)
                a = float(staging.alpha_from_q(np.float64(q), qt, q_next))
            if -1e-12 < a < 0.0:  # q_next = q (equal areas): rounding, not a negative alpha
                a = 0.0
            notes.append(Message("alpha_{k} = {a}: disreef at q = {q:.2f}, where stage "
                                 "{next} opens at the design limit load", k=k + 1,
                                 a=say(a, ".4f", otherwise="none"),
                                 q=Quantity(q_next, "pressure"), next=k + 2))
        else:
            with np.errstate(all="ignore"):
                a = float(staging.alpha_for_final_q(np.float64(q), qt, p.final_q))
            notes.append(f"alpha_{k + 1} = {say(a, '.4f', otherwise='none')}, solved so that "
                         "q_DRN = q_F")
        out.append(a)
        with np.errstate(all="ignore"):
            q = float(staging.disreef_q(np.float64(q), qt, a))
    return out


def _alphas_for_cutter_times(p, q0, areas, cutter_times, notes):
    """Alphas of a design given by its hardware, measured on the closed-form flight.

    Each reefed stage lasts until its cutter fires (``cutter_times``, from deployment
    [s]), so its alpha is Eq. (51) solved for alpha over that duration; the last stage
    runs until q_F (alpha 0 if q is already at or below q_F when it opens).
    """
    n = len(areas)
    out, q, t = [], q0, 0.0
    for k in range(n):
        qt = float(staging.terminal_q(p.weight, areas[k], p.payload_drag_area))
        if k < n - 1:
            dt = cutter_times[k] - t
            a = float(staging.stage_alpha_after(q, qt, dt, p.density, p.gravity))
            q_end = float(staging.stage_q_after(q, qt, dt, p.density, p.gravity))
            notes.append(Message("stage {n}: the cutter fires at t = {t:g} s, {dt:.4g} s after "
                                 "the stage opens; q {q:.2f~} -> {q_end:.2f} (Eq. 43), "
                                 "alpha_{n} = {a:.4f} (Eq. 51 solved for alpha)", n=k + 1,
                                 t=cutter_times[k], dt=dt, q=Quantity(q, "pressure"),
                                 q_end=Quantity(q_end, "pressure"), a=a))
            t, q = cutter_times[k], q_end
        elif q <= p.final_q:
            a = 0.0
            notes.append(Message("stage {n}: q = {q:.2f} is already at or below q_F = {q_f:g} "
                                 "when the last stage opens (alpha_{n} = 0)", n=n,
                                 q=Quantity(q, "pressure"), q_f=Quantity(p.final_q, "pressure")))
        else:
            a = float(staging.alpha_for_final_q(q, qt, p.final_q))
            notes.append(f"alpha_{n} = {a:.4f}: the last stage runs until q_DRN = q_F")
        out.append(a)
    return out


# ---------------------------------------------------------------------------
# Diagnosis: what would have to change
# ---------------------------------------------------------------------------


def too_many_stages(p, n_real, n_min):
    """What would have to change when ``p`` needs more operating stages than it allows."""
    nmax = p.max_operating_stages
    xs = p.max_shock_factor
    lines = [Message("staging: q_F = {q_f:g} needs at least {n_min} operating stages "
                     "(N = {n_real:.2f}) but max_operating_stages = {nmax}",
                     q_f=Quantity(p.final_q, "pressure"), n_min=n_min, n_real=n_real,
                     nmax=nmax)]
    if p.payload_drag_area == 0.0:
        beta = p.weight * xs / p.design_limit_load
        q0_max = p.final_q / beta**nmax
        need_beta = (p.final_q / p.deployment_q) ** (1.0 / nmax)
        lines.append(Message(
            "with {nmax} stages (alpha -> 1): q0 at most {q0:.1f}, or W_T at most {w:.0f}, or "
            "DLL at least {dll:.0f}, or q_F at least {q_f:.1f}", nmax=nmax,
            q0=Quantity(q0_max, "pressure"),
            w=Quantity(need_beta * p.design_limit_load / xs, "force"),
            dll=Quantity(p.weight * xs / need_beta, "force"),
            q_f=Quantity(p.deployment_q * beta**nmax, "pressure")))
    return lines


def _scaled_q0(d: Design) -> list:
    """The q0 that would meet each violated time or altitude limit with the same alphas.

    dt ~ sqrt(q0) and dz ~ q0 at fixed alphas with load-limited areas and no payload drag.
    """
    p = d.problem
    if not (p.payload_drag_area == 0.0 and p.design.drag_areas == "load"
            and p.design.deployment_q != "final_drag_area"):
        return []
    scalable = {"max_cutter_time": 0.5, "max_time": 0.5, "max_altitude_loss": 1.0}
    out = []
    for c in d.constraints:
        if c.name in scalable and not c.met and is_finite(c.value) and c.value > 0:
            q_max = d.q0 * (c.limit / c.value) ** (1.0 / scalable[c.name])
            out.append(Message("{description}: with the same alphas, q0 at most {q0:.1f} "
                               "meets it (time scales as sqrt(q0), altitude as q0)",
                               description=c.description, q0=Quantity(q_max, "pressure")))
    return out


def _payload_stall(d: Design) -> list:
    """The highest q a canopy can open at, where the payload's drag alone reaches DLL."""
    p = d.problem
    q_max = p.design_limit_load / p.payload_drag_area
    first = next(c.stage for c in d.constraints if c.name == "drag_area" and not c.met)
    q_open = d.stages.q_start[first - 1]
    if is_finite(q_open) and q_open >= q_max:
        return [Message(
            "the payload's drag alone exceeds the DLL at stage {n}'s opening: q (C_D S)_M/S"
            " = {load:,.0f} > {dll:,.0f}; no canopy can open above q = DLL / (C_D S)_M/S = "
            "{q_max:,.1f} (lower q0, or raise DLL)", n=first,
            load=Quantity(q_open * p.payload_drag_area, "force"),
            dll=Quantity(p.design_limit_load, "force"), q_max=Quantity(q_max, "pressure"))]
    return []


def _diagnose(d: Design) -> list:
    out = _scaled_q0(d)
    p = d.problem
    failed = {c.name for c in d.constraints if not c.met}
    qt_last = d.stages.q_terminal[-1]
    if is_finite(qt_last) and d.stages.q_start[-1] > p.final_q and qt_last >= p.final_q:
        need = p.weight / p.final_q - p.payload_drag_area
        out.append(Message("the last stage's terminal q_T = {q_t:.2f} is not below q_F = "
                           "{q_f:g}, so it never reaches q_F: its drag area must exceed "
                           "W_T/q_F - (C_D S)_M/S = {need:.2f}", q_t=Quantity(qt_last, "pressure"),
                           q_f=Quantity(p.final_q, "pressure"), need=Quantity(need, "area")))
    if "drag_area" in failed and p.payload_drag_area > 0.0:
        out += _payload_stall(d)
    if "final_q" in failed:
        out.append("the last stage does not reach q_F: raise its alpha (last_alpha = \"final\") "
                   "or add a stage")
    if "min_drag_area_ratio" in failed or "parachute_stages" in failed:
        out.append("drag area ratio: add a parachute stage (stages_per_parachute), or limit the "
                   "last drag area by the DAR (drag_areas = \"dar\")")
    if failed & set(LIMIT_CONSTRAINTS):
        out.append("for the best alphas and the largest q0 that meet every constraint run "
                   "`recopt optimize` (e.g. --objective q0)")
    return out


# ---------------------------------------------------------------------------
# The table over N (Sec. IV.B)
# ---------------------------------------------------------------------------


def stage_count_table(problem: Problem, max_stages: int | None = None) -> list:
    """Equal-alpha designs for every N from the fewest possible up to ``max_stages``.

    Each row: N, alpha, t_F, z_F, N_m (Eq. 30), M (Eq. 33a) and the design itself; the
    last row is the ideal N -> infinity limit (Sec. IV.B), with alpha = 0.
    """
    p = problem
    n_real, n_min, _ = minimum_operating_stages(p)
    if n_min == 0 and p.payload_drag_area == 0.0:
        design(p)  # the bad-input error of W_T X_S >= DLL
    top = max_stages or p.max_operating_stages or 10
    top = min(max(top, n_min), MAX_OPERATING_STAGES)
    xs = p.max_shock_factor
    rows = []
    base = p.with_report_procedure()
    for n in range(max(n_min, 1), top + 1) if n_min else ():
        d = design(base, stages=n)
        a = d.stages.alpha[0]
        row = {"N": n, "alpha": a, "t_F": d.total_time, "z_F": d.altitude_loss, "design": d}
        if p.min_drag_area_ratio is not None and p.payload_drag_area == 0.0:
            row["N_m"] = float(staging.max_stages_per_parachute(
                p.min_drag_area_ratio, a, p.weight, xs, p.design_limit_load))
            row["M"] = float(staging.min_parachute_stages_from_q(
                p.deployment_q, p.final_q, p.min_drag_area_ratio, a, p.weight, xs,
                p.design_limit_load))
        else:
            row["N_m"] = max(d.stages_per_parachute)
            row["M"] = d.parachute_stages
        rows.append(row)
    ideal = {"N": math.inf, "alpha": 0.0,
             "t_F": float(staging.ideal_time(p.deployment_q, p.final_q, p.weight,
                                             p.design_limit_load, xs, p.density, p.gravity,
                                             p.payload_drag_area)),
             "z_F": float(staging.ideal_altitude_loss(p.deployment_q, p.final_q, p.weight,
                                                      p.design_limit_load, xs, p.density,
                                                      p.gravity, p.payload_drag_area)),
             "N_m": math.inf, "M": float("nan"), "design": None,
             "unreachable": _unreachable(p, n_real, n_min)}
    if p.min_drag_area_ratio is not None and p.payload_drag_area == 0.0:
        ideal["M"] = float(staging.min_parachute_stages_from_q(
            p.deployment_q, p.final_q, p.min_drag_area_ratio, 0.0, p.weight, xs,
            p.design_limit_load))
    rows.append(ideal)
    return rows
