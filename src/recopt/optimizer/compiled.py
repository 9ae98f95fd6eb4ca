"""One convex staging program solved by a compiled interior point of bounded length.

Where the staging problem is convex in known coordinates (load-limited stages, no payload
drag, no existing canopy; :mod:`recopt.optimizer.kkt`, docs/certificate.md) and every
constraint of its program is linear there (altitude with no time or cutter limit, time
with no altitude or cutter limit: :func:`linear_form`), one problem is solved here by the
primal-dual interior point of :mod:`recopt.optimizer.interior` written as CasADi SX
Functions, so that a whole solve is a few Function calls instead of a numpy iteration:

* ``start``: the strictly feasible start (the equal alpha that ends just below q_F:
  :func:`recopt.optimizer.start.start_alpha`, as the batch interior point starts), its
  multipliers and the first :data:`FIRST` iterations;
* ``chunk``: :data:`CHUNK` more iterations unrolled, each a Newton step on the perturbed KKT
  conditions (grad f + J^T lam = 0, -lam g = 1/t, t = mu m / eta) with the step cut to
  0.99 of the largest that keeps lam >= 0 and, the constraints being linear, g < 0
  exactly; a converged point is kept as it is (``if_else``). It returns the residuals
  (eta = -g . lam and the largest |grad f + J^T lam|) at its last point.
* ``bound``: the weak-duality bound of :func:`recopt.optimizer.kkt.weak_duality_bound` at
  any point, for any multipliers (clipped to lam >= 0), over the box of
  :func:`recopt.optimizer.kkt.box`: a proven lower bound of the program's minimum.

At most :data:`MAX_CHUNKS` calls run, so a solve is bounded by construction (a fixed
number of SX instructions), whatever the data. The answer proves nothing by itself:
:func:`recopt.optimizer.solve.optimize` re-evaluates the design from its alphas
(:func:`recopt.procedure.evaluate`), judges every constraint there, and bounds the
re-evaluated design's value with the interior point's multipliers; anything short of a
converged, feasible, certified design goes to the general path (FATROP / IPOPT and the
global check).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from recopt.optimizer import kkt
from recopt.optimizer.constants import ALPHA_MAX, BARRIER_FACTOR, ROUNDING
from recopt.optimizer.graph import BufferedCall
from recopt.optimizer.linear import MAX_STAGES, clear_forms, linear_form
from recopt.optimizer.start import start_alpha
from recopt.optimizer.table import COLUMNS, table_columns, table_function, table_row
from recopt.util import buildcache

__all__ = ["CHUNK", "FIRST", "MAX_CHUNKS", "MAX_STAGES", "CACHE_SIZE", "TOLERANCE",
           "CompiledSolution", "Recheck", "linear_form", "solve", "bound", "design_point",
           "active_rows",
           "cached_forms", "clear_cache", "is_built"]

#: interior-point iterations per ``chunk`` call: one, as few programs need more than FIRST
CHUNK = 1
#: iterations of the first call (the start's): the programs converge in 6-9, most in 6-7
FIRST = 7
#: most calls of one solve: at most FIRST + CHUNK * (MAX_CHUNKS - 1) iterations
MAX_CHUNKS = 21
#: compiled programs kept (least recently used dropped first): a sweep over many
#: structures does not grow the memory without bound
CACHE_SIZE = 64
#: stopping tolerance on eta and on the stationarity residual (scaled objective): the
#: duality gap it leaves at the re-evaluated design is below 1e-8, far below CERTIFY_RTOL
TOLERANCE = 1e-9
#: fraction of the largest step to the boundary of lam >= 0 and g <= 0
_TO_BOUNDARY = 0.99
_CACHE: dict = {}


def clear_cache() -> None:
    """Drop the compiled programs (built again on next use)."""
    _CACHE.clear()
    clear_forms()


def is_built(form) -> bool:
    """Whether the compiled program of ``form`` is built (and kept)."""
    return form in _CACHE


def cached_forms() -> tuple:
    """The forms whose compiled programs are kept, least recently used first."""
    return tuple(_CACHE)


class _Program(NamedTuple):
    """The three compiled Functions of one form, through CasADi's buffer interface."""

    start: object
    chunk: object
    bound: object
    recheck: object
    names: list
    build_time: float


