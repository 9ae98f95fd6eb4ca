"""Case sources of a batch: sweep files (grid, random, Latin hypercube) and folders.

The sweep file format: docs/batch.md.
"""

from __future__ import annotations

import copy
import hashlib
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from recopt.problem import (
    SCHEMA,
    ProblemError,
    apply_overrides,
    parse_toml,
    problem_from_dict,
    read_bounded,
)

__all__ = ["Sweep", "FolderCases", "load_sweep", "load_cases", "SWEEP_METHODS"]

SWEEP_METHODS = ("grid", "random", "lhs")
#: most cases of a sweep: a random sample is held as one array (cases x keys), a grid as
#: its values, and either must fit in memory
MAX_CASES = 10_000_000
#: table of a sweep file -> its own keys ([base] and [sweep] also hold problem tables and
#: swept "table.key" entries; docs/batch.md)
SWEEP_SCHEMA = {
    "base": ("file", "problem", "drop"),
    "sweep": ("method", "samples", "seed"),
    "run": ("optimize", "free", "simulate", "stages"),
}
_SPEC_KEYS = {"start", "stop", "num", "low", "high", "values", "log"}


def _sweep_error(key, value, allowed, source):
    return ProblemError(f"[sweep] {key}" if not key.startswith("[") else key, value, allowed,
                        source)


def _flatten_parameters(table: dict, source: str) -> dict:
    """``{"deployment": {"weight": [..]}}`` or ``{"deployment.weight": [..]}`` -> flat."""
    out = {}
    for name, value in table.items():
        if name in SWEEP_SCHEMA["sweep"]:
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


def _whole(value, minimum: int) -> bool:
    """True if ``value`` is an int (not a bool) of at least ``minimum``."""
    return isinstance(value, int) and not isinstance(value, bool) and value >= minimum


#: the unit kind of each number of a problem key whose values are lists, by the key's
#: SCHEMA or INFLATION_KEYS kind (a "design.drag_areas" list holds areas)
ELEMENT_KINDS = {"drag_areas": "area", "cutter_times": "time", "diameters": "length",
                 "stage_time": "time"}


def _schema_kind(name):
    """The kind SCHEMA gives the sweep key ``name`` ("" for none), an [inflation] key's
    from the inflation model's own tables (recopt.inflation.model.INFLATION_KEYS, and
    STAGE_VALUE_KINDS for a per-stage key with units: "stage_time" for t_k)."""
    table, _, key = name.partition(".")
    kind = SCHEMA.get(table, {}).get(key, ("",))[0]
    if kind == "inflation":
        from recopt.inflation.model import INFLATION_KEYS, STAGE_VALUE_KINDS

        kind = INFLATION_KEYS[key][0]
        if kind == "stage_values" and key in STAGE_VALUE_KINDS:
            kind = f"stage_{STAGE_VALUE_KINDS[key]}"
    return kind


def _element_kind(name):
    """The unit kind in which a string inside a list value of the sweep key ``name`` is
    read (a drag area "9.3 m^2" of a "design.drag_areas" list), or None."""
    return ELEMENT_KINDS.get(_schema_kind(name))


def _quantity_kind(name):
    """The unit kind (recopt.units.REPORT_UNITS) in which a string value of the sweep key
    ``name`` is read ("3 km"), or None for a key without one."""
    from recopt.units import REPORT_UNITS

    kind = _schema_kind(name)
    if kind == "stiffness":  # [inflation] line_stiffness: a bare number in lbf/ft
        return None
    kind = {"diameters": "length", "stage_time": "time"}.get(kind, kind)
    return kind if kind in REPORT_UNITS else None


def _number(name, spec, field_, source):
    """A bound of a sweep key: a number in the report's unit, or a string with units
    ("3 km") read in the unit kind of the key (converted to the report's unit)."""
    from recopt.units import UnitError, parse_quantity

    v = spec.get(field_) if isinstance(spec, dict) else None
    kind = _quantity_kind(name)
    if isinstance(v, str) and kind is not None:
        try:
            v = parse_quantity(v, kind)
        except UnitError as exc:
            raise _sweep_error(name, spec, f"{field_!r}: {exc}", source) from None
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise _sweep_error(name, spec, f"{field_!r} must be a finite number or a quantity with "
                           "units", source)
    return float(v)


