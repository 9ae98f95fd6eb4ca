"""A chunk of cases, with the vectorized closed form where it fits."""

from __future__ import annotations

import time

from recopt.batch.arrays import vector_designs
from recopt.batch.case import (
    BatchOptions,
    case_inputs,
    columns,
    design_extra,
    design_row,
    problem_row,
    run_case,
)
from recopt.batch.columns import sweep_columns
from recopt.batch.parts import arrow_schema, column_values, table_from_columns, to_table
from recopt.problem import ProblemError, problem_from_dict

__all__ = ["run_chunk", "chunk_table", "vector_designs"]


def _fast_path_fits(problem, options) -> bool:
    """True if the equal-alpha design can be computed by the array closed form."""
    from recopt.problem import DesignOptions

    o = problem.design
    return (not options.optimize and not options.simulate
            and isinstance(problem.shock_factor, float) and problem.payload_drag_area == 0.0
            and problem.inflation is None and not problem.computed_shock_factor
            and o == DesignOptions(operating_stages=o.operating_stages))


def run_chunk(cases, case_ids, options: BatchOptions = BatchOptions(), vectorize=True) -> list:
    """Rows of the cases ``case_ids`` (a failed case is a row with its reason).

    Design-only cases whose problem is the report's default procedure (equal alpha,
    load-limited areas, q0 given, one shock factor, no payload drag) are evaluated
    together by the array closed form (:func:`vector_designs`): a sweep as columns
    (:func:`recopt.batch.columns.sweep_columns`), a folder's problems one by one into
    arrays; the rest one by one. ``--optimize`` cases with alpha free go through the batch
    interior point where it applies (:func:`recopt.batch.optimized.optimized_rows`).
    """
    if options.optimize and vectorize:
        from recopt.batch.optimized import fits_batch_optimizer, optimized_rows

        if fits_batch_optimizer(options):
            return optimized_rows(cases, case_ids, options)
    if not vectorize or options.optimize or options.simulate:
        return [run_case(cases, cid, options) for cid in case_ids]
    names = list(columns(cases, options))
    cols = sweep_columns(cases, case_ids, options, names)
    if cols is not None:
        return [dict(zip(names, values))
                for values in zip(*(column_values(cols[n]) for n in names))]
    return _problem_rows(cases, case_ids, options)


def _problem_rows(cases, case_ids, options) -> list:
    """run_chunk's rows through one Problem per case, the stage tables from the arrays."""
    rows, fast = [], []
    datas, unread = {}, {}
    for cid in case_ids:
        try:
            datas[cid] = cases.problem_data(cid)
        except ProblemError as exc:  # the case's row gives the reason
            unread[cid] = exc
    densities = _mean_densities(datas)
    for cid in case_ids:
        t0 = time.perf_counter()
        row = case_inputs(cases, cid)
        try:
            if cid in unread:
                raise unread[cid]
            problem = _problem(datas[cid], densities.get(cid), cases.case_label(cid))
        except ProblemError as exc:
            row.update(status="bad_input", reason=str(exc), seconds=time.perf_counter() - t0)
            rows.append(row)
            continue
        if _fast_path_fits(problem, options):
            row.update(problem_row(problem))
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


def chunk_table(cases, case_ids, options: BatchOptions = BatchOptions()):
    """The table (pyarrow) of the cases ``case_ids``: :func:`run_chunk`'s rows, built as
    columns where the sweep allows (no row dicts then)."""
    cols = columns(cases, options)
    schema = arrow_schema(cols)
    # the array paths write their texts in report units: SI texts come from each case's
    # Messages
    report = options.units == "report"
    data = sweep_columns(cases, case_ids, options, list(cols)) if report else None
    if data is None and options.optimize and report:
        from recopt.batch.optimized import optimized_columns

        data = optimized_columns(cases, case_ids, options, list(cols))
    if data is not None:
        return table_from_columns(data, cols, schema)
    return to_table(run_chunk(cases, case_ids, options, options.vectorize and report), cols,
                    schema)


def _mean_densities(datas: dict) -> dict:
    """case id -> standard mean density of ALT_0 and ALT_F, for many cases at once.

    Only for cases whose ``[atmosphere] density`` is "mean" (or absent, the default)
    and whose altitudes are plain numbers [ft] inside the standard atmosphere; the
    others are left to problem_from_dict (which computes or rejects them itself).
    Uses :func:`recopt.core.atmosphere.mean_density` on arrays.
    """
    import numpy as np

    from recopt.core.atmosphere import ALTITUDE_RANGE, mean_density

    low, high = ALTITUDE_RANGE
    ids, alt0, altf = [], [], []
    for cid, data in datas.items():
        try:
            if data.get("atmosphere", {}).get("density", "mean") != "mean":
                continue
            a0, af = data["deployment"]["altitude"], data["final"]["altitude"]
        except (KeyError, AttributeError, TypeError):
            continue
        if (isinstance(a0, bool) or isinstance(af, bool) or not isinstance(a0, (int, float))
                or not isinstance(af, (int, float)) or not (low <= af < a0 <= high)):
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
                update = {**design_row(d), **design_extra(d),
                          "status": "feasible" if d.feasible else "infeasible",
                          "reason": "; ".join(d.violations)}
            except Exception:  # noqa: BLE001 - run_case gives this case its row
                fallback.append(i)
                continue
            rows[i].update(update)
    return sorted(fallback)
