"""One solve of a cached solver: initial guess, bounds, the CasADi call, its outcome.

One CasADi ``nlpsol`` is built per :class:`recopt.optimizer.formulation.Structure` and
cached here; the problem data are its parameters, so a batch of problems with the same
structure reuses one solver.
"""

from __future__ import annotations

import math
import time

from recopt.core import staging
from recopt.errors import ProblemError
from recopt.optimizer import fatrop, ipopt
from recopt.optimizer.baseline import clear_baselines
from recopt.optimizer.constants import (
    ACTIVE_TOL,
    DEFAULT_TIME_LIMIT,
    OBJECTIVE_KINDS,
    cost_unit,
)
from recopt.optimizer.formulation import (
    Layout,
    Structure,
    decode,
    initial_guess,
    nlp_data,
    variable_bounds,
)
from recopt.procedure import Design, evaluate
from recopt.procedure.evaluation import float_table
from recopt.procedure.verdicts import Judged
from recopt.util import buildcache

__all__ = ["FATROP_SHARE", "FATROP_SECONDS", "SolveOutcome", "clear_cache", "solver_cache_size",
           "get_solver", "own_limit", "solve_once", "evaluate_outcome", "ending_at_final_q",
           "active_constraints"]

_CACHE: dict = {}
#: most of the time left that a FATROP solve is given: one ended at its time-out leaves
#: the rest to IPOPT's re-solve
FATROP_SHARE = 0.5
#: longest wall time a FATROP solve is given [s]. A solve of the staging NLP that answers
#: takes far less (docs/theory.md, "FATROP's unbounded loop"), so one still running then
#: is in FATROP's loop, and waiting out FATROP_SHARE of a long limit would only delay
#: IPOPT's answer
FATROP_SECONDS = 2.0
#: limit data entry -> unit kind of the limit (for a multiplier's cost unit)
_LIMIT_KINDS = {"qF": "pressure", "DLL": "force", "Tc": "time", "Tmax": "time",
                "Zmax": "length", "DAR": "dimensionless"}


def clear_cache() -> None:
    """Drop every cached solver and baseline (the next solve rebuilds them)."""
    from recopt.optimizer import watchdog  # the FATROP solves' worker: not every call's

    _CACHE.clear()
    watchdog.stop()
    fatrop.clear_checks()
    clear_baselines()


def solver_cache_size() -> int:
    """Number of cached solvers (one per problem structure)."""
    return len(_CACHE)


def get_solver(s: Structure):
    """((solver, constraint infos, layout), build time [s]: 0 when it came from the cache)."""
    hit = _CACHE.get(s)
    if hit is not None:
        return hit, 0.0
    t0 = time.perf_counter()
    try:
        built = buildcache.built("nlpsol", s, lambda: (fatrop if s.solver == "fatrop"
                                                       else ipopt).build(s))
    except RuntimeError as exc:
        # CasADi refuses an option it does not know while building, with a page of them
        unknown = next((line.rpartition("Unknown option: ")[2]
                        for line in str(exc).splitlines() if "Unknown option: " in line), None)
        if unknown is None or not s.options:
            raise
        raise ProblemError("solver_options", dict(s.options),
                           f"CasADi knows no option {unknown!r} of {s.solver}") from None
    _CACHE[s] = built
    return built, time.perf_counter() - t0