def _quantities(name, values, source) -> list:
    """``values`` with each string of a key with units read as a quantity of its kind, in
    the report's unit (as a {start, stop} bound is), and each string inside a list value
    of a key of lists of quantities (:func:`_element_kind`) read as one of its elements;
    a sweep error if one is not.

    Such a string could not make any case: it is the file's error, not one row per case.
    Read here, the table's column of the key holds numbers in the report's unit (converted
    by --units si with the others), as it does for a linspace.
    """
    from recopt.units import UnitError, parse_quantity

    kind, element = _quantity_kind(name), _element_kind(name)
    if kind is None and element is None:
        return list(values)

    def read(v, kind):
        try:
            return parse_quantity(v, kind)
        except UnitError as exc:
            raise _sweep_error(name, values, f"{v!r}: {exc}", source) from None

    out = []
    for v in values:
        if isinstance(v, str) and kind is not None:
            v = read(v, kind)
        elif isinstance(v, list) and element is not None:
            v = [read(x, element) if isinstance(x, str) else x for x in v]
        out.append(v)
    return out


def _known_entries(name, spec: dict, allowed: set, source) -> None:
    """A sweep error naming an entry of ``spec`` that is not ``allowed`` (a typo such as
    step = 1 would otherwise be dropped without a word)."""
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise _sweep_error(name, spec, f"unknown entries {unknown}; allowed: "
                           f"{', '.join(sorted(allowed))}", source)


def _grid_values(name, spec, source):
    import numpy as np

    if isinstance(spec, list):
        if not spec:
            raise _sweep_error(name, spec, "give at least one value", source)
        return _quantities(name, spec, source)
    if isinstance(spec, dict) and "values" in spec and isinstance(spec["values"], list):
        return _grid_values(name, spec["values"], source)
    if isinstance(spec, dict) and {"start", "stop", "num"} <= set(spec):
        _known_entries(name, spec, {"start", "stop", "num", "log"}, source)
        start, stop = _number(name, spec, "start", source), _number(name, spec, "stop", source)
        num = spec["num"]
        if not _whole(num, 1) or num > MAX_CASES:
            raise _sweep_error(name, spec, f"'num' must be a whole number from 1 to "
                               f"{MAX_CASES:,}", source)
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
    _known_entries(name, spec, {"low", "high", "log"}, source)
    low, high = _number(name, spec, "low", source), _number(name, spec, "high", source)
    if not low < high:
        raise _sweep_error(name, spec, "'low' must be below 'high'", source)
    if spec.get("log", False) and low <= 0:
        raise _sweep_error(name, spec, "a log scale needs positive bounds", source)
    return low, high, bool(spec.get("log", False))


def label_piece(table, key, value) -> str:
    """``table.key=value`` of a case label (numbers as %g, strings quoted)."""
    if isinstance(value, str):
        return f"{table}.{key}={value!r}"
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return f"{table}.{key}={value:g}"
    return f"{table}.{key}={value}"


def python_scalar(value):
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
    base_file: str | None = None  #: the problem file [base] names, if any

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
                out.append((table, key, python_scalar(vals[i])))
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
        return ", ".join(label_piece(t, k, v) for t, k, v in self.overrides(case_id))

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
            h.update(read_bounded(f))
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
        raw = read_bounded(path)
    except OSError as exc:
        raise ProblemError(key, value, f"cannot be read{where}: {exc.strerror}", source) \
            from None
    data = parse_toml(raw, str(path), key, value, source)
    return raw.decode("utf-8"), data


