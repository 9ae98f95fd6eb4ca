"""The single-shooting NLP of a small structure solved in this process, by a compiled
primal-dual interior point of bounded length.

Where the staging problem is not convex in known coordinates (payload drag, an existing
final canopy) or the compiled convex program does not take it (a cutter limit) the general
path solves it by FATROP in a worker process (a process hop per call,
:mod:`recopt.optimizer.watchdog`). For a small structure (alpha the only free
variable, N <= :data:`MAX_STAGES`, objective altitude, time or weighted) this module
solves the same NLP (:func:`recopt.optimizer.formulation.constraint_list`: the variables
w_n = -ln(1 - alpha_n) in [0, W_MAX], the scaled rows g(w) <= 0, the scaled objective) by
a primal-dual interior point written as CasADi SX Functions (one iteration, the start's
slacks, the residuals) that two MX Functions chain into the calls of a solve:

* ``start``: slacks s = max(-g, 1e-2) and multipliers lam = 1e-2 / s at the baseline's w
  (a slack formulation g + s = 0: the start need not be strictly feasible), then
  :data:`FIRST` iterations;
* ``chunk``: :data:`CHUNK` more iterations. Each is a Newton step on the perturbed KKT
  conditions (grad f + J^T lam = 0, g + s = 0, s lam = mu) with the exact Hessian of the
  Lagrangian; the condensed matrix H + J^T diag(lam / s) J is factorized by an LDL^T whose
  pivots are replaced by their magnitude, at least :data:`_PIVOT_FLOOR` (1 + its largest
  diagonal entry) (a modified factorization: positive definite where the Hessian is not).
  Steps are cut to 0.99 of the largest that keeps s > 0 and lam > 0; a converged point is
  kept as it is.

At most :data:`MAX_CHUNKS` calls run, so a solve is bounded by construction. The answer
proves nothing by itself. It is returned (a :class:`recopt.optimizer.engine.SolveOutcome`,
as the NLP solvers' answers are) as converged only when its residuals are below
:data:`TOLERANCE` and :data:`ROW_TOLERANCE`; :func:`recopt.optimizer.solve.optimize` then
re-evaluates its design by the closed form (it must meet every constraint, else the
general path answers) and checks it globally as it checks FATROP's answers. A point that
the global check finds not optimal is re-solved by IPOPT, as FATROP's is.
"""

from __future__ import annotations

import math
import time

import numpy as np

from recopt.optimizer.constants import W_MAX
from recopt.optimizer.engine import SolveOutcome
from recopt.optimizer.formulation import (
    PARAM_NAMES,
    Structure,
    constraint_list,
    initial_guess,
    layout_of,
    nlp_data,
)
from recopt.optimizer.graph import BufferedCall
from recopt.util import buildcache

__all__ = ["MAX_STAGES", "FIRST", "CHUNK", "MAX_CHUNKS", "TOLERANCE", "ROW_TOLERANCE",
           "applies", "solve_once", "clear_cache"]

#: largest N solved here (the Newton system is written out entry by entry)
MAX_STAGES = 6
#: objectives solved here: those whose NLP has no epigraph variable and no free q0
OBJECTIVES = ("altitude", "time", "weighted")
#: iterations of the first call (the bundled small structures converge in 5-7)
FIRST = 7
#: iterations of each later call
CHUNK = 2
#: most calls of one solve: at most FIRST + CHUNK * (MAX_CHUNKS - 1) iterations
MAX_CHUNKS = 16
#: stopping tolerances (scaled NLP): stationarity |grad f + J^T lam| relative to the largest
#: multiplier (below 1e-8 the steps stall where active rows' slacks are ~1e-12: the step to
#: their boundary is cut to ~1 %; a stationarity of 1e-7 changes the objective by far less
#: than CERTIFY_RTOL), and the primal residual |g + s| and complementarity s lam (IPOPT's
#: constr_viol_tol)
TOLERANCE = 1e-7
ROW_TOLERANCE = 1e-10
#: smallest barrier parameter: s lam is not driven below it, so the condensed matrix
#: (lam / s on the active rows) stays within what double precision resolves
_MU_FLOOR = 1e-12
#: the slack and multiplier products of the start, s lam = _START_MU
_START_MU = 1e-2
#: smallest pivot of the modified LDL^T, relative to the matrix's largest diagonal entry
_PIVOT_FLOOR = 1e-10
_TO_BOUNDARY = 0.99
_CACHE: dict = {}
#: the starts of :func:`solve_once` (:func:`_start`)
_STARTS: dict = {}


