"""The dynamic-programming check with payload drag or an existing final canopy.

The drag area of a stage then depends on the q it opens at, so each stage is an edge of a
plain chain with node bounds; the chain is solved on a coarse grid over the whole range,
then on bands of denser nodes near that path, twice.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from recopt.core import staging
from recopt.globalcheck import dp_compiled
from recopt.globalcheck.costs import edge_matrix, stage_cost
from recopt.globalcheck.deadline import check_time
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
    distinct_sorted,
    ln_q_grid,
    parachute_blocks,
    relax_matrix,
    rounding_error_many,
)
from recopt.units import Message, Quantity

#: the payload / canopy chain solves a grid of grid/_REFINE nodes, then again with nodes
#: _REFINE times denser near that path (the resolution of ``grid`` nodes where it matters),
#: then (the polish) _POLISH times denser again
_REFINE = 20
_POLISH = 10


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


def solve_dp_general(p, n, objective, grid, stages_per_parachute, weights, polish, check_limits,
                     alpha_max, refine=None, compiled=True):
    """DP without the scaling of Sections II-III: payload drag and/or a final canopy.

    Every edge cost comes straight from the closed form on the grid (no homogeneity is
    used). A parachute stage's DAR couples its first and last opening q; when one of them
    is fixed (q_0 for the first parachute stage, the canopy's drag area for the last) it is
    a bound on one node, imposed exactly; the DAR of any other parachute stage (and the
    area growth with unequal shock factors) is left out and checked on the result, which
    then fails if it binds. The canopy's opening load (Eq. 1) bounds its opening node.

    The chain is solved on a coarse grid of ``grid / refine`` nodes over the whole range
    (the global search), then again on a band of nodes ``refine`` times denser within two
    coarse steps of its path in each layer, and (``polish``) once more 10 times denser
    within two steps of that path: the grid optimum then lies within about
    (h/2)^2 of the continuous one, h the finest step, without a local solver.

    ``compiled``: run the passes as one Function compiled to C where
    :func:`recopt.globalcheck.dp_compiled.applies` and its code is in
    (:func:`recopt.globalcheck.dp_compiled.kernel`; the same passes, up to round-off), the
    numpy passes else; "now": that Function at once, compiled or not (tests); False: the
    numpy passes, the independent reference.
    """
    plan = plan_of(p, n, objective, grid, stages_per_parachute, weights, polish, alpha_max,
                   refine)
    if isinstance(plan, DPResult):
        return plan
    chain, counts, lo, hi, levels = plan.chain, plan.counts, plan.lo, plan.hi, plan.levels
    coarse = plan.coarse
    if compiled and plan.compilable:
        found = compiled_pass(plan, compiled == "now")
        if found is not None:
            return found.result(check_limits)
    _, q, step = ln_q_grid(p.deployment_q, p.final_q, coarse)
    nodes = _general_pass(p, chain.xs, q, chain.areas, lo, hi, objective, weights,
                          chain.alpha_max, True)
    if nodes is None:
        return _no_path(plan, coarse, step)
    path, step, points = _refined(chain, q[np.asarray(nodes)], step, coarse, levels, lo, hi)
    chosen = chain.design(path, counts)
    value = objective_of(chosen, objective, weights)
    err = chain.rounding_error(path, value, step) if n > 1 else 0.0
    return _result(plan, chosen, value, err, step, points, check_limits)


#: plans kept (:func:`plan_of`), by their arguments; cleared when full
_PLANS: dict = {}


def plan_of(p, n, objective, grid, stages_per_parachute, weights, polish, alpha_max,
            refine=None):
    """The :class:`Plan` of a general DP (:func:`solve_dp_general`'s arguments), or the
    DPResult of its failure (no design can start, a node bound infeasible; made anew at
    each call); a plan is kept, and the same arguments again read it."""
    try:
        key = (p, int(n), objective, grid, stages_per_parachute if isinstance(
            stages_per_parachute, str) or stages_per_parachute is None
            else tuple(stages_per_parachute), None if weights is None else tuple(weights),
            bool(polish), alpha_max, refine)
        hit = _PLANS.get(key)
    except TypeError:  # an unhashable argument: no cache
        return _new_plan(p, n, objective, grid, stages_per_parachute, weights, polish,
                         alpha_max, refine)
    if hit is None:
        hit = _new_plan(p, n, objective, grid, stages_per_parachute, weights, polish,
                        alpha_max, refine)
        if isinstance(hit, Plan):
            if len(_PLANS) >= 256:
                _PLANS.clear()
            _PLANS[key] = hit
    return hit


def _new_plan(p, n, objective, grid, stages_per_parachute, weights, polish, alpha_max,
              refine):
    if objective == "weighted" and (weights is None or len(weights) != 2):
        raise ValueError("objective 'weighted' needs weights=(w_altitude, w_time)")
    alpha_max = ALPHA_MAX if alpha_max is None else alpha_max
    counts = _resolve_counts(p, n, stages_per_parachute)
    why = _general_out_of_reach(p)
    if why:
        return fail(why, objective, n)
    refine = _REFINE if refine is None else int(refine)
    coarse = max(int(math.ceil(grid / refine)), 3)
    # the step of ln_q_grid(q_0, q_F, coarse), whose nodes the compiled chain makes itself
    step = (math.log(p.deployment_q) - math.log(p.final_q)) / (coarse - 1)
    chain = _Chain(p, n, objective, weights, alpha_max)
    lo, hi, relaxed, why = _node_bounds(p, n, counts)
    if why:
        return fail(why, objective, n)
    levels = _refinements(refine, polish, n)
    compilable = dp_compiled.applies(p, n, levels)
    return Plan(chain, counts, lo, hi, relaxed, coarse, step, levels, compilable,
                dp_compiled.structure(chain, coarse, step, levels) if compilable else None,
                dp_compiled.parameters(chain, step, lo, hi) if compilable else None)


def _no_path(plan, points, step):
    return fail("no grid path meets the staging limits (load, DAR, canopy): infeasible "
                "for this N and parachute assignment (or the grid is too coarse)",
                plan.chain.objective, plan.chain.n, points, step)


def _result(plan, chosen, value, err, step, points, check_limits, feasible=None):
    """The DPResult of the design ``chosen`` of a path (its ``value``, the rounding-error
    estimate ``err`` at the final ``step``); ``feasible``: whether it meets every
    constraint, when judged already."""
    chain = plan.chain
    notes = [_grid_note(chain.p, chain.n, chain.objective, plan.coarse, plan.levels, step)]
    lower = grid_lower_bound(value, value, err, notes)
    notes += _assignment_notes(plan.counts, plan.relaxed)
    # a design judged feasible already gives verdict's answer, with no note
    success = feasible or verdict(chosen, check_limits, notes, "the DP optimum violates: ",
                                  "a relaxed DAR binds: not supported by the DP"
                                  if plan.relaxed else None)
    return make_dp_result(chosen, value, lower, success, notes, step, chain.objective, chain.n,
                          value, err, points, plan.counts)


@dataclass(frozen=True)
class Plan:
    """What the passes of one general DP share: the chain, the parachute assignment, the
    node bounds, the DARs relaxed, the coarse grid (nodes, step), the band factors,
    whether the compiled chain takes it (:func:`recopt.globalcheck.dp_compiled.applies`)
    and then its structure and input (:func:`~recopt.globalcheck.dp_compiled.structure`,
    :func:`~recopt.globalcheck.dp_compiled.parameters`)."""

    chain: object
    counts: list | None
    lo: object
    hi: object
    relaxed: list
    coarse: int
    step: float
    levels: list
    compilable: bool
    structure: tuple | None
    params: object


@dataclass
class CompiledPass:
    """The answer of the compiled chain (:func:`compiled_pass`) before its sentences:
    ``value`` of the path's design ``design`` (re-evaluated by the closed form's stage
    table, its constraints judged: ``feasible``), ``lower`` the bracket's lower end (NaN
    where the rounding-error estimate failed). :meth:`result` is the DPResult, the same
    as :func:`solve_dp_general` returns."""

    plan: Plan
    design: object
    value: float
    lower: float
    err: float
    step: float
    points: int
    feasible: bool

    def result(self, check_limits=True):
        """The :class:`recopt.globalcheck.DPResult` of this pass."""
        if self.design is None:
            return _no_path(self.plan, self.points, self.step)
        return _result(self.plan, self.design, self.value, self.err, self.step, self.points,
                       check_limits, self.feasible)


def compiled_pass(plan, now=False):
    """The passes of ``plan`` by the compiled chain (:mod:`.dp_compiled`), or None where its
    Function does not serve yet (``now``: at once, compiled or not)."""
    from recopt.optimizer.table import stage_table
    from recopt.procedure.verdicts import CONSTRAINT_RTOL, Judged

    chain = plan.chain
    fun = dp_compiled.kernel(chain, plan.coarse, plan.step, plan.levels, now, plan.structure)
    if fun is None:
        return None
    found = dp_compiled.solve_chain(fun, plan.params, plan.step, plan.levels)
    points = plan.coarse
    if found is None:
        return CompiledPass(plan, None, math.nan, math.nan, math.nan, plan.step, points, False)
    path, err, step = found
    points += sum((4 * f + 1) * (chain.n - 1) for f in plan.levels)
    # the compiled route's stage table (the closed form, one Function call), its
    # constraints judged at once and made only when read
    chosen = chain.design(path, plan.counts, table=stage_table, checked=False)
    judged = Judged(chosen)
    feasible = judged.meets(CONSTRAINT_RTOL)
    chosen.defer_constraints(judged)
    value = objective_of(chosen, chain.objective, chain.weights)
    lower = value - err if np.isfinite(err) else math.nan
    return CompiledPass(plan, chosen, value, lower, err, step, points, feasible)


def _refinements(refine, polish, n) -> list:
    """The factors of the band passes after the coarse one: ``refine`` (if above 1), then the
    polish's (with ``polish``, for more than one stage)."""
    return ([refine] if refine > 1 else []) + ([_POLISH] if polish and n > 1 else [])


