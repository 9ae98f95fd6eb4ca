"""Batch runs: many problems (a folder of files or a sweep around a base problem).

A *case* is one problem. Each case runs :func:`recopt.procedure.design`, optionally
:func:`recopt.optimizer.optimize` and optionally :func:`recopt.simulator.simulate`, and
gives one row of a table: its inputs, outputs, status and solver statistics. A case
that fails (bad input, a solver error, an infeasible design) is a row with its reason;
it never stops the batch.

The sweep file format and the table columns: docs/batch.md.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

from recopt.errors import SolverError
from recopt.problem import SCHEMA, ProblemError, apply_overrides, parse_toml, problem_from_dict

__all__ = [
    "Sweep",
    "FolderCases",
    "BatchOptions",
    "BatchSummary",
    "load_sweep",
    "load_cases",
    "run_case",
    "run_chunk",
    "run_chunks",
    "connect_scheduler",
    "DEFAULT_CONNECT_TIMEOUT",
    "run_batch",
    "columns",
    "DEFAULT_CHUNK_SIZE",
    "TIMING_COLUMNS",
]

DEFAULT_CHUNK_SIZE = 500
DEFAULT_CONNECT_TIMEOUT = 10.0  #: longest wait for a Dask scheduler to answer [s]
SWEEP_METHODS = ("grid", "random", "lhs")
_RESERVED = ("method", "samples", "seed")
_SPEC_KEYS = {"start", "stop", "num", "low", "high", "values", "log"}

#: wall-clock columns: the only ones that differ between two runs of the same batch
TIMING_COLUMNS = ("seconds", "opt_seconds", "sim_seconds")

#: constraint names in the order of the ``*_violated`` columns (recopt.procedure)
CONSTRAINT_ORDER = (
    "operating_stages", "parachute_stages", "design_limit_load", "alpha", "alpha_min",
    "drag_area", "increasing_drag_area", "min_drag_area_ratio", "final_q", "max_cutter_time", "max_time",
    "max_altitude_loss", "final_altitude",
)


# ---------------------------------------------------------------------------
# Case sources
# ---------------------------------------------------------------------------


def _sweep_error(key, value, allowed, source):
    return ProblemError(f"[sweep] {key}" if not key.startswith("[") else key, value, allowed,
                        source)


def _flatten_parameters(table: dict, source: str) -> dict:
    """``{"deployment": {"weight": [..]}}`` or ``{"deployment.weight": [..]}`` -> flat."""
    out = {}
    for name, value in table.items():
        if name in _RESERVED:
            continue
        if "." in name:
            out[name] = value
        elif isinstance(value, dict) and not (set(value) & _SPEC_KEYS):
            for key, spec in value.items():
                out[f"{name}.{key}"] = spec
        else:
            raise _sweep_error(name, value, 'a sweep key is "table.key" (e.g. '
                               '"deployment.weight") with a list of values, a '
                               "{start, stop, num} linspace or {low, high} bounds", source)
    return out


def _check_key(name, value, source):
    table, _, key = name.partition(".")
    if table not in SCHEMA or table == "problem":
        allowed = ", ".join(t for t in SCHEMA if t != "problem")
        raise _sweep_error(name, value, f"unknown problem table {table!r}; allowed: {allowed}",
                           source)
    if key not in SCHEMA[table]:
        raise _sweep_error(name, value, f"unknown key {key!r} of [{table}]; allowed: "
                           f"{', '.join(SCHEMA[table])}", source)
    return table, key


def _number(name, spec, field_, source):
    """A bound of a sweep key: a number in the report's unit, or a string with units
    ("3 km") read in the unit kind of the key (converted to the report's unit)."""
    from recopt.units import REPORT_UNITS, UnitError, parse_quantity

    v = spec.get(field_) if isinstance(spec, dict) else None
    table, _, key = name.partition(".")
    kind = SCHEMA.get(table, {}).get(key, ("",))[0]
    if isinstance(v, str) and kind in REPORT_UNITS:
        try:
            v = parse_quantity(v, kind)
        except UnitError as exc:
            raise _sweep_error(name, spec, f"{field_!r}: {exc}", source) from None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _sweep_error(name, spec, f"{field_!r} must be a finite number or a quantity with "
                           "units", source)
    return float(v)


def _grid_values(name, spec, source):
    import numpy as np

    if isinstance(spec, list):
        if not spec:
            raise _sweep_error(name, spec, "give at least one value", source)
        return list(spec)
    if isinstance(spec, dict) and "values" in spec and isinstance(spec["values"], list):
        return _grid_values(name, spec["values"], source)
    if isinstance(spec, dict) and {"start", "stop", "num"} <= set(spec):
        start, stop = _number(name, spec, "start", source), _number(name, spec, "stop", source)
        num = spec["num"]
        if isinstance(num, bool) or not isinstance(num, int) or num < 1:
            raise _sweep_error(name, spec, "'num' must be a whole number >= 1", source)
        if spec.get("log", False):
            if start <= 0 or stop <= 0:
                raise _sweep_error(name, spec, "a log spacing needs positive start and stop",
                                   source)
            return [float(v) for v in np.geomspace(start, stop, num)]
        return [float(v) for v in np.linspace(start, stop, num)]
    raise _sweep_error(name, spec, "a grid key takes a list of values or "
                       "{ start = .., stop = .., num = .. } (optionally log = true)", source)


def _bounds(name, spec, source):
    if not (isinstance(spec, dict) and {"low", "high"} <= set(spec)):
        raise _sweep_error(name, spec, "a random / lhs key takes { low = .., high = .. } "
                           "(optionally log = true)", source)
    low, high = _number(name, spec, "low", source), _number(name, spec, "high", source)
    if not low < high:
        raise _sweep_error(name, spec, "'low' must be below 'high'", source)
    if spec.get("log", False) and low <= 0:
        raise _sweep_error(name, spec, "a log scale needs positive bounds", source)
    return low, high, bool(spec.get("log", False))


def _python(value):
    """numpy scalars -> Python scalars (TOML-like values for problem_from_dict)."""
    if hasattr(value, "item"):
        return value.item()
    return value


@dataclass
class Sweep:
    """Cases varying problem keys around a base problem (see the module docstring)."""

    base: dict
    keys: list  #: "table.key" of every varied parameter, in file order
    method: str = "grid"
    values: list = field(default_factory=list)  #: grid: one list per key
    sample: object = None  #: random / lhs: array (cases, keys)
    source: str | None = None
    run: dict = field(default_factory=dict)  #: the [run] table
    text_hash: str = ""

    @property
    def size(self) -> int:
        """Number of cases."""
        if self.method == "grid":
            return math.prod(len(v) for v in self.values)
        return int(self.sample.shape[0])

    def overrides(self, case_id: int) -> list:
        """``[(table, key, value)]`` of case ``case_id``."""
        if self.method == "grid":
            out, rest = [], case_id
            idx = []
            for vals in reversed(self.values):
                rest, i = divmod(rest, len(vals))
                idx.append(i)
            idx.reverse()
            for name, vals, i in zip(self.keys, self.values, idx):
                table, _, key = name.partition(".")
                out.append((table, key, _python(vals[i])))
            return out
        row = self.sample[case_id]
        out = []
        for name, v in zip(self.keys, row):
            table, _, key = name.partition(".")
            v = float(v)
            if SCHEMA[table][key][0] in ("count",):
                v = int(round(v))
            out.append((table, key, v))
        return out

    def case_label(self, case_id: int) -> str:
        """A readable label of a case: ``key=value`` pairs."""
        return ", ".join(f"{t}.{k}={v!r}" if isinstance(v, str) else f"{t}.{k}={v:g}"
                         if isinstance(v, (int, float)) and not isinstance(v, bool)
                         else f"{t}.{k}={v}" for t, k, v in self.overrides(case_id))

    def problem_data(self, case_id: int) -> dict:
        """The problem dict (TOML-like) of case ``case_id`` (a new dict of new tables)."""
        # tables copied one level deep: the values are TOML scalars or lists, which
        # problem_from_dict reads without changing (it deep-copies into Problem.raw)
        data = {t: dict(v) if isinstance(v, dict) else v for t, v in self.base.items()}
        for table, key, value in self.overrides(case_id):
            if not isinstance(data.setdefault(table, {}), dict):
                return apply_overrides(self.base, self.overrides(case_id))  # its error
            data[table][key] = value
        return data

    def input_types(self) -> dict:
        """``"table.key"`` -> "int", "float", "bool" or "string" (the table's column types)."""
        out = {}
        for j, name in enumerate(self.keys):
            if self.method != "grid":
                table, _, key = name.partition(".")
                out[name] = "int" if SCHEMA[table][key][0] == "count" else "float"
                continue
            vals = self.values[j]
            if all(isinstance(v, bool) for v in vals):
                out[name] = "bool"
            elif all(isinstance(v, int) and not isinstance(v, bool) for v in vals):
                out[name] = "int"
            elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in vals):
                out[name] = "float"
            else:
                out[name] = "string"
        return out

    def fingerprint(self) -> str:
        """Hash identifying the cases (for resuming)."""
        return hashlib.sha256(f"sweep:{self.text_hash}".encode()).hexdigest()