class SolveOutcome:
    """What one solver call returned.

    Attributes
    ----------
    return_status : str
        IPOPT's return status ("Solve_Succeeded" also for a successful FATROP solve),
        "error: ..." when CasADi raised, "time limit: ..." when the worker gave no answer
        in time (:mod:`recopt.optimizer.watchdog`), "skipped: ..." when FATROP was not
        given the data (badly scaled, :data:`recopt.optimizer.fatrop.SCALE_LIMIT`, or no
        worker to bound it).
    converged : bool
    solve_time, build_time : float
        Wall time of the solver call, of building the solver (0 if cached). [s]
    iterations : int
    constraints : list
        ConstraintInfo of every row (None for FATROP's dynamics rows).
    layout : Layout
    values : dict
        The data entries by name (references t_ref, z_ref, q_ref, a_ref ...).
    x, lam_g, g : list of float or None
        Solution, constraint multipliers and scaled constraint values (None on error).
    f : float
        Scaled objective (NaN on error).
    note : str or None
        What the path did beyond the solve (a FATROP failure re-solved by IPOPT ...).
    design : Design or None
        The solution re-evaluated by :func:`evaluate_outcome` (without notes), where the
        solve path made it to judge the answer; kept so that it is not made twice.
    """

    __slots__ = ("return_status", "converged", "solve_time", "build_time", "iterations",
                 "constraints", "layout", "values", "x", "lam_g", "g", "f", "note", "design")

    def __init__(self, return_status: str, converged: bool, solve_time: float,
                 build_time: float, iterations: int, constraints: list, layout: Layout,
                 values: dict, x: list | None = None, lam_g: list | None = None,
                 g: list | None = None, f: float = math.nan, note: str | None = None,
                 design: Design | None = None):
        self.return_status, self.converged = return_status, converged
        self.solve_time, self.build_time, self.iterations = solve_time, build_time, iterations
        self.constraints, self.layout, self.values = constraints, layout, values
        self.x, self.lam_g, self.g, self.f = x, lam_g, g, f
        self.note, self.design = note, design


def own_limit(s: Structure) -> float:
    """The wall-time limit of a structure's solves [s]: its IPOPT ``max_wall_time``."""
    return float(dict(s.options).get("ipopt.max_wall_time", DEFAULT_TIME_LIMIT))


def _timeout(s: Structure, deadline) -> float | None:
    """How long the worker waits for a solve of ``s`` [s]; None: in this process.

    FATROP has no limit of its own: FATROP_SHARE of what is left (of its structure's
    limit without a deadline), at most FATROP_SECONDS. IPOPT stops itself at
    ``max_wall_time``; only a solve that would outlast the deadline that way runs in the
    worker, until the deadline.
    """
    left = math.inf if deadline is None else deadline - time.perf_counter()
    if s.solver == "fatrop":
        return min(FATROP_SECONDS, FATROP_SHARE * min(own_limit(s), left))
    return left if left < own_limit(s) else None


def _run(solver, args: dict, timeout):
    """(solution arrays or None, stats, wall time [s], error text or None, timed out).

    ``timeout`` None: the call in this process; else in the worker of
    :mod:`recopt.optimizer.watchdog`, ended after ``timeout`` [s].
    """
    if timeout is not None:
        from recopt.optimizer import watchdog

        call = watchdog.solve(solver, args, timeout)
        return call.solution, call.stats, call.elapsed, call.error, call.timed_out
    t0 = time.perf_counter()
    try:
        sol = solver(**args)
        sol, err = {k: sol[k].full().ravel() for k in ("x", "lam_g", "g", "f")}, None
    except RuntimeError as exc:  # CasADi raises on evaluation errors (NaN etc.)
        sol, err = None, str(exc)
    return sol, solver.stats(), time.perf_counter() - t0, err, False


def _guess_and_bounds(problem, s, lay, infos, baseline, values, start_alphas):
    """(x0, lbx, ubx, lbg, ubg) of either formulation."""
    lbx, ubx = variable_bounds(lay, values, problem)
    if not lay.ocp:
        x0 = initial_guess(lay, baseline, values, start_alphas)
        return x0, lbx, ubx, [-math.inf] * len(infos), [0.0] * len(infos)
    x0 = fatrop.initial_guess(s, lay, baseline, values, start_alphas)
    lbg = [0.0 if e else -math.inf for e in lay.equality]
    # FATROP meets the stage dynamics to ~1e-8 only; its inequality bounds are backed
    # off by BACKOFF (scaled, i.e. relative) so that the re-evaluation by the closed form
    # in floats lands inside them (q_DRN <= q_F too: snap_final_q then re-solves the last
    # alpha to end at q_F exactly; not the cutter-time epigraph rows: no limit, tau is
    # re-evaluated)
    ubg = [0.0 if e or (c is not None and c.key.startswith("cutter_epigraph"))
           else -fatrop.BACKOFF for e, c in zip(lay.equality, infos)]
    return x0, lbx, ubx, lbg, ubg


