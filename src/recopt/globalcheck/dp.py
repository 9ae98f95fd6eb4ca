"""An independent global check of optimal staging: dynamic programming over ln q.

Load-limited stages without payload drag (:func:`dp_optimum`): a stage's cost depends only
on the ln q nodes it joins, so the optimum over the grid is a shortest path with exactly N
edges, DAR blocks per parachute stage, and a polish of the nodes. Payload drag and an
existing final canopy go to :mod:`.dp_general`. Theory and scope: docs/theory.md, "The
dynamic-programming global check".
"""

from __future__ import annotations

import math

import numpy as np

from recopt.core import staging
from recopt.globalcheck import dp_compiled
from recopt.globalcheck.costs import edge_matrix, nodes_cost
from recopt.globalcheck.deadline import DEFAULT_TIME_LIMIT, bounded, check_time
from recopt.globalcheck.dp_general import Plan, plan_of, solve_dp_general
from recopt.globalcheck.dp_result import (
    DPResult,
    fail,
    grid_lower_bound,
    make_dp_result,
    objective_of,
    verdict,
)
from recopt.globalcheck.grid import (
    ALPHA_MAX,
    backtrack_path,
    compositions,
    ln_q_grid,
    parachute_blocks,
    relax_layer,
    relax_matrix,
    rounding_error,
)
from recopt.units import Message, Quantity

__all__ = ["dp_optimum", "compiled_plan", "OBJECTIVES", "DEFAULT_GRID", "DEFAULT_TIME_LIMIT"]
#: objectives the DP can minimise
OBJECTIVES = ("altitude", "time", "weighted")
#: grid points over ln q between q_F and q_0
DEFAULT_GRID = 3000


def _chain(q, mats):
    """Exactly N edges from node 0 to the last node; returns value, nodes."""
    values = np.full(len(q), np.inf)
    values[0] = 0.0
    args = []
    for m in mats:
        check_time()
        values, arg = relax_matrix(values, m)
        args.append(arg)
    return values[-1], backtrack_path(args, len(q) - 1)


def _blocks(q, mats, counts, max_drop, degree):
    """Parachute stages of ``counts`` operating stages, each with the DAR block limit."""
    points = len(q)
    scale = (q / q[0]) ** degree
    start, profiles = 0, []
    cache = {}
    for count in counts:
        key = (count, tuple(id(m) for m in mats[start:start + count]))
        if key not in cache:
            values = np.full(points, np.inf)
            values[0] = 0.0
            args = []
            for j, m in enumerate(mats[start:start + count]):
                check_time()
                if j == count - 1:
                    values = values.copy()
                    values[max_drop + 1:] = np.inf  # last opening within DAR of the first
                values, arg = relax_matrix(values, m)
                args.append(arg)
            cache[key] = (values, args)
        profiles.append(cache[key])
        start += count
    outer = np.full(points, np.inf)
    outer[0] = 0.0
    outer_args = []
    for prof, _ in profiles:
        reach = int(np.flatnonzero(np.isfinite(prof))[-1]) + 1 if np.isfinite(prof).any() else 0
        outer, arg = relax_layer(outer, lambda d, prof=prof: scale[: points - d] * prof[d], reach)
        outer_args.append(arg)
    if not np.isfinite(outer[-1]):
        return np.inf, None
    # backtrack: outer gives each parachute's opening node, the profile its inner path
    opening = backtrack_path(outer_args, points - 1)
    nodes = [0]
    for m, (prof, args) in enumerate(profiles):
        drop = opening[m + 1] - opening[m]
        inner = backtrack_path(args, drop)
        nodes += [opening[m] + i for i in inner[1:]]
    return outer[-1], nodes


def _alphas_from_nodes(problem, xs, q):
    q = np.asarray(q, dtype=float)
    area = staging.load_limited_drag_area(q[:-1], problem.design_limit_load, xs)
    q_t = staging.terminal_q(problem.weight, area)
    return [float(a) for a in staging.alpha_from_q(q[:-1], q_t, q[1:])]