@dataclass
class FolderCases:
    """One case per problem file (``*.toml``) in a folder, in sorted order."""

    files: list
    root: str

    @property
    def size(self) -> int:
        """Number of cases."""
        return len(self.files)

    def case_label(self, case_id: int) -> str:
        """The file's path relative to the folder."""
        return os.path.relpath(self.files[case_id], self.root)

    def problem_data(self, case_id: int):
        """The problem dict of a file (ProblemError if unreadable)."""
        path = self.files[case_id]
        return _read_toml(path, "(file)", path)[1]

    keys: list = field(default_factory=list)
    run: dict = field(default_factory=dict)

    def input_types(self) -> dict:
        """No varied keys: the inputs are the files."""
        return {}

    def fingerprint(self) -> str:
        """Hash of the file names and contents."""
        h = hashlib.sha256(b"folder")
        for f in self.files:
            h.update(os.path.relpath(f, self.root).encode())
            h.update(Path(f).read_bytes())
        return h.hexdigest()


def _merge(base: dict, extra: dict) -> dict:
    out = copy.deepcopy(base)
    for table, content in extra.items():
        if isinstance(content, dict) and isinstance(out.get(table), dict):
            out[table].update(copy.deepcopy(content))
        else:
            out[table] = copy.deepcopy(content)
    return out


def _read_toml(path, key, value, source=None, where=""):
    """(text, data) of a TOML file; ProblemError(key, value, ...) if unreadable or not TOML."""
    try:
        raw = Path(path).read_bytes()
    except OSError as exc:
        raise ProblemError(key, value, f"cannot be read{where}: {exc.strerror}", source) \
            from None
    data = parse_toml(raw, str(path), key, value, source)
    return raw.decode("utf-8"), data


