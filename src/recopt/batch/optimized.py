"""The ``--optimize`` cases of a chunk through the batch interior point where it applies.

The cases whose optimization the batch interior point covers
(:func:`recopt.optimizer.optimize_many`: alpha free, altitude or time, load-limited
stages, no payload drag, no existing canopy, limits convex in the objective's
coordinates, one parachute stage) are solved together; each optimum is re-evaluated by
:func:`recopt.procedure.evaluate` and handed to :func:`recopt.batch.case.run_case`, which
writes the case's row around it as it does around ``optimize()``'s (design, status,
warnings, simulation). A case the interior point leaves without a feasible optimum (or,
with ``--certify``, without a certificate), and every other case, runs through
``run_case`` and ``optimize()`` alone, so a row is the same whichever path made it, up to
the solvers' tolerance in the optimal alphas. A sweep that fits the arrays of
:mod:`recopt.batch.columns` runs as columns instead (:func:`optimized_columns`).
"""

from __future__ import annotations

import time
from dataclasses import replace

from recopt.batch.case import BatchOptimum, BatchOptions, run_case
from recopt.problem import ProblemError, problem_from_dict

__all__ = ["fits_batch_optimizer", "optimized_rows", "optimized_columns"]


def fits_batch_optimizer(options: BatchOptions) -> bool:
    """True if the options are ones the batch interior point answers (alphas free)."""
    from recopt.optimizer.interior import MANY_OBJECTIVES

    return (options.optimize in MANY_OBJECTIVES and options.free in (None, ("alpha",))
            and options.time_limit is None)


def optimized_rows(cases, case_ids, options: BatchOptions) -> list:
    """Rows of the cases ``case_ids`` with ``options.optimize`` (see the module)."""
    from recopt.optimizer.formulation import default_stages

    problems, batch = {}, []
    for cid in case_ids:
        try:
            p = problem_from_dict(cases.problem_data(cid), source=cases.case_label(cid))
            n = options.stages or default_stages(p, options.optimize)
        except ProblemError:
            continue  # run_case gives its row
        problems[cid] = p
        if _one_parachute(p, n):
            batch.append((cid, p, n))
    optima = _solve_together(batch, options) if batch else {}
    return [run_case(cases, cid, options, problems.get(cid), optima.get(cid))
            for cid in case_ids]


def _one_parachute(problem, n) -> bool:
    # the assignment optimize() gives (Eqs. 25-33): one parachute stage without a DAR
    # or with one parachute stage allowed, unless the file assigns the stages itself
    spp = problem.design.stages_per_parachute
    if spp is not None and sum(spp) == n:
        return len(spp) == 1
    return problem.max_parachute_stages == 1 or problem.min_drag_area_ratio is None


def _solve_together(batch, options) -> dict:
    """case id -> BatchOptimum of the ``batch`` cases the interior point answers."""
    from recopt.optimizer import optimize_many
    from recopt.procedure import evaluate

    t0 = time.perf_counter()
    many = optimize_many([p for _, p, _ in batch], options.optimize, stages=options.stages,
                         check=options.certify, fallback=False, others=False)
    share = (time.perf_counter() - t0) / len(batch)
    optima = {}
    for k, (cid, p, n) in enumerate(batch):
        t = time.perf_counter()
        certified = bool(many.certified[k] == 1.0) if options.certify else None
        if not (many.status[k] == "optimal" and many.success[k] and many.stages[k] == n
                and certified is not False):
            continue
        d = evaluate(p, p.deployment_q, [float(a) for a in many.alpha[k, :n]], None, [n],
                     method=f"optimal ({options.optimize}, batch interior point)")
        if not d.feasible:
            continue
        value = d.altitude_loss if options.optimize == "altitude" else d.total_time
        optima[cid] = BatchOptimum(design=d, value=float(value), certified=certified,
                                   iterations=int(many.iterations[k]),
                                   solver=str(many.solver[k]),
                                   seconds=share + time.perf_counter() - t)
    return optima


# ---------------------------------------------------------------------------
# A sweep as columns: no Problem per case
# ---------------------------------------------------------------------------

#: the opt_ columns run_case writes, from the design columns of the same stage table
_OPT_FROM_DESIGN = ("feasible", "N", "q0", "alphas", "drag_areas", "total_time",
                    "altitude_loss", "cutter_time", "final_q", "violated")


def optimized_columns(sweep, case_ids, options: BatchOptions, names):
    """The table columns ``names`` of an ``--optimize`` chunk of a sweep, as columns.

    The sweep's design columns come from the array closed form
    (:func:`recopt.batch.columns.sweep_columns`' path), the optima from one
    :func:`recopt.optimizer.optimize_columns` call per stage count, and their stage
    tables, constraints and verdicts from the same arrays as the design's; a case the
    arrays or the interior point do not answer (not optimal, not feasible, with
    ``--certify`` not certified) runs alone through ``run_case``.

    Returns
    -------
    dict or None
        Column name -> list of values in ``case_ids`` order; None if the sweep or the
        options do not fit (then :func:`optimized_rows` answers).
    """
    import numpy as np

    from recopt.batch import columns as cl

    design_only = replace(options, optimize=None)
    if not (fits_batch_optimizer(options) and not options.simulate
            and options.units == "report" and cl.column_options(sweep, design_only)):
        return None
    t0 = time.perf_counter()
    ids = np.asarray(case_ids, dtype=np.int64)
    template = cl.column_template(sweep, case_ids)
    if template is None:
        return None
    n = len(ids)
    labels, inputs, read = cl.sweep_inputs(sweep, ids)
    fields, ok = cl.column_fields(template, read, n)
    cols = {name: [None] * n for name in names}
    cols["case_id"], cols["case"] = ids.tolist(), labels
    cols.update(inputs)
    alone = set(cl.design_all(template, fields, ok, design_only, cols))
    carried = np.array([i not in alone for i in range(n)], dtype=bool)
    answered = _optima_columns(fields, carried, options, cols)
    seconds = (time.perf_counter() - t0) / n
    cols["seconds"] = [seconds] * n
    cols["opt_seconds"] = [seconds if a else None for a in answered.tolist()]
    alone = np.nonzero(~answered)[0].tolist()
    cl.put_rows(cols, names, alone, (run_case(sweep, int(ids[i]), options) for i in alone))
    return cols