def _skip_reason(solver, data, x0, lbg, ubg) -> str | None:
    """Why FATROP is not given these data (IPOPT is), or None."""
    from recopt.optimizer import watchdog

    if not watchdog.AVAILABLE:
        return "no worker process to bound it on this platform (os.fork)"
    if not fatrop.data_in_range(data.vector):
        low, high = fatrop.DATA_RANGE
        return f"badly scaled data (a datum outside {low:g}..{high:g} in magnitude)"
    worst = fatrop.initial_violation(solver, x0, data.vector, lbg, ubg)
    if not worst <= fatrop.SCALE_LIMIT:
        return (f"badly scaled data (a scaled constraint {worst:.3g} off its bound at the "
                f"initial guess, more than {fatrop.SCALE_LIMIT:g})")
    return None


def solve_once(problem, s: Structure, baseline: Design, weights, start_alphas=None,
               deadline: float | None = None) -> SolveOutcome:
    """One solve of structure ``s`` from the baseline (or from ``start_alphas``).

    ``deadline`` (time.perf_counter()) is when the solve must have ended, None for the
    structure's own limit (:func:`own_limit`): FATROP, which has no limit of its own,
    runs in a worker process ended after FATROP_SHARE of the time left, at most
    FATROP_SECONDS (:mod:`recopt.optimizer.watchdog`); IPOPT stops itself at
    ``max_wall_time``, and in the worker at a deadline before that.
    """
    (solver, infos, lay), build_time = get_solver(s)
    data = nlp_data(problem, s, baseline, weights)
    x0, lbx, ubx, lbg, ubg = _guess_and_bounds(problem, s, lay, infos, baseline, data.values,
                                               start_alphas)
    if s.solver == "fatrop":
        why = _skip_reason(solver, data, x0, lbg, ubg)
        if why:
            return SolveOutcome(return_status=f"skipped: {why}",
                                converged=False, solve_time=0.0, build_time=build_time,
                                iterations=0, constraints=infos, layout=lay,
                                values=data.values)
    timeout = _timeout(s, deadline)
    if timeout is not None and not timeout > 0.0:
        return SolveOutcome(return_status="time limit: it had passed before the solve",
                            converged=False, solve_time=0.0, build_time=build_time,
                            iterations=0, constraints=infos, layout=lay, values=data.values)
    sol, stats, elapsed, err, timed_out = _run(
        solver, {"x0": x0, "p": data.vector, "lbx": lbx, "ubx": ubx, "lbg": lbg, "ubg": ubg},
        timeout)
    ret = stats.get("return_status", "unknown")
    if timed_out:
        ret = f"time limit: no answer within {timeout:.3g} s, its worker process was ended"
    elif s.solver == "fatrop":  # FATROP reports success and a numeric status
        ok = err is None and bool(stats.get("success"))
        ret = "Solve_Succeeded" if ok else f"fatrop status {ret}"
    failed = err is not None and not timed_out
    out = SolveOutcome(return_status=f"error: {err}" if failed else ret,
                       converged=not failed and ret == "Solve_Succeeded",
                       solve_time=elapsed, build_time=build_time,
                       iterations=int(stats.get("iter_count", 0) or 0), constraints=infos,
                       layout=lay, values=data.values)
    if sol is not None:
        out.x = [float(v) for v in sol["x"]]
        out.lam_g = [float(v) for v in sol["lam_g"]]
        out.g = [float(v) for v in sol["g"]]
        out.f = float(sol["f"][0])
    return out


def evaluate_outcome(problem, s: Structure, outcome: SolveOutcome, spp, notes,
                     checked=True) -> Design:
    """The solution as a Design, every constraint re-evaluated by the closed form on floats
    (``checked`` False: the stage table only, as :func:`recopt.procedure.evaluate`).

    On floats, one evaluation per solve costs about what a call of the stage table's
    Function (:mod:`recopt.optimizer.table`) costs, and needs nothing built or loaded in a
    process's first solve."""
    q0, alphas, areas = decode(s, outcome.layout, outcome.x, outcome.values, problem)
    areas = None if areas.count(None) == len(areas) else areas
    table = None
    if outcome.layout.ocp:
        seq = float_table(problem, q0, alphas, areas)
        alphas, snapped = fatrop.snap_final_q(problem, alphas, seq)
        if snapped:
            notes = list(notes) + ["alpha_N re-solved so that q_DRN = q_F exactly (Eqs. 12, "
                                   "18; FATROP meets the stage dynamics to ~1e-8)"]
        else:  # the table at these alphas is made already
            def table(*_):
                return seq
    method = f"optimal ({s.objective}, {s.solver.upper()})"
    d = evaluate(problem, q0, alphas, areas, list(spp), notes, method=method, table=table,
                 checked=False)
    if checked:
        d.defer_constraints(Judged(d))  # judged now, Constraint objects made when read
        if 0.0 < d.final_q / problem.final_q - 1.0 <= 1e-6 and not d.feasible:
            return ending_at_final_q(problem, s, d, areas, spp, notes, method) or d
    return d


