"""The convex parts of optimal staging, solved with cvxpy (imported lazily).

Theory and scope: docs/theory.md, "The convex parts of optimal staging".
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

from recopt.core import staging
from recopt.optimizer.constants import OBJECTIVE_KINDS
from recopt.units import Message, Quantity

__all__ = [
    "ConvexResult",
    "staging_feasibility",
    "max_deployment_q_bound",
    "min_stages",
    "convex_optimum",
    "CONVEX_OBJECTIVES",
    "DEFAULT_ALPHA_MAX",
    "SOLVER",
    "SOLVER_OPTIONS",
    "DEFAULT_TIME_LIMIT",
]

SOLVER = "CLARABEL"  #: cvxpy solver (LP and exponential cone)
#: Clarabel's feasibility and gap tolerances (its defaults are 1e-8). At an active alpha
#: bound (the cutter time has alpha_N at alpha_max) the default left the bound by 0.4 % of
#: 1 - alpha_max, and a cutter time ten stages long came out 1.2e-6 below the true
#: optimum (recopt.optimizer certifies at 1e-6); 1e-10 keeps it inside to 3e-5 of it, at
#: the same cost. Where they cannot be reached ("optimal_inaccurate")
#: the program is solved again with the looser settings of FALLBACK_OPTIONS, in order.
SOLVER_OPTIONS = {"tol_feas": 1e-10, "tol_gap_abs": 1e-10, "tol_gap_rel": 1e-10}
#: 1e-9, then Clarabel's defaults (1e-8) with more iterations than its 200: a random
#: three-stage time problem (tests/test_convex.py @example) ran out of iterations at 1e-10
#: and at the defaults, and converged at 1e-9 and at the defaults with max_iter 500.
FALLBACK_OPTIONS = (
    {"tol_feas": 1e-9, "tol_gap_abs": 1e-9, "tol_gap_rel": 1e-9},
    {"max_iter": 1000},
)
#: default wall-time limit [s] of one convex_optimum call (Clarabel's ``time_limit``, what
#: is left of it for each program of its parachute assignments) and of each program of
#: the other functions; the iteration limit is Clarabel's 200 (1000 in the last fallback).
#: A program stopped by either is no answer: convex_optimum then says so
#: (status "time_limit")
DEFAULT_TIME_LIMIT = 30.0
_STOPPED = ("user_limit", "time_limit")  # cvxpy's status of Clarabel's MaxTime/MaxIterations


@dataclass
class ConvexResult:
    """Result of one convex program.

    Attributes
    ----------
    status : str
        cvxpy's status ("optimal", "infeasible", ...) or "unsupported".
    success : bool
        True only for an optimal (or, for feasibility, strictly feasible) solution.
    value : float
        Objective: the slack [-] (feasibility), q_0 [psf] (bound), z_N [ft] or t_N [s].
    stages : int
    q_disreef : list of float
        q_DR0 = q_0, q_DR1, ..., q_DRN of the solution. [psf]
    alphas : list of float
        alpha_n from Eq. (4) with the load-limited q_Tn. [-]
    stages_per_parachute : list of int or None
    message : str
    design : recopt.procedure.Design or None
        Re-evaluation by the closed form (:func:`recopt.procedure.evaluate`), when a design.
    """

    status: str
    success: bool
    value: float = math.nan
    stages: int = 0
    q_disreef: list = field(default_factory=list)
    alphas: list = field(default_factory=list)
    stages_per_parachute: list | None = None
    message: str = ""
    design: object = field(default=None, repr=False)
    space: str = ""  #: "q" or "u" (sqrt q): the variables in which the program is convex


def _cp():
    import cvxpy

    return cvxpy


def _unsupported(problem, stages, objective=None):
    if problem.payload_drag_area != 0.0:
        return ("payload drag: q_T/q_DR(n-1) = W X_S/(DLL + q (C_D S)_M/S (X_S - 1)) depends "
                "on q, so the staging constraints are not linear (or convex) in ln q")
    if any(problem.weight * x >= problem.design_limit_load for x in problem.shock_factors(stages)):
        return "W_T X_S >= DLL: a load-limited stage cannot decelerate"
    if objective is not None and problem.final_drag_area is not None:
        return ("an existing final canopy makes the last stage's cost ln(q_s - q_T) - ln(q_e - "
                "q_T) with fixed q_T, not convex in q_s")
    return None


def _blocks(stages, stages_per_parachute):
    if stages_per_parachute is None:
        return []
    if sum(stages_per_parachute) != stages:
        raise ValueError(f"stages_per_parachute {list(stages_per_parachute)} does not add up "
                         f"to N = {stages}")
    out, start = [], 0
    for count in stages_per_parachute:
        out.append((start, start + count - 1))  # 0-based stage indices
        start += count
    return out


def _canopy(problem, final_canopy):
    if final_canopy is None:
        return problem.final_drag_area
    return problem.final_drag_area if final_canopy else None


def _log_constraints(cp, problem, x, stages, blocks, canopy, slack, alpha_max):
    """Linear staging constraints in x = ln q_DR (x[0] = ln q_0)."""
    p = problem
    xs = p.shock_factors(stages)
    dll, w = p.design_limit_load, p.weight
    cons = [x[stages] <= math.log(p.final_q)]
    for n in range(stages):
        cons.append(x[n + 1] <= x[n])
        last_canopy = canopy is not None and n == stages - 1
        if last_canopy:
            q_t = w / canopy
            cons.append(x[n] <= math.log(dll / (xs[n] * canopy)))  # opening load, Eq. (1)
            cons.append(x[n + 1] >= math.log(q_t) + slack)  # q_DRN above its q_T
        else:
            beta = w * xs[n] / dll
            floor = math.log(beta + (1.0 - alpha_max) * (1.0 - beta))
            cons.append(x[n + 1] - x[n] >= floor + slack)
    for first, last in blocks:
        for n in range(first, last):  # stage n + 1 has the larger drag area
            if canopy is not None and n + 1 == stages - 1:
                cons.append(x[n] >= math.log(dll / (xs[n] * canopy)))
            else:
                cons.append(x[n + 1] - x[n] <= math.log(xs[n] / xs[n + 1]))
        if last > first and p.min_drag_area_ratio is not None:
            dar = p.min_drag_area_ratio
            if canopy is not None and last == stages - 1:
                cons.append(x[first] <= math.log(dll / (xs[first] * canopy * dar)))
            else:
                cons.append(x[last] - x[first] >= math.log(dar) + math.log(xs[first] / xs[last]))
    return cons


def _alphas(problem, q, canopy):
    n = len(q) - 1
    xs = problem.shock_factors(n)
    out = []
    for k in range(n):
        if canopy is not None and k == n - 1:
            qt = staging.terminal_q(problem.weight, canopy)
        else:
            area = staging.load_limited_drag_area(q[k], problem.design_limit_load, xs[k])
            qt = staging.terminal_q(problem.weight, area)
        out.append(float(staging.alpha_from_q(q[k], qt, q[k + 1])))
    return out


def _solve(cp, prob, deadline=None):
    """cvxpy's status of ``prob`` solved by Clarabel until ``deadline`` (time.perf_counter;
    default :data:`DEFAULT_TIME_LIMIT` from now), "time_limit" when it has passed."""
    import warnings

    if deadline is None:
        deadline = time.perf_counter() + DEFAULT_TIME_LIMIT
    try:
        with warnings.catch_warnings():
            # "Solution may be inaccurate": the status says so ("optimal_inaccurate"),
            # which every caller treats as no answer
            warnings.simplefilter("ignore", UserWarning)
            for options in (SOLVER_OPTIONS,) + FALLBACK_OPTIONS:  # 1e-10 out of reach: looser
                left = deadline - time.perf_counter()
                if left <= 0.0:
                    return "time_limit"
                prob.solve(solver=SOLVER, time_limit=left, **options)
                if prob.status != "optimal_inaccurate":
                    break
    except cp.error.SolverError as exc:
        return f"solver error: {exc}"
    return prob.status


def staging_feasibility(problem, stages, stages_per_parachute=None, final_canopy=None,
                        q0=None) -> ConvexResult:
    """Can ``stages`` load-limited stages take q_0 to q_F within the staging limits? (LP)

    Maximises the smallest margin s of ln q_DRn - ln q_DR(n-1) >= ln beta_n + s (how far
    every alpha stays below 1, in ln q) over the linear staging constraints. Strictly
    feasible (alpha < 1 possible everywhere) iff s > 0.

    Parameters
    ----------
    problem : recopt.problem.Problem
    stages : int
        N.
    stages_per_parachute : sequence of int, optional
        Parachute assignment, for the DAR and increasing-area constraints; None: no
        parachute constraint (unlimited parachute stages).
    final_canopy : bool, optional
        Last stage is the existing ``final_drag_area`` canopy (default: when given).
    q0 : float, optional
        Deployment q [psf]; default the problem's.

    Returns
    -------
    ConvexResult
        ``value`` = s, the max-margin design in ``q_disreef`` / ``alphas``.

    Notes
    -----
    Eqs. (2)-(5) (alpha in [0, 1]), (22)-(24) (DAR), (20): without parachute constraints
    the LP is feasible iff N > ln(q_F/q_0)/ln(W_T X_S/DLL).
    """
    cp = _cp()
    why = _unsupported(problem, stages)
    if why:
        return ConvexResult("unsupported", False, stages=stages, message=why)
    canopy = _canopy(problem, final_canopy)
    blocks = _blocks(stages, stages_per_parachute)
    x = cp.Variable(stages + 1)
    s = cp.Variable()
    q_start = problem.deployment_q if q0 is None else q0
    cons = [x[0] == math.log(q_start), s <= 10.0]
    cons += _log_constraints(cp, problem, x, stages, blocks, canopy, s, 1.0)
    prob = cp.Problem(cp.Maximize(s), cons)
    status = _solve(cp, prob)
    if status != "optimal":
        return ConvexResult(status, False, stages=stages, stages_per_parachute=_list(
            stages_per_parachute), message=f"LP {status}")
    q = [math.exp(v) for v in x.value]
    q[0] = q_start
    slack = float(s.value)
    ok = slack > 1e-9
    msg = (f"max margin {slack:.6g} in ln q: " + ("strictly feasible" if ok else
                                                  "infeasible (alpha would have to reach 1)"))
    return ConvexResult(status, ok, slack, stages, q, _alphas(problem, q, canopy),
                        _list(stages_per_parachute), msg)


def _list(v):
    return None if v is None else list(v)


def _assignments(problem, stages, stages_per_parachute):
    """Candidate parachute assignments: given, file's, or all compositions up to M."""
    if stages_per_parachute is not None:
        return [list(stages_per_parachute)]
    given = problem.design.stages_per_parachute
    if given is not None and sum(given) == stages:
        return [list(given)]
    if problem.min_drag_area_ratio is None:
        return [None]
    m_max = problem.max_parachute_stages
    if m_max is None:
        return [None]  # unlimited parachute stages: the DAR never binds
    out = []
    for parts in range(1, min(stages, m_max) + 1):
        for cuts in itertools.combinations(range(1, stages), parts - 1):
            b = (0,) + cuts + (stages,)
            out.append([b[i + 1] - b[i] for i in range(parts)])
    return out