def _polish(problem, xs, x_grid, blocks, dar, objective, weights, step, alpha_max=ALPHA_MAX):
    """Local continuous optimum of the interior ln q nodes from the grid path (SLSQP)."""
    from scipy.optimize import minimize

    n = len(x_grid) - 1
    x0, xf = x_grid[0], x_grid[-1]
    beta = problem.weight * xs / problem.design_limit_load
    log_beta = np.log(beta + (1.0 - min(alpha_max, ALPHA_MAX)) * (1.0 - beta))
    ref = nodes_cost(problem, xs, x_grid, objective, weights)

    def full(y):
        return np.concatenate(([x0], y, [xf]))

    def fun(y):
        check_time()
        v = nodes_cost(problem, xs, full(y), objective, weights)
        return v / ref if np.isfinite(v) else 1e6

    cons = []
    rows = []
    for i in range(n):  # x_i - x_(i+1) >= 0 and x_(i+1) - x_i - ln beta_i >= margin
        a = np.zeros(n + 1)
        a[i], a[i + 1] = 1.0, -1.0
        rows.append((a, 0.0))
        rows.append((-a, -log_beta[i] - 1e-12))
    if dar is not None:
        for first, last in blocks:
            if last > first:
                a = np.zeros(n + 1)
                a[last], a[first] = 1.0, -1.0
                rows.append((a, -math.log(dar)))
    for a, b in rows:
        inner = a[1:n]
        const = a[0] * x0 + a[n] * xf + b
        if not inner.any():
            continue
        cons.append({"type": "ineq", "fun": lambda y, inner=inner, c=const: inner @ y + c,
                     "jac": lambda y, inner=inner: inner})
    y0 = np.asarray(x_grid[1:-1], dtype=float)
    if n == 1:
        return x_grid, ref, 0.0
    res = minimize(fun, y0, method="SLSQP", constraints=cons,
                   options={"ftol": 1e-15, "maxiter": 500})
    y = res.x if res.success and fun(res.x) <= fun(y0) else y0
    feasible = all(c["fun"](y) >= -1e-12 for c in cons)
    if not feasible:
        y = y0
    return full(y), fun(y) * ref, rounding_error(fun, y, ref, step)