def _build(form) -> _Program:
    t0 = time.perf_counter()
    *funs, names = buildcache.built("compiled", form, lambda: _functions(form))
    return _Program(*map(BufferedCall, funs), list(names), time.perf_counter() - t0)


def _functions(form):
    """The compiled Functions of ``form`` (start, chunk, bound) and its rows' names."""
    # long: the start, the iteration, the bound and the re-check share the symbols d, y
    # and lam and the data's entries; split, each piece would take all of them as arguments
    import casadi as ca

    funs = kkt.functions(form)
    n, p = form.stages, form.power
    ny, m = funs.first.size1_in(0), len(funs.names)
    d = ca.SX.sym("d", funs.first.size1_in(1))
    names = kkt.data_names()
    q_ref, qf, w, dll = (d[names.index(k)] for k in ("q_ref", "qF", "W", "DLL"))
    alpha_max = d[names.index("alpha_max")]
    beta = [w * d[len(names) + k] / dll for k in range(n)]

    # start: the equal alpha that ends just inside the final-q and alpha_max rows
    a_eq = start_alpha(q_ref, qf, beta, alpha_max)
    v, y0 = ca.SX(1.0), []
    for k in range(n):
        v = v * (1.0 + a_eq * (beta[k] - 1.0)) ** p
        y0.append(v)
    y0 = ca.vertcat(*y0)
    g0 = funs.first(y0, d)[2]
    # multipliers with -lam g = 1e-3 on every row: eta starts at 1e-3 m, and the 30-fold
    # barrier steps reach the tolerance in fewer iterations than from 1e-2 m, with the
    # same problems converging
    lam0 = 1e-3 / ca.fmax(-g0, 1e-300)

    # the rows are linear in y: g = J y + c, J and c from the data alone, computed once
    # per call and shared by its iterations
    y = ca.SX.sym("y", ny)
    rows = funs.first(y, d)[2]
    jac = ca.sparsify(ca.jacobian(rows, y))
    if ca.depends_on(jac, y):
        raise ValueError(f"the rows of {form} are not linear in its coordinates")
    offset = ca.substitute(rows, y, ca.DM.zeros(ny))
    linear = ca.Function("recopt_compiled_rows", [d], [jac, offset])

    # one iteration of the primal-dual interior point. The Lagrangian's Hessian is the
    # objective's, and the objective is the sum of the stages' costs, each a function of
    # its opening and disreef q alone: a tridiagonal Hessian
    lam = ca.SX.sym("lam", m)
    jac_in, offset_in = ca.SX.sym("J", jac.sparsity()), ca.SX.sym("c", m)
    f, grad, hess = _objective_derivatives(form, y, d)
    g = ca.mtimes(jac_in, y) + offset_in
    eta = -ca.dot(g, lam)
    dual = grad + ca.mtimes(jac_in.T, lam)
    inv_g = 1.0 / g
    hmat = hess - ca.mtimes(jac_in.T, ca.mtimes(ca.diag(lam * inv_g), jac_in))
    hmat = hmat + 1e-14 * (1.0 + ca.mmax(ca.fabs(ca.diag(hmat)))) * ca.SX.eye(ny)
    t = BARRIER_FACTOR * m / ca.fmax(eta, 1e-300)
    cent = -lam * g - 1.0 / t
    dy = _ldl_apply(_ldl(hmat), -dual - ca.mtimes(jac_in.T, cent * inv_g))
    jdy = ca.mtimes(jac_in, dy)
    dlam = (cent - lam * jdy) * inv_g
    # the largest step in [0, 1] keeping lam >= 0 and g <= 0 (lam > 0, g < 0 here)
    push = ca.fmax(1.0, ca.fmax(ca.mmax(-dlam / lam), ca.mmax(-jdy * inv_g)))
    # the stationarity residual is resolved down to what rounding y alone leaves,
    # |H_ii| eps |y_i| (far below TOLERANCE unless an alpha is near alpha_max, where the
    # stage costs are steep); a row that rounds to g >= 0 ends the solve (no 1 / g)
    floor = ROUNDING * ca.mmax(ca.fabs(ca.diag(hess)) * ca.fabs(y))
    residual = ca.fmax(eta, TOLERANCE * ca.mmax(ca.fabs(dual)) / ca.fmax(TOLERANCE, floor))
    done = ca.logic_or(residual <= TOLERANCE, ca.mmax(g) >= 0.0)
    step = _TO_BOUNDARY * (1.0 - done) / push
    args = [y, lam, jac_in, offset_in, d]
    one = ca.Function("recopt_compiled_iteration", args,
                      [y + step * dy, lam + step * dlam, 1.0 - done])
    at_end = ca.Function("recopt_compiled_residual", args, [residual, ca.mmax(g)])

    def iterations(yk, lk, steps):
        jk, ck = linear(d)
        count = ca.SX(0.0)
        for _ in range(steps):
            yk, lk, c = one(yk, lk, jk, ck, d)
            count = count + c
        residual, g_max = at_end(yk, lk, jk, ck, d)
        return [yk, lk, count, residual, g_max, alphas(yk, d)]

    y_any = ca.SX.sym("y", ny)
    alphas = ca.Function("recopt_compiled_alphas", [y_any, d], [_alphas(form, y_any, d)])

    # the first chunk starts from the start (its largest row, g0, must be < 0)
    start = ca.Function("recopt_compiled_start", [d], iterations(y0, lam0, FIRST)
                        + [ca.mmax(g0)], {"cse": True})
    chunk = ca.Function("recopt_compiled_chunk", [y, lam, d], iterations(y, lam, CHUNK),
                        {"cse": True})

    # the weak-duality bound at any y, for any lam (clipped to >= 0), over the box
    fb, gradb, gb, jacb = funs.first(y, d)
    lam_ok = ca.fmax(lam, 0.0)
    lo, floor_prod = [], ca.SX(1.0)
    for k in range(n):
        floor_prod = floor_prod * (beta[k] + (1.0 - alpha_max) * (1.0 - beta[k])) ** p
        lo.append(floor_prod)
    lo = ca.vertcat(*lo)
    # the box's top as kkt.box's: v_N <= (q_F / q_ref)^p, v_(k-1) <= v_k / floor_k
    hi, top = [], (qf / q_ref) ** p
    for k in reversed(range(n)):
        hi.insert(0, ca.fmin(1.0, top))
        top = top / (beta[k] + (1.0 - alpha_max) * (1.0 - beta[k])) ** p
    hi = ca.vertcat(*hi)
    r = gradb + ca.mtimes(jacb.T, lam_ok)
    box_term = ca.sum1(ca.fmin(r * (lo - y), r * (hi - y)))
    lower = fb + ca.dot(lam_ok, gb) + box_term
    bound_fun = ca.Function("recopt_compiled_bound", [y, lam, d],
                            [lower, ca.mmax(ca.fabs(r)), gb])

    # the re-check of an answer: the stage table at its alphas (the closed form of
    # recopt.optimizer.table on the table's row), and the bound at the design point
    # (q_DRn / q_0) ** power of that table, so that one call serves both
    row = ca.SX.sym("row", 2 * n + 6)
    table = table_function(n, (False,) * n)(row)
    q_disreef = table[COLUMNS.index("q_disreef") * n:(COLUMNS.index("q_disreef") + 1) * n]
    recheck = ca.Function("recopt_compiled_recheck", [row, lam, d],
                          [table, *bound_fun((q_disreef / row[0]) ** p, lam, d)])
    return start, chunk, bound_fun, recheck, list(funs.names)