def _refined(chain, path, step, points, factors, lo, hi):
    """(path, step, nodes counted) after one :func:`_band_pass` per factor, in turn."""
    for factor in factors:
        path, step = _band_pass(chain, path, step, factor, lo, hi)
        points += (4 * factor + 1) * (chain.n - 1)
    return path, step, points


def _assignment_notes(counts, relaxed) -> list:
    """The notes of the parachute assignment solved and the DARs relaxed."""
    notes = [] if counts is None else [f"parachute stages {counts}"]
    if relaxed:
        notes.append(f"DAR of parachute stage(s) {relaxed} relaxed and checked afterwards")
    return notes


def _general_out_of_reach(p):
    """Why no design of the problem can start (a sentence), or None."""
    q0, qf = p.deployment_q, p.final_q
    if qf >= q0:
        return Message("q_F = {qf:g} >= q_0 = {q0:g}: no deceleration needed",
                       qf=Quantity(qf, "pressure"), q0=Quantity(q0, "pressure"))
    if p.design_limit_load / q0 <= p.payload_drag_area:
        return Message("DLL/q_0 = {a:.4g} <= payload drag {pay:g}: the payload alone "
                       "exceeds the load limit at q_0",
                       a=Quantity(p.design_limit_load / q0, "area"),
                       pay=Quantity(p.payload_drag_area, "area"))
    return None