def dp_optimum(problem, stages, objective="altitude", grid=DEFAULT_GRID,
               stages_per_parachute="auto", weights=None, polish=True,
               check_limits=True, alpha_max=None, refine=None,
               time_limit=DEFAULT_TIME_LIMIT, compiled=True) -> DPResult:
    """Globally optimal alphas of N load-limited stages by dynamic programming.

    Parameters
    ----------
    problem : recopt.problem.Problem
        See the module docstring for what is supported (payload drag and an existing
        final canopy go through the plain chain).
    stages : int
        Operating stages N.
    objective : {"altitude", "time", "weighted", "cutter_time"}
        z_N [ft], t_N [s], ``weights[0] z_N + weights[1] t_N``, or the reefing cutter
        time t_DR(N-1) [s] of one parachute stage (N >= 2): the time to reach
        q_cap = q_F / (1 + alpha_max (W X_S/DLL - 1)), the highest q_DR(N-1) from which
        the last stage still reaches q_F (a cheaper target is never worse), by N - 1
        stages, plus a last stage with alpha_N solved for q_F.
    grid : int, optional
        Grid points over ln q from q_F to q_0 (both are nodes).
    stages_per_parachute : "auto", sequence of int, or None
        Parachute assignment for the DAR. "auto": ``[design] stages_per_parachute`` when
        it adds up to N, else every composition of N into at most ``max_parachute_stages``
        parts when that limit and DAR_min_a are given, else no DAR block (any number
        of parachute stages may be used, so the DAR never binds). None: no DAR block.
    weights : (float, float), optional
        (w_z [1/ft], w_t [1/s]) for ``objective="weighted"``.
    polish : bool, optional
        Refine the grid path by a local continuous solve (SLSQP on the closed form).
    check_limits : bool, optional
        True: ``success`` needs every constraint of the problem met, including the time,
        cutter-time and altitude limits and ALT_F that the DP relaxes. False: only the
        staging constraints (load, alpha, DAR, parachute stages, q_F) count, i.e. the
        problem with those limits removed.
    alpha_max : float, optional
        Upper bound of every alpha (default: none below 1). The objective
        ``"cutter_time"`` needs it (default there 1 - 1e-4, the bound of
        :data:`recopt.core.staging.ALPHA_MAX`): its infimum has alpha_N -> 1.
    refine : int, optional
        Payload drag or an existing canopy (the plain chain): solve a grid of
        ``grid / refine`` nodes, then again with nodes ``refine`` times denser within two
        steps of its path (default 10; 1: one uniform grid of ``grid`` nodes).
    time_limit : float, optional
        Wall-time limit of the call [s] (default :data:`DEFAULT_TIME_LIMIT`), checked in
        every loop over stages and parachute assignments and in the polish: past it the
        result has ``success`` False, ``timed_out`` True and says so in ``message``.
    compiled : bool or "now", optional
        Payload drag or an existing canopy: run the chain's passes as one Function
        compiled to C once this process has asked for the structure often enough and the
        code is in (:mod:`recopt.globalcheck.dp_compiled`; the same passes up to
        round-off), the numpy passes before. "now": that Function at once, compiled or
        not; False: always the numpy passes (the independent reference).

    Returns
    -------
    DPResult

    Notes
    -----
    Stage costs are Eqs. (2), (3), (4), (51) and (55) of the report, through
    :mod:`recopt.core.staging`. The grid value is an upper bound (a feasible design, exactly
    re-evaluated); the rounding error of the continuous optimum is O(h^2) at an
    interior optimum, O(h) where a DAR constraint is active (``error_estimate``).
    """
    def stopped(text):
        r = fail(text, objective, int(stages))
        r.timed_out = True
        return r

    return bounded(lambda: _dp_optimum(problem, stages, objective, grid, stages_per_parachute,
                                       weights, polish, check_limits, alpha_max, refine,
                                       compiled),
                   time_limit, stopped)


def compiled_plan(problem, stages, objective="altitude", stages_per_parachute="auto",
                  weights=None, alpha_max=None):
    """The :class:`recopt.globalcheck.dp_general.Plan` of :func:`dp_optimum` with its
    default grid, refinement and polish where the compiled chain serves it now
    (:func:`recopt.globalcheck.dp_compiled.serves`: payload drag or an existing canopy,
    its Function's C code in), else None. ``recopt.globalcheck.dp_general.compiled_pass``
    of the plan then gives dp_optimum's answer before its sentences are made; asking
    counts as no request towards building the Function."""
    p = problem
    if objective not in OBJECTIVES or (p.payload_drag_area == 0.0
                                       and p.final_drag_area is None):
        return None
    plan = plan_of(p, stages, objective, DEFAULT_GRID, stages_per_parachute, weights, True,
                   alpha_max)
    if not isinstance(plan, Plan) or not plan.compilable or not dp_compiled.serves(
            plan.structure):
        return None
    return plan


def _dp_optimum(problem, stages, objective, grid, stages_per_parachute, weights, polish,
                check_limits, alpha_max, refine, compiled=True) -> DPResult:
    p = problem
    n = int(stages)
    if objective == "cutter_time":
        return _cutter_time(p, n, grid, stages_per_parachute, polish, check_limits,
                            staging.ALPHA_MAX if alpha_max is None else alpha_max)
    alpha_max = ALPHA_MAX if alpha_max is None else alpha_max
    if objective == "q0":
        return fail(f"objective {objective!r} is not supported by the DP check: without "
                    "limits its supremum needs alpha -> 1; use recopt.globalcheck.convex."
                    "max_deployment_q_bound for the staging bound, or multistart",
                    objective, n)
    _check_arguments(objective, weights, stages)
    if p.payload_drag_area != 0.0 or p.final_drag_area is not None:
        return solve_dp_general(p, n, objective, grid, stages_per_parachute, weights, polish,
                                check_limits, alpha_max, refine, compiled)
    return _dp_load_limited(p, n, objective, grid, stages_per_parachute, weights, polish,
                            check_limits, alpha_max)


