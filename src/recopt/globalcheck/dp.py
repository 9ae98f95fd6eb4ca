"""An independent global check of optimal staging: dynamic programming over ln q.

Theory and scope: docs/theory.md, "The dynamic-programming global check".
"""

from __future__ import annotations

import contextvars
import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np

from recopt.core import staging
from recopt.core.bisection import bisect

__all__ = [
    "DPResult",
    "dp_optimum",
    "certify",
    "MultistartResult",
    "multistart",
    "alpha_starts",
    "EnvelopeResult",
    "dp_max_deployment_q",
    "OBJECTIVES",
    "DEFAULT_GRID",
    "DEFAULT_TIME_LIMIT",
]

#: objectives the DP can minimise
OBJECTIVES = ("altitude", "time", "weighted")
#: grid points over ln q between q_F and q_0
DEFAULT_GRID = 3000
_ALPHA_MAX = 1.0 - 1e-12  # a grid edge with alpha at or above this is infeasible
#: the payload / canopy chain solves a grid of grid/_REFINE nodes, then again with nodes
#: _REFINE times denser near that path: the resolution of ``grid`` nodes where it matters
_REFINE = 10
#: default wall-time limit of one dp_optimum or dp_max_deployment_q call [s]: the loops
#: over stages, parachute assignments and trial q_0 stop there (the result says so)
DEFAULT_TIME_LIMIT = 30.0
#: the deadline (time.perf_counter) of the innermost DP call running: nested calls (the
#: cutter time's, the envelope's trials) keep the earliest
_DEADLINE = contextvars.ContextVar("recopt_dp_deadline", default=math.inf)


class _TimeUp(Exception):
    """The DP call's time limit has passed."""


def _check_time():
    if time.perf_counter() > _DEADLINE.get():
        raise _TimeUp


def _time_left() -> float:
    return _DEADLINE.get() - time.perf_counter()


def _bounded(call, time_limit, stopped):
    """``call()`` with the deadline of ``time_limit`` [s]; ``stopped(text)`` when it passes."""
    if not (isinstance(time_limit, (int, float)) and time_limit > 0):
        raise ValueError(f"time_limit = {time_limit!r}: seconds > 0")
    token = _DEADLINE.set(min(_DEADLINE.get(), time.perf_counter() + time_limit))
    try:
        return call()
    except _TimeUp:
        return stopped(f"stopped at its time limit of {time_limit:g} s (time_limit)")
    finally:
        _DEADLINE.reset(token)


@dataclass
class DPResult:
    """Global optimum of the load-limited staging problem by dynamic programming.

    Attributes
    ----------
    value : float
        Objective of the best design found (polished DP path), re-evaluated by
        :func:`recopt.procedure.evaluate`. [ft], [s], or weighted
    alphas : list of float
        alpha_n of that design. [-]
    q_disreef : list of float
        q_DRn of that design. [psf]
    success : bool
        True only if the problem is in the supported class and the design meets every
        constraint of the problem.
    message : str
        What was solved, or why not.
    resolution : float
        Grid step in ln q (relative step in q). [-]
    objective : str
    stages : int
        N.
    grid_value : float
        Optimum over the grid (a feasible design: an upper bound). [objective unit]
    lower_bound, upper_bound : float
        Bracket for the global optimum over load-limited designs: ``upper_bound`` =
        ``value`` (a feasible design), ``lower_bound`` = ``grid_value`` minus the
        rounding-error estimate ``error_estimate``.
    error_estimate : float
        Estimated cost of rounding the continuous optimum to the grid: sum |g_i| h +
        (h/2)^2/2 sum |H_ij| of the objective over the interior ln q nodes at the
        polished design (g = 0 at an interior optimum, so the error is O(h^2); g is
        nonzero only where a DAR constraint is active, and the error is then O(h)).
        A second-order Taylor estimate, not a proof.
    grid_points : int
    stages_per_parachute : list of int or None
        The parachute assignment of the optimum (None: no DAR block imposed).
    design : recopt.procedure.Design or None
        The independent re-evaluation of the design.
    timed_out : bool
        The call stopped at its ``time_limit`` (``success`` False, no bound).
    """

    value: float
    alphas: list
    q_disreef: list
    success: bool
    message: str
    resolution: float
    objective: str = "altitude"
    stages: int = 0
    grid_value: float = math.nan
    lower_bound: float = math.nan
    upper_bound: float = math.nan
    error_estimate: float = math.nan
    grid_points: int = 0
    stages_per_parachute: list | None = None
    design: object = field(default=None, repr=False)
    timed_out: bool = False

    @property
    def gap(self) -> float:
        """upper_bound - lower_bound, the width of the bracket. [objective unit]"""
        return self.upper_bound - self.lower_bound


def _fail(message, objective, stages, points=0, resolution=math.nan):
    return DPResult(math.nan, [], [], False, message, resolution, objective, stages,
                    grid_points=points)


# ---------------------------------------------------------------------------
# Grid and stage costs (the closed form of recopt.core.staging, vectorised)
# ---------------------------------------------------------------------------