def max_deployment_q_bound(problem, stages=None, stages_per_parachute=None,
                           final_canopy=None) -> ConvexResult:
    """Upper bound on the deployment q_0 from the staging constraints alone (LP).

    Maximises x_0 = ln q_0 over the linear staging constraints with alpha <= 1 (the
    closure: the bound is a supremum, reached only as alpha -> 1). Time, cutter-time
    and altitude limits are left out, so this bounds the largest q_0 of the full problem
    from above. With ``stages`` None, the best N up to ``max_operating_stages`` (or 10).

    Returns
    -------
    ConvexResult
        ``value`` = the bound [psf]; ``q_disreef`` the limiting staging.

    Notes
    -----
    Without parachute constraints the bound is q_F / prod beta_n, Eq. (19) solved for
    q_0 with every alpha = 1 (:func:`recopt.core.staging.deployment_q_for_alphas`).
    """
    cp = _cp()
    if stages is None:
        from recopt.procedure import largest_stage_count

        top = largest_stage_count(problem)
        best = None
        for n in range(1, top + 1):
            r = max_deployment_q_bound(problem, n, None, final_canopy)
            if r.success and (best is None or r.value > best.value):
                best = r
        return best if best is not None else ConvexResult(
            "infeasible", False, message=f"no N up to {top} is feasible")
    why = _unsupported(problem, stages)
    if why:
        return ConvexResult("unsupported", False, stages=stages, message=why)
    canopy = _canopy(problem, final_canopy)
    best = None
    for spp in _assignments(problem, stages, stages_per_parachute):
        x = cp.Variable(stages + 1)
        cons = _log_constraints(cp, problem, x, stages, _blocks(stages, spp), canopy, 0.0, 1.0)
        prob = cp.Problem(cp.Maximize(x[0]), cons)
        status = _solve(cp, prob)
        if status != "optimal":
            continue
        q = [math.exp(v) for v in x.value]
        if best is None or q[0] > best.value:
            best = ConvexResult(status, True, q[0], stages, q, _alphas(problem, q, canopy),
                                _list(spp), Message("LP: q_0 <= {q:.6g} with N = {n}{chutes}",
                                                    q=Quantity(q[0], "pressure"), n=stages,
                                                    chutes=f", parachute stages {spp}"
                                                    if spp else ""))
    if best is None:
        return ConvexResult("infeasible", False, stages=stages,
                            message=f"no staging with N = {stages} meets the constraints")
    return best