def _dp_load_limited(p, n, objective, grid, stages_per_parachute, weights, polish,
                     check_limits, alpha_max) -> DPResult:
    """The DP of load-limited stages without payload drag (the scaled chain of Secs. II-III)."""
    why = _out_of_reach(p, n)
    if why:
        return fail(why, objective, n)
    candidates = _candidates(p, n, stages_per_parachute)
    dar, xs_list = p.min_drag_area_ratio, p.shock_factors(n)
    use_blocks = dar is not None and any(c is not None and max(c) > 1 for c in candidates)
    if use_blocks and len(set(xs_list)) > 1:
        return fail("DAR blocks with per-stage shock factors: not supported by the DP",
                    objective, n)
    # weighted: z and t scale differently with q (q and sqrt q), so parachute blocks cannot
    # be scaled; solve without the DAR (a relaxation) and accept only if the DAR is met
    relax_dar = use_blocks and objective == "weighted"
    points, q, step = ln_q_grid(p.deployment_q, p.final_q, grid)
    value, nodes, counts = _grid_optimum(p, n, q, step, points, candidates, objective,
                                         weights, alpha_max, relax_dar)
    if not np.isfinite(value):
        return fail("no grid path meets the DAR and staging limits: infeasible for this N and "
                    "parachute assignment (or the grid is too coarse)", objective, n, points, step)
    grid_design, chosen, err = _grid_and_polished(p, n, q, step, nodes, counts, objective,
                                                  weights, alpha_max, polish, relax_dar)
    grid_value = objective_of(grid_design, objective, weights)
    value = objective_of(chosen, objective, weights)
    notes = [f"DP over {points} ln q nodes (h = {step:.3g}), N = {n}, objective {objective}"]
    if counts is not None and dar is not None:
        notes.append(f"parachute stages {counts} (DAR_min_a = {dar:g})")
    lower = grid_lower_bound(value, grid_value, err, notes)
    success = verdict(chosen, check_limits, notes, "the DP optimum (limits relaxed) violates: ",
                      "the DAR binds: a weighted objective with a binding DAR is not "
                      "supported by the DP" if relax_dar else None)
    return make_dp_result(chosen, value, lower, success, notes, step, objective, n, grid_value,
                          err, points, counts)


def _check_arguments(objective, weights, stages) -> None:
    """ValueError for an objective the DP does not know, weights missing, or N < 1."""
    if objective not in OBJECTIVES:
        raise ValueError(f"objective {objective!r}: choose one of {OBJECTIVES + ('cutter_time',)}")
    if objective == "weighted" and (weights is None or len(weights) != 2):
        raise ValueError("objective 'weighted' needs weights=(w_altitude, w_time)")
    if int(stages) < 1:
        raise ValueError(f"stages = {stages}: at least one operating stage")


def _out_of_reach(p, n) -> str | None:
    """Why N load-limited stages cannot take q0 to q_F (None when they can)."""
    betas = [p.weight * x / p.design_limit_load for x in p.shock_factors(n)]
    if max(betas) >= 1.0:
        return "W_T X_S >= DLL: a load-limited stage cannot decelerate"
    q0, qf = p.deployment_q, p.final_q
    if qf >= q0:
        return Message("q_F = {qf:g} >= q_0 = {q0:g}: no deceleration needed",
                       qf=Quantity(qf, "pressure"), q0=Quantity(q0, "pressure"))
    if math.prod(betas) >= qf / q0:
        return Message("infeasible: {n} load-limited stages reach at best q0 prod(W X_S/DLL) "
                       "= {q:.4g} (alpha -> 1, Eq. 20) > q_F = {qf:g}", n=n,
                       q=Quantity(q0 * math.prod(betas), "pressure"),
                       qf=Quantity(qf, "pressure"))
    return None


