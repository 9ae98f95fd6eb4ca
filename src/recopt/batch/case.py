"""One case of a batch: a problem through design, optionally optimize and simulate,
to one row of the table (its inputs, outputs, status and reason).

A case that fails (bad input, a solver error, an infeasible design) is a row with its
reason; it never stops the batch. The table's columns: docs/batch.md.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass

from recopt.batch.sweep import ELEMENT_KINDS, Sweep
from recopt.errors import SolverError
from recopt.problem import ProblemError, problem_from_dict, unit_kind
from recopt.procedure import CONSTRAINT_NAMES

__all__ = ["BatchOptions", "BatchOptimum", "run_case", "columns", "TIMING_COLUMNS",
           "CONSTRAINT_ORDER"]

#: wall-clock columns: the only ones that differ between two runs of the same batch
TIMING_COLUMNS = ("seconds", "opt_seconds", "sim_seconds")

#: constraint names in the order of the ``*_violated`` columns
CONSTRAINT_ORDER = CONSTRAINT_NAMES



@dataclass(frozen=True)
class BatchOptions:
    """What each case runs besides the design procedure."""

    optimize: str | None = None  #: objective, or None for design only
    free: tuple | None = None  #: free variables of the optimizer (None: its default)
    simulate: bool = False
    stages: int | None = None  #: operating stages N (None: the problem's choice)
    certify: bool = False  #: run the optimizer's global check and diagnosis (slower)
    vectorize: bool = True  #: array closed form for design-only default-procedure cases
    #: wall-time limit of each case's optimize [s] (None: its default)
    time_limit: float | None = None
    #: units of the table and its texts: "report" (psf, lbf, ft ...) or "si"
    units: str = "report"

    def __post_init__(self):
        # checked once for the batch: a bad option would make every case a failed row
        # (or, for the units, label report numbers with a system that is not one)
        from recopt.optimizer.constants import FREE_VARIABLES, OBJECTIVES
        from recopt.procedure import check_stage_count
        from recopt.units import check_system

        if self.optimize is not None and self.optimize not in OBJECTIVES:
            raise ProblemError("optimize", self.optimize,
                               f"None (design only) or one of {', '.join(OBJECTIVES)}")
        if self.free is not None and (isinstance(self.free, str) or not all(
                f in FREE_VARIABLES for f in self.free)):
            raise ProblemError("free", self.free, "None or a sequence of "
                               + ", ".join(FREE_VARIABLES))
        check_stage_count(self.stages, "stages")
        if self.time_limit is not None and not (
                isinstance(self.time_limit, (int, float)) and not isinstance(self.time_limit, bool)
                and 0.0 < self.time_limit < math.inf):
            raise ProblemError("time_limit", self.time_limit, "None or a number of seconds > 0")
        check_system(self.units)

    def fingerprint(self) -> str:
        """Hash of the options (for resuming)."""
        return json.dumps([self.optimize, list(self.free) if self.free else None,
                           self.simulate, self.stages, self.certify]
                          + ([self.units] if self.units != "report" else []))


@dataclass(frozen=True)
class BatchOptimum:
    """A case's optimum found with others (:mod:`recopt.batch.optimized`), for its row."""

    design: object  #: the optimal Design, re-evaluated by recopt.procedure.evaluate
    value: float  #: the objective's value of ``design`` (z_N [ft] or t_N [s])
    certified: bool | None  #: the duality gap's verdict (None: not checked)
    iterations: int  #: of the batch solve
    solver: str  #: the batch solver's name
    seconds: float  #: this case's share of the batch solve [s]


_PROBLEM_COLUMNS = {  # column -> (Problem attribute, type)
    "name": ("name", "string"),
    "weight": ("weight", "float"),
    "deployment_q": ("deployment_q", "float"),
    "deployment_altitude": ("deployment_altitude", "float"),
    "final_q": ("final_q", "float"),
    "final_altitude": ("final_altitude", "float"),
    "design_limit_load": ("design_limit_load", "float"),
    "density": ("density", "float"),
    "gravity": ("gravity", "float"),
}

_DESIGN_COLUMNS = {
    "design_feasible": "bool", "design_method": "string", "design_N": "int",
    "design_M": "int", "design_q0": "float", "design_alphas": "string",
    "design_drag_areas": "string", "design_total_time": "float",
    "design_altitude_loss": "float", "design_cutter_time": "float", "design_final_q": "float",
    "design_max_load": "float", "design_ideal_time": "float",
    "design_ideal_altitude_loss": "float", "design_violated": "string",
}

_OPT_COLUMNS = {
    "opt_success": "bool", "opt_status": "string", "opt_certified": "bool",
    "opt_value": "float", "opt_feasible": "bool", "opt_N": "int", "opt_q0": "float",
    "opt_alphas": "string", "opt_drag_areas": "string", "opt_total_time": "float",
    "opt_altitude_loss": "float", "opt_cutter_time": "float", "opt_final_q": "float",
    "opt_violated": "string", "opt_iterations": "int", "opt_solver": "string",
    "opt_seconds": "float",
}

