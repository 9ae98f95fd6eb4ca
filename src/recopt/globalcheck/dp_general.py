"""The dynamic-programming check with payload drag or an existing final canopy.

The drag area of a stage then depends on the q it opens at, so each stage is an edge of a
plain chain with node bounds; the chain is solved on a coarse grid, then again on a grid
refined near that path, and the nodes are polished by IPOPT.
"""

from __future__ import annotations

import math

import numpy as np

from recopt.core import staging
from recopt.globalcheck.costs import _edge_matrix, _stage_cost
from recopt.globalcheck.deadline import _check_time, _time_left
from recopt.globalcheck.dp_result import _dp_result, _fail, _lower_bound, _objective_of
from recopt.globalcheck.grid import (
    _ALPHA_MAX,
    _backtrack,
    _grid,
    _matrix_column,
    _parachute_blocks,
    _refined_grid,
    _relax,
    _rounding_error,
)
from recopt.units import Message, Quantity

#: the payload / canopy chain solves a grid of grid/_REFINE nodes, then again with nodes
#: _REFINE times denser near that path: the resolution of ``grid`` nodes where it matters
_REFINE = 10


def _resolve_counts(p, n, stages_per_parachute):
    if isinstance(stages_per_parachute, str):
        given = p.design.stages_per_parachute
        if given is not None and sum(given) == n:
            return list(given)
        if p.min_drag_area_ratio is not None and p.max_parachute_stages == 1:
            return [n]
        return None
    if stages_per_parachute is None:
        return None
    counts = list(stages_per_parachute)
    if sum(counts) != n:
        raise ValueError(f"stages_per_parachute {counts} does not add up to N = {n}")
    return counts


def _dp_general(p, n, objective, grid, stages_per_parachute, weights, polish, check_limits,
                alpha_max, refine=None):
    """DP without the scaling of Sections II-III: payload drag and/or a final canopy.

    Every edge cost comes straight from the closed form on the grid (no homogeneity is
    used). A parachute stage's DAR couples its first and last opening q; when one of them
    is fixed (q_0 for the first parachute stage, the canopy's drag area for the last) it is
    a bound on one node, imposed exactly; the DAR of any other parachute stage (and the
    area growth with unequal shock factors) is left out and checked on the result, which
    then fails if it binds. The canopy's opening load (Eq. 1) bounds its opening node.
    """
    from recopt.procedure import evaluate

    if objective == "weighted" and (weights is None or len(weights) != 2):
        raise ValueError("objective 'weighted' needs weights=(w_altitude, w_time)")
    alpha_max = _ALPHA_MAX if alpha_max is None else alpha_max
    canopy = p.final_drag_area
    pay, dll = p.payload_drag_area, p.design_limit_load
    xs_list = p.shock_factors(n)
    q0, qf = p.deployment_q, p.final_q
    counts = _resolve_counts(p, n, stages_per_parachute)
    if qf >= q0:
        return _fail(Message("q_F = {qf:g} >= q_0 = {q0:g}: no deceleration needed",
                             qf=Quantity(qf, "pressure"), q0=Quantity(q0, "pressure")),
                     objective, n)
    if dll / q0 <= pay:
        return _fail(Message("DLL/q_0 = {a:.4g} <= payload drag {pay:g}: the payload alone "
                             "exceeds the load limit at q_0", a=Quantity(dll / q0, "area"),
                             pay=Quantity(pay, "area")), objective, n)
    refine = _REFINE if refine is None else int(refine)
    points, q, step = _grid(q0, qf, max(int(math.ceil(grid / refine)), 3))
    areas = [canopy if (canopy is not None and k == n - 1) else None for k in range(n)]
    extras = Message("{pay}{canopy}",
                     pay=Message(", payload drag {a:g}", a=Quantity(pay, "area")) if pay else "",
                     canopy=Message(", final canopy {a:g}", a=Quantity(canopy, "area"))
                     if canopy is not None else "")
    notes = [Message("DP over {points} ln q nodes (h = {h:.3g}), N = {n}, objective {obj}{x}",
                     points=points, h=step, n=n, obj=objective, x=extras)]
    lo, hi, relaxed, why = _node_bounds(p, n, counts)
    if why:
        return _fail(why, objective, n)
    nodes = _general_pass(p, xs_list, q, areas, lo, hi, objective, weights, alpha_max, True)
    if nodes is not None and refine > 1:
        q, step = _refined_grid(q, nodes, refine)
        nodes = _general_pass(p, xs_list, q, areas, lo, hi, objective, weights, alpha_max,
                              False)
        points = len(q)
        coarse = int(math.ceil(grid / refine))
        notes[0] = Message("DP over {points} ln q nodes (a {coarse}-node grid, refined "
                           "{refine}x within 2 steps of its path: h = {h:.3g} there), N = {n}, "
                           "objective {obj}{x}", points=points, coarse=coarse, refine=refine,
                           h=step, n=n, obj=objective, x=extras)
    if nodes is None:
        return _fail("no grid path meets the staging limits (load, DAR, canopy): infeasible "
                     "for this N and parachute assignment (or the grid is too coarse)",
                     objective, n, points, step)
    q_grid = q[np.asarray(nodes)]
    drag = None if canopy is None else [None] * (n - 1) + [canopy]

    def design_of(qn):
        alphas = _general_alphas(p, xs_list, qn, areas)
        return evaluate(p, q0, alphas, drag, counts, method="DP")

    grid_design = design_of(q_grid)
    grid_value = _objective_of(grid_design, objective, weights)
    chosen, err = grid_design, math.nan
    if polish and n > 1:
        y, err = _polish_general(p, xs_list, np.log(q_grid), areas, lo, hi, objective, weights,
                                 step, alpha_max)
        qp = np.exp(y)
        qp[0], qp[-1] = q0, qf
        d_pol = design_of(qp)
        if d_pol.staging_met and _objective_of(d_pol, objective, weights) <= grid_value:
            chosen = d_pol
    elif n == 1:
        err = 0.0
    value = _objective_of(chosen, objective, weights)
    lower = _lower_bound(value, grid_value, err, notes)
    if counts is not None:
        notes.append(f"parachute stages {counts}")
    if relaxed:
        notes.append(f"DAR of parachute stage(s) {relaxed} relaxed and checked afterwards")
    success = (chosen.feasible if check_limits else True) and chosen.staging_met
    if not chosen.feasible:
        notes.append(("" if check_limits else "(ignored) ") + "the DP optimum violates: "
                     + "; ".join(chosen.violations))
    if not chosen.staging_met and relaxed:
        notes.append("a relaxed DAR binds: not supported by the DP")
    return _dp_result(chosen, value, lower, success, notes, step, objective, n, grid_value,
                      err, points, counts)