def clear_cache() -> None:
    """Drop the compiled programs and the starts (made again on next use)."""
    _CACHE.clear()
    _STARTS.clear()


def applies(problem, s: Structure) -> bool:
    """Whether structure ``s`` of ``problem`` is solved here (the module docstring)."""
    return (s.objective in OBJECTIVES and not s.free_area and not s.free_q0
            and 1 <= s.n <= MAX_STAGES
            and (problem.payload_drag_area != 0.0 or s.canopy or s.cutter)
            and all(k == "ipopt.max_wall_time" for k, _ in s.options))


class _Program:
    """The calls of a structure's solves: ``start`` (:data:`FIRST` iterations from the
    start), ``chunk`` (:data:`CHUNK` more; composed on first use: most solves end in the
    first call), the ConstraintInfo of each NLP row, the build's time [s] and the layout.
    A plain class: none of a dataclass's generated methods would be used, and making them
    costs every process that imports this module."""

    __slots__ = ("start", "infos", "build_time", "layout", "_parts", "_chunk")

    def __init__(self, start, parts, infos, build_time, layout):
        self.start = start
        self.infos, self.build_time, self.layout = infos, build_time, layout
        self._parts, self._chunk = parts, None

    @property
    def chunk(self):
        if self._chunk is None:
            self._chunk = BufferedCall(_composed(*self._parts, CHUNK, False))
        return self._chunk


def program(s: Structure) -> tuple:
    """(the compiled Functions of structure ``s``, whether they were cached): built and
    cached on first use; the solver and its options are no part of the program."""
    hit = _CACHE.get(s)
    cached = hit is not None
    if not cached:
        from dataclasses import replace

        key = replace(s, solver="interior", options=())
        t0 = time.perf_counter()
        head, step, tail, infos = buildcache.built("smallnlp", key, lambda: _functions(key))
        start = BufferedCall(_composed(head, step, tail, FIRST, True))
        hit = _CACHE[s] = _Program(start, (head, step, tail), list(infos),
                                   time.perf_counter() - t0, layout_of(s))
    return hit, cached


def _functions(s: Structure):
    """(head, step, tail, ConstraintInfo of each NLP row) of the interior point of ``s``:
    SX Functions of the start's slacks and multipliers, of one iteration and of the
    residuals at a point, which :func:`_composed` chains into the calls of a solve.

    Each is built (its derivatives, its common subexpressions) once, not once per
    iteration of a call, and stored so in the build cache: building and storing the
    unrolled iterations costs several times the solve they serve in a command's one call.

    The common subexpressions are found once, in the NLP's parts (objective, rows and
    their derivatives), which the three Functions then share: finding them again in each
    Function costs more to build than it saves (a few instructions of the one-iteration
    Function, none of the others'); the numbers are the same to the bit.
    """
    import casadi as ca

    lay = layout_of(s)
    nx = lay.size
    x = ca.SX.sym("x", nx)
    d = ca.SX.sym("d", len(PARAM_NAMES) + s.n)
    cons, f, _ = constraint_list(s, [x[i] for i in range(nx)], [d[i] for i in range(d.shape[0])],
                                 ca)
    # the NLP's rows, then the bounds 0 <= w <= W_MAX of every alpha as rows
    g = ca.vertcat(*[c for c, _ in cons], -x, x - W_MAX)
    m = g.shape[0]
    lam = ca.SX.sym("lam", m)
    sl = ca.SX.sym("s", m)
    jac = ca.jacobian(g, x)
    hess = ca.hessian(f + ca.dot(lam, g), x)[0]
    grad = ca.gradient(f, x)
    parts = ca.Function("recopt_smallnlp_parts", [x, lam, d], [f, grad, g, jac, hess],
                        {"cse": True})
    fk, gk_f, gk, jk, hk = parts(x, lam, d)
    step = ca.Function("recopt_smallnlp_step", [x, sl, lam, d],
                       _iteration(x, sl, lam, m, gk_f, gk, jk, hk))
    residual = _residual(gk_f + ca.mtimes(jk.T, lam), gk + sl, sl * lam, lam)
    tail = ca.Function("recopt_smallnlp_tail", [x, sl, lam, d], [residual, gk, fk])
    # the start: slacks s = max(-g, _START_MU) at the baseline's point, s lam = _START_MU
    s0 = ca.fmax(-parts(x, ca.DM.zeros(m), d)[2], _START_MU)
    head = ca.Function("recopt_smallnlp_head", [x, d], [s0, _START_MU / s0])
    return head, step, tail, [info for _, info in cons]