_SIM_COLUMNS = {"sim_time": "float", "sim_altitude_loss": "float", "sim_q": "float",
                "sim_seconds": "float"}


#: column -> unit kind (recopt.units) of its numbers; the swept inputs have their keys'
COLUMN_KINDS = {
    "weight": "force", "deployment_q": "pressure", "deployment_altitude": "length",
    "final_q": "pressure", "final_altitude": "length", "design_limit_load": "force",
    "density": "density", "gravity": "acceleration", "seconds": "time",
    "opt_seconds": "time", "sim_seconds": "time",
    "sim_time": "time", "sim_altitude_loss": "length", "sim_q": "pressure",
}
for _prefix in ("design_", "opt_"):
    COLUMN_KINDS.update({_prefix + "q0": "pressure", _prefix + "drag_areas": "area",
                         _prefix + "total_time": "time", _prefix + "altitude_loss": "length",
                         _prefix + "cutter_time": "time", _prefix + "final_q": "pressure"})
COLUMN_KINDS.update({"design_max_load": "force", "design_ideal_time": "time",
                     "design_ideal_altitude_loss": "length"})


def column_kind(name, optimize=None):
    """Unit kind of a column's numbers, or None (text, counts, flags, alphas)."""
    if name == "opt_value" and optimize:
        from recopt.optimizer.constants import OBJECTIVE_KINDS

        return OBJECTIVE_KINDS[optimize]
    if name in COLUMN_KINDS:
        return COLUMN_KINDS[name]
    if "." in name:
        return _key_kind(name)
    return None


def _key_kind(name):
    """Unit kind of every number of the problem key ``name`` ("table.key"), or None."""
    from recopt.units import SI_UNITS

    try:
        kind = unit_kind(name)
    except KeyError:
        return None
    if kind == "inflation":  # the [inflation] table's own kinds
        from recopt.inflation.model import INFLATION_KEYS

        key = name.partition(".")[2]
        # overinflation_time: a per-stage parameter, in seconds
        kind = "time" if key == "overinflation_time" else INFLATION_KEYS[key][0]
    kind = ELEMENT_KINDS.get(kind, kind)
    return kind if kind in SI_UNITS and kind not in ("angle", "dimensionless") else None


def columns(cases, options: BatchOptions) -> dict:
    """Column name -> type ("int", "float", "bool", "string") of the batch's table."""
    out = {"case_id": "int", "case": "string"}
    out.update(cases.input_types())
    out.update({k: t for k, (_, t) in _PROBLEM_COLUMNS.items()})
    out.update({"status": "string", "reason": "string", "warnings": "string"})
    out.update(_DESIGN_COLUMNS)
    if options.optimize:
        out.update(_OPT_COLUMNS)
    if options.simulate:
        out.update(_SIM_COLUMNS)
    out["seconds"] = "float"
    return out


def _floats(values) -> str:
    from recopt.util.finite import is_finite

    return json.dumps([float(v) if is_finite(v) else None for v in values])


def _violated(constraints) -> str:
    names = {c.name for c in constraints if not c.met}
    return ",".join(n for n in CONSTRAINT_ORDER if n in names)


def _finite_or_none(value):
    """A number for the table, None where the design has none (no NaN in a row)."""
    from recopt.util.finite import is_finite

    return value if is_finite(value) else None


def design_row(d, prefix="design_") -> dict:
    s = d.stages
    row = {
        f"{prefix}feasible": d.feasible,
        f"{prefix}N": d.operating_stages,
        f"{prefix}q0": d.q0,
        f"{prefix}alphas": _floats(s.alpha),
        f"{prefix}drag_areas": _floats(s.drag_area),
        f"{prefix}total_time": d.total_time,
        f"{prefix}altitude_loss": d.altitude_loss,
        f"{prefix}cutter_time": d.cutter_time,
        f"{prefix}final_q": d.final_q,
        f"{prefix}violated": _violated(d.constraints),
    }
    for key in ("total_time", "altitude_loss", "cutter_time", "final_q"):
        row[prefix + key] = _finite_or_none(row[prefix + key])
    return row


def case_inputs(cases, case_id) -> dict:
    row = {"case_id": case_id, "case": cases.case_label(case_id)}
    if isinstance(cases, Sweep):
        for table, key, value in cases.overrides(case_id):
            row[f"{table}.{key}"] = value if not isinstance(value, (list, dict)) else \
                json.dumps(value)
    return row


def problem_row(p) -> dict:
    return {col: getattr(p, attr) for col, (attr, _) in _PROBLEM_COLUMNS.items()}