def _ldl(matrix):
    """An LDL^T factorization of ``matrix``, written out entry by entry: (L, D, n).

    The matrix (symmetric positive definite: the objective's Hessian plus J^T diag(-lam/g) J
    with -lam/g > 0) is nearly tridiagonal; the factor's entries are built only where the
    sparsity pattern (with its fill-in) has them, so the instructions grow with the
    pattern, not with N^3. A pivot <= 0 gives a non-finite step, which ends the solve as
    not converged.
    """
    import casadi as ca

    n = matrix.size1()
    pattern = matrix.sparsity()
    entry = {(i, j): matrix[i, j] for i in range(n) for j in range(i + 1)
             if pattern.has_nz(i, j) or pattern.has_nz(j, i)}
    low, pivot = {}, []
    for j in range(n):
        acc = entry.get((j, j), ca.SX(0.0))
        for k in range(j):
            if (j, k) in low:
                acc = acc - low[j, k] * low[j, k] * pivot[k]
        pivot.append(acc)
        for i in range(j + 1, n):
            acc, nonzero = entry.get((i, j)), (i, j) in entry
            acc = ca.SX(0.0) if acc is None else acc
            for k in range(j):
                if (i, k) in low and (j, k) in low:
                    acc, nonzero = acc - low[i, k] * low[j, k] * pivot[k], True
            if nonzero:
                low[i, j] = acc / pivot[j]
    return low, pivot, n