def load_sweep(path) -> Sweep:
    """Read and check a sweep file (TOML); ProblemError names any malformed key."""
    import numpy as np

    path = Path(path)
    source = str(path)
    text, data = _read_toml(path, "(file)", source)
    for table in data:
        if table not in ("base", "sweep", "run"):
            raise ProblemError(f"[{table}]", "(table)", "unknown table of a sweep file; "
                               "allowed: [base], [sweep], [run]", source)
    base_table = data.get("base")
    if not isinstance(base_table, dict):
        raise ProblemError("[base]", base_table if base_table is not None else "(missing)",
                           'required: file = "FILE.toml" and/or inline problem tables '
                           "([base.deployment] ...)", source)
    base: dict = {}
    text_for_hash = text
    ref_key = "file" if "file" in base_table else "problem"
    if ref_key == "file" or isinstance(base_table.get("problem"), str):
        ref = base_table[ref_key]
        if not isinstance(ref, str):
            raise ProblemError(f"[base] {ref_key}", ref, "a path to a problem file (TOML)",
                               source)
        ref_path = (path.parent / ref) if not os.path.isabs(ref) else Path(ref)
        ref_text, base = _read_toml(ref_path, f"[base] {ref_key}", ref, source,
                                    f" ({ref_path})")
        text_for_hash += "\n#base\n" + ref_text
    drop = base_table.get("drop", [])
    if not isinstance(drop, list) or not all(isinstance(d, str) for d in drop):
        raise ProblemError("[base] drop", drop, 'a list of tables or "table.key" strings',
                           source)
    for item in drop:
        table, _, key = item.partition(".")
        if key:
            if not isinstance(base.get(table), dict) or key not in base[table]:
                raise ProblemError("[base] drop", item, "not in the base problem", source)
            del base[table][key]
        else:
            if table not in base:
                raise ProblemError("[base] drop", item, "not in the base problem", source)
            del base[table]
    inline = {k: v for k, v in base_table.items()
              if k not in ("file", "drop") and not (k == "problem" and isinstance(v, str))}
    for table, content in inline.items():
        if not isinstance(content, dict):
            raise ProblemError(f"[base] {table}", content, "inline problem data are tables "
                               "([base.deployment] ...)", source)
    base = _merge(base, inline)
    if not base:
        raise ProblemError("[base]", "(empty)", 'give file = "FILE.toml" or inline problem '
                           "tables", source)
    # the base problem itself must be a valid problem, up to the swept keys
    sweep = data.get("sweep")
    if not isinstance(sweep, dict):
        raise ProblemError("[sweep]", sweep if sweep is not None else "(missing)",
                           'required: the keys to vary, e.g. "deployment.weight" = [4500, 6000]',
                           source)
    method = sweep.get("method", "grid")
    if method not in SWEEP_METHODS:
        raise ProblemError("[sweep] method", method,
                           f"must be one of {', '.join(map(repr, SWEEP_METHODS))}", source)
    params = _flatten_parameters(sweep, source)
    if not params:
        raise ProblemError("[sweep]", "(no keys)", 'give at least one key to vary, e.g. '
                           '"deployment.weight" = [4500, 6000]', source)
    for name, spec in params.items():
        _check_key(name, spec, source)
    run = data.get("run", {})
    if not isinstance(run, dict):
        raise ProblemError("[run]", run, "a table: optimize, free, simulate, stages", source)
    for key in run:
        if key not in ("optimize", "free", "simulate", "stages"):
            raise ProblemError(f"[run] {key}", run[key], "unknown key; allowed: optimize, "
                               "free, simulate, stages", source)
    out = Sweep(base=base, keys=list(params), method=method, source=source, run=run,
                text_hash=hashlib.sha256(text_for_hash.encode()).hexdigest())
    if method == "grid":
        for key in ("samples", "seed"):
            if key in sweep:
                raise ProblemError(f"[sweep] {key}", sweep[key],
                                   'only for method = "random" or "lhs"', source)
        out.values = [_grid_values(name, spec, source) for name, spec in params.items()]
        for name, vals in zip(out.keys, out.values):
            table, _, key = name.partition(".")
            if SCHEMA[table][key][0] == "count":
                vals[:] = [int(v) if isinstance(v, float) and v.is_integer() else v
                           for v in vals]
    else:
        samples = sweep.get("samples")
        if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
            raise ProblemError("[sweep] samples", samples if samples is not None else
                               "(missing)", f'method = "{method}" needs samples = a whole '
                               "number >= 1", source)
        seed = sweep.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
            raise ProblemError("[sweep] seed", seed, "a whole number >= 0", source)
        bounds = [_bounds(name, spec, source) for name, spec in params.items()]
        if method == "lhs":
            from scipy.stats import qmc

            unit = qmc.LatinHypercube(d=len(bounds), seed=seed).random(samples)
        else:
            unit = np.random.default_rng(seed).random((samples, len(bounds)))
        cols = []
        for j, (low, high, log) in enumerate(bounds):
            u = unit[:, j]
            cols.append(np.exp(np.log(low) + u * (np.log(high) - np.log(low))) if log
                        else low + u * (high - low))
        out.sample = np.column_stack(cols)
    # a clear error now, rather than one row per case, if the base is not a problem
    try:
        problem_from_dict(out.problem_data(0), source=source)
    except ProblemError as exc:
        if exc.key not in {f"[{n.partition('.')[0]}] {n.partition('.')[2]}" for n in out.keys}:
            raise ProblemError(exc.key, exc.value, f"{exc.allowed} (in the sweep's base "
                               "problem)", source) from None
    return out


def load_cases(path):
    """A :class:`Sweep` (a TOML file) or :class:`FolderCases` (a directory)."""
    p = Path(path)
    if p.is_dir():
        files = sorted(str(f) for f in p.glob("*.toml"))
        if not files:
            raise ProblemError("DIR_OR_SWEEP", str(path), "the folder holds no *.toml problem "
                               "files")
        return FolderCases(files=files, root=str(p))
    if not p.exists():
        raise ProblemError("DIR_OR_SWEEP", str(path), "no such file or folder")
    return load_sweep(p)


# ---------------------------------------------------------------------------
# One case
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class BatchOptions:
    """What each case runs besides the design procedure."""

    optimize: str | None = None  #: objective, or None for design only
    free: tuple | None = None  #: free variables of the optimizer (None: its default)
    simulate: bool = False
    stages: int | None = None  #: operating stages N (None: the problem's choice)
    certify: bool = False  #: run the optimizer's global check and diagnosis (slower)
    vectorize: bool = True  #: array closed form for design-only default-procedure cases
    time_limit: float | None = None  #: wall-time limit of each case's optimize [s] (None: its default)

    def fingerprint(self) -> str:
        """Hash of the options (for resuming)."""
        return json.dumps([self.optimize, list(self.free) if self.free else None,
                           self.simulate, self.stages, self.certify])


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