def min_stages(problem, max_stages=60, final_canopy=None) -> ConvexResult:
    """Smallest N whose staging LP is strictly feasible (alpha < 1 for every stage).

    Tries N = 1, 2, ... with the parachute assignments the problem allows (its
    ``stages_per_parachute`` when it adds up to N; every composition into at most
    ``max_parachute_stages`` parts when that limit and a DAR are given; otherwise none,
    since unlimited parachute stages make the DAR irrelevant).

    Notes
    -----
    Without parachute constraints this is floor(N_real) + 1 with N_real from Eq. (20)
    with alpha = 1; with at most M parachute stages the N -> infinity limit is Eq. (33a)
    with alpha = 1: M >= ln(q_F/q_0)/(ln DAR + ln beta).
    """
    why = _unsupported(problem, 1)
    if why:
        return ConvexResult("unsupported", False, message=why)
    for n in range(1, max_stages + 1):
        for spp in _assignments(problem, n, None):
            r = staging_feasibility(problem, n, spp, final_canopy)
            if r.success:
                r.message = Message("N = {n} is the smallest feasible ({m})", n=n, m=r.message)
                return r
    bound = max_deployment_q_bound(problem, None, None, final_canopy)
    extra = ""
    if bound.success and bound.value < problem.deployment_q:
        extra = Message("; the staging bound is q_0 <= {q:.6g} (N = {n}) < {q0:g}",
                        q=Quantity(bound.value, "pressure"), n=bound.stages,
                        q0=Quantity(problem.deployment_q, "pressure"))
    return ConvexResult("infeasible", False,
                        message=Message("no N up to {n} meets the staging constraints{extra}",
                                        n=max_stages, extra=extra))


