"""Sweeps as columns: a chunk of design-only cases evaluated as arrays, end to end.

The sweep's base problem is validated once (a template :class:`~recopt.problem.Problem`);
each swept key is a column whose values are read and checked by the problem file's rules
(once per distinct grid value, or on arrays for a random / Latin-hypercube sample), and
the cross-checks between keys (q_F below q0, ALT_F below ALT_0, the standard atmosphere's
range for a mean density) are array comparisons. The equal-alpha design of every case
comes from the array closed form (:func:`recopt.batch.arrays.vector_designs`); its
parachute stages, constraints, verdicts and table columns are built on arrays too, with
the rules and wording of :mod:`recopt.procedure` (the tests hold the two paths to equal
rows). A case the arrays cannot represent (a value the file's rules refuse, a problem
that design() refuses or answers without stages) is run alone by
:func:`recopt.batch.case.run_case`, so its row and its one-line message are the
per-case path's.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from itertools import repeat
from string import Formatter
from types import SimpleNamespace

import numpy as np

from recopt.batch.arrays import vector_designs
from recopt.batch.case import CONSTRAINT_ORDER, run_case
from recopt.batch.parts import column_values, is_masked
from recopt.batch.sweep import Sweep, label_piece, python_scalar
from recopt.errors import UnitError
from recopt.problem import (
    MAX_COUNT,
    DesignOptions,
    ProblemError,
    problem_from_dict,
    source_name,
    unit_kind,
)
from recopt.procedure import (
    CONSTRAINT_RTOL,
    EXACT_CONSTRAINTS,
    MAX_OPERATING_STAGES,
    constraint_rows,
    unbounded_sentence,
    unbounded_verdict,
    undefined_stage,
    violation_format,
)
from recopt.units import parse_quantity

__all__ = ["COLUMN_KEYS", "fits_columns", "sweep_columns"]

#: swept key -> (Problem field, rule of its value) of the keys a column can carry
COLUMN_KEYS = {
    "deployment.dynamic_pressure": ("deployment_q", "positive"),
    "deployment.weight": ("weight", "positive"),
    "deployment.altitude": ("deployment_altitude", "finite"),
    "final.dynamic_pressure": ("final_q", "positive"),
    "final.altitude": ("final_altitude", "finite"),
    "limits.design_limit_load": ("design_limit_load", "positive"),
    "limits.max_cutter_time": ("max_cutter_time", "positive"),
    "limits.max_time": ("max_time", "positive"),
    "limits.max_altitude_loss": ("max_altitude_loss", "positive"),
    "limits.min_drag_area_ratio": ("min_drag_area_ratio", "ratio"),
    "limits.max_operating_stages": ("max_operating_stages", "count"),
    "limits.max_parachute_stages": ("max_parachute_stages", "count"),
    "design.operating_stages": ("operating_stages", "count"),
    "parachute.shock_factor": ("shock_factor", "shock"),
    "atmosphere.gravity": ("gravity", "positive"),
    "atmosphere.density": ("density", "positive"),
}

_LIMIT_FIELDS = ("max_operating_stages", "max_parachute_stages", "min_drag_area_ratio",
                 "max_cutter_time", "max_time", "max_altitude_loss", "final_altitude")
_BIT = {name: 1 << i for i, name in enumerate(CONSTRAINT_ORDER)}


# ---------------------------------------------------------------------------
# Reading the columns
# ---------------------------------------------------------------------------


def _read_one(name, value):
    """A swept value as problem_from_dict reads it (report units), or None if it refuses it
    (the case then runs alone and gets that error)."""
    rule = COLUMN_KEYS[name][1]
    if isinstance(value, bool):
        return None
    if rule == "count":
        return value if isinstance(value, int) and 1 <= value <= MAX_COUNT else None
    if rule in ("ratio", "shock"):
        if not isinstance(value, (int, float)):
            return None
        try:
            v = float(value)
        except OverflowError:
            return None
        ok = math.isfinite(v) and (0.0 < v <= 1.0 if rule == "ratio" else v >= 1.0)
        return v if ok else None
    try:
        v = parse_quantity(value, unit_kind(name))
    except UnitError:
        return None
    return v if rule == "finite" or v > 0.0 else None


def _read_array(name, values):
    """(values, valid) of a sampled column (floats; whole-number keys already rounded)."""
    rule = COLUMN_KEYS[name][1]
    v = np.asarray(values, dtype=float)
    if rule == "count":
        return v, (v >= 1) & (v <= MAX_COUNT)
    ok = np.isfinite(v)
    if rule == "ratio":
        ok &= (v > 0.0) & (v <= 1.0)
    elif rule == "shock":
        ok &= v >= 1.0
    elif rule == "positive":
        ok &= v > 0.0
    return v, ok


def column_template(sweep, case_ids):
    """The Problem of the first case of ``case_ids`` that reads, if it fits the arrays."""
    for cid in case_ids:
        try:
            p = problem_from_dict(sweep.problem_data(cid), source=sweep.case_label(cid))
        except ProblemError:
            continue
        fits = (isinstance(p.shock_factor, float) and p.payload_drag_area == 0.0
                and p.inflation is None and not p.computed_shock_factor
                and p.design == DesignOptions(operating_stages=p.design.operating_stages))
        return p if fits else None
    return None


def sweep_inputs(sweep, ids):
    """Case labels and input columns of ``ids`` (as run_case writes them), and the read
    value and validity of each swept key per case."""
    pieces, inputs, read = [], {}, {}
    columns = _grid_inputs(sweep, ids) if sweep.method == "grid" else _sample_inputs(sweep, ids)
    for name, shown, values, got in columns:
        pieces.append(shown)
        inputs[name] = values
        read[name] = got
    labels = [", ".join(parts) for parts in zip(*pieces)] if pieces else [""] * len(ids)
    return labels, inputs, read


def _grid_inputs(sweep, ids):
    """(key, label pieces, input column, (value, valid)) of each key of a grid sweep: every
    distinct grid value is read once."""
    codes = np.unravel_index(ids, [len(v) for v in sweep.values])
    for name, vals, code in zip(sweep.keys, sweep.values, codes):
        table, _, key = name.partition(".")
        vals = [python_scalar(v) for v in vals]
        shown = [label_piece(table, key, v) for v in vals]
        shown_value = [json.dumps(v) if isinstance(v, (list, dict)) else v for v in vals]
        got = [_read_one(name, v) for v in vals]
        good = np.array([g is not None for g in got])
        value = np.array([np.nan if g is None else float(g) for g in got])
        code_list = code.tolist()
        yield (name, [shown[c] for c in code_list], [shown_value[c] for c in code_list],
               (value[code], good[code]))


def _sample_inputs(sweep, ids):
    """As :func:`_grid_inputs`, for a random or Latin-hypercube sample (read on arrays)."""
    types = sweep.input_types()
    for j, name in enumerate(sweep.keys):
        table, _, key = name.partition(".")
        col = sweep.sample[ids, j]
        if types[name] == "int":
            col = np.rint(col)
            values = [int(v) for v in col.tolist()]
        else:
            values = col.tolist()
        yield name, [label_piece(table, key, v) for v in values], values, _read_array(name, col)


# ---------------------------------------------------------------------------
# The chunk
# ---------------------------------------------------------------------------


def column_options(sweep, options) -> bool:
    return (isinstance(sweep, Sweep) and not options.optimize and not options.simulate
            and options.vectorize and all(k in COLUMN_KEYS for k in sweep.keys)
            and (options.stages is None or options.stages <= MAX_OPERATING_STAGES))


def fits_columns(cases, options) -> bool:
    """True if the batch runs as columns (:func:`sweep_columns`), judged on its first
    cases."""
    return (column_options(cases, options)
            and column_template(cases, range(min(cases.size, 100))) is not None)


def sweep_columns(sweep, case_ids, options, names):
    """The table columns ``names`` of the cases ``case_ids`` of a design-only sweep.

    Returns
    -------
    dict or None
        Column name -> values, one per case in ``case_ids`` order (a row's values as
        :func:`recopt.batch.case.run_case` gives them): a list, or for numbers a numpy
        array (masked where a value is empty: :func:`recopt.batch.parts.column_values`
        gives its list); None if the sweep does not fit the arrays (then every case
        runs alone).
    """
    if not column_options(sweep, options):
        return None
    t0 = time.perf_counter()
    ids = np.asarray(case_ids, dtype=np.int64)
    template = column_template(sweep, case_ids)
    if template is None:
        return None
    n = len(ids)
    labels, inputs, read = sweep_inputs(sweep, ids)
    fields, ok = column_fields(template, read, n)
    cols = {name: [None] * n for name in names}
    cols["case_id"] = ids
    cols["case"] = labels
    for name, values in inputs.items():
        cols[name] = values
    alone = design_all(template, fields, ok, options, cols)
    seconds = (time.perf_counter() - t0) / n
    cols["seconds"] = np.full(n, seconds)
    put_rows(cols, names, alone, (run_case(sweep, int(ids[i]), options) for i in alone))
    return cols


def put_rows(cols, names, positions, rows) -> None:
    """Write the columns ``names`` of each of ``rows`` (dicts) at its position in ``cols``
    (the columns of these positions as lists, then)."""
    for i, row in zip(positions, rows):
        for name in names:
            if not isinstance(cols[name], list):
                cols[name] = column_values(cols[name])
            cols[name][i] = row.get(name)


def column_fields(template, read, n):
    """Problem field -> array over the cases, and which cases the arrays can carry."""
    ok = np.ones(n, dtype=bool)
    fields = {}
    for name, (value, good) in read.items():
        fields[COLUMN_KEYS[name][0]] = value
        ok &= good
    for field in ("deployment_q", "weight", "deployment_altitude", "final_q",
                  "design_limit_load", "shock_factor", "gravity", *_LIMIT_FIELDS):
        if field not in fields:
            v = getattr(template, field)
            fields[field] = None if v is None else np.full(n, float(v))
    if "operating_stages" not in fields:
        v = template.design.operating_stages
        fields["operating_stages"] = None if v is None else np.full(n, float(v))
    with np.errstate(invalid="ignore"):
        ok &= fields["final_q"] < fields["deployment_q"]
        altf, alt0 = fields["final_altitude"], fields["deployment_altitude"]
        if altf is not None:
            ok &= altf < alt0
        if "density" in fields:
            pass  # a number per case: density_model "value"
        elif template.density_model == "mean":
            from recopt.core.atmosphere import ALTITUDE_RANGE, mean_density

            ok &= (alt0 <= ALTITUDE_RANGE[1]) & (altf >= ALTITUDE_RANGE[0])
            fields["density"] = np.where(ok, mean_density(np.where(ok, alt0, 0.0),
                                                          np.where(ok, altf, 0.0)), np.nan)
        else:
            fields["density"] = np.full(n, template.density)
    stages = fields["operating_stages"]
    if stages is not None:
        ok &= stages <= MAX_OPERATING_STAGES  # design() refuses more, one case at a time
    return fields, ok


def design_all(template, f, ok, options, cols) -> list:
    """Fill ``cols`` for the cases the arrays carry; return the positions left to run alone."""
    idx = np.nonzero(ok)[0]
    if options.stages:
        stages = np.full(len(idx), options.stages)
    elif f["operating_stages"] is not None:
        stages = f["operating_stages"][idx].astype(int)
    else:
        stages = np.zeros(len(idx), dtype=int)
    sub = {k: (None if v is None else v[idx]) for k, v in f.items()}
    res = vector_designs(sub["deployment_q"], sub["weight"], sub["final_q"],
                         sub["design_limit_load"], sub["shock_factor"], sub["density"],
                         sub["gravity"], stages)
    alone = set(np.nonzero(~ok)[0].tolist())
    alone.update(idx[(res["n_min"] == 0) | (res["N"] > MAX_OPERATING_STAGES)].tolist())
    problem_cols = {"weight": "weight", "deployment_q": "deployment_q",
                    "deployment_altitude": "deployment_altitude", "final_q": "final_q",
                    "final_altitude": "final_altitude", "design_limit_load": "design_limit_load",
                    "density": "density", "gravity": "gravity"}
    filled = {}  # column -> the positions written, of the columns scattered as arrays
    for group, seq in res["groups"]:
        pos = idx[group]
        g = {k: (None if v is None else v[group]) for k, v in sub.items()}
        out = design_group(seq, g)
        out["name"] = _names(template, [cols["case"][i] for i in pos.tolist()])
        for col, field in problem_cols.items():
            v = g[field]
            out[col] = [None] * len(pos) if v is None else v
        whole = len(pos) == len(ok)  # every case of the chunk, in order
        for col, values in out.items():
            if whole:
                cols[col] = values
            else:
                _scatter(cols, col, pos, values, filled)
    for col, written in filled.items():
        if not written.all():  # masked where no group wrote
            cols[col] = np.ma.masked_array(cols[col], mask=~written)
    return sorted(alone)


def _scatter(cols, col, pos, values, filled) -> None:
    """Write ``values`` at the positions ``pos`` of column ``col``: into an array when
    they are one (the column, still empty, becomes one; ``filled[col]`` marks the
    positions that hold a value, a masked one not), else into the list."""
    target = cols[col]
    if isinstance(values, np.ndarray):
        if isinstance(target, list):  # no value yet
            target = cols[col] = np.zeros(len(target), dtype=values.dtype)
            filled[col] = np.zeros(len(target), dtype=bool)
        target[pos] = np.ma.getdata(values) if is_masked(values) else values
        filled[col][pos] = ~np.ma.getmaskarray(values) if is_masked(values) else True
        return
    if not isinstance(target, list):
        target = cols[col] = column_values(target)
    for i, v in zip(pos.tolist(), values):
        target[i] = v


def _names(template, labels):
    """The name column: the file's [problem] name, else what problem_from_dict makes of
    the case's label (its source, :func:`recopt.problem.source_name`)."""
    if template.raw.get("problem", {}).get("name"):
        return [template.name] * len(labels)
    from recopt.util.labels import shorten

    return [shorten(source_name(lb)) for lb in labels]