def _ldl_apply(factor, rhs):
    """x with L D L^T x = rhs (the factor of :func:`_ldl`)."""
    import casadi as ca

    low, pivot, n = factor
    x = [rhs[i] for i in range(n)]
    for i in range(n):
        for k in range(i):
            if (i, k) in low:
                x[i] = x[i] - low[i, k] * x[k]
    x = [x[i] / pivot[i] for i in range(n)]
    for i in reversed(range(n)):
        for k in range(i + 1, n):
            if (k, i) in low:
                x[i] = x[i] - low[k, i] * x[k]
    return ca.vertcat(*x)


def _alphas(form, y, d):
    """The alphas of the program's point y (q_DR1 .. q_DRN): Eq. (4) of each stage, in [0,
    ALPHA_MAX]; where the final-q row is active the last alpha is re-solved to end at q_F
    exactly (Eqs. 12, 18), as :func:`recopt.optimizer.interior.optimize_columns` does."""
    import casadi as ca

    from recopt.core import staging

    names = kkt.data_names()
    datum = {name: d[i] for i, name in enumerate(names)}
    n = form.stages
    q = [datum["q_ref"]] + [datum["q_ref"] * ca.fmax(y[k], 0.0) ** (1.0 / form.power)
                            for k in range(n)]
    out = []
    for k in range(n):
        qt = staging.terminal_q(datum["W"], staging.load_limited_drag_area(
            q[k], datum["DLL"], d[len(names) + k]))
        end = q[k + 1]
        if k == n - 1:
            end = ca.if_else(q[n] >= datum["qF"] * (1.0 - 1e-7), datum["qF"], q[n])
        out.append(ca.fmin(ca.fmax(staging.alpha_from_q(q[k], qt, end), 0.0), ALPHA_MAX))
    return ca.vertcat(*out)


def _stage_cost(form, k, q_start, q_end, d):
    """Stage k's altitude loss or duration over f_ref, from opening at ``q_start`` to
    disreef at ``q_end``: its load-limited drag area, terminal q and alpha (Eqs. 2, 3, 4),
    then :mod:`recopt.core.staging`'s Eq. (55) or (51)."""
    from recopt.core import staging

    names = kkt.data_names()
    datum = {name: d[i] for i, name in enumerate(names)}
    xs = d[len(names) + k]
    qt = staging.terminal_q(datum["W"], staging.load_limited_drag_area(q_start, datum["DLL"],
                                                                       xs))
    alpha = staging.alpha_from_q(q_start, qt, q_end)
    if form.objective == "altitude":
        cost = staging.stage_altitude(qt, alpha, datum["rho"], datum["g"])
    else:
        cost = staging.stage_time(q_start, qt, alpha, datum["rho"], datum["g"])
    return cost / datum["f_ref"]


def _objective_derivatives(form, y, d):
    """(f, grad f, Hessian of f) of the program's objective f / f_ref at y.

    f is the sum of the stages' costs; stage k opens at v_(k-1) and disreefs at v_k
    (v_0 = 1). Each cost is positively homogeneous of degree 1 in (v_(k-1), v_k)
    (docs/certificate.md), so it is the perspective a psi_k(b / a) of the one-variable
    psi_k(x), the cost of the stage opening at q_ref and disreefing at q_ref x^(1/p):
    the derivatives follow from psi_k, psi_k' and psi_k'' alone, far fewer operations
    than differentiating the sum twice, and the Hessian is tridiagonal by construction.
    """
    import casadi as ca

    n, p = form.stages, form.power
    q_ref = d[kkt.data_names().index("q_ref")]
    x = ca.SX.sym("x")
    v = [ca.SX(1.0)] + [y[k] for k in range(n)]
    f, grad = ca.SX(0.0), [ca.SX(0.0)] * n
    hess = ca.SX(n, n)
    for k in range(n):
        psi = _stage_cost(form, k, q_ref, q_ref * x ** (1.0 / p), d)
        dpsi = ca.gradient(psi, x)
        d2psi = ca.gradient(dpsi, x)
        a, ratio = v[k], v[k + 1] / v[k]
        psi_k, dpsi_k, d2psi_k = ca.substitute([psi, dpsi, d2psi], [x], [ratio])
        f = f + a * psi_k
        grad[k] = grad[k] + dpsi_k
        curvature = d2psi_k / a
        hess[k, k] = hess[k, k] + curvature
        if k > 0:  # v_0 = 1 is no variable
            grad[k - 1] = grad[k - 1] + psi_k - ratio * dpsi_k
            hess[k - 1, k - 1] = hess[k - 1, k - 1] + ratio * ratio * curvature
            hess[k - 1, k] = hess[k - 1, k] - ratio * curvature
            hess[k, k - 1] = hess[k - 1, k]
    return f, ca.vertcat(*grad), hess