#: objectives of :func:`convex_optimum`
CONVEX_OBJECTIVES = ("altitude", "time", "cutter_time", "q0")
#: alpha bound used where the optimum would otherwise need alpha -> 1 (as recopt.optimizer)
DEFAULT_ALPHA_MAX = staging.ALPHA_MAX


def _limits(p):
    return p.altitude_limit, p.max_time, p.max_cutter_time


def convex_optimum(problem, stages, objective="altitude", stages_per_parachute=None,
                   include_limits=True, alpha_max=None,
                   time_limit=DEFAULT_TIME_LIMIT) -> ConvexResult:
    """Global optimum of a load-limited staging problem that is convex.

    Parameters
    ----------
    problem : recopt.problem.Problem
        Load-limited stages, no payload drag, no existing final canopy.
    stages : int
    objective : {"altitude", "time", "cutter_time", "q0"}
        Minimise z_N (convex in q), t_N or the longest reefing cutter delay (convex in
        u = sqrt(2 q / rho); a max of convex delays), or maximise q_0 (linear) subject to
        the limits that are convex in one of those variables (see Notes).
    stages_per_parachute : sequence of int, optional
        Fixed parachute assignment for the DAR and the cutter delays; None: the
        problem's when it adds up to N, else the best over the allowed compositions
        (as :func:`min_stages`).
    include_limits : bool
        Add the limits that are convex in the objective's variables: z_N <=
        min(max_altitude_loss, ALT_0 - ALT_F) in q; t_N <= max_time and every cutter
        delay <= max_cutter_time in u. The others are checked on the re-evaluated
        design: ``success`` is False if it violates one.
    alpha_max : float, optional
        Upper bound of every alpha; default none (< 1) for altitude and time, 1 - 1e-4
        (:data:`recopt.core.staging.ALPHA_MAX`) for cutter_time and q0, whose optimum
        otherwise needs alpha -> 1.
    time_limit : float, optional
        Wall-time limit of the call [s] (default :data:`DEFAULT_TIME_LIMIT`), shared by the
        programs of every parachute assignment and space: a program stopped by it (or by
        Clarabel's iteration limit) leaves the optimum undecided, status "time_limit".

    Returns
    -------
    ConvexResult
        ``value`` = z_N [ft], t_N [s], the cutter time [s] or q_0 [psf], re-evaluated by
        the closed form.

    Notes
    -----
    Eq. (55) (altitude) and Eq. (51) (time) with alpha from Eq. (4) and load-limited
    q_T = beta q_DR(n-1) (Eqs. 2, 3); the module docstring gives the convex forms. For
    q0 the space is q when only altitude limits exist, u when only time and cutter
    limits exist; with both kinds each is solved with its own limits (a relaxation) and
    the smaller q_0 is the answer only if its design meets every limit.
    """
    if not (isinstance(time_limit, (int, float)) and time_limit > 0):
        raise ValueError(f"time_limit = {time_limit!r}: seconds > 0")
    deadline = time.perf_counter() + time_limit
    cp = _cp()
    refused = _refusal(problem, stages, objective)
    if refused is not None:
        return refused
    if alpha_max is None and objective in ("cutter_time", "q0"):
        alpha_max = DEFAULT_ALPHA_MAX
    limits = _limits(problem) if include_limits else (None, None, None)
    per_space = _optimum_per_space(cp, problem, stages, objective, stages_per_parachute,
                                   alpha_max, limits, deadline, time_limit)
    if isinstance(per_space, ConvexResult):  # undecided, or a relaxation infeasible
        return per_space
    # q0 with altitude and time limits: each space is a relaxation; the smaller q0 bounds
    best = min(per_space, key=lambda r: r.value) if objective == "q0" else per_space[0]
    if len(per_space) > 1:
        best.message = Message("{m}; relaxations: q0 <= {qz:.8g} (altitude limits, in q), "
                               "<= {qt:.8g} (time limits, in sqrt q)", m=best.message,
                               qz=Quantity(per_space[0].value, "pressure"),
                               qt=Quantity(per_space[1].value, "pressure"))
    return _reevaluated(best, problem, objective, include_limits)