# ---------------------------------------------------------------------------
# One stage count: parachute stages, constraints, verdicts, columns
# ---------------------------------------------------------------------------


def _py_max(values):
    """max() of a list of arrays, element by element, as Python's max compares (a NaN
    first stays; a NaN later is passed over)."""
    out = values[0]
    for v in values[1:]:
        out = np.where(v > out, v, out)
    return out


def _parachutes(area, dar, most):
    """Parachute stage of each stage, (cases, N): recopt.procedure.assign_parachute_stages
    on arrays (greedy by the DAR; the last allowed stage takes the rest)."""
    k, count = area[0].shape[0], len(area)
    chute = np.ones((k, count), dtype=int)
    if dar is None:
        return chute
    m, first = np.ones(k, dtype=int), area[0]
    with np.errstate(all="ignore"):
        for n in range(1, count):
            a = area[n]
            new = (a <= 0) | (first / a < dar * (1 - CONSTRAINT_RTOL)) | (a < first)
            m = m + new
            first = np.where(new, a, first)
            chute[:, n] = m
    if most is not None:
        chute = np.minimum(chute, most.astype(int)[:, None])
    return chute


def _undefined(s, i) -> str | None:
    """Why case i's stage table stops being numbers (:func:`recopt.procedure.undefined_stage`)."""
    return undefined_stage(*([float(v[i]) for v in s[name]]
                             for name in ("alpha", "q_terminal", "q_disreef", "drag_area")))


