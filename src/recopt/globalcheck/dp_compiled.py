"""The payload / canopy chain of :mod:`.dp_general` as one compiled CasADi Function.

The passes of :func:`recopt.globalcheck.dp_general.solve_dp_general` (the coarse grid over
the whole range, then the bands of denser nodes near its path, then the rounding-error
estimate at the final path) run here as one MX Function per structure (N, objective,
whether the last stage is an existing canopy, whether there is payload drag, the grid and
the refinement factors, the coarse drop width), compiled to C by :mod:`recopt.util.native`
once it has been called often enough. The stage costs are
:func:`recopt.globalcheck.costs.area_cost`, the function the numpy passes evaluate, traced
in CasADi SX; the shortest paths are min-plus sweeps, each an unrolled chain of calls of a
small SX body that keeps the least cost into every node (a fold would copy its whole
state at every step), and the path is read back by recomputing, node by node from the
end, the candidates into the chosen node exactly as the sweep formed them.

Where it differs from the numpy passes, and why:

* A middle stage (load-limited, no payload drag: every stage but the first and the last)
  is positively homogeneous: its cost is q_s^p psi(q_e / q_s) (p = 1 for altitude, 1/2 for
  time; both terms for weighted). On a grid uniform in ln q the ratio takes one value per
  drop in nodes, so a sweep evaluates psi once per drop (the numpy coarse pass does the
  same), not once per pair of nodes. The band nodes are therefore the lattice
  c exp(o) (c the path's node, o the band's offsets) without the clip to [q_F, q_0] (a node
  outside that range is infeasible anyway: every alpha must lie in [0, 1)), and the bound
  nodes the numpy band inserts (a node bound inside the band, and q_F, q_0) are two extra
  nodes per layer, max(lo, q_F) and min(hi, q_0) clipped into the band, evaluated
  directly.
* A coarse middle stage looks only at drops below numpy's own cut ln(1/beta) / h + 2
  (:func:`_drop_width`): its targets are a window that moves with the source.
* Payload drag makes the middle stages' costs depend on q_s itself: those structures with
  a middle stage (N >= 3) stay with the numpy passes (:func:`applies`).

The answer is the numpy passes' up to round-off (the same nodes up to the last bits of
their logarithms, the same costs); ``tests/test_dp_compiled.py`` compares the two on
random problems.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from recopt.globalcheck.costs import area_cost
from recopt.globalcheck.grid import ALPHA_MAX

__all__ = ["BUILD_AFTER", "MAX_STAGES", "applies", "structure", "kernel", "serves",
           "parameters", "solve_chain", "clear_cache"]

#: largest N run here (the rounding-error estimate has 2 m + 2 m (m + 1) points, m = N - 1)
MAX_STAGES = 6
#: the step of the rounding-error estimate's central differences (as the numpy passes')
_FD_STEP = 1e-4
#: requests of a structure before its Function is built (building it costs about as
#: much as this many numpy passes; a short script never pays for it)
BUILD_AFTER = 32
_CACHE: dict = {}
_CALLS: dict = {}
#: the psi parts of each objective (the altitude's scales with q_s, the time's with sqrt q_s)
_PARTS = {"altitude": ("psi_z",), "time": ("psi_t",), "weighted": ("psi_z", "psi_t")}
#: the objective of each psi part
_PSI_OF = {"psi_z": "altitude", "psi_t": "time"}
#: parameters of one stage's edge Function: W, DLL, payload drag, rho, g, w_z, w_t,
#: alpha_max, X_S, drag area (the canopy's; unused for a load-limited stage)
_EDGE_PARAMS = 10
#: edges per call of a stage-cost block (:func:`_edge_block`)
_BLOCK = 16
#: sources per call of a coarse middle stage's sweep (:func:`_coarse_sweep`)
_SOURCES = 2


def clear_cache() -> None:
    """Drop the built Functions and the request counts (built again on later use)."""
    _CACHE.clear()
    _CALLS.clear()


def applies(problem, n, levels) -> bool:
    """Whether the chain of N stages with band factors ``levels`` can run here."""
    return (2 <= n <= MAX_STAGES and len(levels) in (1, 2)
            and (problem.payload_drag_area == 0.0 or n == 2))


def structure(chain, points, step, levels) -> tuple:
    """The structure of a chain: what its Function is built for (:func:`kernel`'s key)."""
    return (chain.n, chain.objective, chain.areas[-1] is not None,
            chain.p.payload_drag_area != 0.0, int(points), tuple(levels),
            _drop_width(chain, points, step))


def serves(key) -> bool:
    """Whether the compiled Function of structure ``key`` (:func:`structure`) would serve
    a request now (its C code loaded), without counting the question as a request
    (:func:`kernel`)."""
    fun = _CACHE.get(key)
    return fun is not None and fun.native.state in ("native", "loaded")


def kernel(chain, points, step, levels, now=False, key=None):
    """The structure's compiled Function when it serves (its C code loaded), else None.

    The Function is built at the structure's :data:`BUILD_AFTER`-th request in this
    process (``now``: at once, and returned whether compiled or not, for tests), then
    counts towards its compilation (:class:`recopt.util.native.Compiled`) at each request.
    ``key``: the chain's :func:`structure`, when known.
    """
    key = structure(chain, points, step, levels) if key is None else key
    fun = _CACHE.get(key)
    if fun is None:
        calls = _CALLS[key] = _CALLS.get(key, 0) + 1
        if not now and (calls < BUILD_AFTER or not _compilable()):
            return None
        fun = _CACHE[key] = _kernel(*key)
    handle = fun.native
    if now or handle.state in ("native", "loaded"):
        return fun  # a loaded library is checked against the VM at this call
    if handle.pending:
        handle.tick()
    return None


def _compilable() -> bool:
    """Whether compiled code can come (a Function that the VM would serve for good is not
    worth building: the numpy passes are as fast)."""
    from recopt.util import native

    return native.enabled() and native.compiler() is not None


def _drop_width(chain, points, step) -> int:
    """Drops in nodes a coarse middle stage can take, rounded up to a multiple of 16 (few
    structures): beyond ln(1/beta) / step + 2 (numpy's cut, beta = q_T / q_s of a
    load-limited stage without payload drag) no alpha below 1 connects two nodes."""
    from recopt.core import staging

    p = chain.p
    widest = 0
    for xs in chain.xs[1:-1]:
        ratio = float(staging.load_ratio(p.deployment_q, p.weight, p.design_limit_load, xs,
                                         p.payload_drag_area))
        drops = points if ratio <= 0 else int(math.ceil(-math.log(ratio) / step)) + 2
        widest = max(widest, drops)
    return min(points, -(-widest // 16) * 16)


def parameters(chain, step, lo, hi):
    """The input of the chain's Function: the problem's data, the coarse grid's ``step``
    (:func:`recopt.globalcheck.grid.ln_q_grid`, whose nodes the Function makes itself)
    and the node bounds ``lo``, ``hi``
    (:func:`recopt.globalcheck.dp_general._node_bounds`)."""
    p, n = chain.p, chain.n
    canopy = chain.areas[-1] is not None
    weights = chain.weights if chain.objective == "weighted" else (0.0, 0.0)
    common = [p.weight, p.design_limit_load, p.payload_drag_area, p.density, p.gravity,
              float(weights[0]), float(weights[1]), float(min(chain.alpha_max, ALPHA_MAX))]
    params = np.array(common + list(chain.xs) + [chain.areas[-1] if canopy else 1.0, step]
                      + [float(v) for v in lo[1:n]] + [float(v) for v in hi[1:n]]
                      + [p.deployment_q, p.final_q])
    params.flags.writeable = False
    return params


def solve_chain(fun, params, step, levels):
    """(path of q nodes, the rounding-error estimate at it, the final step) of a chain by
    its Function ``fun`` (:func:`kernel`) on its :func:`parameters`, or None when no
    coarse path meets the staging limits; ``step`` is the coarse grid's, ``levels`` the
    band factors."""
    path, coarse, err = fun(params)
    if not math.isfinite(float(coarse[0])):
        return None
    for factor in levels:
        step = step / factor  # as the numpy passes divide it
    return path.copy(), float(err[0]), step


def _kernel(n, objective, canopy, payload, points, levels, width):
    """The BufferedCall of the structure's Function: params -> (path, coarse value,
    rounding-error estimate)."""
    import casadi as ca

    from recopt.optimizer.graph import BufferedCall

    params = ca.MX.sym("params", 8 + n + 2 + 2 * (n - 1) + 2)
    q = _grid(params[-2], params[-1], points)
    kit = _Kit(n, objective, canopy, params)
    path, coarse = kit.coarse(q, width)
    step = params[8 + n + 1]
    for factor in levels:
        step = step / factor
        path = kit.band(path, step, factor)
    fun = ca.Function(f"recopt_dp_chain_{n}", [params],
                      [ca.vertcat(*path), coarse, kit.rounding_error(path, step)])
    return BufferedCall(fun)


def _grid(q0, qf, points):
    """The nodes of :func:`recopt.globalcheck.grid.ln_q_grid`, as numpy's linspace forms
    them (i * step + ln q_0, step = (ln q_F - ln q_0) / (points - 1)), q_0 and q_F
    exact."""
    import casadi as ca

    start, stop = ca.log(q0), ca.log(qf)
    inner = ca.exp(ca.DM(np.arange(1, points - 1)) * ((stop - start) / (points - 1)) + start)
    return ca.vertcat(q0, inner, qf)


class _Kit:
    """The pieces of one structure's Function: stage costs, sweeps, picks."""

    def __init__(self, n, objective, canopy, params):
        import casadi as ca

        self.ca, self.n, self.objective, self.canopy = ca, n, objective, canopy
        self.common = params[:8]
        self.xs = [params[8 + k] for k in range(n)]
        self.area = params[8 + n]
        self.lo = [None] + [params[8 + n + 2 + k] for k in range(n - 1)]
        self.hi = [None] + [params[8 + n + 2 + (n - 1) + k] for k in range(n - 1)]

    def stage_params(self, k):
        ca = self.ca
        return ca.vertcat(self.common, self.xs[k], self.area)

    def costs(self, k, q_start, q_end):
        """Costs of stage k (0-based) from q_start to q_end, (columns of) equal length; a
        scalar on either side is shared."""
        kind = "canopy" if (self.canopy and k == self.n - 1) else "load"
        return _blocked(self.objective, kind, q_start, q_end, self.stage_params(k))

    def psi(self, k, ratios):
        """psi of middle stage k's homogeneous cost at ``ratios`` (a column), one column per
        part of the objective (q_e / q_s -> the cost of opening at q_s = 1)."""
        ca = self.ca
        return [_blocked(_PSI_OF[name], "psi", ca.MX(1.0), ratios, self.stage_params(k))
                for name in _PARTS[self.objective]]

    def penalty(self, k, nodes):
        """0 where the nodes of layer k meet its bounds, inf else."""
        ca = self.ca
        ok = ca.logic_and(nodes >= self.lo[k] * (1 - 1e-12), nodes <= self.hi[k] * (1 + 1e-12))
        return ca.if_else(ok, ca.MX.zeros(nodes.shape), ca.inf)

    def coarse(self, q, width):
        """The coarse pass over the uniform grid ``q``: (path of MX nodes, its value). A
        middle stage's drop is below ``width`` nodes (:func:`_drop_width`)."""
        ca = self.ca
        points = q.numel()
        q0, qf = q[0], q[points - 1]
        values = self.costs(0, q0, q) + self.penalty(1, q)
        stages = []
        for k in range(1, self.n - 1):
            psi = self.psi(k, q[:width] / q0)
            state, parts, best = ca.inf * ca.DM.ones(width), ca.vertcat(*psi), []
            for i in range(0, points, _SOURCES):
                count = min(_SOURCES, points - i)
                feed = [v for j in range(i, i + count) for v in (values[j], q[j])]
                state, final = _coarse_sweep(width, self.objective, count)(
                    state, parts, ca.vertcat(*feed, self.common[5:7]))
                best.append(final)
            stages.append((values, psi))
            values = ca.vertcat(*best) + self.penalty(k + 1, q)
        value, node = _pick(values + self.costs(self.n - 1, q, qf))
        nodes = [node]
        pad = ca.DM.ones(width)
        for before, psi in reversed(stages):
            # the candidates into the chosen node by drop, as the sweep formed them; a tie
            # goes to the smaller drop (as the numpy pass)
            source = nodes[-1] + width - ca.DM(np.arange(width))
            row = _scaled_row(self.objective, psi, ca.vertcat(pad, q)[source],
                              (self.common[5], self.common[6]))
            drop = _pick(ca.vertcat(ca.inf * pad, before)[source] + row)[1]
            nodes.append(nodes[-1] - drop)
        return [q0] + [q[i] for i in reversed(nodes)] + [qf], value

    def band(self, path, fine, factor, width=2):
        """The band pass around ``path`` with nodes ``fine`` apart: the new path."""
        ca = self.ca
        n = self.n
        size = 2 * width * factor + 1
        offsets = ca.DM(np.arange(-width * factor, width * factor + 1))
        lattice, layers = [None], [None]
        q0, qf = path[0], path[-1]
        # the ratios of the lattice's nodes within a layer; its factors exp(fine * offsets)
        # are their middle
        ratios = ca.exp(fine * ca.DM(np.arange(-(size - 1), size))) if n > 2 else None
        scale = ratios[size // 2:size // 2 + size] if n > 2 else ca.exp(fine * offsets)
        for k in range(1, n):
            grid = path[k] * scale
            low = ca.fmax(self.lo[k], qf)
            high = ca.fmin(self.hi[k], q0)
            extra = ca.vertcat(ca.fmin(ca.fmax(low, grid[0]), grid[size - 1]),
                               ca.fmin(ca.fmax(high, grid[0]), grid[size - 1]))
            lattice.append(grid)
            layers.append(ca.vertcat(grid, extra))
        values = self.costs(0, q0, layers[1]) + self.penalty(1, layers[1])
        stages = []
        for k in range(1, n - 1):
            psi = self.psi(k, path[k + 1] / path[k] * ratios)
            stages.append((k, values, psi))
            best = self._band_sweep(k, values, psi, lattice[k], layers[k], layers[k + 1], size)
            values = best + self.penalty(k + 1, layers[k + 1])
        picks = [_pick(values + self.costs(n - 1, layers[n - 1], qf))[1]]
        for k, before, psi in reversed(stages):
            cand = self._band_column(k, before, psi, lattice[k], layers[k],
                                     layers[k + 1][picks[-1]], picks[-1], size)
            picks.append(_pick(cand)[1])
        picks = picks[::-1]
        return [q0] + [layers[k + 1][i] for k, i in enumerate(picks)] + [qf]

    def _band_sweep(self, k, values, psi, lattice, src, dst, size):
        """The best cost into each node of layer k + 1 by middle stage k: the lattice
        sources by homogeneity (psi per offset difference b - a, a window shifted by one
        per source), then the two extra sources directly."""
        ca = self.ca
        # window of source a: psi[b - a + size - 1] over targets b; it takes psi[size - 2 - a]
        # in front for source a + 1
        state = ca.vertcat(*[p[size - 1:] for p in psi], ca.inf * ca.DM.ones(size + 2))
        sweep = _band_sweep(size, self.objective)
        shared = ca.vertcat(dst[size:], self.stage_params(k))
        for a in range(size):
            feed = [p[max(size - 2 - a, 0)] for p in psi]
            state = sweep(state, ca.vertcat(values[a], lattice[a], *feed, shared))
        best = state[-(size + 2):]
        for i in range(2):
            best = ca.fmin(best, values[size + i] + self.costs(k, src[size + i], dst))
        return best

    def _band_column(self, k, values, psi, lattice, src, target, index, size):
        """The candidates of every node of layer k into node ``index`` (``target`` its q)
        of layer k + 1, as :meth:`_band_sweep` formed them."""
        ca = self.ca
        pad = ca.inf * ca.DM.ones(2)  # an extra target's offsets lie past the lattice's
        offset = index + (size - 1) - ca.DM(np.arange(size))
        windows = [ca.vertcat(p, pad)[offset] for p in psi]
        homogeneous = values[:size] + _scaled_row(self.objective, windows, lattice,
                                                  (self.common[5], self.common[6]))
        direct = values[:size] + self.costs(k, lattice, target)
        extras = [values[size + i] + self.costs(k, src[size + i], target) for i in range(2)]
        return ca.vertcat(ca.if_else(index < size, homogeneous, direct), *extras)

    def rounding_error(self, path, step, d=_FD_STEP):
        """:func:`recopt.globalcheck.grid.rounding_error_many` at the path, relative to the
        path's cost."""
        ca = self.ca
        n = self.n
        x = [ca.log(v) for v in path]
        m = n - 1

        def total(y):
            full = [x[0]] + list(y) + [x[-1]]
            q = [ca.exp(v) for v in full]
            return sum(self.costs(k, q[k], q[k + 1]) for k in range(n))

        value = sum(self.costs(k, path[k], path[k + 1]) for k in range(n))
        y = x[1:-1]

        def at(shift):
            raw = total([y[i] + shift.get(i, 0.0) for i in range(m)]) / value
            return ca.if_else(_finite(raw), raw, 1e6)

        g = [(at({i: d}) - at({i: -d})) / (2 * d) for i in range(m)]
        hess = {}
        for i in range(m):
            for j in range(i, m):
                corners = []
                for si, sj in ((d, d), (d, -d), (-d, d), (-d, -d)):
                    shift = {i: si} if i != j else {i: si + sj}
                    if i != j:
                        shift[j] = sj
                    corners.append(at(shift))
                pp, pm, mp, mm = corners
                hess[i, j] = (pp - pm - mp + mm) / (4 * d * d)
        sum_g = sum(ca.fabs(v) for v in g)
        sum_h = sum(ca.fabs(v) * (1 if i == j else 2) for (i, j), v in hess.items())
        largest = ca.mmax(ca.fabs(ca.vertcat(*g, *hess.values())))
        ok = ca.logic_and(_finite(largest), largest <= 1e5)
        err = value * (sum_g * step + 0.5 * (step / 2) ** 2 * sum_h)
        return ca.if_else(ok, err, math.nan)


def _finite(x):
    import casadi as ca

    return ca.logic_and(x == x, ca.fabs(x) < ca.inf)


def _edge_cost(objective, kind, qs, qe, e):
    """The cost of edges q_start -> q_end in SX (inf where infeasible), ``e`` the stage
    params: ``kind`` "load" (load-limited area), "canopy" (the given area) or "psi"
    (load-limited without payload drag: with q_start = 1 the psi of the homogeneous
    form)."""
    from recopt.core import staging

    weight, dll, pay, rho, g, wz, wt, amax, xs, area = (e[i] for i in range(_EDGE_PARAMS))
    if kind == "psi":
        pay = 0.0
    if kind != "canopy":
        area = staging.load_limited_drag_area(qs, dll, xs, pay)
    return area_cost(weight, pay, rho, g, area, qs, qe, objective, (wz, wt), amax)


@functools.lru_cache(maxsize=None)
def _edge_block(objective, kind, start, end):
    """SX Function (q_start, q_end, stage params) -> the costs of :data:`_BLOCK` edges
    (:func:`_edge_cost`); ``start``, ``end``: that side is a column of :data:`_BLOCK`
    nodes (else one node, shared; neither: one edge)."""
    import casadi as ca

    qs = ca.SX.sym("qs", _BLOCK if start else 1)
    qe = ca.SX.sym("qe", _BLOCK if end else 1)
    e = ca.SX.sym("e", _EDGE_PARAMS)
    cost = _edge_cost(objective, kind, qs, qe, e)
    if cost.numel() == 1 and (start or end):
        cost = ca.repmat(cost, _BLOCK, 1)
    return ca.Function(f"recopt_dp_edges_{objective}_{kind}_{int(start)}{int(end)}",
                       [qs, qe, e], [cost])


def _blocked(objective, kind, q_start, q_end, params):
    """Costs of the edges q_start -> q_end (MX columns of equal length, or one node
    shared), :data:`_BLOCK` per call of :func:`_edge_block`: one call's overhead is
    shared by a block and the stage params are read once per block, not once per edge
    (the last block is padded with copies of the last node, its extra costs dropped)."""
    import casadi as ca

    size = max(q_start.numel(), q_end.numel())
    blocks = -(-size // _BLOCK)
    sides = [v.numel() > 1 for v in (q_start, q_end)]
    if not any(sides):
        return _edge_block(objective, kind, False, False)(q_start, q_end, params)
    args = []
    for v, vector in zip((q_start, q_end), sides):
        if vector:
            v = ca.vertcat(v, ca.repmat(v[size - 1], blocks * _BLOCK - size, 1))
            v = ca.reshape(v, _BLOCK, blocks)
        args.append(v)
    fun = _edge_block(objective, kind, *sides)
    if blocks > 1:
        shared = [i for i, vector in enumerate(sides) if not vector] + [2]
        fun = fun.map(f"{fun.name()}_{blocks}", "serial", blocks, shared, [])
    out = ca.reshape(fun(*args, params), blocks * _BLOCK, 1)
    return out[:size]


@functools.lru_cache(maxsize=None)
def _argmin_block(last):
    """SX Function (best, index of it), (a block of :data:`_BLOCK` values v_i, index of
    its first) -> the same after a scan that takes v_i where it is smaller (``last``: or
    equal); NaN is never taken."""
    import casadi as ca

    state, step = ca.SX.sym("state", 2), ca.SX.sym("step", _BLOCK + 1)
    best, index = state[0], state[1]
    for i in range(_BLOCK):
        better = step[i] <= best if last else step[i] < best
        best = ca.if_else(better, step[i], best)
        index = ca.if_else(better, step[_BLOCK] + i, index)
    return ca.Function(f"recopt_dp_argmin_{int(last)}", [state, step],
                       [ca.vertcat(best, index)])


def _pick(column, last=False):
    """(min, index of the first min, ``last``: of the last) of an MX column, a scan from
    (inf, 0) by blocks (:func:`_argmin_block`; the last one padded with NaN, never
    taken); the first is numpy's argmin."""
    import casadi as ca

    size = column.numel()
    blocks = -(-size // _BLOCK)
    padded = ca.vertcat(column, ca.DM.nan(blocks * _BLOCK - size, 1))
    steps = ca.vertcat(ca.reshape(padded, _BLOCK, blocks),
                       ca.DM(np.arange(blocks) * _BLOCK).T)
    out = _argmin_block(last).fold(blocks)(ca.vertcat(ca.inf, 0.0), steps)
    return out[0], out[1]


def _scaled_row(objective, windows, q_start, weights):
    """sum over the objective's parts of weight * scale(q_start) * window (as numpy's
    homogeneous costs: weight 1 unless weighted)."""
    import casadi as ca

    row = 0.0
    for name, window in zip(_PARTS[objective], windows):
        scale = q_start if name == "psi_z" else ca.sqrt(q_start)
        if objective == "weighted":
            scale = weights[0 if name == "psi_z" else 1] * scale
        row = row + scale * window
    return row


def _smaller(a, b):
    """min(a, b) by a comparison (inline code, where fmin is a libm call); a NaN b is
    never taken, as by fmin."""
    import casadi as ca

    return ca.if_else(b < a, b, a)


@functools.lru_cache(maxsize=None)
def _coarse_sweep(width, objective, count):
    """``count`` sources s, s + 1, ... of a coarse middle stage in turn: (best into targets
    s .. s + width - 1, psi of the drops 0 .. width - 1 of each part, step (V and q of each
    source, then w_z, w_t)) -> (best into s + count .. s + count + width - 1, the final
    best into s .. s + count - 1: no later source reaches them)."""
    import casadi as ca

    parts = len(_PARTS[objective])
    start = ca.SX.sym("best", width)
    psi = ca.SX.sym("psi", parts * width)
    step = ca.SX.sym("step", 2 * count + 2)
    weights = (step[2 * count], step[2 * count + 1])
    windows = [psi[i * width:(i + 1) * width] for i in range(parts)]
    before, finals = start, []
    for j in range(count):
        value, q_start = step[2 * j], step[2 * j + 1]
        best = _smaller(before, value + _scaled_row(objective, windows, q_start, weights))
        finals.append(best[0])
        before = ca.vertcat(best[1:], ca.inf)
    return ca.Function(f"recopt_dp_coarse_{objective}_{width}_{count}", [start, psi, step],
                       [before, ca.vertcat(*finals)])


@functools.lru_cache(maxsize=None)
def _band_sweep(size, objective):
    """One lattice source a of a band's middle stage: state (psi windows over the lattice
    targets, best over all size + 2 targets), step (V_a, q_a, the next psi entry of each
    part, the two extra targets, the stage params) -> state."""
    import casadi as ca

    parts = len(_PARTS[objective])
    targets = size + 2
    state = ca.SX.sym("state", parts * size + targets)
    step = ca.SX.sym("step", 2 + parts + 2 + _EDGE_PARAMS)
    value, q_start = step[0], step[1]
    feed = [step[2 + i] for i in range(parts)]
    extras = [step[2 + parts], step[3 + parts]]
    params = step[4 + parts:]
    windows = [state[i * size:(i + 1) * size] for i in range(parts)]
    best = state[parts * size:]
    row = ca.vertcat(_scaled_row(objective, windows, q_start, (params[5], params[6])),
                     *[_edge_cost(objective, "load", q_start, e, params) for e in extras])
    out = [ca.vertcat(f, w[:size - 1]) for f, w in zip(feed, windows)]
    out.append(_smaller(best, value + row))
    return ca.Function(f"recopt_dp_band_{objective}_{size}", [state, step],
                       [ca.vertcat(*out)])