def _grid_note(p, n, objective, coarse, levels, step):
    """The sentence saying what the DP solved."""
    pay, canopy = p.payload_drag_area, p.final_drag_area
    extras = Message("{pay}{canopy}",
                     pay=Message(", payload drag {a:g}", a=Quantity(pay, "area")) if pay else "",
                     canopy=Message(", final canopy {a:g}", a=Quantity(canopy, "area"))
                     if canopy is not None else "")
    if not levels:
        return Message("DP over {points} ln q nodes (h = {h:.3g}), N = {n}, objective "
                       "{obj}{x}", points=coarse, h=step, n=n, obj=objective, x=extras)
    return Message("DP over a {coarse}-node ln q grid, refined {levels} within 2 steps of its "
                   "path (h = {h:.3g} there), N = {n}, objective {obj}{x}", coarse=coarse,
                   levels=" then ".join(f"{f}x" for f in levels), h=step, n=n, obj=objective,
                   x=extras)


class _Chain:
    """The stages of one general DP: costs, alphas and the design of a path of q nodes."""

    def __init__(self, p, n, objective, weights, alpha_max):
        self.p, self.n, self.objective, self.weights = p, n, objective, weights
        self.alpha_max = alpha_max
        self.xs = p.shock_factors(n)
        canopy = p.final_drag_area
        self.areas = [canopy if (canopy is not None and k == n - 1) else None
                      for k in range(n)]

    def cost(self, k, q_start, q_end):
        """Cost of stage k (0-based) between arrays of opening and disreef q (inf where
        infeasible)."""
        area = None if self.areas[k] is None else np.full(np.shape(q_end), self.areas[k])
        return stage_cost(self.p, self.xs[k], q_start, q_end, self.objective, self.weights,
                          self.alpha_max, area)

    def total(self, paths):
        """Cost of each row of ``paths`` (q_0 .. q_N per row)."""
        paths = np.atleast_2d(paths)
        return sum(self.cost(k, paths[:, k], paths[:, k + 1]) for k in range(self.n))

    def design(self, path, counts, **how):
        """The path's design, re-evaluated by :func:`recopt.procedure.evaluate` (``how``:
        its keyword arguments ``table`` and ``checked``)."""
        from recopt.procedure import evaluate

        drag = None if self.p.final_drag_area is None else self.areas
        return evaluate(self.p, self.p.deployment_q, _general_alphas(self.p, self.xs, path,
                                                                     self.areas),
                        drag, counts, method="DP", **how)

    def rounding_error(self, path, value, step):
        """:func:`recopt.globalcheck.grid.rounding_error` of the interior ln q nodes."""
        x = np.log(path)

        def many(y):
            full = np.tile(x, (len(y), 1))
            full[:, 1:-1] = y
            v = self.total(np.exp(full)) / value
            return np.where(np.isfinite(v), v, 1e6)

        return rounding_error_many(many, x[1:-1], value, step)