def _candidates(p, n, stages_per_parachute) -> list:
    """The parachute assignments to try (None: no DAR block); see :func:`dp_optimum`."""
    if stages_per_parachute is None:
        return [None]
    if not isinstance(stages_per_parachute, str):
        counts = list(stages_per_parachute)
        if sum(counts) != n:
            raise ValueError(f"stages_per_parachute {counts} does not add up to N = {n}")
        return [counts]
    if stages_per_parachute != "auto":
        raise ValueError(f"stages_per_parachute = {stages_per_parachute!r}")
    given = p.design.stages_per_parachute
    if given is not None and sum(given) == n:
        return [list(given)]
    if p.min_drag_area_ratio is not None and p.max_parachute_stages is not None:
        return list(compositions(n, p.max_parachute_stages))
    return [None]


def _grid_optimum(p, n, q, step, points, candidates, objective, weights, alpha_max, relax_dar):
    """(value, nodes, parachute assignment) of the best grid path over the candidates."""
    from recopt.procedure import evaluate

    dar, xs_list = p.min_drag_area_ratio, p.shock_factors(n)
    mats_by_xs = {}
    mats = []
    for xs in xs_list:
        check_time()
        if xs not in mats_by_xs:
            mats_by_xs[xs] = edge_matrix(p, xs, q, objective, weights, alpha_max)
        mats.append(mats_by_xs[xs])
    if relax_dar:
        value, nodes = _chain(q, mats)
        q_nodes = q[np.asarray(nodes)]
        alphas = _alphas_from_nodes(p, np.asarray(xs_list, dtype=float), q_nodes)
        ok = [c for c in candidates
              if evaluate(p, p.deployment_q, alphas, stages_per_parachute=c).staging_met]
        return value, nodes, ok[0] if ok else candidates[0]
    best = (np.inf, None, None)
    degree = 1.0 if objective == "altitude" else 0.5
    max_drop = int(math.floor(-math.log(dar) / step + 1e-9)) if dar is not None else points
    for counts in candidates:
        check_time()
        if counts is None or dar is None or max(counts) == 1:
            value, nodes = _chain(q, mats)
        else:
            value, nodes = _blocks(q, mats, counts, max_drop, degree)
        if value < best[0]:
            best = (value, nodes, counts)
    return best


def _grid_and_polished(p, n, q, step, nodes, counts, objective, weights, alpha_max, polish,
                       relax_dar):
    """(grid design, chosen design, rounding-error estimate): the grid path re-evaluated,
    and its polish where that meets the staging constraints and is no worse."""
    from recopt.procedure import evaluate

    dar, q0, qf = p.min_drag_area_ratio, p.deployment_q, p.final_q
    blocks = parachute_blocks(counts) if dar is not None and not relax_dar else []
    xs_arr = np.asarray(p.shock_factors(n), dtype=float)
    x_grid = np.log(q[np.asarray(nodes)])
    grid_design = evaluate(p, q0, _alphas_from_nodes(p, xs_arr, q[np.asarray(nodes)]),
                           stages_per_parachute=counts, method="DP (grid)")
    if not polish:
        return grid_design, grid_design, math.nan
    grid_value = objective_of(grid_design, objective, weights)
    x_pol, _, err = _polish(p, xs_arr, x_grid, blocks, dar, objective, weights, step, alpha_max)
    q_pol = np.exp(x_pol)
    q_pol[0], q_pol[-1] = q0, qf
    d_pol = evaluate(p, q0, _alphas_from_nodes(p, xs_arr, q_pol), stages_per_parachute=counts,
                     method="DP (polished)")
    pol_value = objective_of(d_pol, objective, weights)
    chosen = d_pol if d_pol.staging_met and pol_value <= grid_value else grid_design
    return grid_design, chosen, err