def _refusal(problem, stages, objective) -> ConvexResult | None:
    """The "unsupported" result of an objective or problem that is not convex, else None."""
    if objective not in CONVEX_OBJECTIVES:
        return ConvexResult("unsupported", False, stages=stages,
                            message=f"objective {objective!r} is not convex in q or sqrt(q) "
                                    "(time is convex in sqrt q, altitude in q)")
    why = _unsupported(problem, stages, objective)
    return ConvexResult("unsupported", False, stages=stages, message=why) if why else None


def _optimum_per_space(cp, p, stages, objective, stages_per_parachute, alpha_max, limits,
                       deadline, time_limit):
    """The best result over the parachute assignments in each space of the objective
    (:func:`_spaces`), or the ConvexResult that ends the search: stopped by a limit, or
    infeasible in one space (a relaxation, so the problem is)."""
    z_lim, t_lim, c_lim = limits
    assignments = _assignments(p, stages, stages_per_parachute)
    if (objective == "cutter_time" or c_lim is not None) and assignments == [None] \
            and p.min_drag_area_ratio is not None:
        assignments = [[stages]]  # cutter delays need an assignment: one parachute stage
    per_space = []
    for space in _spaces(objective, z_lim, t_lim, c_lim):
        best_here, last = _best_assignment(cp, p, stages, objective, assignments, space,
                                           alpha_max, z_lim if space == "q" else None,
                                           (t_lim, c_lim) if space == "u" else (None, None),
                                           deadline)
        if last is not None and last.status in _STOPPED:  # undecided: no global optimum
            return ConvexResult("time_limit", False, stages=stages, message=Message(
                "stopped at its time limit of {limit:g} (time_limit) or Clarabel's iteration "
                "limit: {m}", limit=Quantity(time_limit, "time"), m=last.message))
        if best_here is None:
            return last
        per_space.append(best_here)
    return per_space