def _design_row(d, prefix="design_") -> dict:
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


def _inputs(cases, case_id) -> dict:
    row = {"case_id": case_id, "case": cases.case_label(case_id)}
    if isinstance(cases, Sweep):
        for table, key, value in cases.overrides(case_id):
            row[f"{table}.{key}"] = value if not isinstance(value, (list, dict)) else \
                json.dumps(value)
    return row


def _problem_row(p) -> dict:
    return {col: getattr(p, attr) for col, (attr, _) in _PROBLEM_COLUMNS.items()}


def run_case(cases, case_id: int, options: BatchOptions = BatchOptions(),
             problem=None) -> dict:
    """Run one case; never raises (a failure is a row with status and reason).

    ``problem``: the case's Problem if already built (else built from the case's data).
    """
    t0 = time.perf_counter()
    row = _inputs(cases, case_id)
    try:
        if problem is None:
            problem = problem_from_dict(cases.problem_data(case_id),
                                        source=cases.case_label(case_id))
    except ProblemError as exc:
        row.update(status="bad_input", reason=str(exc), seconds=time.perf_counter() - t0)
        return row
    row.update(_problem_row(problem))
    import warnings

    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            _run_steps(problem, options, row)
        # numpy's RuntimeWarnings (NaN of an impossible stage) are not news: the
        # constraints already say it; the others (e.g. the simulator's) go in a column
        texts = list(dict.fromkeys(str(w.message) for w in caught
                                   if not issubclass(w.category, RuntimeWarning)))
        if texts:
            row["warnings"] = "; ".join(texts)
    except ProblemError as exc:
        row.update(status="bad_input", reason=str(exc))
    except SolverError as exc:
        row.update(status="not_converged", reason=str(exc))
    except Exception as exc:  # noqa: BLE001 - a failed case is a row, never a stopped batch
        row.update(status="error", reason=f"{type(exc).__name__}: {exc}")
    row["seconds"] = time.perf_counter() - t0
    return row


def _run_steps(problem, options, row):
    from recopt.procedure import design

    d = design(problem, stages=options.stages)
    row.update(_design_row(d))
    row.update(_design_extra(d))
    status = "feasible" if d.feasible else "infeasible"
    reason = "; ".join(d.violations)
    final = d
    if options.optimize:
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
            reason = "; ".join(["optimizer: " + res.message] + list(res.diagnosis))
        else:
            status = "not_converged" if res.status == "not_converged" else "error"
            reason = f"optimizer ({res.status}): {res.message}"
    if options.simulate:
        from recopt.simulator import flight_obstacle, simulate

        obstacle = flight_obstacle(final)
        if obstacle:  # an infeasible design: its verdict is the row's, nothing to fly
            row.update(status=status, reason="; ".join(
                x for x in (reason, f"not simulated: {obstacle}") if x))
            return
        t = time.perf_counter()
        sim = simulate(final)
        row["sim_seconds"] = time.perf_counter() - t
        fin = sim.to_dict()["final"]
        row.update(sim_time=fin.get("time"), sim_altitude_loss=fin.get("altitude_loss"),
                   sim_q=fin.get("q"))
    row.update(status=status, reason=reason)


def _design_extra(d) -> dict:
    return {"design_method": d.method, "design_M": d.parachute_stages,
            "design_max_load": _finite_or_none(max((float(x) for x in d.stages.load),
                                                   default=None)),
            "design_ideal_time": _finite_or_none(d.ideal_time),
            "design_ideal_altitude_loss": _finite_or_none(d.ideal_altitude_loss)}


def _opt_row(res) -> dict:
    row = {"opt_success": bool(res.success), "opt_status": str(res.status),
           "opt_certified": getattr(res, "certified", None),
           "opt_value": None if res.value is None else float(res.value),
           "opt_iterations": getattr(res, "iterations", None),
           "opt_solver": getattr(res, "solver", None)}
    if res.design is not None:
        row.update(_design_row(res.design, "opt_"))
    return row


# ---------------------------------------------------------------------------
# A chunk of cases, with the vectorized closed form where it fits
# ---------------------------------------------------------------------------


def _fast_path_fits(problem, options) -> bool:
    """True if the equal-alpha design can be computed by the array closed form."""
    from recopt.problem import DesignOptions

    o = problem.design
    return (not options.optimize and not options.simulate
            and isinstance(problem.shock_factor, float) and problem.payload_drag_area == 0.0
            and o == DesignOptions(operating_stages=o.operating_stages))


def run_chunk(cases, case_ids, options: BatchOptions = BatchOptions(), vectorize=True) -> list:
    """Rows of the cases ``case_ids`` (a failed case is a row with its reason).

    Design-only cases whose problem is the report's default procedure (equal alpha,
    load-limited areas, q0 given, one shock factor, no payload drag) are evaluated
    together by the array closed form (:func:`vector_designs`); the rest one by one.
    """
    rows, fast = [], []
    if not vectorize or options.optimize or options.simulate:
        return [run_case(cases, cid, options) for cid in case_ids]
    datas = {}
    for cid in case_ids:
        try:
            datas[cid] = cases.problem_data(cid)
        except ProblemError:
            pass  # run_case below gives the row
    densities = _mean_densities(datas)
    for cid in case_ids:
        t0 = time.perf_counter()
        row = _inputs(cases, cid)
        try:
            if cid not in datas:
                raise ProblemError("(file)", cases.case_label(cid), "cannot be read")
            problem = _problem(datas[cid], densities.get(cid), cases.case_label(cid))
        except ProblemError as exc:
            row.update(status="bad_input", reason=str(exc), seconds=time.perf_counter() - t0)
            rows.append(row)
            continue
        if _fast_path_fits(problem, options):
            row.update(_problem_row(problem))
            row["seconds"] = time.perf_counter() - t0
            rows.append(row)
            fast.append((row, problem))
        else:
            rows.append(run_case(cases, cid, options))
    if fast:
        t0 = time.perf_counter()
        fallback = _vector_fill([p for _, p in fast], [r for r, _ in fast], options)
        share = (time.perf_counter() - t0) / len(fast)
        for row, _ in fast:
            row["seconds"] += share
        for i in fallback:  # cases the array path cannot represent: one by one
            row, problem = fast[i]
            rows[rows.index(row)] = run_case(cases, row["case_id"], options, problem)
    return rows