def _stage_cost(problem, shock_factor, q_start, q_end, objective, weights,
                alpha_max=_ALPHA_MAX, area=None):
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
        q_t = staging.terminal_q(p.weight, limit, p.payload_drag_area)
        alpha = staging.alpha_from_q(q_start, q_t, q_end)
    ok = ((q_end <= q_start) & (alpha < min(alpha_max, _ALPHA_MAX) + 1e-15) & (alpha >= 0.0)
          & (limit > 0.0) & (q_t < q_start))
    alpha = np.where(ok, alpha, 0.0)
    q_t = np.where(ok, q_t, 1.0)
    qs = np.where(ok, q_start, 2.0)
    cost = 0.0
    if objective in ("altitude", "weighted"):
        dz = staging.stage_altitude(q_t, alpha, p.density, p.gravity)
        cost = cost + (weights[0] if objective == "weighted" else 1.0) * dz
    if objective in ("time", "weighted"):
        dt = staging.stage_time(qs, q_t, alpha, p.density, p.gravity)
        cost = cost + (weights[1] if objective == "weighted" else 1.0) * dt
    return np.where(ok, cost, np.inf)


def _edge_matrix(problem, shock_factor, q, objective, weights, alpha_max=_ALPHA_MAX,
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
    cost = _stage_cost(p, shock_factor, qs, qe, objective, weights, alpha_max, fixed)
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
        row = _stage_cost(p, shock_factor, one, ratio, part, weights, alpha_max)
        weight = 1.0 if objective != "weighted" else weights[0 if part == "altitude" else 1]
        cost = cost + weight * scale[:, None] * row[None, :]
    return cost


def _relax(values, column, width):
    """One DP layer: best[t] = min_k values[t - k] + cost(t - k, k); returns best, argk.

    ``column(k)`` gives the cost of a drop of k nodes from every departure node
    0 .. G - 1 - k (an array of length G - k).
    """
    points = len(values)
    best = np.full(points, np.inf)
    arg = np.zeros(points, dtype=np.int64)
    for k in range(min(width, points)):
        c = column(k)
        if not np.isfinite(c).any():
            continue
        cand = values[: points - k] + c
        tgt = best[k:]
        better = cand < tgt
        if better.any():
            tgt[better] = cand[better]
            arg[k:][better] = k
    return best, arg


def _matrix_column(matrix):
    points = matrix.shape[0]
    return (lambda k: matrix[: points - k, k]), matrix.shape[1]


def _grid(q0, qf, grid):
    """(points, q nodes [psf] equally spaced in ln q from q_0 down to q_F exactly, step h)."""
    points = int(grid)
    q = np.exp(np.linspace(math.log(q0), math.log(qf), points))
    q[0], q[-1] = q0, qf
    return points, q, (math.log(q0) - math.log(qf)) / (points - 1)


def _compositions(total, max_parts):
    for parts in range(1, min(total, max_parts) + 1):
        for cuts in itertools.combinations(range(1, total), parts - 1):
            bounds = (0,) + cuts + (total,)
            yield [bounds[i + 1] - bounds[i] for i in range(parts)]


def _backtrack(args, end):
    """Nodes of the path (layer 0 .. L) that ends at ``end`` after len(args) layers."""
    nodes = [end]
    for arg in reversed(args):
        nodes.append(nodes[-1] - int(arg[nodes[-1]]))
    return nodes[::-1]


# ---------------------------------------------------------------------------
# The DP
# ---------------------------------------------------------------------------


def _chain(q, mats):
    """Exactly N edges from node 0 to the last node; returns value, nodes."""
    values = np.full(len(q), np.inf)
    values[0] = 0.0
    args = []
    for m in mats:
        _check_time()
        col, width = _matrix_column(m)
        values, arg = _relax(values, col, width)
        args.append(arg)
    return values[-1], _backtrack(args, len(q) - 1)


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
                _check_time()
                if j == count - 1:
                    values = values.copy()
                    values[max_drop + 1:] = np.inf  # last opening within DAR of the first
                col, width = _matrix_column(m)
                values, arg = _relax(values, col, width)
                args.append(arg)
            cache[key] = (values, args)
        profiles.append(cache[key])
        start += count
    outer = np.full(points, np.inf)
    outer[0] = 0.0
    outer_args = []
    for prof, _ in profiles:
        reach = int(np.flatnonzero(np.isfinite(prof))[-1]) + 1 if np.isfinite(prof).any() else 0
        outer, arg = _relax(outer, lambda d, prof=prof: scale[: points - d] * prof[d], reach)
        outer_args.append(arg)
    if not np.isfinite(outer[-1]):
        return np.inf, None
    # backtrack: outer gives each parachute's opening node, the profile its inner path
    opening = _backtrack(outer_args, points - 1)
    nodes = [0]
    for m, (prof, args) in enumerate(profiles):
        drop = opening[m + 1] - opening[m]
        inner = _backtrack(args, drop)
        nodes += [opening[m] + i for i in inner[1:]]
    return outer[-1], nodes


def _objective_of(design, objective, weights):
    if objective == "altitude":
        return design.altitude_loss
    if objective == "time":
        return design.total_time
    return weights[0] * design.altitude_loss + weights[1] * design.total_time


def _nodes_cost(problem, xs, x, objective, weights):
    q = np.exp(x)
    return float(np.sum(_stage_cost(problem, xs, q[:-1], q[1:], objective, weights)))


def _alphas_from_nodes(problem, xs, q):
    q = np.asarray(q, dtype=float)
    area = staging.load_limited_drag_area(q[:-1], problem.design_limit_load, xs)
    q_t = staging.terminal_q(problem.weight, area)
    return [float(a) for a in staging.alpha_from_q(q[:-1], q_t, q[1:])]


def _polish(problem, xs, x_grid, blocks, dar, objective, weights, step, alpha_max=_ALPHA_MAX):
    """Local continuous optimum of the interior ln q nodes from the grid path (SLSQP)."""
    from scipy.optimize import minimize

    n = len(x_grid) - 1
    x0, xf = x_grid[0], x_grid[-1]
    beta = problem.weight * xs / problem.design_limit_load
    log_beta = np.log(beta + (1.0 - min(alpha_max, _ALPHA_MAX)) * (1.0 - beta))
    ref = _nodes_cost(problem, xs, x_grid, objective, weights)

    def full(y):
        return np.concatenate(([x0], y, [xf]))

    def fun(y):
        _check_time()
        v = _nodes_cost(problem, xs, full(y), objective, weights)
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
    return full(y), fun(y) * ref, _rounding_error(fun, y, ref, step)


def _rounding_error(fun, y, ref, step, d=1e-4):
    """Estimated cost of rounding the continuous optimum ``y`` to the grid of step ``step``.

    ``fun`` is the objective over the interior ln q nodes divided by ``ref``. First-order
    term (nonzero next to an active constraint, where a feasible node may be h away)
    plus the second-order term (nearest-node rounding moves each interior node by at
    most h/2): ref (sum |g_i| h + (h/2)^2/2 sum |H_ij|), central differences of step d.
    NaN when the differences are not finite or exceed 1e5 (a kink: no estimate).
    """
    m = len(y)
    g = np.zeros(m)
    hess = np.zeros((m, m))
    for i in range(m):
        ei = np.zeros(m)
        ei[i] = d
        g[i] = (fun(y + ei) - fun(y - ei)) / (2 * d)
        for j in range(i, m):
            ej = np.zeros(m)
            ej[j] = d
            hess[i, j] = hess[j, i] = (fun(y + ei + ej) - fun(y + ei - ej) - fun(y - ei + ej)
                                       + fun(y - ei - ej)) / (4 * d * d)
    if not (np.isfinite(g).all() and np.isfinite(hess).all()) or max(
            abs(g).max(), abs(hess).max()) > 1e5:
        return math.nan
    return ref * (np.abs(g).sum() * step + 0.5 * (step / 2) ** 2 * np.abs(hess).sum())


def dp_optimum(problem, stages, objective="altitude", grid=DEFAULT_GRID,
               stages_per_parachute="auto", weights=None, polish=True,
               check_limits=True, alpha_max=None, refine=None,
               time_limit=DEFAULT_TIME_LIMIT) -> DPResult:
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
        r = _fail(text, objective, int(stages))
        r.timed_out = True
        return r

    return _bounded(lambda: _dp_optimum(problem, stages, objective, grid, stages_per_parachute,
                                        weights, polish, check_limits, alpha_max, refine),
                    time_limit, stopped)


def _dp_optimum(problem, stages, objective, grid, stages_per_parachute, weights, polish,
                check_limits, alpha_max, refine) -> DPResult:
    from recopt.procedure import evaluate

    p = problem
    n = int(stages)
    if objective == "cutter_time":
        return _cutter_time(p, n, grid, stages_per_parachute, polish, check_limits,
                            staging.ALPHA_MAX if alpha_max is None else alpha_max)
    alpha_max = _ALPHA_MAX if alpha_max is None else alpha_max
    if objective not in OBJECTIVES:
        if objective == "q0":
            return _fail(f"objective {objective!r} is not supported by the DP check: without "
                         "limits its supremum needs alpha -> 1; use recopt.globalcheck.convex."
                         "max_deployment_q_bound for the staging bound, or multistart",
                         objective, n)
        raise ValueError(f"objective {objective!r}: choose one of {OBJECTIVES + ('cutter_time',)}")
    if objective == "weighted" and (weights is None or len(weights) != 2):
        raise ValueError("objective 'weighted' needs weights=(w_altitude, w_time)")
    if n < 1:
        raise ValueError(f"stages = {stages}: at least one operating stage")
    if p.payload_drag_area != 0.0 or p.final_drag_area is not None:
        return _dp_general(p, n, objective, grid, stages_per_parachute, weights, polish,
                           check_limits, alpha_max, refine)
    xs_list = p.shock_factors(n)
    betas = [p.weight * x / p.design_limit_load for x in xs_list]
    if max(betas) >= 1.0:
        return _fail("W_T X_S >= DLL: a load-limited stage cannot decelerate", objective, n)
    q0, qf = p.deployment_q, p.final_q
    if qf >= q0:
        return _fail(f"q_F = {qf:g} >= q_0 = {q0:g}: no deceleration needed", objective, n)
    if math.prod(betas) >= qf / q0:
        return _fail(f"infeasible: {n} load-limited stages reach at best q0 prod(W X_S/DLL) = "
                     f"{q0 * math.prod(betas):.4g} psf (alpha -> 1, Eq. 20) > q_F = {qf:g} psf",
                     objective, n)

    dar = p.min_drag_area_ratio
    if isinstance(stages_per_parachute, str):
        if stages_per_parachute != "auto":
            raise ValueError(f"stages_per_parachute = {stages_per_parachute!r}")
        given = p.design.stages_per_parachute
        if given is not None and sum(given) == n:
            candidates = [list(given)]
        elif dar is not None and p.max_parachute_stages is not None:
            candidates = list(_compositions(n, p.max_parachute_stages))
        else:
            candidates = [None]
    elif stages_per_parachute is None:
        candidates = [None]
    else:
        candidates = [list(stages_per_parachute)]
        if sum(candidates[0]) != n:
            raise ValueError(f"stages_per_parachute {candidates[0]} does not add up to N = {n}")
    use_blocks = dar is not None and any(c is not None and max(c) > 1 for c in candidates)
    if use_blocks and len(set(xs_list)) > 1:
        return _fail("DAR blocks with per-stage shock factors: not supported by the DP",
                     objective, n)
    # weighted: z and t scale differently with q (q and sqrt q), so parachute blocks cannot
    # be scaled; solve without the DAR (a relaxation) and accept only if the DAR is met
    relax_dar = use_blocks and objective == "weighted"

    points, q, step = _grid(q0, qf, grid)
    mats_by_xs = {}
    mats = []
    for xs in xs_list:
        _check_time()
        if xs not in mats_by_xs:
            mats_by_xs[xs] = _edge_matrix(p, xs, q, objective, weights, alpha_max)
        mats.append(mats_by_xs[xs])

    best = (np.inf, None, None)
    degree = 1.0 if objective == "altitude" else 0.5
    max_drop = int(math.floor(-math.log(dar) / step + 1e-9)) if dar is not None else points
    if relax_dar:
        value, nodes = _chain(q, mats)
        q_nodes = q[np.asarray(nodes)]
        alphas = _alphas_from_nodes(p, np.asarray(xs_list, dtype=float), q_nodes)
        ok = [c for c in candidates
              if evaluate(p, q0, alphas, stages_per_parachute=c).staging_met]
        best = (value, nodes, ok[0] if ok else candidates[0])
    for counts in ([] if relax_dar else candidates):
        _check_time()
        if counts is None or dar is None or max(counts) == 1:
            value, nodes = _chain(q, mats)
        else:
            value, nodes = _blocks(q, mats, counts, max_drop, degree)
        if value < best[0]:
            best = (value, nodes, counts)
    value, nodes, counts = best
    if not np.isfinite(value):
        return _fail("no grid path meets the DAR and staging limits: infeasible for this N and "
                     "parachute assignment (or the grid is too coarse)", objective, n, points, step)

    blocks = []
    if counts is not None and dar is not None and not relax_dar:
        start = 0
        for c in counts:
            blocks.append((start, start + c - 1))
            start += c
    xs_arr = np.asarray(xs_list, dtype=float)
    x_grid = np.log(q[np.asarray(nodes)])
    grid_design = evaluate(p, q0, _alphas_from_nodes(p, xs_arr, q[np.asarray(nodes)]),
                           stages_per_parachute=counts, method="DP (grid)")
    grid_value = _objective_of(grid_design, objective, weights)
    err = math.nan
    chosen = grid_design
    if polish:
        x_pol, _, err = _polish(p, xs_arr, x_grid, blocks, dar, objective, weights, step,
                                alpha_max)
        q_pol = np.exp(x_pol)
        q_pol[0], q_pol[-1] = q0, qf
        d_pol = evaluate(p, q0, _alphas_from_nodes(p, xs_arr, q_pol), stages_per_parachute=counts,
                         method="DP (polished)")
        pol_value = _objective_of(d_pol, objective, weights)
        if d_pol.staging_met and pol_value <= grid_value:
            chosen = d_pol
    value = _objective_of(chosen, objective, weights)
    notes = [f"DP over {points} ln q nodes (h = {step:.3g}), N = {n}, objective {objective}"]
    if counts is not None and dar is not None:
        notes.append(f"parachute stages {counts} (DAR_min_a = {dar:g})")
    lower = _lower_bound(value, grid_value, err, notes)
    success = chosen.feasible if check_limits else chosen.staging_met
    if not chosen.feasible:
        notes.append(("" if check_limits else "(ignored) ")
                     + "the DP optimum (limits relaxed) violates: " + "; ".join(chosen.violations))
    if not chosen.staging_met:
        success = False
        if relax_dar:
            notes.append("the DAR binds: a weighted objective with a binding DAR is not "
                         "supported by the DP")
    return _dp_result(chosen, value, lower, success, notes, step, objective, n, grid_value,
                      err, points, counts)


def _lower_bound(value, grid_value, err, notes):
    """grid_value - err (the bracket's lower end), never above the polished ``value``."""
    lower = grid_value - err if np.isfinite(err) else math.nan
    if np.isfinite(lower) and value < lower:
        notes.append(f"warning: polished value {value:.10g} below the grid bound {lower:.10g}; "
                     "the rounding estimate is too small")
        lower = value
    return lower


def _dp_result(chosen, value, lower, success, notes, step, objective, n, grid_value, err,
               points, counts):
    return DPResult(
        value=float(value), alphas=list(chosen.stages.alpha),
        q_disreef=list(chosen.stages.q_disreef), success=bool(success),
        message="; ".join(notes), resolution=step, objective=objective, stages=n,
        grid_value=float(grid_value), lower_bound=float(lower), upper_bound=float(value),
        error_estimate=float(err), grid_points=points,
        stages_per_parachute=None if counts is None else list(counts), design=chosen)


def _cutter_time(p, n, grid, stages_per_parachute, polish, check_limits, alpha_max):
    """Minimum t_DR(N-1) of one parachute stage (see dp_optimum)."""
    from recopt.procedure import evaluate

    if n < 2:
        return _fail("cutter_time needs N >= 2 (one stage has no reefing cutter)",
                     "cutter_time", n)
    counts = stages_per_parachute
    if isinstance(counts, str):
        given = p.design.stages_per_parachute
        counts = list(given) if given is not None and sum(given) == n else [n]
    if counts is not None and len(counts) > 1:
        return _fail("cutter_time with several parachute stages is a max over their delays, "
                     "not a sum: not supported by the DP", "cutter_time", n)
    if p.payload_drag_area != 0.0 or p.final_drag_area is not None:
        return _fail("cutter_time: payload drag or an existing final canopy are not supported "
                     "by the DP (payload drag, final_drag_area)", "cutter_time", n)
    xs = p.shock_factors(n)
    q_cap = p.final_q / float(staging.decay_ratio(alpha_max, p.weight, xs[-1],
                                                  p.design_limit_load))
    if q_cap >= p.deployment_q:
        return _fail(f"cutter_time: the last stage alone reaches q_F from q_0 (q_cap = "
                     f"{q_cap:.4g} psf >= q_0): every reefed stage can have alpha = 0",
                     "cutter_time", n)
    dar = p.min_drag_area_ratio
    if dar is not None and counts is not None and q_cap < dar * p.deployment_q * xs[0] / xs[-1]:
        return _fail(f"infeasible: one parachute stage needs q_DR(N-1) >= DAR q_0 = "
                     f"{dar * p.deployment_q:.4g} psf but the last stage reaches q_F only from "
                     f"q_DR(N-1) <= {q_cap:.4g} psf (alpha_N <= {alpha_max})", "cutter_time", n)
    sub = p.with_values(final_q=q_cap, shock_factor=tuple(xs[:-1]) if isinstance(
        p.shock_factor, tuple) else p.shock_factor, min_drag_area_ratio=None)
    r = dp_optimum(sub, n - 1, "time", grid=grid, stages_per_parachute=None, polish=polish,
                   check_limits=False, alpha_max=alpha_max)
    if not r.success:
        r.objective, r.stages = "cutter_time", n
        r.message = "cutter_time: " + r.message
        return r
    area = staging.load_limited_drag_area(r.q_disreef[-1], p.design_limit_load, xs[-1])
    qt = staging.terminal_q(p.weight, area)
    alphas = list(r.alphas) + [float(staging.alpha_for_final_q(r.q_disreef[-1], qt, p.final_q))]
    d = evaluate(p, p.deployment_q, alphas, stages_per_parachute=counts,
                 method="DP (cutter time)")
    value = d.cutter_time
    notes = [r.message.replace("objective time", "objective cutter_time (N - 1 stages to "
                               f"q_cap = {q_cap:.6g} psf)")]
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


# ---------------------------------------------------------------------------
# Payload drag and an existing final canopy: a plain chain with node bounds
# ---------------------------------------------------------------------------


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
        return _fail(f"q_F = {qf:g} >= q_0 = {q0:g}: no deceleration needed", objective, n)
    if dll / q0 <= pay:
        return _fail(f"DLL/q_0 = {dll / q0:.4g} ft^2 <= payload drag {pay:g} ft^2: the payload "
                     "alone exceeds the load limit at q_0", objective, n)
    refine = _REFINE if refine is None else int(refine)
    points, q, step = _grid(q0, qf, max(int(math.ceil(grid / refine)), 3))
    areas = [canopy if (canopy is not None and k == n - 1) else None for k in range(n)]
    lo = np.zeros(n + 1)
    hi = np.full(n + 1, np.inf)
    notes = [f"DP over {points} ln q nodes (h = {step:.3g}), N = {n}, objective {objective}"
             + (f", payload drag {pay:g} ft^2" if pay else "")
             + (f", final canopy {canopy:g} ft^2" if canopy is not None else "")]
    if canopy is not None:
        hi[n - 1] = dll / (xs_list[n - 1] * canopy + pay)  # its opening load <= DLL
    blocks = []
    if counts is not None:
        start = 0
        for c in counts:
            blocks.append((start, start + c - 1))
            start += c
    dar = p.min_drag_area_ratio
    relaxed = []
    for m, (first, last) in enumerate(blocks):
        if canopy is not None and last == n - 1 and last > first:  # area growth into canopy
            lo[n - 2] = max(lo[n - 2], dll / (xs_list[n - 2] * canopy + pay))
        if dar is None or last == first:
            continue
        if first == 0 and canopy is not None and last == n - 1:
            a0 = float(staging.load_limited_drag_area(q0, dll, xs_list[0], pay))
            if a0 / canopy < dar:
                return _fail(f"infeasible: DAR {a0 / canopy:.4g} = (C_D S)_R1 {a0:.4g} ft^2 at "
                             f"q_0 over the canopy {canopy:g} ft^2 < DAR_min_a {dar:g}: q_0 is "
                             "too high for this canopy in one parachute stage", objective, n)
        elif first == 0:  # (C_D S)_R(last) <= (C_D S)_R1 / DAR: a lower bound on its q
            a0 = float(staging.load_limited_drag_area(q0, dll, xs_list[0], pay))
            lo[last] = max(lo[last], dll / (xs_list[last] * a0 / dar + pay))
        elif canopy is not None and last == n - 1:  # (C_D S)_R(first) >= DAR A_F
            hi[first] = min(hi[first], dll / (xs_list[first] * dar * canopy + pay))
        else:
            relaxed.append(m + 1)
    nodes = _general_pass(p, xs_list, q, areas, lo, hi, objective, weights, alpha_max, True)
    if nodes is not None and refine > 1:
        q, step = _refined_grid(q, nodes, refine)
        nodes = _general_pass(p, xs_list, q, areas, lo, hi, objective, weights, alpha_max,
                              False)
        points = len(q)
        coarse = int(math.ceil(grid / refine))
        notes[0] = (f"DP over {points} ln q nodes (a {coarse}-node grid, refined {refine}x "
                    f"within 2 steps of its path: h = {step:.3g} there), N = {n}, objective "
                    f"{objective}" + notes[0].split(f"objective {objective}", 1)[1])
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


def _refined_grid(q, nodes, refine, width=2):
    """The grid plus nodes ``refine`` times denser within ``width`` steps of the path.

    Returns (nodes [psf], descending, q_0 and q_F kept exactly; the fine step in ln q).
    """
    x = np.log(q)
    step = (x[0] - x[-1]) / (len(q) - 1)
    fine = step / refine
    extra = [x[i] + fine * np.arange(-width * refine, width * refine + 1) for i in nodes[1:-1]]
    allx = np.concatenate([x] + extra)
    allx = allx[(allx <= x[0]) & (allx >= x[-1])]
    allx = np.unique(np.round(allx / (1e-9 * fine)) * (1e-9 * fine))[::-1]
    out = np.exp(allx)
    out[0], out[-1] = q[0], q[-1]
    return out, fine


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


# ---------------------------------------------------------------------------
# The envelope: the largest q_0 that meets every limit, bracketed by the DP
# ---------------------------------------------------------------------------


@dataclass
class EnvelopeResult:
    """Bracket for the largest deployment q_0 that meets every constraint.

    Attributes
    ----------
    success : bool
        True when a feasible q_0 was found and the bracket closed to ``rtol`` or to the
        DP's resolution (every step of the bisection was decided).
    feasible_q0 : float
        Largest q_0 with a design meeting every constraint (the DP's design). [psf]
    infeasible_q0 : float
        Smallest q_0 tried above it at which no design can meet the limits: the DP's lower
        bound of z_N (or t_N) exceeds the limit, or the staging is impossible. [psf]
    design : recopt.procedure.Design or None
        The feasible design at ``feasible_q0``.
    message : str
    evaluations : int
        DP solves used.
    timed_out : bool
        The call stopped at its ``time_limit`` (``success`` False).
    """

    success: bool
    feasible_q0: float
    infeasible_q0: float
    design: object = field(default=None, repr=False)
    message: str = ""
    evaluations: int = 0
    timed_out: bool = False

    def contains(self, q0, rtol=1e-6) -> bool:
        """True if ``q0`` lies in [feasible_q0, infeasible_q0] widened by ``rtol``."""
        return self.feasible_q0 * (1 - rtol) <= q0 <= self.infeasible_q0 * (1 + rtol)


def dp_max_deployment_q(problem, stages, stages_per_parachute="auto", grid=1000, rtol=1e-6,
                        q_max=None, q_start=None, step=None,
                        max_evaluations=None, time_limit=DEFAULT_TIME_LIMIT) -> EnvelopeResult:
    """Bracket the largest q_0 that meets every constraint, by bisection over DP solves.

    At each trial q_0 the DP minimises the altitude loss (or the time, when only a time
    limit is given) with the limits relaxed. The trial is *feasible* if that design meets
    every constraint, *infeasible* if the staging is impossible or the DP's lower bound
    exceeds the limit (for altitude and time limits both when both are given), and
    undecided otherwise (the bisection then stops). Starts at the file's q_0 and walks up
    (x2) or down (x0.8) to a feasible / not feasible pair, then bisects; this assumes the
    feasible q_0 form an interval (a higher q_0 is harder for the limits and the staging;
    a much lower one may break the area growth into an existing canopy). The bracket
    cannot close below the DP's resolution (``lower_bound`` to
    ``upper_bound``, about 1e-4 of the value on 1000 nodes).

    Parameters
    ----------
    problem : recopt.problem.Problem
        Needs a time or an altitude limit (else the supremum needs alpha -> 1).
    stages : int
    stages_per_parachute, grid
        As in :func:`dp_optimum`.
    rtol : float
        Relative width at which to stop.
    q_max : float, optional
        Upper end of the search [psf]; default 64 q_0 of the file.
    q_start : float, optional
        First trial q_0 [psf]; default the file's q_0.
    step : float, optional
        Relative first step of the walk: up by the factor (1 + step), down by
        1/(1 + step), each later step squaring the factor (up to x2 up, x0.8 down), so a
        good ``q_start`` (e.g. a local optimizer's answer) is bracketed by two DP solves
        per limit kind. Default: the x2 / x0.8 walk.
    max_evaluations : int, optional
        Stop (``success=False``) before the DP solve that would exceed this many.
    time_limit : float, optional
        Wall-time limit of the whole search [s] (default :data:`DEFAULT_TIME_LIMIT`; every
        trial's DP shares it): past it ``success`` is False and ``timed_out`` True.

    Only decided trials move the ends: ``feasible_q0`` always has a DP design meeting
    every constraint and ``infeasible_q0`` is always a q_0 where the DP's lower bound
    exceeds a limit (or the staging is impossible); an undecided trial (the DP bracket
    straddles the limit) during the walk is passed over, during the bisection it stops it.
    """
    def stopped(text):
        return EnvelopeResult(False, math.nan, math.nan, message=text, timed_out=True)

    return _bounded(lambda: _dp_max_deployment_q(problem, stages, stages_per_parachute, grid,
                                                 rtol, q_max, q_start, step, max_evaluations),
                    time_limit, stopped)


def _dp_max_deployment_q(problem, stages, stages_per_parachute, grid, rtol, q_max, q_start,
                         step, max_evaluations) -> EnvelopeResult:
    p = problem
    z_lim = p.altitude_limit
    t_lim = p.max_time
    if z_lim is None and t_lim is None:
        return EnvelopeResult(False, math.nan, math.nan, message=(
            "no altitude or time limit: the largest q_0 is the staging supremum (alpha -> 1);"
            " see recopt.globalcheck.convex.max_deployment_q_bound"))
    count = 0

    def trial(q0):
        nonlocal count
        if max_evaluations is not None and count >= max_evaluations:
            raise _OutOfBudget
        pq = p.with_values(deployment_q=q0)
        objs = (["altitude"] if z_lim is not None else []) + (["time"] if t_lim is not None
                                                              else [])
        verdict, design = "unknown", None
        for obj in objs:
            _check_time()
            count += 1
            r = dp_optimum(pq, stages, obj, grid=grid, stages_per_parachute=stages_per_parachute)
            if r.timed_out:
                raise _TimeUp
            if r.success:
                return "feasible", r.design
            if not math.isfinite(r.value):  # staging impossible (or unsupported)
                return ("infeasible" if "infeasible" in r.message or "no grid path"
                        in r.message else "unsupported:" + r.message), None
            limit = z_lim if obj == "altitude" else t_lim
            if math.isfinite(r.lower_bound) and r.lower_bound > limit:
                return "infeasible", None
        return verdict, design

    def search():
        top = q_max or 64.0 * p.deployment_q
        q = min(p.deployment_q if q_start is None else q_start, top)
        up, down = (2.0, 0.8) if step is None else (1.0 + step, 1.0 / (1.0 + step))
        v, d = trial(q)
        if v.startswith("unsupported"):
            return EnvelopeResult(False, math.nan, math.nan, message=v, evaluations=count)
        if v == "feasible":  # walk up to the first q_0 that is proven infeasible
            lo, d_lo, hi = q, d, None
            while hi is None:
                if lo >= top:
                    return EnvelopeResult(False, lo, math.inf, d_lo,
                                          f"feasible up to q_max = {top:g} psf", count)
                q = min(up * q, top)  # from the last trial (feasible or undecided)
                up = min(up * up, 2.0) if step is not None else up
                v, d = trial(q)
                if v == "feasible":
                    lo, d_lo = q, d
                elif v == "infeasible":
                    hi = q
                elif q >= top:
                    return EnvelopeResult(False, lo, math.inf, d_lo, (
                        f"feasible at {lo:.8g} psf, undecided up to q_max = {top:g} psf"), count)
        else:  # walk down to the first feasible q_0 (the feasible set is taken as an interval)
            hi = q if v == "infeasible" else None
            lo = None
            while lo is None:
                q_prev, q = q, down * q
                down = max(down * down, 0.8) if step is not None else down
                if q <= p.final_q:
                    return EnvelopeResult(False, math.nan, math.inf if hi is None else hi, message=(
                        f"no q_0 between q_F and {q_prev:.6g} psf meets the limits with "
                        f"N = {stages}"), evaluations=count)
                v, d = trial(q)
                if v == "feasible":
                    lo, d_lo = q, d
                elif v == "infeasible":
                    hi = q
            if hi is None:
                return EnvelopeResult(False, lo, math.inf, d_lo, (
                    f"feasible at {lo:.8g} psf; every trial above it was undecided (the DP "
                    "bracket straddles the limit): no proven infeasible q_0"), count)
        at_lo = [d_lo]  # the last feasible trial is the design at the bracket's lo

        def feasible(q):
            v, d = trial(q)
            if v == "feasible":
                at_lo[0] = d
            return {"feasible": True, "infeasible": False}.get(v)

        edge = bisect(feasible, lo, hi, rtol=rtol, geometric=True)
        lo, hi, d_lo, closed = edge.lo, edge.hi, at_lo[0], edge.closed
        note = ("" if edge.undecided is None else
                f"; undecided at q_0 = {edge.undecided:.8g} psf: the DP bracket straddles the "
                "limit (its resolution)")
        return EnvelopeResult(
            True, lo, hi, d_lo,
            f"largest q_0 in [{lo:.8g}, {hi:.8g}] psf with N = {stages} (bisection on DP solves, "
            f"{grid} nodes{'' if closed else ', stopped at the DP resolution'})" + note, count)

    try:
        return search()
    except _OutOfBudget:
        return EnvelopeResult(False, math.nan, math.nan, message=(
            f"stopped after {count} DP solves (max_evaluations)"), evaluations=count)


class _OutOfBudget(Exception):
    """dp_max_deployment_q used its max_evaluations."""


def certify(value, dp: DPResult, rtol=1e-6, kind="dimensionless") -> tuple:
    """Is a local optimum's ``value`` globally optimal according to ``dp``?

    ``kind`` is the unit kind of ``value`` (recopt.units), for the sentence.

    Returns
    -------
    (bool, str)
        True when lower_bound - tol <= value <= upper_bound + tol, tol = rtol |upper|:
        the local solver is at least as good as the best DP design and not better than
        the DP's lower bound (which would mean one of the two is wrong).
    """
    from recopt.units import Message, Quantity

    if not dp.success or not np.isfinite(dp.lower_bound):
        return False, f"no DP certificate: {dp.message}"
    tol = rtol * abs(dp.upper_bound)
    q = dict(value=Quantity(value, kind), lo=Quantity(dp.lower_bound, kind),
             hi=Quantity(dp.upper_bound, kind))
    if value > dp.upper_bound + tol:
        return False, Message("not optimal: DP found {hi:.8g} < {value:.8g} ({pct:.3g} % "
                              "worse)", pct=(value / dp.upper_bound - 1) * 100, **q)
    if value < dp.lower_bound - tol:
        return False, Message("inconsistent: {value:.8g} below the DP lower bound {lo:.8g}",
                              **q)
    return True, Message("certified global: {value:.8g} in the DP bracket [{lo:.8g~}, "
                         "{hi:.8g~}] {hi:unit}", **q)


# ---------------------------------------------------------------------------
# Multi-start, for the cases the DP does not cover
# ---------------------------------------------------------------------------


@dataclass
class MultistartResult:
    """Results of a local solver run from several starts.

    Attributes
    ----------
    best : object or None
        The successful result with the lowest value (None if none succeeded).
    results : list
        Every result, in the order of the starts.
    values : list of float
        Value of each result (NaN for a failed one).
    successes : int
    agree : bool
        True if at least two starts succeeded and every successful value lies within
        ``rtol`` of the best (no start found a different, better basin).
    spread : float
        (worst - best) / |best| over the successful starts. [-]
    """

    best: object
    results: list
    values: list
    successes: int
    agree: bool
    spread: float


def multistart(solve, starts, value=lambda r: r.value, success=lambda r: r.success,
               rtol=1e-6) -> MultistartResult:
    """Run ``solve(start)`` for each start and compare the local optima.

    Parameters
    ----------
    solve : callable
        ``solve(start) -> result``; exceptions count as failures.
    starts : iterable
    value, success : callable, optional
        How to read a result's objective and success flag.
    rtol : float, optional
        Relative agreement asked of the successful values.
    """
    results, values = [], []
    for s in starts:
        try:
            r = solve(s)
        except Exception as exc:  # noqa: BLE001 - a failed start is data, not an error
            r = exc
        results.append(r)
        ok = not isinstance(r, Exception) and bool(success(r))
        values.append(float(value(r)) if ok else math.nan)
    good = [(v, r) for v, r in zip(values, results) if np.isfinite(v)]
    if not good:
        return MultistartResult(None, results, values, 0, False, math.nan)
    vbest, rbest = min(good, key=lambda t: t[0])
    worst = max(v for v, _ in good)
    spread = (worst - vbest) / max(abs(vbest), 1e-300)
    return MultistartResult(rbest, results, values, len(good), len(good) >= 2 and spread <= rtol,
                            spread)


def alpha_starts(problem, stages, count=8, seed=0) -> list:
    """Random feasible alpha lists for load-limited stages from q_0 to exactly q_F.

    The log-q decay ln(q_0/q_F) is split among the stages: a random (Dirichlet) split,
    pulled toward the split proportional to each stage's largest decay ln(DLL/(W_T X_S))
    until every share is below 0.99 of that largest decay; alphas follow from Eq. (4)
    with the load-limited q_T (payload drag included, Appendix). Starts that cannot be
    made feasible (e.g. N too small) are skipped, so fewer than ``count`` may be returned.
    """
    p = problem
    rng = np.random.default_rng(seed)
    xs = p.shock_factors(stages)
    total = math.log(p.deployment_q / p.final_q)
    cap = np.array([-math.log(p.weight * x / p.design_limit_load) if p.weight * x
                    < p.design_limit_load else 0.0 for x in xs])
    out = []
    if cap.sum() * 0.99 <= total:
        return out
    proportional = total * cap / cap.sum()
    for _ in range(20 * count):
        if len(out) >= count:
            break
        share = rng.dirichlet(np.ones(stages)) * total
        for mix in (1.0, 0.7, 0.5, 0.3, 0.1, 0.0):
            trial = mix * share + (1.0 - mix) * proportional
            if (trial < 0.99 * cap).all():
                break
        alphas = _alphas_for_shares(p, xs, trial)
        if alphas is not None:
            out.append(alphas)
    return out


def _alphas_for_shares(p, xs, shares):
    q, alphas = p.deployment_q, []
    for n, share in enumerate(shares):
        q_end = p.final_q if n == len(shares) - 1 else q * math.exp(-share)
        area = staging.load_limited_drag_area(q, p.design_limit_load, xs[n], p.payload_drag_area)
        if area <= 0:
            return None
        qt = staging.terminal_q(p.weight, area, p.payload_drag_area)
        a = float(staging.alpha_from_q(q, qt, q_end))
        if not 0.0 <= a < 0.9999:
            return None
        alphas.append(a)
        q = q_end
    return alphas
