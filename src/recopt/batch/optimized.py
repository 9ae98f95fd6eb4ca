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
the solvers' tolerance in the optimal alphas.
"""

from __future__ import annotations

import time

from recopt.batch.case import BatchOptimum, BatchOptions, run_case
from recopt.problem import ProblemError, problem_from_dict

__all__ = ["fits_batch_optimizer", "optimized_rows"]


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