def _mean_densities(datas: dict) -> dict:
    """case id -> standard mean density of ALT_0 and ALT_F, for many cases at once.

    Only for cases whose ``[atmosphere] density`` is "mean" (or absent, the default)
    and whose altitudes are plain numbers [ft] inside the standard atmosphere; the
    others are left to problem_from_dict (which computes or rejects them itself).
    Uses :func:`recopt.core.atmosphere.mean_density` on arrays.
    """
    import numpy as np

    from recopt.core.atmosphere import mean_density

    ids, alt0, altf = [], [], []
    for cid, data in datas.items():
        try:
            if data.get("atmosphere", {}).get("density", "mean") != "mean":
                continue
            a0, af = data["deployment"]["altitude"], data["final"]["altitude"]
        except (KeyError, AttributeError, TypeError):
            continue
        if (isinstance(a0, bool) or isinstance(af, bool) or not isinstance(a0, (int, float))
                or not isinstance(af, (int, float)) or not (-16000.0 <= af < a0 <= 282000.0)):
            continue
        ids.append(cid)
        alt0.append(float(a0))
        altf.append(float(af))
    if not ids:
        return {}
    rho = mean_density(np.array(alt0), np.array(altf))
    return dict(zip(ids, rho.tolist()))


def _problem(data, density, source):
    """problem_from_dict, with a precomputed standard mean density when given."""
    if density is None:
        return problem_from_dict(data, source=source)
    fast = {t: dict(v) if isinstance(v, dict) else v for t, v in data.items()}
    fast.setdefault("atmosphere", {})["density"] = density
    p = problem_from_dict(fast, source=source)
    return p.with_values(density_model="mean", raw=data)


def vector_designs(q0, weight, final_q, design_limit_load, shock_factor, density, gravity,
                   stages=None):
    """Equal-alpha designs of many cases at once (numpy arrays, one entry per case).

    The report's default procedure (Sec. IV) with load-limited stages and no payload
    drag: N from Eq. (20) with alpha = 1 (or ``stages``), the equal alpha from Eq. (19)
    and the stage table from :func:`recopt.core.staging.stage_sequence` evaluated on arrays,
    one pass per stage index over every case with that N.

    Returns
    -------
    dict
        ``"N"`` (int array) and, per N, ``"groups"``: list of (index array, StageSequence).
    """
    import numpy as np

    from recopt.core import staging
    from recopt.procedure import MAX_OPERATING_STAGES

    q0 = np.asarray(q0, float)
    weight, final_q = np.broadcast_to(weight, q0.shape), np.broadcast_to(final_q, q0.shape)
    dll = np.broadcast_to(design_limit_load, q0.shape)
    xs = np.broadcast_to(shock_factor, q0.shape)
    rho, g = np.broadcast_to(density, q0.shape), np.broadcast_to(gravity, q0.shape)
    with np.errstate(all="ignore"):
        # Eq. (20) with alpha = 1 in the arithmetic of procedure.minimum_operating_stages
        # (staging.load_limited_stage_count): at a whole N the two must round alike
        n_real = np.log(q0 / final_q) / np.log(dll / (weight * xs))
        n_min = np.where(n_real == np.floor(n_real), np.floor(n_real) + 1, np.ceil(n_real))
        # beyond the cap the count only routes the case to design() (no int64 overflow)
        n_min = np.where(np.isfinite(n_min) & (n_real > 0),
                         np.minimum(n_min, MAX_OPERATING_STAGES + 1), 0).astype(int)
    n = n_min.copy() if stages is None else np.where(np.asarray(stages) > 0, stages, n_min)
    n = np.where(n_min > 0, n, 0)  # W_T X_S >= DLL: no load-limited stage decelerates
    groups = []
    for count in np.unique(n):
        if count <= 0 or count > MAX_OPERATING_STAGES:  # design() answers these one by one
            continue
        idx = np.nonzero(n == count)[0]
        with np.errstate(all="ignore"):
            alpha = staging.equal_alpha(q0[idx], final_q[idx], int(count), weight[idx], xs[idx],
                                        dll[idx])
            seq = staging.stage_sequence(q0[idx], [alpha] * int(count), weight[idx], dll[idx],
                                         xs[idx], rho[idx], g[idx])
        groups.append((idx, seq))
    return {"N": n, "n_min": n_min, "n_real": n_real, "groups": groups}