def run_case(cases, case_id: int, options: BatchOptions = BatchOptions(),
             problem=None, optimum: BatchOptimum | None = None) -> dict:
    """Run one case; never raises (a failure is a row with status and reason).

    ``problem``: the case's Problem if already built (else built from the case's data).
    ``optimum``: the case's optimum found with other cases, in place of its optimize().
    """
    t0 = time.perf_counter()
    row = case_inputs(cases, case_id)
    try:
        if problem is None:
            problem = problem_from_dict(cases.problem_data(case_id),
                                        source=cases.case_label(case_id))
    except ProblemError as exc:
        row.update(status="bad_input", reason=str(exc), seconds=time.perf_counter() - t0)
        return row
    row.update(problem_row(problem))
    import warnings

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            _run_steps(problem, options, row, optimum)
        # numpy's RuntimeWarnings (NaN of an impossible stage) are not news: the
        # constraints already say it; the others (e.g. the simulator's) go in a column
        from recopt.units import text

        texts = list(dict.fromkeys(
            text(w.message.args[0], options.units) if w.message.args else str(w.message)
            for w in caught if not issubclass(w.category, RuntimeWarning)))
        if texts:
            row["warnings"] = "; ".join(texts)
    except ProblemError as exc:
        row.update(status="bad_input", reason=str(exc))
    except SolverError as exc:
        row.update(status="not_converged", reason=str(exc))
    except Exception as exc:  # noqa: BLE001 - a failed case is a row, never a stopped batch
        row.update(status="error", reason=f"{type(exc).__name__}: {exc}")
    row["seconds"] = time.perf_counter() - t0 + (optimum.seconds if optimum else 0.0)
    return row


def _run_steps(problem, options, row, optimum=None):
    from recopt.procedure import design
    from recopt.units import text

    units = options.units
    d = design(problem, stages=options.stages)
    row.update(design_row(d))
    row.update(design_extra(d))
    status = "feasible" if d.feasible else "infeasible"
    reason = "; ".join(text(v, units) for v in d.violations)
    final = d
    if options.optimize and optimum is not None:
        row.update(_optimum_row(optimum))
        final, status, reason = optimum.design, "feasible", ""
    elif options.optimize:
        from recopt.optimizer import optimize

        t = time.perf_counter()
        kwargs = {"objective": options.optimize, "stages": options.stages,
                  "check": options.certify, "diagnose": options.certify}
        if options.free:
            kwargs["free"] = tuple(options.free)
        if options.time_limit is not None:
            kwargs["time_limit"] = options.time_limit
        res = optimize(problem, **kwargs)
        row["opt_seconds"] = time.perf_counter() - t
        row.update(_opt_row(res))
        if res.success and res.design is not None:
            final = res.design
            status, reason = "feasible", ""
        elif res.status == "infeasible":
            status = "infeasible"
            reason = "; ".join(["optimizer: " + text(res.message, units)]
                               + [text(x, units) for x in res.diagnosis])
        else:
            status = "not_converged" if res.status == "not_converged" else "error"
            reason = f"optimizer ({res.status}): {text(res.message, units)}"
    if options.simulate:
        from recopt.simulator import flight_obstacle, simulate

        obstacle = flight_obstacle(final)
        if obstacle:  # an infeasible design: its verdict is the row's, nothing to fly
            row.update(status=status, reason="; ".join(
                x for x in (reason, "not simulated: " + text(obstacle, units)) if x))
            return
        t = time.perf_counter()
        sim = simulate(final)
        row["sim_seconds"] = time.perf_counter() - t
        fin = sim.to_dict()["final"]
        row.update(sim_time=fin.get("time"), sim_altitude_loss=fin.get("altitude_loss"),
                   sim_q=fin.get("q"))
    row.update(status=status, reason=reason)


def design_extra(d) -> dict:
    return {"design_method": d.method, "design_M": d.parachute_stages,
            "design_max_load": _finite_or_none(max((float(x) for x in d.stages.load),
                                                   default=None)),
            "design_ideal_time": _finite_or_none(d.ideal_time),
            "design_ideal_altitude_loss": _finite_or_none(d.ideal_altitude_loss)}


def _optimum_row(optimum: BatchOptimum) -> dict:
    # the columns _opt_row writes for an optimal OptimizationResult
    return {"opt_success": True, "opt_status": "optimal", "opt_certified": optimum.certified,
            "opt_value": float(optimum.value), "opt_iterations": int(optimum.iterations),
            "opt_solver": optimum.solver, "opt_seconds": optimum.seconds,
            **design_row(optimum.design, "opt_")}


def _opt_row(res) -> dict:
    row = {"opt_success": bool(res.success), "opt_status": str(res.status),
           "opt_certified": getattr(res, "certified", None),
           "opt_value": None if res.value is None else float(res.value),
           "opt_iterations": getattr(res, "iterations", None),
           "opt_solver": getattr(res, "solver", None)}
    if res.design is not None:
        row.update(design_row(res.design, "opt_"))
    return row
