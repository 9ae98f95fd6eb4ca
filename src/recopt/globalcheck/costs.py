"""Stage costs on the edges of the ln q grid: the closed form of recopt.core.staging, vectorised.

The cost of a stage from q_start to q_end is its altitude loss, its time or a weighted
sum (Eqs. 51, 55), infinite where no alpha in [0, alpha_max) or no positive drag area
connects the two nodes.
"""

from __future__ import annotations

import math

import numpy as np

from recopt.core import staging
from recopt.core.backend import all_of, fmin, where
from recopt.globalcheck.grid import ALPHA_MAX


def stage_cost(problem, shock_factor, q_start, q_end, objective, weights,
               alpha_max=ALPHA_MAX, area=None):
    """Cost of stages from q_start to q_end (arrays); inf where infeasible.

    The drag area is the load-limited one (Eq. 2 / Appendix, with the problem's payload
    drag), or ``area`` where given (an existing canopy; NaN entries: load-limited).
    """
    p = problem
    limit = staging.load_limited_drag_area(q_start, p.design_limit_load, shock_factor,
                                           p.payload_drag_area)
    if area is not None:
        limit = np.where(np.isnan(area), limit, area)
    with np.errstate(divide="ignore", invalid="ignore"):
        return area_cost(p.weight, p.payload_drag_area, p.density, p.gravity, limit, q_start,
                         q_end, objective, weights, alpha_max)


def area_cost(weight, payload_drag_area, density, gravity, drag_area, q_start, q_end,
              objective, weights, alpha_max=ALPHA_MAX):
    """Cost of a stage of drag area ``drag_area`` from q_start to q_end; inf where no alpha
    in [0, alpha_max) or no positive area connects them. Floats, numpy arrays or CasADi
    symbols alike (the compiled DP traces it)."""
    q_t = staging.terminal_q(weight, drag_area, payload_drag_area)
    alpha = staging.alpha_from_q(q_start, q_t, q_end)
    ok = all_of(q_end <= q_start, alpha < fmin(alpha_max, ALPHA_MAX) + 1e-15, alpha >= 0.0,
                drag_area > 0.0, q_t < q_start)
    alpha = where(ok, alpha, 0.0)
    q_t = where(ok, q_t, 1.0)
    qs = where(ok, q_start, 2.0)
    cost = 0.0
    if objective in ("altitude", "weighted"):
        dz = staging.stage_altitude(q_t, alpha, density, gravity)
        cost = cost + (weights[0] if objective == "weighted" else 1.0) * dz
    if objective in ("time", "weighted"):
        dt = staging.stage_time(qs, q_t, alpha, density, gravity)
        cost = cost + (weights[1] if objective == "weighted" else 1.0) * dt
    return where(ok, cost, math.inf)


def edge_matrix(problem, shock_factor, q, objective, weights, alpha_max=ALPHA_MAX,
                area=None, uniform=True):
    """Cost[s, k] of a stage opening at grid node s and disreefing at node s + k.

    ``uniform``: the nodes are equally spaced in ln q, so a load-limited stage's largest
    drop in nodes is known and the matrix is cut there; else it is full width.
    """
    p = problem
    points = len(q)
    step = math.log(q[0] / q[-1]) / (points - 1)
    if area is None and uniform:  # smallest q_T/q_s of a load-limited stage: at the largest q
        ratio = float(staging.load_ratio(q[0], p.weight, p.design_limit_load, shock_factor,
                                         p.payload_drag_area))
        kmax = points if ratio <= 0 else min(points, int(math.ceil(-math.log(ratio) / step)) + 2)
    else:
        kmax = points
    s = np.arange(points)[:, None]
    e = s + np.arange(kmax)[None, :]
    inside = e < points
    if area is None and uniform and p.payload_drag_area == 0.0:
        cost = _homogeneous_costs(p, shock_factor, q, kmax, objective, weights, alpha_max)
        return np.where(inside, cost, np.inf)
    qs = np.broadcast_to(q[:, None], e.shape)
    qe = q[np.minimum(e, points - 1)]
    fixed = None if area is None else np.full(e.shape, float(area))
    cost = stage_cost(p, shock_factor, qs, qe, objective, weights, alpha_max, fixed)
    return np.where(inside, cost, np.inf)


def _homogeneous_costs(p, shock_factor, q, kmax, objective, weights, alpha_max):
    """Cost[s, k] of load-limited stages without payload drag, from one row of costs.

    With q_T = beta q_s (Eq. 2, 3) alpha depends only on q_e / q_s, which on a grid
    uniform in ln q depends only on the drop k; Eq. (55) then scales as q_s and Eq. (51)
    as sqrt(q_s): Cost[s, k] = q_s dz(1, r_k) w_z + sqrt(q_s) dt(1, r_k) w_t.
    """
    ratio = q[:kmax] / q[0]
    one = np.ones(kmax)
    cost = 0.0
    for part, scale in (("altitude", q), ("time", np.sqrt(q))):
        if objective not in (part, "weighted"):
            continue
        row = stage_cost(p, shock_factor, one, ratio, part, weights, alpha_max)
        weight = 1.0 if objective != "weighted" else weights[0 if part == "altitude" else 1]
        cost = cost + weight * scale[:, None] * row[None, :]
    return cost


def nodes_cost(problem, xs, x, objective, weights):
    q = np.exp(x)
    return float(np.sum(stage_cost(problem, xs, q[:-1], q[1:], objective, weights)))