def _reevaluated(best, p, objective, include_limits) -> ConvexResult:
    """``best`` with its design re-evaluated by the closed form: the value, and success
    only if it meets the staging constraints (and the limits, if included)."""
    from recopt.procedure import evaluate

    q0 = best.q_disreef[0]
    pe = p.with_values(deployment_q=q0) if objective == "q0" else p
    d = evaluate(pe, q0, best.alphas, stages_per_parachute=best.stages_per_parachute,
                 method=f"convex ({objective})")
    best.design = d
    best.value = {"altitude": d.altitude_loss, "time": d.total_time,
                  "cutter_time": d.cutter_time, "q0": d.q0}[objective]
    best.success = bool(d.staging_met and (d.feasible or not include_limits))
    if not d.feasible:
        best.message = Message("{m}; violates: {v}", m=best.message,
                               v=Message.join("; ", d.violations))
    return best


def _spaces(objective, z_lim, t_lim, c_lim) -> list:
    """The variables the objective is convex in: "q" (altitude), "u" = sqrt(2 q / rho)
    (time, cutter time); for q0 one relaxation per kind of limit given."""
    if objective != "q0":
        return ["q" if objective == "altitude" else "u"]
    spaces = []
    if z_lim is not None:
        spaces.append("q")
    if t_lim is not None or c_lim is not None:
        spaces.append("u")
    return spaces or ["q"]


def _best_assignment(cp, p, n, objective, assignments, space, alpha_max, z_lim, t_lims,
                     deadline):
    """(best successful result or None, the last result) over the parachute assignments;
    the search stops at a result stopped by the time or iteration limit (then the last)."""
    best, last = None, None
    for spp in assignments:
        last = _convex_solve(cp, p, n, objective, spp, space, alpha_max, z_lim, t_lims,
                             deadline)
        if last.status in _STOPPED:
            return None, last
        if last.success and (best is None or (last.value > best.value if objective == "q0"
                                              else last.value < best.value)):
            best = last
    return best, last


def _stage_costs(cp, p, beta, v, space):
    """(costs, scale, power): each stage's convex cost in the variables ``v`` (q / q_ref for
    space "q", u / u_ref for "u"), the factor that makes their sum z_N [ft] or t_N [s], and
    the power of q the variables stand for."""
    import numpy as np

    a, e = v[:-1], v[1:]
    q_ref = p.deployment_q
    if space == "q":
        scale = q_ref / (p.density * p.gravity)  # z = scale * sum(costs)
        costs = (cp.multiply(beta, cp.rel_entr(a, e - cp.multiply(beta, a)))
                 + cp.multiply(beta * np.log(1.0 - beta), a))
        return costs, scale, 1.0
    scale = math.sqrt(2.0 * q_ref / p.density) / (2.0 * p.gravity)  # t = scale * sum
    c = np.sqrt(beta)
    hi, lo = e + cp.multiply(c, a), e - cp.multiply(c, a)
    costs = (cp.multiply(c * np.log((1.0 - c) / (1.0 + c)), a)
             + 0.5 * (cp.rel_entr(hi, lo) + cp.rel_entr(lo, hi)))
    return costs, scale, 0.5