def _iteration(xk, sk, lk, m, gk_f, gk, jk, hk):
    """(x, s, lam, 1 - converged) after one Newton step from (xk, sk, lk) (the module
    docstring), given the objective's gradient, the rows, their Jacobian and the
    Lagrangian's Hessian at that point; a converged point is kept as it is."""
    import casadi as ca

    r_d = gk_f + ca.mtimes(jk.T, lk)
    r_p = gk + sk
    gap = ca.dot(sk, lk) / m
    mu = ca.fmax(ca.fmin(0.1, gap) * gap, _MU_FLOOR)  # superlinear decrease near the end
    r_c = sk * lk - mu
    sigma = lk / sk
    mat = hk + ca.mtimes(jk.T, ca.mtimes(ca.diag(sigma), jk))
    rhs = -r_d - ca.mtimes(jk.T, sigma * r_p - r_c / sk)
    dx = _solve_modified(mat, rhs)
    jdx = ca.mtimes(jk, dx)
    ds = -r_p - jdx
    dl = sigma * (jdx + r_p) - r_c / sk
    done = _residual(r_d, r_p, sk * lk, lk) <= 1.0
    step_p = ca.fmin(1.0, _TO_BOUNDARY / ca.fmax(1e-300, ca.mmax(-ds / sk)))
    step_d = ca.fmin(1.0, _TO_BOUNDARY / ca.fmax(1e-300, ca.mmax(-dl / lk)))
    keep = 1.0 - done
    return [xk + keep * step_p * dx, sk + keep * step_p * ds, lk + keep * step_d * dl, keep]


def _composed(head, step, tail, steps, first):
    """An MX Function that calls ``step`` ``steps`` times, then ``tail``, from (x, data)
    and ``head``'s slacks and multipliers (``first``: the start) or from (x, s, lam,
    data) (a chunk); it returns (x, s, lam, iterations taken, residual, rows, objective)."""
    import casadi as ca

    def iterations(xk, sk, lk, d, steps):
        count = 0.0
        for _ in range(steps):
            xk, sk, lk, keep = step(xk, sk, lk, d)
            count = count + keep
        residual, gk, fk = tail(xk, sk, lk, d)
        return [xk, sk, lk, count, residual, gk, fk]

    x = ca.MX.sym("x", step.size1_in(0))
    d = ca.MX.sym("d", step.size1_in(3))
    if first:
        s0, l0 = head(x, d)
        return ca.Function("recopt_smallnlp_start", [x, d], iterations(x, s0, l0, d, steps))
    sl = ca.MX.sym("s", step.size1_in(1))
    lam = ca.MX.sym("lam", step.size1_in(2))
    return ca.Function("recopt_smallnlp_chunk", [x, sl, lam, d],
                       iterations(x, sl, lam, d, steps))


def _residual(dual, primal, complementarity, lam):
    """The largest residual over its tolerance (<= 1: converged). The stationarity is
    judged relative to the largest multiplier (when above 1), as IPOPT scales it: the
    terms of grad f + J^T lam are that large, and so is their round-off."""
    import casadi as ca

    return ca.fmax(ca.mmax(ca.fabs(dual)) / (TOLERANCE * ca.fmax(1.0, ca.mmax(lam))),
                   ca.fmax(ca.mmax(ca.fabs(primal)), ca.mmax(complementarity)) / ROW_TOLERANCE)