def program(form) -> _Program:
    """The compiled Functions of ``form`` (built and cached on first use)."""
    return _program(form)[0]


def _program(form):
    """(:func:`program` of ``form``, whether this call built it)."""
    hit = _CACHE.get(form)
    if hit is None:
        hit = _build(form)
        while len(_CACHE) >= CACHE_SIZE:  # the least recently used goes first
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[form] = hit
        return hit, True
    if next(reversed(_CACHE)) is not form:  # now the most recently used
        _CACHE[form] = _CACHE.pop(form)
    return hit, False


@dataclass
class CompiledSolution:
    """The compiled interior point's answer for one problem.

    Attributes
    ----------
    y : ndarray
        The program's variables v_1 .. v_N (q_DRn / q_0, or its square root for time).
    lam : ndarray
        Multipliers of the program's rows (scaled objective f / f_ref).
    alphas : list of float
        The design's alphas at y (Eq. 4; the last one re-solved to end at q_F where the
        final-q row is active).
    names : list of str
        The rows' names (:func:`recopt.optimizer.kkt.functions`).
    g : float
        Largest row value at y (< 0: strictly feasible in the program).
    converged : bool
        eta and the (scaled) stationarity residual both <= :data:`TOLERANCE`.
    iterations : int
    residual : float
        max(eta, |grad f + J^T lam| scaled to TOLERANCE by the rounding floor of
        the stationarity residual, where that floor is above TOLERANCE) at y.
    build_time : float
        Time spent compiling the form's Functions in this call [s] (0 when cached).
    """

    y: np.ndarray
    lam: np.ndarray
    alphas: list
    names: list
    g: float
    converged: bool
    iterations: int
    residual: float
    build_time: float


def solve(form, data) -> CompiledSolution:
    """Solve the program of ``form`` for one problem's data row (at most
    FIRST + CHUNK * (MAX_CHUNKS - 1) iterations).

    Parameters
    ----------
    form : ConvexForm
        From :func:`linear_form`.
    data : ndarray
        The problem's data row (:func:`recopt.optimizer.kkt.problem_data`), q_ref = q_0.

    Returns
    -------
    CompiledSolution
        ``converged`` False when the start is not strictly feasible, when a value is not
        finite, or after the last chunk.
    """
    prog, built = _program(form)
    y, lam, count, residual, g_max, alphas, g_start = prog.start(data)
    feasible_start = g_start[0] < 0.0
    iterations, converged = 0, False
    for calls in range(1, MAX_CHUNKS + 1):
        iterations += int(count[0])
        res, g_last = float(residual[0]), float(g_max[0])
        # the sum is finite only where every entry is (one that overflows only sends
        # the solve to the general path)
        if not (feasible_start and math.isfinite(res)
                and math.isfinite(sum(y.tolist()) + sum(lam.tolist()))):
            break
        if res <= TOLERANCE or g_last >= 0.0:  # converged, or a row rounded to g >= 0
            converged = res <= TOLERANCE and g_last < 0.0
            break
        if calls < MAX_CHUNKS:
            y, lam, count, residual, g_max, alphas = prog.chunk(y, lam, data)
    y, lam, alphas = y.copy(), lam.copy(), alphas.tolist()
    return CompiledSolution(y=y, lam=lam, alphas=alphas, names=prog.names, g=g_last,
                            converged=converged,
                            iterations=iterations, residual=res,
                            build_time=prog.build_time if built else 0.0)