def _node_bounds(p, n, counts):
    """(lo, hi, relaxed, why): bounds on the q of each node, from the canopy's opening load
    (Eq. 1) and the DAR of a parachute stage with one end fixed (q_0, or the canopy's
    area); the parachute stages whose DAR is left to the check on the result; why: the
    infeasibility found on the way (None if none)."""
    canopy, dar = p.final_drag_area, p.min_drag_area_ratio
    pay, dll = p.payload_drag_area, p.design_limit_load
    xs_list, q0 = p.shock_factors(n), p.deployment_q
    lo = np.zeros(n + 1)
    hi = np.full(n + 1, np.inf)
    if canopy is not None:
        hi[n - 1] = dll / (xs_list[n - 1] * canopy + pay)  # its opening load <= DLL
    blocks = _parachute_blocks(counts)
    relaxed = []
    for m, (first, last) in enumerate(blocks):
        if canopy is not None and last == n - 1 and last > first:  # area growth into canopy
            lo[n - 2] = max(lo[n - 2], dll / (xs_list[n - 2] * canopy + pay))
        if dar is None or last == first:
            continue
        if first == 0 and canopy is not None and last == n - 1:
            a0 = float(staging.load_limited_drag_area(q0, dll, xs_list[0], pay))
            if a0 / canopy < dar:
                return lo, hi, relaxed, Message(
                    "infeasible: DAR {ratio:.4g} = (C_D S)_R1 {a0:.4g} at q_0 over the canopy "
                    "{canopy:g} < DAR_min_a {dar:g}: q_0 is too high for this canopy in one "
                    "parachute stage", ratio=a0 / canopy, a0=Quantity(a0, "area"),
                    canopy=Quantity(canopy, "area"), dar=dar)
        elif first == 0:  # (C_D S)_R(last) <= (C_D S)_R1 / DAR: a lower bound on its q
            a0 = float(staging.load_limited_drag_area(q0, dll, xs_list[0], pay))
            lo[last] = max(lo[last], dll / (xs_list[last] * a0 / dar + pay))
        elif canopy is not None and last == n - 1:  # (C_D S)_R(first) >= DAR A_F
            hi[first] = min(hi[first], dll / (xs_list[first] * dar * canopy + pay))
        else:
            relaxed.append(m + 1)
    return lo, hi, relaxed, None


def _general_pass(p, xs_list, q, areas, lo, hi, objective, weights, alpha_max, uniform):
    """Nodes (indices into q) of the cheapest path with exactly N edges, or None."""
    n = len(xs_list)
    points = len(q)
    q0, qf = q[0], q[-1]
    mats_cache, args = {}, []
    values = np.full(points, np.inf)
    values[0] = 0.0
    for k in range(n - 1):
        _check_time()
        if k == 0:  # the first stage opens at q_0 only: a vector, not a matrix
            first_area = None if areas[0] is None else np.full(points, float(areas[0]))
            values = _stage_cost(p, xs_list[0], np.full(points, q0), q, objective, weights,
                                 alpha_max, first_area)
            arg = np.arange(points, dtype=np.int64)
        else:
            key = (xs_list[k], areas[k])
            if key not in mats_cache:
                mats_cache[key] = _edge_matrix(p, xs_list[k], q, objective, weights, alpha_max,
                                               areas[k], uniform)
            col, width = _matrix_column(mats_cache[key])
            values, arg = _relax(values, col, width)
        layer = k + 1
        values[(q < lo[layer] * (1 - 1e-12)) | (q > hi[layer] * (1 + 1e-12))] = np.inf
        args.append(arg)
    # the last stage ends at q_F: only edges into the last node (a vector, not a matrix)
    last_area = None if areas[-1] is None else np.full(points, float(areas[-1]))
    into = _stage_cost(p, xs_list[-1], q, np.full(points, qf), objective, weights, alpha_max,
                       last_area)
    total = values + into
    best = int(np.argmin(total))
    arg = np.zeros(points, dtype=np.int64)
    arg[-1] = points - 1 - best
    values = np.full(points, np.inf)
    values[-1] = total[best]
    args.append(arg)
    if lo[0] > q0 or hi[0] < q0 or not np.isfinite(values[-1]):
        return None
    return _backtrack(args, points - 1)