def _solve_modified(matrix, rhs):
    """x with M x = rhs, M the modified LDL^T of ``matrix`` (pivots of at least
    _PIVOT_FLOOR times the largest diagonal entry in magnitude; the matrix is small and
    dense)."""
    import casadi as ca

    n = matrix.size1()
    floor = _PIVOT_FLOOR * (1.0 + ca.mmax(ca.fabs(ca.diag(matrix))))
    low, pivot = {}, []
    for j in range(n):
        acc = matrix[j, j]
        for k in range(j):
            acc = acc - low[j, k] * low[j, k] * pivot[k]
        pivot.append(ca.fmax(ca.fabs(acc), floor))
        for i in range(j + 1, n):
            acc = matrix[i, j]
            for k in range(j):
                acc = acc - low[i, k] * low[j, k] * pivot[k]
            low[i, j] = acc / pivot[j]
    y = [rhs[i] for i in range(n)]
    for i in range(n):
        for k in range(i):
            y[i] = y[i] - low[i, k] * y[k]
    y = [y[i] / pivot[i] for i in range(n)]
    for i in reversed(range(n)):
        for k in range(i + 1, n):
            y[i] = y[i] - low[k, i] * y[k]
    return ca.vertcat(*y)


def _run(prog: _Program, x0, data):
    """(x, lam, g, f, iterations, converged) of one bounded solve; x, lam and g as lists
    of floats (read once from the Functions' output buffers)."""
    x, s, lam, count, residual, g, f = prog.start(x0, data)
    iterations, converged = 0, False
    for calls in range(1, MAX_CHUNKS + 1):
        iterations += int(count[0])
        res = float(residual[0])
        xs, lams = x.tolist(), lam.tolist()
        if not (math.isfinite(res) and math.isfinite(sum(xs) + sum(lams))):
            break
        if res <= 1.0:
            gs = g.tolist()
            return xs, lams, gs, float(f[0]), iterations, max(gs) <= ROW_TOLERANCE
        if calls < MAX_CHUNKS:
            x, s, lam, count, residual, g, f = prog.chunk(x, s, lam, data)
    return x.tolist(), lam.tolist(), g.tolist(), float(f[0]), iterations, converged


def _start(problem, s: Structure, baseline, weights, lay):
    """(data vector, data values, x0) of a solve from ``baseline``: made once per problem,
    structure, weights and baseline stage table, then read.

    The table is keyed by its identity (each optimize call's baseline is a copy that
    shares its setup's table, which nothing changes once built); the entry holds the
    table, so that its identity is not another's while the entry is kept."""
    st = baseline.stages
    try:
        key = (problem, s, tuple(weights), baseline.q0, id(st))
        hit = _STARTS.get(key)
    except TypeError:  # an unhashable argument: no cache
        key, hit = None, None
    if hit is None or hit[3] is not st:
        data = nlp_data(problem, s, baseline, weights)
        # read-only arrays: a Function's input buffer filled from one is not filled again
        # (graph.BufferedCall)
        hit = (_frozen(data.vector), data.values,
               _frozen(initial_guess(lay, baseline, data.values)), st)
        if key is not None:
            if len(_STARTS) >= 512:
                _STARTS.clear()
            _STARTS[key] = hit
    return hit[:3]


def _frozen(values) -> np.ndarray:
    """``values`` as a read-only float array of its own."""
    out = np.array(values, dtype=float)
    out.flags.writeable = False
    return out


def solve_once(problem, s: Structure, baseline, weights) -> SolveOutcome:
    """One bounded solve of structure ``s`` (:func:`applies`) from the baseline.

    Returns
    -------
    SolveOutcome
        As :func:`recopt.optimizer.engine.solve_once` returns for IPOPT (the
        single-shooting layout): ``converged`` only when every residual is below
        its tolerances and every row is met to :data:`ROW_TOLERANCE`.
    """
    prog, cached = program(s)
    infos, lay = prog.infos, prog.layout
    vector, values, x0 = _start(problem, s, baseline, weights, lay)
    t0 = time.perf_counter()
    x, lam, g, f, iterations, converged = _run(prog, x0, vector)
    elapsed = time.perf_counter() - t0
    rows = len(infos)
    out = SolveOutcome(return_status="Solve_Succeeded" if converged else
                       "not converged within the iteration bound",
                       converged=converged, solve_time=elapsed,
                       build_time=0.0 if cached else prog.build_time,
                       iterations=iterations, constraints=infos, layout=lay,
                       values=dict(values))
    if converged:
        out.x, out.lam_g, out.g, out.f = x, lam[:rows], g[:rows], f
    return out