def _convex_solve(cp, p, n, objective, spp, space, alpha_max, z_lim, t_lims, deadline=None):
    # a solver's assembly: one exponential-cone program, each constraint beside the
    # variables it bounds, reads best in one place
    import numpy as np

    xs = p.shock_factors(n)
    beta = np.array([p.weight * x / p.design_limit_load for x in xs])
    floor = beta if alpha_max is None else beta + (1.0 - alpha_max) * (1.0 - beta)
    blocks = _blocks(n, spp)
    q_ref = p.deployment_q
    v = cp.Variable(n + 1)  # q_DRn / q_ref (space q) or u_n / u_ref (space u)
    a, e = v[:-1], v[1:]
    costs, scale, power = _stage_costs(cp, p, beta, v, space)
    cons = [v[n] <= (p.final_q / q_ref) ** power, e <= a,
            e >= cp.multiply(floor ** power, a)]
    xs_p = np.array(xs) ** power
    delays = []
    for first, last in blocks:
        cons += [xs_p[k + 1] * v[k + 1] <= xs_p[k] * v[k] for k in range(first, last)]
        if last > first and p.min_drag_area_ratio is not None:
            cons.append(xs_p[last] * v[last] >= p.min_drag_area_ratio ** power * xs_p[first]
                        * v[first])
        if last > first:
            delays.append(cp.sum(costs[first:last]))  # stages first .. last - 1 (reefed)
    if spp is None and n > 1:
        delays.append(cp.sum(costs[: n - 1]))
    if z_lim is not None:
        cons.append(cp.sum(costs) <= z_lim / scale)
    t_lim, c_lim = t_lims
    if t_lim is not None:
        cons.append(cp.sum(costs) <= t_lim / scale)
    if c_lim is not None:
        cons += [dl <= c_lim / scale for dl in delays]
    if objective == "q0":
        cons.append(v[0] <= 64.0 ** power)  # the optimizer's q0 range (64 q_file)
        prob = cp.Problem(cp.Maximize(v[0]), cons)
    else:
        cons.append(v[0] == 1.0)
        if objective == "cutter_time":
            if not delays:
                return ConvexResult("unsupported", False, stages=n, message="no reefed stage")
            tau = cp.Variable()
            cons += [dl <= tau for dl in delays]
            prob = cp.Problem(cp.Minimize(tau), cons)
        else:
            prob = cp.Problem(cp.Minimize(cp.sum(costs)), cons)
    status = _solve(cp, prob, deadline)
    if status != "optimal":
        return ConvexResult(status, False, stages=n, stages_per_parachute=_list(spp),
                            message=f"exponential-cone program ({space}) {status}")
    return _convex_answer(p, objective, spp, space, power, v.value, prob.value, scale)


def _convex_answer(p, objective, spp, space, power, nodes, optimum, scale) -> ConvexResult:
    """The design of a solved program of :func:`_convex_solve`: its ``nodes`` (q_DRn /
    q_ref in space q, u_n / u_ref in space u, ``power`` 1 or 1/2) as q and alphas, and its
    value (``optimum`` times ``scale``; q_0 itself for objective "q0")."""
    q_ref = p.deployment_q
    vals = [max(float(t), 0.0) for t in nodes]
    q = [q_ref * t ** (1.0 / power) for t in vals]
    if objective != "q0":
        q[0] = q_ref
    q[-1] = min(q[-1], p.final_q)  # ends at q_F: remove solver round-off above it
    pe = p.with_values(deployment_q=q[0])
    # alphas from the nodes (Eq. 4); not clipped to alpha_max (a solver bound, not a
    # constraint of the problem): round-off may put the last one a hair above it
    alphas = [min(max(x, 0.0), 1.0 - 1e-15) for x in _alphas(pe, q, None)]
    value = q[0] if objective == "q0" else float(optimum) * scale
    r = ConvexResult("optimal", True, value, len(q) - 1, q, alphas, _list(spp),
                     Message("{obj}: convex in {space}; {solver} optimum {value:.10g}",
                             obj=objective, space="q" if space == "q" else "sqrt q",
                             solver=SOLVER, value=Quantity(value, OBJECTIVE_KINDS[objective])))
    r.space = space
    return r