def bound(form, data, y, lam):
    """(proven lower bound of the scaled minimum, stationarity, rows g) at y with lam.

    Valid for any y in the functions' domain and any lam (clipped to >= 0): weak duality
    over the box of every feasible point (module docstring).
    """
    lower, stat, g = program(form).bound(y, lam, data)
    return float(lower[0]), float(stat[0]), g.copy()


class Recheck:
    """The stage table of an answer's alphas, as :func:`recopt.procedure.evaluate`'s
    ``table`` (:func:`recopt.optimizer.table.stage_table`'s closed form, on its row), and
    from the same call the bound (:func:`bound`) at the design point of that table with
    the answer's multipliers: ``lower``, ``stationarity`` and ``g`` once called.

    Parameters
    ----------
    form : ConvexForm
    data : ndarray
        The problem's data row (as :func:`solve`'s).
    lam : ndarray
        The multipliers the bound is taken with.
    """

    __slots__ = ("form", "data", "lam", "lower", "stationarity", "g")

    def __init__(self, form, data, lam):
        self.form, self.data, self.lam = form, data, lam

    def __call__(self, problem, q0, alphas, drag_areas):
        # the program's stages are load-limited: no drag area is given
        flat, lower, stat, g = program(self.form).recheck(
            table_row(problem, q0, alphas, None), self.lam, self.data)
        self.lower, self.stationarity, self.g = float(lower[0]), float(stat[0]), g.copy()
        return table_columns(flat.tolist(), self.form.stages)


def design_point(form, design) -> np.ndarray:
    """The program's y of a (re-evaluated) design: (q_DRn / q_0) ** power."""
    q0, power = design.q0, form.power
    return np.array([(float(q) / q0) ** power for q in design.stages.q_disreef])


_ROWS = {"final_q": ("final_q", "final dynamic pressure q_DRN", "qF"),
         "alpha_min": ("alpha_min", "alpha, stage {k} (must not be negative)", None),
         "alpha_max": ("alpha", "alpha, stage {k} (at most ALPHA_MAX)", None),
         "increasing_drag_area": ("increasing_drag_area", "drag area grows into stage {k}",
                                  None),
         "min_drag_area_ratio": ("min_drag_area_ratio",
                                 "drag area ratio DAR, parachute stage {k}", "DAR")}


def active_rows(problem, form, sol: CompiledSolution, g, f_ref, tol):
    """(active rows, {row: lam}) of a solution, with what each limit costs.

    A row is active where lam > 0 and its value is above -``tol``. The cost of a row with
    a limit (q_F, the DAR) is d(objective*)/d(limit) = f_ref lam dg/d(limit) (envelope
    theorem), in objective units per limit unit; ``multiplier`` is the row's lam (the
    program's scaled objective f / f_ref, its rows as :mod:`recopt.optimizer.kkt` writes
    them).
    """
    p, pw = problem, form.power
    lams = sol.lam.tolist()
    mult = dict(zip(sol.names, lams))
    active = []
    for (name, cname, description, index, limit), lam, value in zip(
            _row_labels(tuple(sol.names)), lams, g.tolist()):
        if not (lam > 0.0 and value > -tol):
            continue
        cost = None
        if limit == "qF":
            cost = f_ref * lam * -pw * (p.final_q / p.deployment_q) ** pw / p.final_q
        elif limit == "DAR":
            first = form.blocks()[index - 1][0]
            v_first = 1.0 if first == 0 else float(sol.y[first - 1])
            cost = (f_ref * lam * pw * p.min_drag_area_ratio ** (pw - 1.0)
                    * p.shock_factors(form.stages)[first] ** pw * v_first)
        active.append({"key": name, "name": cname, "description": description,
                       "stage": index, "multiplier": lam, "cost": cost, "limit": limit})
    return active, mult


@functools.lru_cache(maxsize=CACHE_SIZE)
def _row_labels(names):
    """(key, constraint name, description, stage, limit) of each row name ("alpha_max_3")."""
    out = []
    for name in names:
        head, _, tail = name.rpartition("_")
        base, index = (head, int(tail)) if tail.isdigit() else (name, None)
        cname, description, limit = _ROWS.get(base, (base, base, None))
        out.append((name, cname, description.format(k=index), index, limit))
    return tuple(out)