def _check_tables(data: dict, source: str) -> None:
    if "deployment" in data and not {"base", "sweep"} & data.keys():
        # the usual slip: a problem file where the batch takes a sweep or a folder
        raise ProblemError("(file)", source, "is a problem file, not a sweep file: give "
                           "a sweep file ([base], [sweep]) or a folder of problem files, or "
                           "run recopt design on it", None)
    for table in data:
        if table not in SWEEP_SCHEMA:
            raise ProblemError(f"[{table}]", "(table)", "unknown table of a sweep file; "
                               f"allowed: {', '.join(f'[{t}]' for t in SWEEP_SCHEMA)}", source)


def _base_reference(base_table: dict, path: Path, source: str):
    """(problem dict, its text, its path) of the problem file [base] names, or
    ({}, "", None) if none."""
    ref_key = "file" if "file" in base_table else "problem"
    if not (ref_key == "file" or isinstance(base_table.get("problem"), str)):
        return {}, "", None
    ref = base_table[ref_key]
    if not isinstance(ref, str):
        raise ProblemError(f"[base] {ref_key}", ref, "a path to a problem file (TOML)", source)
    ref_path = (path.parent / ref) if not os.path.isabs(ref) else Path(ref)
    ref_text, base = _read_toml(ref_path, f"[base] {ref_key}", ref, source, f" ({ref_path})")
    return base, "\n#base\n" + ref_text, str(ref_path)


def _drop(base: dict, drop, source: str) -> None:
    """Remove the tables and "table.key" entries of ``[base] drop`` from ``base``."""
    if not isinstance(drop, list) or not all(isinstance(d, str) for d in drop):
        raise ProblemError("[base] drop", drop, 'a list of tables or "table.key" strings',
                           source)
    for item in drop:
        table, _, key = item.partition(".")
        holder, name = (base.get(table), key) if key else (base, table)
        if not isinstance(holder, dict) or name not in holder:
            raise ProblemError("[base] drop", item, "not in the base problem", source)
        del holder[name]


def _inline_tables(base_table: dict, source: str) -> dict:
    """The problem tables written inside [base] ([base.deployment] ...)."""
    # a string `problem` names the problem file; a table `problem` is the [problem] table
    inline = {k: v for k, v in base_table.items()
              if k not in SWEEP_SCHEMA["base"] or (k == "problem" and not isinstance(v, str))}
    for table, content in inline.items():
        if not isinstance(content, dict):
            raise ProblemError(f"[base] {table}", content, "inline problem data are tables "
                               "([base.deployment] ...)", source)
    return inline


def _read_base(base_table, path: Path, source: str):
    """(base problem dict, the referenced file's text for the hash, its path) of the [base]
    table."""
    if not isinstance(base_table, dict):
        raise ProblemError("[base]", base_table if base_table is not None else "(missing)",
                           'required: file = "FILE.toml" and/or inline problem tables '
                           "([base.deployment] ...)", source)
    base, ref_text, ref_path = _base_reference(base_table, path, source)
    _drop(base, base_table.get("drop", []), source)
    base = _merge(base, _inline_tables(base_table, source))
    if not base:
        raise ProblemError("[base]", "(empty)", 'give file = "FILE.toml" or inline problem '
                           "tables", source)
    return base, ref_text, ref_path


def _read_sweep_table(sweep, source: str):
    """(method, {"table.key": spec}) of the [sweep] table, every key checked."""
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
    return method, params


def _read_run(run, source: str) -> dict:
    allowed = ", ".join(SWEEP_SCHEMA["run"])
    if not isinstance(run, dict):
        raise ProblemError("[run]", run, f"a table: {allowed}", source)
    for key in run:
        if key not in SWEEP_SCHEMA["run"]:
            raise ProblemError(f"[run] {key}", run[key], f"unknown key; allowed: {allowed}",
                               source)
    if "simulate" in run and not isinstance(run["simulate"], bool):
        # a string such as "false" would otherwise be a true value
        raise ProblemError("[run] simulate", run["simulate"], "true or false", source)
    return run