def _general_alphas(p, xs_list, qn, areas):
    out = []
    for k in range(len(xs_list)):
        a = areas[k] if areas[k] is not None else staging.load_limited_drag_area(
            qn[k], p.design_limit_load, xs_list[k], p.payload_drag_area)
        qt = staging.terminal_q(p.weight, a, p.payload_drag_area)
        out.append(float(staging.alpha_from_q(qn[k], qt, qn[k + 1])))
    return out


def _polish_general(p, xs_list, x_grid, areas, lo, hi, objective, weights, step, alpha_max):
    """Local optimum of the interior ln q nodes with the closed form (payload, canopy).

    IPOPT through CasADi (loaded already by the optimizer this checks) on the stage costs
    of :mod:`recopt.core.staging`, alpha of every stage in [0, alpha_max], the node
    bounds ``lo`` / ``hi``; the grid path is kept unless the polished nodes are better.
    """
    x0, xf = x_grid[0], x_grid[-1]
    xs_arr = np.asarray(xs_list, dtype=float)
    area_arr = np.array([np.nan if a is None else a for a in areas])

    def full(y):
        return np.concatenate(([x0], y, [xf]))

    def raw(y):
        qn = np.exp(full(y))
        return float(np.sum(_stage_cost(p, xs_arr, qn[:-1], qn[1:], objective, weights,
                                        alpha_max, area_arr)))

    ref = raw(x_grid[1:-1])

    def fun(y):
        _check_time()
        v = raw(y)
        return v / ref if np.isfinite(v) else 1e6

    amax = min(alpha_max, _ALPHA_MAX) - 1e-9
    y0 = np.asarray(x_grid[1:-1], dtype=float)
    y = _ipopt_nodes(p, xs_list, areas, x0, xf, y0, lo, hi, objective, weights, ref, amax)
    if y is None or not fun(y) <= fun(y0) or not all(
            -1e-12 <= a <= amax + 1e-12 for a in _general_alphas(p, xs_list, np.exp(full(y)),
                                                                 areas)):
        y = y0
    return full(y), _rounding_error(fun, y, ref, step)


def _ipopt_nodes(p, xs_list, areas, x0, xf, y0, lo, hi, objective, weights, ref, amax):
    """Interior ln q nodes minimizing the stage costs / ``ref`` from ``y0``, or None."""
    import casadi as ca

    n = len(xs_list)
    y = ca.SX.sym("y", n - 1)
    q = [math.exp(x0)] + [ca.exp(y[i]) for i in range(n - 1)] + [math.exp(xf)]
    cost, alphas = 0.0, []
    pay = p.payload_drag_area
    for k in range(n):
        area = areas[k] if areas[k] is not None else staging.load_limited_drag_area(
            q[k], p.design_limit_load, xs_list[k], pay)
        qt = staging.terminal_q(p.weight, area, pay)
        alpha = staging.alpha_from_q(q[k], qt, q[k + 1])
        alphas.append(alpha)
        if objective in ("altitude", "weighted"):
            cost = cost + (weights[0] if objective == "weighted" else 1.0) * \
                staging.stage_altitude(qt, alpha, p.density, p.gravity)
        if objective in ("time", "weighted"):
            cost = cost + (weights[1] if objective == "weighted" else 1.0) * \
                staging.stage_time(q[k], qt, alpha, p.density, p.gravity)
    lbx = [math.log(lo[i]) if lo[i] > 0 else -math.inf for i in range(1, n)]
    ubx = [math.log(hi[i]) if np.isfinite(hi[i]) else math.inf for i in range(1, n)]
    solver = ca.nlpsol("recopt_dp_polish", "ipopt", {"x": y, "f": cost / ref,
                                                     "g": ca.vertcat(*alphas)},
                       {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
                        "ipopt.tol": 1e-12, "ipopt.bound_relax_factor": 0.0,
                        "ipopt.max_iter": 200,
                        "ipopt.max_wall_time": max(min(5.0, _time_left()), 1e-3)})
    try:
        sol = solver(x0=y0, lbx=lbx, ubx=ubx, lbg=[0.0] * n, ubg=[amax] * n)
    except RuntimeError:  # an evaluation error (NaN) at a trial point
        return None
    if not solver.stats().get("success"):
        return None
    return np.asarray(sol["x"].full(), dtype=float).ravel()