def _vector_fill(problems, rows, options) -> list:
    """Fill the design columns of ``rows`` by :func:`vector_designs`; return fallbacks.

    The stage tables come from the array closed form; each case's constraints are then
    judged by recopt.procedure's own checks (one set of rules, no copy), so a row equals
    the one :func:`run_case` gives up to floating-point rounding.
    """
    import numpy as np

    from recopt.core.staging import StageSequence
    from recopt.procedure import (
        MAX_OPERATING_STAGES,
        Design,
        assign_parachute_stages,
        design_constraints,
    )

    def arr(attr):
        return np.array([getattr(p, attr) for p in problems], float)

    q0, w, qf = arr("deployment_q"), arr("weight"), arr("final_q")
    if options.stages:
        stages = np.full(len(problems), options.stages)
    else:
        stages = np.array([p.design.operating_stages or 0 for p in problems])
    res = vector_designs(q0, w, qf, arr("design_limit_load"), arr("shock_factor"),
                         arr("density"), arr("gravity"), stages)
    fallback = [int(i) for i in np.nonzero((res["n_min"] == 0)
                                           | (res["N"] > MAX_OPERATING_STAGES))[0]]
    names = ("alpha", "drag_area", "q_start", "q_terminal", "q_disreef", "load",
             "load_limited_drag_area", "dt", "t", "dz", "z")
    for idx, seq in res["groups"]:
        table = {nm: np.array(getattr(seq, nm), float).T.tolist() for nm in names}
        # alpha >= 1 (N below Eq. 20's) gives NaN stage values here exactly as in
        # design(); the constraints then fail the same way (NaN never meets a bound)
        for j, i in enumerate(idx.tolist()):
            p = problems[i]
            try:
                s = StageSequence(**{nm: table[nm][j] for nm in names})
                chute = assign_parachute_stages(s.drag_area, p.min_drag_area_ratio, None,
                                                p.max_parachute_stages)  # as design.evaluate
                d = Design(problem=p, q0=float(q0[i]), stages=s, parachute=chute,
                           method="equal alpha")
                d.constraints = design_constraints(d)
                update = {**_design_row(d), **_design_extra(d),
                          "status": "feasible" if d.feasible else "infeasible",
                          "reason": "; ".join(d.violations)}
            except Exception:  # noqa: BLE001 - run_case gives this case its row
                fallback.append(i)
                continue
            rows[i].update(update)
    return sorted(fallback)


# ---------------------------------------------------------------------------
# The batch: chunks on local processes or a Dask cluster, streamed to part files
# ---------------------------------------------------------------------------


@dataclass
class BatchSummary:
    """What a batch did."""

    total: int  #: cases in the batch
    skipped: int  #: cases already finished before (resume)
    ran: int  #: cases run now
    failed: int  #: rows with status bad_input / error / not_converged (this run)
    infeasible: int  #: rows with status infeasible (this run)
    seconds: float  #: wall time of this run [s]
    outputs: list  #: files written
    workers: int | str  #: worker processes, or the Dask scheduler's address

    @property
    def rate(self) -> float:
        """Cases per second of this run [1/s]."""
        return self.ran / self.seconds if self.seconds > 0 else float("nan")

    def to_dict(self) -> dict:
        """JSON-ready dict."""
        return {"total": self.total, "skipped": self.skipped, "ran": self.ran,
                "failed": self.failed, "infeasible": self.infeasible,
                "seconds": self.seconds, "rate": self.rate, "outputs": self.outputs,
                "workers": self.workers}


_FAILED = ("bad_input", "error", "not_converged")
_WORKER_STATE: dict = {}


def _arrow_schema(cols: dict):
    import pyarrow as pa

    kinds = {"int": pa.int64(), "float": pa.float64(), "bool": pa.bool_(), "string": pa.string()}
    return pa.schema([(name, kinds[kind]) for name, kind in cols.items()])


def _to_table(rows, cols, schema):
    import pyarrow as pa

    data = {}
    for name, kind in cols.items():
        values = [r.get(name) for r in rows]
        if kind == "float":
            values = [None if v is None else float(v) for v in values]
        elif kind == "int":
            values = [None if v is None else int(v) for v in values]
        elif kind == "string":
            values = [None if v is None else str(v) for v in values]
        elif kind == "bool":
            values = [None if v is None else bool(v) for v in values]
        data[name] = values
    return pa.Table.from_pydict(data, schema=schema)


def _atomic_write_parquet(table, path):
    import pyarrow.parquet as pq

    from recopt.output.files import write_atomic

    write_atomic(path, lambda tmp: pq.write_table(table, tmp))


def _chunks(ids, size):
    """Contiguous runs of ``ids`` (sorted), cut into pieces of at most ``size``."""
    out, run = [], []
    for i in ids:
        if run and (i != run[-1] + 1 or len(run) >= size):
            out.append(run)
            run = []
        run.append(i)
    if run:
        out.append(run)
    return out


def _done_ids(parts_dir):
    import pyarrow.parquet as pq

    done, seq = set(), 0
    for f in sorted(Path(parts_dir).glob("part-*.parquet")):
        seq = max(seq, int(f.stem.split("-")[1]) + 1)
        done.update(pq.read_table(f, columns=["case_id"]).column("case_id").to_pylist())
    return done, seq