def _band_pass(chain, path, step, factor, lo, hi, width=2):
    """The cheapest chain through bands of nodes ``factor`` times denser than ``step``
    within ``width`` steps of ``path`` in each layer (the layer's node of ``path`` among
    them, so the result is never worse). Returns (the new path of q, the new step)."""
    fine = step / factor
    offsets = fine * np.arange(-width * factor, width * factor + 1)
    top, bottom = math.log(path[0]), math.log(path[-1])
    layers = [path[:1]]
    for k in range(1, chain.n):
        x = np.clip(math.log(path[k]) + offsets, bottom, top)
        band = np.concatenate([np.exp(x), [path[k]]])
        # a node bound inside the band is a node: an optimum on it is then exact
        edges = [b for b in (lo[k], hi[k]) if band.min() < b < band.max()]
        band = distinct_sorted(np.concatenate([band, edges]))
        keep = (band >= lo[k] * (1 - 1e-12)) & (band <= hi[k] * (1 + 1e-12))
        layers.append(band[keep])
    layers.append(path[-1:])
    values, args = np.zeros(1), []
    for k in range(chain.n):
        # opening q down the rows, disreef q along the columns (broadcast, not tiled)
        total = values[:, None] + chain.cost(k, layers[k][:, None], layers[k + 1][None, :])
        arg = np.argmin(total, axis=0)
        values = total[arg, np.arange(total.shape[1])]
        args.append(arg)
    picks = [0]
    for arg in reversed(args):
        picks.append(int(arg[picks[-1]]))
    picks = picks[::-1]
    return np.array([layers[k][i] for k, i in enumerate(picks)]), fine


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
    blocks = parachute_blocks(counts)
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
        check_time()
        if k == 0:  # the first stage opens at q_0 only: a vector, not a matrix
            first_area = None if areas[0] is None else np.full(points, float(areas[0]))
            values = stage_cost(p, xs_list[0], np.full(points, q0), q, objective, weights,
                                alpha_max, first_area)
            arg = np.arange(points, dtype=np.int64)
        else:
            key = (xs_list[k], areas[k])
            if key not in mats_cache:
                mats_cache[key] = edge_matrix(p, xs_list[k], q, objective, weights, alpha_max,
                                              areas[k], uniform)
            values, arg = relax_matrix(values, mats_cache[key])
        layer = k + 1
        values[(q < lo[layer] * (1 - 1e-12)) | (q > hi[layer] * (1 + 1e-12))] = np.inf
        args.append(arg)
    # the last stage ends at q_F: only edges into the last node (a vector, not a matrix)
    last_area = None if areas[-1] is None else np.full(points, float(areas[-1]))
    into = stage_cost(p, xs_list[-1], q, np.full(points, qf), objective, weights, alpha_max,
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
    return backtrack_path(args, points - 1)


def _general_alphas(p, xs_list, qn, areas):
    out = []
    for k in range(len(xs_list)):
        a = areas[k] if areas[k] is not None else staging.load_limited_drag_area(
            qn[k], p.design_limit_load, xs_list[k], p.payload_drag_area)
        qt = staging.terminal_q(p.weight, a, p.payload_drag_area)
        out.append(float(staging.alpha_from_q(qn[k], qt, qn[k + 1])))
    return out