def _area_ratio(areas):
    """DAR of one parachute stage on arrays, as Python's min() over max() compares."""
    lo = areas[0]
    for a in areas[1:]:
        lo = np.where(a < lo, a, lo)
    with np.errstate(all="ignore"):
        return lo / _py_max(areas)


@dataclass
class _Layout:
    """The cases of one parachute layout, as :func:`recopt.procedure.constraint_rows` reads
    a design: the per-stage columns and the totals, arrays over the cases."""

    stages: SimpleNamespace  #: load, alpha, drag_area: one array per stage
    parachute: list  #: parachute stage of each operating stage
    operating_stages: int
    parachute_stages: int
    final_q: np.ndarray
    cutter_time: np.ndarray
    total_time: np.ndarray
    altitude_loss: np.ndarray
    final_altitude: np.ndarray


def _constraints(s, chute_row, g, count, parachute_count):
    """(name, description, value, limit, sense, kind) of recopt.procedure's constraints
    for one parachute layout, in its order; values and limits are arrays over the cases."""
    layout = _Layout(SimpleNamespace(load=s["load"], alpha=s["alpha"], drag_area=s["drag_area"]),
                     list(chute_row), count, parachute_count, s["final_q"], s["cutter_time"],
                     s["total_time"], s["altitude_loss"],
                     g["deployment_altitude"] - s["altitude_loss"])
    shape = s["q0"].shape
    return [(name, desc, _column(value, shape), _column(limit, shape), sense, kind)
            for name, desc, value, limit, sense, kind, _ in
            constraint_rows(layout, SimpleNamespace(**g), _area_ratio)]