def run_batch(path_or_cases, out=None, parquet=None, options: BatchOptions = BatchOptions(),
              workers=None, chunk_size=DEFAULT_CHUNK_SIZE, scheduler=None, resume=False,
              progress=True, connect_timeout=DEFAULT_CONNECT_TIMEOUT) -> BatchSummary:
    """Run a batch and write its table (CSV ``out`` and/or Parquet ``parquet``).

    Parameters
    ----------
    path_or_cases : str, Path, Sweep or FolderCases
        A sweep file, a folder of problem files, or a loaded case source.
    out, parquet : str, optional
        Output table files; at least one (default: ``<name>_results.csv``).
    options : BatchOptions
        optimize / free / simulate / stages.
    workers : int, optional
        Local worker processes (default: the number of cores); 0 runs in this process.
    chunk_size : int
        Cases per chunk (one part file each).
    scheduler : str, optional
        Address of a Dask distributed scheduler (e.g. ``tcp://host:8786``): run there.
    connect_timeout : float
        Longest wait for the scheduler to answer [s]; one that does not, or that is no
        Dask scheduler, is a :class:`ProblemError` and leaves nothing behind.
    resume : bool
        Continue an interrupted batch with the same outputs: skip the finished case ids.
    progress : bool
        Show a tqdm progress bar on stderr.

    The folders of ``out`` and ``parquet`` must exist and be writable (ProblemError
    naming the folder otherwise; none is created). Local workers end when this process
    ends, however it ends.
    """
    cases = load_cases(path_or_cases) if isinstance(path_or_cases, (str, Path)) \
        else path_or_cases
    if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
        raise ProblemError("--chunk-size", chunk_size, "a whole number >= 1")
    if workers is not None and (not isinstance(workers, int) or workers < 0):
        raise ProblemError("--workers", workers, "a whole number >= 0 (0: in this process)")
    if out is None and parquet is None:
        stem = Path(getattr(cases, "source", None) or getattr(cases, "root", "batch")).stem
        out = f"{stem}_results.csv"
    for key, path in (("--out", out), ("--parquet", parquet)):
        if path is not None:
            _check_folder(key, path)
    main_out = out or parquet
    parts_dir = Path(f"{main_out}.parts")
    cols = columns(cases, options)
    schema = _arrow_schema(cols)
    fingerprint = hashlib.sha256(
        (cases.fingerprint() + options.fingerprint() + json.dumps(list(cols))).encode()
    ).hexdigest()
    manifest = {"fingerprint": fingerprint, "cases": cases.size, "columns": cols,
                "source": getattr(cases, "source", None) or getattr(cases, "root", None),
                "options": dict(zip(("optimize", "free", "simulate", "stages", "certify"),
                                    json.loads(options.fingerprint())))}
    manifest_path = parts_dir / "manifest.json"
    if parts_dir.exists():
        if not resume:
            raise ProblemError("--out", str(main_out),
                               f"{parts_dir} holds an unfinished batch: pass --resume to "
                               "continue it, or delete that directory to start again")
        try:
            old = json.loads(manifest_path.read_text())
        except (OSError, ValueError):
            old = {}
        if old.get("fingerprint") != fingerprint:
            raise ProblemError("--resume", str(parts_dir),
                               "the unfinished batch there was started with other cases or "
                               "options; delete that directory to start again")
        done, seq = _done_ids(parts_dir)
    # connect before anything is written: a scheduler that does not answer leaves nothing
    client = connect_scheduler(scheduler, connect_timeout) if scheduler else None
    if not parts_dir.exists():
        parts_dir.mkdir()
        from recopt.output.files import write_atomic

        write_atomic(manifest_path,
                     lambda tmp: Path(tmp).write_text(json.dumps(manifest, indent=2)))
        done, seq = set(), 0
    todo = [i for i in range(cases.size) if i not in done]
    chunks = _chunks(todo, chunk_size)
    if workers is None:
        workers = os.cpu_count() or 1
    counts = {"failed": 0, "infeasible": 0, "ran": 0}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=cases.size, initial=len(done), unit="case", file=sys.stderr,
                   dynamic_ncols=True, mininterval=0.5, desc="batch")
    t0 = time.perf_counter()

    def finished(rows):
        nonlocal seq
        table = _to_table(rows, cols, schema)
        _atomic_write_parquet(table, parts_dir / f"part-{seq:06d}.parquet")
        seq += 1
        counts["ran"] += len(rows)
        counts["failed"] += sum(r.get("status") in _FAILED for r in rows)
        counts["infeasible"] += sum(r.get("status") == "infeasible" for r in rows)
        if bar is not None:
            bar.update(len(rows))
            bar.set_postfix(failed=counts["failed"], infeasible=counts["infeasible"],
                            refresh=False)

    started = seq
    try:
        if client is not None:
            _run_dask(client, cases, options, chunks, finished)
            where = scheduler
        elif workers == 0 or len(chunks) <= 1:  # one chunk: a pool would not help
            for chunk in chunks:
                finished(run_chunk(cases, chunk, options, options.vectorize))
            where = 0
        else:
            _run_local(workers, cases, options, chunks, finished)
            where = workers
    except BaseException:
        if seq == 0 and started == 0:  # nothing finished: nothing to resume, leave nothing
            import shutil

            shutil.rmtree(parts_dir, ignore_errors=True)
        raise
    finally:
        if bar is not None:
            bar.close()
    seconds = time.perf_counter() - t0
    outputs = _merge_parts(parts_dir, out, parquet, schema)
    import shutil

    shutil.rmtree(parts_dir)
    return BatchSummary(total=cases.size, skipped=len(done), ran=counts["ran"],
                        failed=counts["failed"], infeasible=counts["infeasible"],
                        seconds=seconds, outputs=outputs, workers=where)


def _batch_task(shared, case_ids):
    cases, options = shared
    return run_chunk(cases, case_ids, options, options.vectorize)


def _run_local(workers, cases, options, chunks, finished):
    preload = (["recopt.batch", "recopt.procedure", "numpy"]
               + (["recopt.optimizer"] if options.optimize else [])
               + (["recopt.simulator"] if options.simulate else []))
    run_chunks(_batch_task, (cases, options), chunks, finished, workers=workers,
               preload=preload)


def _run_dask(client, cases, options, chunks, finished):
    run_chunks(_batch_task, (cases, options), chunks, finished, scheduler=client)


def _pool_init(task, shared, main_pid):
    from recopt.batch.procwatch import exit_when_gone

    exit_when_gone(main_pid)  # no worker computes on for a main process that is gone
    _WORKER_STATE["task"], _WORKER_STATE["shared"] = task, shared


def _pool_call(chunk):
    return _WORKER_STATE["task"](_WORKER_STATE["shared"], chunk)