def _cutter_time(p, n, grid, stages_per_parachute, polish, check_limits, alpha_max):
    """Minimum t_DR(N-1) of one parachute stage (see dp_optimum)."""
    from recopt.procedure import evaluate

    if n < 2:
        return fail("cutter_time needs N >= 2 (one stage has no reefing cutter)",
                    "cutter_time", n)
    counts = stages_per_parachute
    if isinstance(counts, str):
        given = p.design.stages_per_parachute
        counts = list(given) if given is not None and sum(given) == n else [n]
    if counts is not None and len(counts) > 1:
        return fail("cutter_time with several parachute stages is a max over their delays, "
                    "not a sum: not supported by the DP", "cutter_time", n)
    if p.payload_drag_area != 0.0 or p.final_drag_area is not None:
        return fail("cutter_time: payload drag or an existing final canopy are not supported "
                    "by the DP (payload drag, final_drag_area)", "cutter_time", n)
    xs = p.shock_factors(n)
    q_cap = p.final_q / float(staging.decay_ratio(alpha_max, p.weight, xs[-1],
                                                  p.design_limit_load))
    if q_cap >= p.deployment_q:
        return fail(Message("cutter_time: the last stage alone reaches q_F from q_0 (q_cap = "
                            "{q:.4g} >= q_0): every reefed stage can have alpha = 0",
                            q=Quantity(q_cap, "pressure")), "cutter_time", n)
    dar = p.min_drag_area_ratio
    if dar is not None and counts is not None and q_cap < dar * p.deployment_q * xs[0] / xs[-1]:
        return fail(Message("infeasible: one parachute stage needs q_DR(N-1) >= DAR q_0 = "
                            "{q_dar:.4g} but the last stage reaches q_F only from q_DR(N-1) "
                            "<= {q_cap:.4g} (alpha_N <= {a})",
                            q_dar=Quantity(dar * p.deployment_q, "pressure"),
                            q_cap=Quantity(q_cap, "pressure"), a=alpha_max), "cutter_time", n)
    sub = p.with_values(final_q=q_cap, shock_factor=tuple(xs[:-1]) if isinstance(
        p.shock_factor, tuple) else p.shock_factor, min_drag_area_ratio=None)
    r = dp_optimum(sub, n - 1, "time", grid=grid, stages_per_parachute=None, polish=polish,
                   check_limits=False, alpha_max=alpha_max)
    if not r.success:
        r.objective, r.stages = "cutter_time", n
        r.message = Message("cutter_time: {m}", m=r.message)
        return r
    area = staging.load_limited_drag_area(r.q_disreef[-1], p.design_limit_load, xs[-1])
    qt = staging.terminal_q(p.weight, area)
    alphas = list(r.alphas) + [float(staging.alpha_for_final_q(r.q_disreef[-1], qt, p.final_q))]
    d = evaluate(p, p.deployment_q, alphas, stages_per_parachute=counts,
                 method="DP (cutter time)")
    value = d.cutter_time
    notes = [Message("objective cutter_time: the first N - 1 stages to q_cap = {q:.6g} by "
                     "the time DP ({m})", q=Quantity(q_cap, "pressure"), m=r.message)]
    success = (d.feasible if check_limits else d.staging_met) and d.staging_met
    if not d.feasible:
        notes.append(("" if check_limits else "(ignored) ") + "violates: "
                     + "; ".join(d.violations))
    shift = value - r.value  # 0 up to round-off: t_DR(N-1) is the sub-problem's t
    return DPResult(
        value=float(value), alphas=list(d.stages.alpha), q_disreef=list(d.stages.q_disreef),
        success=bool(success), message="; ".join(notes), resolution=r.resolution,
        objective="cutter_time", stages=n, grid_value=float(r.grid_value + shift),
        lower_bound=float(r.lower_bound + shift), upper_bound=float(value),
        error_estimate=r.error_estimate, grid_points=r.grid_points,
        stages_per_parachute=None if counts is None else list(counts), design=d)