def _column(v, shape):
    """A value of every case: an array over them as it is, a number repeated (a view)."""
    v = np.asarray(v, dtype=float)
    return v if v.shape == shape else np.broadcast_to(v, shape)


def _cutter_time(s, chute_row, count):
    """Longest reefing cutter delay from its parachute's deployment (Design.cutter_time)."""
    delays, start = [], np.zeros_like(s["q0"])
    for n in range(count):
        last_of_chute = n == count - 1 or chute_row[n + 1] != chute_row[n]
        if last_of_chute:
            start = s["t"][n]
        else:
            delays.append(s["t"][n] - start)
    return _py_max(delays) if delays else np.zeros_like(s["q0"])


def _json_floats(matrix):
    """One JSON list per case of the (stages, cases) values (recopt's _floats)."""
    values = np.asarray(matrix, dtype=float)
    count = len(values)
    if (values == values[0]).all():  # the equal alphas: one number shown N times
        return ["[" + ", ".join([text] * count) + "]" for text in _json_texts(values[0])]
    texts = _json_texts(values.T.ravel())  # case by case, stage by stage
    return ["[" + ", ".join(texts[i:i + count]) + "]" for i in range(0, len(texts), count)]


def _json_texts(values) -> list:
    """Each value as JSON writes it (repr; null where not finite)."""
    floats = values.tolist()
    texts = list(map(repr, floats))
    if np.isfinite(values).all():
        return texts
    return [t if math.isfinite(v) else "null" for t, v in zip(texts, floats)]