def _grid(sweep: dict, params: dict, source: str) -> list:
    """One list of values per swept key (counts given as whole floats read as ints)."""
    for key in ("samples", "seed"):
        if key in sweep:
            raise ProblemError(f"[sweep] {key}", sweep[key],
                               'only for method = "random" or "lhs"', source)
    values = []
    for name, spec in params.items():
        vals = _grid_values(name, spec, source)
        table, _, key = name.partition(".")
        if SCHEMA[table][key][0] == "count":
            vals = [int(v) if isinstance(v, float) and v.is_integer() else v for v in vals]
        values.append(vals)
        if math.prod(len(v) for v in values) > MAX_CASES:
            raise ProblemError("[sweep]", " x ".join(str(len(v)) for v in values),
                               f"a grid of at most {MAX_CASES:,} cases", source)
    return values


def _sample_plan(sweep: dict, method: str, params: dict, source: str):
    """(samples, seed, bounds) of a random or Latin hypercube sweep, each checked."""
    samples = sweep.get("samples")
    if not _whole(samples, 1) or samples > MAX_CASES:
        raise ProblemError("[sweep] samples", samples if samples is not None else
                           "(missing)", f'method = "{method}" needs samples = a whole '
                           f"number from 1 to {MAX_CASES:,}", source)
    seed = sweep.get("seed", 0)
    if not _whole(seed, 0):
        raise ProblemError("[sweep] seed", seed, "a whole number >= 0", source)
    return samples, seed, [_bounds(name, spec, source) for name, spec in params.items()]


def _sample(method: str, samples: int, seed: int, bounds: list):
    """Array (samples, keys) of a random or Latin hypercube sweep within each key's bounds."""
    import numpy as np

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
    return np.column_stack(cols)


def _check_base_problem(sweep: Sweep, source: str) -> None:
    """A clear error now, rather than one row per case, if the base is not a problem."""
    try:
        problem_from_dict(sweep.problem_data(0), source=source)
    except ProblemError as exc:
        swept = {f"[{n.partition('.')[0]}] {n.partition('.')[2]}" for n in sweep.keys}
        if exc.key not in swept:
            raise ProblemError(exc.key, exc.value, f"{exc.allowed} (in the sweep's base "
                               "problem)", source) from None


def load_sweep(path, before_sampling=None) -> Sweep:
    """Read and check a sweep file (TOML); ProblemError names any malformed key.

    ``before_sampling``, if given, is called with the sweep once its files are read and its
    keys checked, before a random or Latin hypercube sample is drawn and the base problem
    is checked on the first case: a command checks its own options there, so that bad
    ones are refused without the sampling (scipy.stats, for a Latin hypercube).
    """
    path = Path(path)
    source = str(path)
    text, data = _read_toml(path, "(file)", source)
    _check_tables(data, source)
    base, ref_text, base_file = _read_base(data.get("base"), path, source)
    method, params = _read_sweep_table(data.get("sweep"), source)
    run = _read_run(data.get("run", {}), source)
    out = Sweep(base=base, keys=list(params), method=method, source=source, run=run,
                text_hash=hashlib.sha256((text + ref_text).encode()).hexdigest(),
                base_file=base_file)
    if method == "grid":
        out.values = _grid(data["sweep"], params, source)
    else:
        plan = _sample_plan(data["sweep"], method, params, source)
    if before_sampling is not None:
        before_sampling(out)
    if method != "grid":
        out.sample = _sample(method, *plan)
    _check_base_problem(out, source)
    return out


def load_cases(path, before_sampling=None):
    """A :class:`Sweep` (a TOML file) or :class:`FolderCases` (a directory).

    ``before_sampling``: as in :func:`load_sweep`; for a folder, called before it returns.
    """
    p = Path(path)
    if p.is_dir():
        files = sorted(str(f) for f in p.glob("*.toml"))
        if not files:
            raise ProblemError("DIR_OR_SWEEP", str(path), "the folder holds no *.toml problem "
                               "files")
        cases = FolderCases(files=files, root=str(p))
        if before_sampling is not None:
            before_sampling(cases)
        return cases
    if not p.exists():
        raise ProblemError("DIR_OR_SWEEP", str(path), "no such file or folder")
    return load_sweep(p, before_sampling)