def _optima_columns(f, carried, options, cols):
    """Fill the opt_ columns (and status, reason) of the cases the batch answers; which."""
    import numpy as np

    from recopt.batch.arrays import vector_designs

    k = len(carried)
    answered = np.zeros(k, dtype=bool)
    idx = np.nonzero(carried & _one_parachute_columns(f, k))[0]
    if not idx.size:
        return answered
    sub = {key: (None if v is None else v[idx]) for key, v in f.items()}
    stages = (np.full(len(idx), options.stages) if options.stages
              else np.zeros(len(idx), dtype=int) if sub["operating_stages"] is None
              else sub["operating_stages"].astype(int))
    counts = vector_designs(sub["deployment_q"], sub["weight"], sub["final_q"],
                            sub["design_limit_load"], sub["shock_factor"], sub["density"],
                            sub["gravity"], stages)["N"]
    altitude_limit = _altitude_limit(sub)
    for count in np.unique(counts).tolist():
        if count < 1:
            continue
        rows = np.nonzero(counts == count)[0]
        g = {key: (None if v is None else v[rows]) for key, v in sub.items()}
        limit = None if altitude_limit is None else altitude_limit[rows]
        found = _optima_of_count(count, g, limit, options)
        if found is not None:
            pick, many, out = found
            _fill_optima(cols, answered, idx[rows[pick]].tolist(), pick, many, out, options)
    return answered


def _one_parachute_columns(f, k):
    """Which cases have one parachute stage, as :func:`_one_parachute` judges."""
    import numpy as np

    if f["min_drag_area_ratio"] is None:
        return np.ones(k, dtype=bool)
    most = f["max_parachute_stages"]
    return np.zeros(k, dtype=bool) if most is None else most == 1


def _altitude_limit(g):
    """The tighter of the altitude-loss limit and ALT_0 - ALT_F per case, or None."""
    import numpy as np

    limits = [z for z in (g["max_altitude_loss"], None if g["final_altitude"] is None
                          else g["deployment_altitude"] - g["final_altitude"])
              if z is not None]
    return np.fmin(*limits) if len(limits) == 2 else (limits or [None])[0]


def _optima_of_count(count, g, altitude_limit, options):
    """(pick, result, design columns) of the cases with ``count`` stages that the batch
    interior point solves (``pick``: their positions in ``g``), or None if none."""
    import numpy as np

    from recopt.batch.columns import design_group
    from recopt.batch.parts import column_values
    from recopt.core import staging
    from recopt.optimizer import optimize_columns

    many = optimize_columns(
        options.optimize, (count,), q0=g["deployment_q"], final_q=g["final_q"],
        weight=g["weight"], design_limit_load=g["design_limit_load"],
        shock_factor=np.repeat(g["shock_factor"][:, None], count, axis=1),
        density=g["density"], gravity=g["gravity"],
        min_drag_area_ratio=g["min_drag_area_ratio"], max_cutter_time=g["max_cutter_time"],
        max_time=g["max_time"], altitude_limit=altitude_limit, check=options.certify)
    good = (many.status == "optimal") & many.success
    if options.certify:
        good &= many.certified == 1.0
    if not good.any():
        return None
    pick = np.nonzero(good)[0]
    gp = {key: (None if v is None else v[pick]) for key, v in g.items()}
    alphas = np.nan_to_num(many.alpha[pick], nan=0.0)
    with np.errstate(all="ignore"):
        seq = staging.stage_sequence(gp["deployment_q"], [alphas[:, j] for j in range(count)],
                                     gp["weight"], gp["design_limit_load"],
                                     gp["shock_factor"], gp["density"], gp["gravity"])
    return pick, many, {name: column_values(values)
                        for name, values in design_group(seq, gp).items()}


def _fill_optima(cols, answered, positions, pick, many, out, options):
    """Write the optima ``out`` (design columns of the solved cases ``pick``) into the
    opt_ columns at ``positions``; an optimum that fails a constraint is left to run_case."""
    value = out["design_altitude_loss" if options.optimize == "altitude"
                else "design_total_time"]
    for j, pos in enumerate(positions):
        if not out["design_feasible"][j] or value[j] is None:
            continue  # run_case answers it (the batch's optimum fails a constraint)
        answered[pos] = True
        for key in _OPT_FROM_DESIGN:
            cols[f"opt_{key}"][pos] = out[f"design_{key}"][j]
        cols["opt_success"][pos], cols["opt_status"][pos] = True, "optimal"
        cols["opt_certified"][pos] = True if options.certify else None
        cols["opt_value"][pos] = float(value[j])
        cols["opt_iterations"][pos] = int(many.iterations[pick[j]])
        cols["opt_solver"][pos] = str(many.solver[pick[j]])
        cols["status"][pos], cols["reason"][pos] = "feasible", ""