def _finite(values):
    """The values, masked where not finite (empty in the table); a plain array when all
    are finite (:func:`recopt.batch.parts.is_masked`: no import of numpy.ma then)."""
    values = np.array(values, dtype=float)
    return values if np.isfinite(values).all() else np.ma.masked_invalid(values)


def _met(name, value, limit, sense):
    """(met, margin) of a constraint on arrays, as :attr:`recopt.procedure.Constraint.met`
    judges one value: never met where the value is not finite (the caller silences
    numpy's invalid-value warnings: one state for all the constraints)."""
    finite = np.isfinite(value)
    margin = limit - value if sense == "<=" else value - limit
    if sense == ">":
        return finite & (margin > 0.0), margin
    if name in EXACT_CONSTRAINTS:
        return finite & (margin >= 0.0), margin
    return finite & (margin >= -CONSTRAINT_RTOL * np.maximum(1.0, np.abs(limit))), margin


def _sentences(template, values, limits, margins):
    """``template.format(value, limit, margin)`` of each case (the lists' items; fields 0,
    1, 2 of :func:`recopt.procedure.violation_format`), the limit written into the
    template once where every case has the same (most limits are not swept)."""
    if limits and limits.count(limits[0]) == len(limits):
        return map(_with_field(template, "1", limits[0]).format, values, repeat(None), margins)
    return map(template.format, values, limits, margins)


def _with_field(template, field, value) -> str:
    """The ``str.format`` template ``template`` with its field ``field`` written in, as
    ``template.format`` would write ``value`` there; its other fields left to fill."""
    formatter, out = Formatter(), []
    for literal, name, spec, conversion in formatter.parse(template):
        out.append(_escaped(literal))
        if name == field:
            out.append(_escaped(formatter.format_field(
                formatter.convert_field(value, conversion), spec)))
        elif name is not None:
            out.append("{" + name + (f"!{conversion}" if conversion else "")
                       + (f":{spec}" if spec else "") + "}")
    return "".join(out)


def _escaped(text) -> str:
    """``text`` as a literal of a ``str.format`` template."""
    return text.replace("{", "{{").replace("}", "}}")