def run_chunks(task, shared, chunks, finished, *, workers=None, scheduler=None, preload=(),
               connect_timeout=DEFAULT_CONNECT_TIMEOUT):
    """Run ``task(shared, chunk)`` for every chunk on local processes or a Dask cluster.

    Parameters
    ----------
    task : callable
        A module-level function (it is pickled by reference).
    shared : object
        Sent once to every worker (picklable).
    chunks : iterable
        The chunks, in order.
    finished : callable
        Called in this process with each chunk's result as it completes (completion
        order, not chunk order).
    workers : int, optional
        Local worker processes (default: the number of cores); 0 runs in this process.
    scheduler : str or dask.distributed.Client, optional
        Address of a Dask distributed scheduler, or a client connected to one (closed at
        the end): run there instead.
    preload : sequence of str
        Modules the local workers' fork server imports once.
    connect_timeout : float
        Longest wait for the scheduler at an address to answer [s] (ProblemError).

    Notes
    -----
    At most 4 chunks per worker are in flight, so memory stays bounded. Local workers
    fork from a clean fork-server process (no fork of this process's threads); like
    spawn, a script that calls this needs the ``if __name__ == "__main__":`` guard.
    On Ctrl-C or a broken pool the workers are stopped at once; each worker also ends
    by itself when this process ends (even by SIGKILL).
    """
    if scheduler is not None:
        client = (connect_scheduler(scheduler, connect_timeout) if isinstance(scheduler, str)
                  else scheduler)
        _chunks_dask(client, task, shared, chunks, finished)
        return
    chunks = list(chunks)
    if workers is None:
        workers = os.cpu_count() or 1
    if workers == 0 or len(chunks) <= 1:  # one chunk: a pool would not help
        for chunk in chunks:
            finished(task(shared, chunk))
        return
    import multiprocessing as mp
    from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait

    if "forkserver" in mp.get_all_start_methods():
        ctx = mp.get_context("forkserver")
        ctx.set_forkserver_preload(list(preload) + ["numpy"])
    else:  # pragma: no cover - Windows, macOS without forkserver
        ctx = mp.get_context("spawn")
    pending = set()
    queue = iter(chunks)
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_pool_init,
                               initargs=(task, shared, os.getpid()))
    try:
        for chunk in queue:  # at most 4 chunks per worker in flight: bounded memory
            pending.add(pool.submit(_pool_call, chunk))
            if len(pending) >= 4 * workers:
                break
        while pending:
            done, pending = wait(pending, return_when=FIRST_COMPLETED)
            for fut in done:
                finished(fut.result())
                nxt = next(queue, None)
                if nxt is not None:
                    pending.add(pool.submit(_pool_call, nxt))
    except BaseException:  # Ctrl-C or a broken pool: stop now, finished parts are kept
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in list((getattr(pool, "_processes", None) or {}).values()):
            proc.terminate()
        raise
    pool.shutdown(wait=True)


def _check_folder(key, path):
    """ProblemError naming the folder of output ``path`` unless it exists and takes files."""
    import tempfile

    folder = Path(path).parent
    shown = str(folder) if str(folder) else "."
    if not folder.is_dir():
        raise ProblemError(key, str(path), f"the folder {shown!r} does not exist (create it "
                           "first)" if not folder.exists() else f"{shown!r} is not a folder")
    try:  # try it: permissions, read-only file systems and quotas all show here
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".recopt-probe-")
    except OSError as exc:
        raise ProblemError(key, str(path), f"the folder {shown!r} cannot be written "
                           f"({exc.strerror})") from None
    os.close(fd)
    os.unlink(probe)


def connect_scheduler(address: str, timeout: float = DEFAULT_CONNECT_TIMEOUT):
    """A Dask ``Client`` connected to the scheduler at ``address`` within ``timeout`` [s].

    Raises :class:`ProblemError` (key ``--scheduler``) when no scheduler answers in time
    or something other than a Dask scheduler answers, and (key ``--connect-timeout``)
    for a timeout that is not a number of seconds in (0, 3600].
    """
    if isinstance(timeout, bool) or not isinstance(timeout, (int, float)) \
            or not 0 < timeout <= 3600:
        raise ProblemError("--connect-timeout", timeout, "seconds, more than 0 and at most "
                           "3600")
    try:
        from dask.distributed import Client
    except ImportError as exc:  # pragma: no cover - dask is an optional dependency
        raise ProblemError("--scheduler", address, "needs dask[distributed]: "
                           "pip install 'dask[distributed]'") from exc
    try:
        return Client(address, timeout=timeout)
    except (OSError, TimeoutError) as exc:
        raise ProblemError("--scheduler", address, f"no Dask scheduler answered within "
                           f"{timeout:g} s (--connect-timeout): {exc}") from None
    except Exception as exc:  # something answered, but not as a Dask scheduler
        raise ProblemError("--scheduler", address, f"is not a Dask scheduler "
                           f"({type(exc).__name__}: {exc})") from None


def _chunks_dask(client, task, shared, chunks, finished):
    from dask.distributed import as_completed

    with client:
        n_workers = max(1, len(client.scheduler_info().get("workers", {})))
        [remote] = client.scatter([shared], broadcast=True)
        queue = iter(chunks)
        futures = []
        for chunk in queue:
            futures.append(client.submit(task, remote, chunk, pure=False))
            if len(futures) >= 4 * n_workers:
                break
        ac = as_completed(futures)
        for fut in ac:
            finished(fut.result())
            fut.release()
            nxt = next(queue, None)
            if nxt is not None:
                ac.add(client.submit(task, remote, nxt, pure=False))


def _merge_parts(parts_dir, out, parquet, schema) -> list:
    """Merge the part files, in case-id order, into the outputs (streamed, atomic)."""
    import pyarrow.csv as pacsv
    import pyarrow.parquet as pq

    parts = []
    for f in Path(parts_dir).glob("part-*.parquet"):
        meta = pq.read_table(f, columns=["case_id"]).column("case_id")
        parts.append((min(meta.to_pylist()) if len(meta) else -1, f))
    parts.sort()
    written = []
    targets = []
    if out:
        targets.append(("csv", out))
    if parquet:
        targets.append(("parquet", parquet))
    writers = []
    try:
        for kind, path in targets:
            tmp = f"{path}.tmp{os.getpid()}"
            w = (pacsv.CSVWriter(tmp, schema) if kind == "csv"
                 else pq.ParquetWriter(tmp, schema))
            writers.append((w, tmp, path))
        for _, f in parts:
            table = pq.read_table(f, schema=schema)
            for w, _, _ in writers:
                w.write_table(table)
    finally:
        for w, _, _ in writers:
            w.close()
    for _, tmp, path in writers:
        os.replace(tmp, path)
        written.append(str(path))
    return written