def ending_at_final_q(problem, s, d, areas, spp, notes, method):
    """The design ``d``, which ends above q_F by a solver's tolerance (at most 1e-6), made
    to end at q_F, or None where that design misses another constraint.

    A solver meets q_DRN <= q_F to its tolerance, ~1e-8: FATROP's stage dynamics, IPOPT's
    relaxed bounds. With q0 free, q0 scaled by q_F / q_DRN ends there (exactly where the
    stages are load-limited without payload drag, whose q_DRN is q0 times the alphas' decay
    ratios, Eq. 19), which lowers the objective q0 by the same ~1e-8; else alpha_N re-solved
    (Eqs. 12, 18) ends there but lengthens the last stage. So the design is kept only where
    it meets every constraint."""
    alphas, q0, notes = list(d.stages.alpha), d.q0, list(notes)
    if s.free_q0:
        notes.append("q0 scaled so that q_DRN = q_F (the solver meets it to ~1e-8)")
    else:
        a_n = float(staging.alpha_for_final_q(d.stages.q_start[-1], d.stages.q_terminal[-1],
                                              problem.final_q))
        if not alphas[-1] < a_n <= staging.ALPHA_MAX:
            return None
        alphas[-1] = a_n
        notes.append("alpha_N re-solved so that q_DRN = q_F exactly (Eqs. 12, 18; the solver "
                     "meets it to ~1e-8)")
    q_f, last, exact = problem.final_q, None, d
    # q0 scaled first, then secant steps: payload drag makes q_DRN nonlinear in q0
    for _ in range(_STEPS if s.free_q0 else 1):
        if s.free_q0:
            here = (exact.q0, exact.final_q)
            rise, run = (here[1] - last[1], here[0] - last[0]) if last else here
            if not rise or not run:  # no step left in floats
                break
            q0, last = here[0] - (here[1] - q_f) * run / rise, here
        exact = evaluate(problem, q0, alphas, areas, list(spp), notes, method=method,
                         checked=False)
        exact.defer_constraints(Judged(exact))
        if exact.final_q <= q_f:
            break
    return exact if exact.feasible else None


#: most evaluations of the design that :func:`ending_at_final_q` makes
_STEPS = 6



def active_constraints(outcome: SolveOutcome, objective: str, value: float):
    """(active constraints with what each costs, {key: multiplier}) of a solution.

    The cost is the envelope theorem on the scaled NLP: d(objective*)/d(limit) =
    lam d g/d(limit), in objective units per limit unit.
    """
    active, mult = [], {}
    if outcome.lam_g is None:
        return active, mult
    values = outcome.values
    f_scale = {"altitude": values["z_ref"], "time": values["t_ref"],
               "cutter_time": values["t_ref"], "weighted": 1.0}
    kind = OBJECTIVE_KINDS[objective]
    for c, lam, gval in zip(outcome.constraints, outcome.lam_g, outcome.g):
        if c is None:  # dynamics / initial condition of the FATROP formulation
            continue
        mult[c.key] = lam
        if gval < -ACTIVE_TOL:  # scaled constraint strictly inside its bound
            continue
        cost = None
        if c.limit is not None:
            # d(scaled g)/d(limit): g = (c - L)/L near the bound, or DAR - ratio
            dg = 1.0 if c.limit == "DAR" else -1.0 / values[c.limit]
            dfdl = lam * dg
            cost = -value * dfdl if objective == "q0" else f_scale[objective] * dfdl
        lim_kind = _LIMIT_KINDS.get(c.limit)
        active.append({"key": c.key, "name": c.name, "description": c.description,
                       "stage": c.stage, "multiplier": lam, "cost": cost,
                       "cost_kind": (kind, lim_kind) if c.limit is not None else None,
                       "cost_unit": (cost_unit(kind, lim_kind)
                                     if c.limit is not None else None)})
    return active, mult