@dataclass
class _Verdicts:
    """Every case's verdict, built constraint by constraint."""

    met: np.ndarray  #: every constraint met
    bits: np.ndarray  #: the violated constraints, one bit each (_BIT)
    texts: list  #: per case, the sentence of each violated constraint

    def judge(self, sub, rows, constraints) -> None:
        """Add the verdicts of ``constraints`` (:func:`_constraints`) on the cases ``rows``,
        whose columns are ``sub``; sentences are built for the violated ones only."""
        undefined = {}
        with np.errstate(invalid="ignore"):  # inf - inf: a NaN margin, never met
            judged = [_met(name, value, limit, sense)
                      for name, _, value, limit, sense, _ in constraints]
        for (name, desc, value, limit, sense, kind), (met, margin) in zip(constraints, judged):
            bad = np.nonzero(~met)[0]
            if not bad.size:
                continue
            self.met[rows[bad]] = False
            self.bits[rows[bad]] |= _BIT[name]
            finite = np.isfinite(value[bad])
            shown = bad[finite]  # each case takes at most one sentence per constraint
            sentences = _sentences(violation_format(desc, sense, kind), value[shown].tolist(),
                                   limit[shown].tolist(), np.abs(margin[shown]).tolist())
            for i, text in zip(rows[shown].tolist(), sentences):
                self.texts[i].append(text)
            for b in bad[~finite].tolist():
                if b not in undefined:
                    undefined[b] = _undefined(sub, b)
                self.texts[rows[b]].append(unbounded_sentence(desc,
                                                              unbounded_verdict(undefined[b])))

    def violated(self) -> list:
        """Per case, the names of the violated constraints, comma-separated in order."""
        bits = self.bits.tolist()
        names = {b: ",".join(n for n in CONSTRAINT_ORDER if b & _BIT[n]) for b in set(bits)}
        return [names[b] for b in bits]


def design_group(seq, g) -> dict:
    """The design columns of cases with one stage count (equal alpha, load-limited)."""
    from recopt.core import staging

    count = len(seq.alpha)
    k = g["deployment_q"].shape[0]
    s = {name: [_column(v, (k,)) for v in getattr(seq, name)]
         for name in ("alpha", "drag_area", "q_terminal", "q_disreef", "load", "t", "z")}
    s["q0"] = g["deployment_q"]
    s["total_time"], s["altitude_loss"] = s["t"][-1], s["z"][-1]
    s["final_q"] = s["q_disreef"][-1]
    chute = _parachutes(s["drag_area"], g["min_drag_area_ratio"], g["max_parachute_stages"])
    if (chute == chute[0]).all():  # one layout, as most groups have: no sort, no copies
        layouts = [(chute[0].tolist(), None)]
    else:
        unique, which = np.unique(chute, axis=0, return_inverse=True)
        which = which.reshape(-1)
        layouts = [(row, np.nonzero(which == j)[0]) for j, row in enumerate(unique.tolist())]
    verdicts = _Verdicts(np.ones(k, dtype=bool), np.zeros(k, dtype=np.int64),
                         [[] for _ in range(k)])
    cutter = np.zeros(k)
    parachutes = np.zeros(k, dtype=int)
    for row, rows in layouts:
        if rows is None:  # every case
            rows, sub, gs = np.arange(k), dict(s), g
        else:
            sub = {name: ([v[rows] for v in val] if isinstance(val, list) else val[rows])
                   for name, val in s.items()}
            gs = {name: (None if v is None else v[rows]) for name, v in g.items()}
        sub["cutter_time"] = _cutter_time(sub, row, count)
        cutter[rows] = sub["cutter_time"]
        parachutes[rows] = max(row)
        verdicts.judge(sub, rows, _constraints(sub, row, gs, count, max(row)))
    with np.errstate(all="ignore"):
        args = (g["deployment_q"], g["final_q"], g["weight"], g["design_limit_load"],
                g["shock_factor"], g["density"], g["gravity"])
        ideal_t, ideal_z = staging.ideal_time(*args), staging.ideal_altitude_loss(*args)
    return {
        "status": ["feasible" if m else "infeasible" for m in verdicts.met.tolist()],
        "reason": ["; ".join(t) for t in verdicts.texts],
        "design_feasible": verdicts.met,
        "design_method": ["equal alpha"] * k,
        "design_N": np.full(k, count),
        "design_M": parachutes,
        "design_q0": np.array(g["deployment_q"], dtype=float),
        "design_alphas": _json_floats(s["alpha"]),
        "design_drag_areas": _json_floats(s["drag_area"]),
        "design_total_time": _finite(s["total_time"]),
        "design_altitude_loss": _finite(s["altitude_loss"]),
        "design_cutter_time": _finite(cutter),
        "design_final_q": _finite(s["final_q"]),
        "design_max_load": _finite(_py_max(s["load"])),
        "design_ideal_time": _finite(ideal_t),
        "design_ideal_altitude_loss": _finite(ideal_z),
        "design_violated": verdicts.violated(),
    }
