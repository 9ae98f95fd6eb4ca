"""Many load-limited staging problems at once: a vectorized primal-dual interior point.

Where the staging problem is convex in known coordinates (load-limited stages, no
payload drag, no existing canopy; :mod:`recopt.optimizer.kkt`, docs/certificate.md), its
program min f(y) s.t. g(y) <= 0 in those coordinates (y: q_DRn / q_0 for the altitude
loss, sqrt(q_DRn / q_0) for the total time) is solved here for a whole array of problems
at once: one Newton system per problem per iteration, every array of the iteration with
the problems on its last axis, so that each step, the systems' assembly over the rows'
nonzero entries and their elimination included, is a short list of numpy operations over
all the problems. The functions and their exact derivatives come from the closed form of
:func:`recopt.core.staging.stage_sequence` traced in CasADi: where every row is linear in
y (the forms without a cutter-delay limit) the objective is a sum of stage costs, each a
function of its stage's two coordinates, so one stage's cost with its gradient and 2 x 2
Hessian, traced once, runs on every stage of every problem and gives f, grad f and the
tridiagonal Hessian, while the rows keep the constant Jacobian of the whole program's
Function (:func:`recopt.optimizer.kkt.functions`); that whole Function, mapped over the
problems, serves the other forms and one problem alone.

The iteration is the primal-dual interior point of Boyd and Vandenberghe (Convex
Optimization, Sec. 11.7) on the modified KKT conditions grad f + J^T lam = 0,
-lam g = 1/t, a fraction-to-the-boundary step on lam and a backtracking line search that
keeps g < 0 and the closed form finite; at most :data:`MAX_ITER` iterations, after which
a problem is ``not_converged``. A converged point is then

* re-evaluated from its own stage table (:func:`recopt.core.staging.stage_sequence` on the
  alphas it gives) and its constraints judged there, and
* bounded by the weak-duality certificate of :mod:`recopt.optimizer.kkt` with the
  interior point's own multipliers (any lam >= 0 gives a valid bound).

Only a converged, re-checked point is ever feasible; :func:`optimize_many` returns
``status`` "optimal", "infeasible" (the certified smallest value reachable misses the
objective's own limit) or "not_converged" for every problem.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from recopt.core import staging
from recopt.optimizer import graph, kkt
from recopt.optimizer.constants import (
    ALPHA_MAX,
    BARRIER_FACTOR,
    CERTIFY_RTOL,
    FEASIBILITY_RTOL,
    ROUNDING,
)
from recopt.optimizer.kkt import MANY_OBJECTIVES, supported_form
from recopt.optimizer.start import start_alpha
from recopt.problem import ProblemError, check_problem
from recopt.util.finite import is_whole

__all__ = ["MAX_ITER", "TOLERANCE", "MANY_OBJECTIVES", "ManyResult", "supported_form",
           "solve_program", "optimize_columns", "optimize_many"]

#: iteration bound of the interior point (it converges in 10-25 where the problem is
#: feasible)
MAX_ITER = 60
#: most interior-point iterations a caller may ask for (each costs every problem's step)
MAX_ITER_LIMIT = 10_000
#: stopping tolerance on the scaled residuals (stationarity, constraints) and on the
#: mean complementarity s lam: far below CERTIFY_RTOL, so the duality gap it leaves is
#: too
TOLERANCE = 1e-10
_MAX_HALVINGS = 40


# ---------------------------------------------------------------------------
# The interior point on K problems of one form
# ---------------------------------------------------------------------------


@dataclass
class Solution:
    """The interior point's answer for K problems of one form (arrays over problems)."""

    y: np.ndarray  #: (K, ny) the program's variables
    lam: np.ndarray  #: (K, m) multipliers of the scaled rows (>= 0)
    f: np.ndarray  #: (K,) scaled objective at y
    iterations: np.ndarray  #: (K,) iterations used
    converged: np.ndarray  #: (K,) bool


_EVALUATORS: dict = {}


class _Evaluator:
    """f, grad f, g, jac g and the Lagrangian's Hessian of K problems in one call.

    One problem: the CasADi Function through its buffer interface; many: its graph run
    on numpy arrays (:mod:`recopt.optimizer.graph`).
    """

    def __init__(self, form, data, part="every"):
        key = (form, part, data.shape[0] == 1)
        fun = _EVALUATORS.get(key)
        if fun is None:
            casadi_function = getattr(kkt.functions(form), part)
            fun = (graph.BufferFunction if data.shape[0] == 1 else graph.ArrayFunction)(
                casadi_function)
            _EVALUATORS[key] = fun
        self.fun = fun
        self.data = data
        self.k = data.shape[0]
        self.ny = fun.shapes[1][0]
        self.m = fun.shapes[2][0]

    def __call__(self, y, lam=None):
        args = (y, self.data) if lam is None else (y, lam, self.data)
        out = self.fun(*args)
        return [out[0].reshape(self.k), out[1][:, :, 0], out[2][:, :, 0]] + list(out[3:])


def _stage_function(form):
    """One stage's cost (z or t of the stage) with its gradient and Hessian in (v_(n-1), v_n).

    The program's objective is a sum of stage costs, each a function of the stage's
    opening and disreef coordinates only (load-limited stages: the drag area and q_T
    follow from the opening q): the same closed form as the whole program's Function,
    traced for one stage, so its graph is a small fraction of the whole one and runs once
    on every stage of every problem. Outputs: cost, d/da, d/db, d2/da2, d2/dadb, d2/db2
    (a = v_(n-1), b = v_n); inputs (a, b) and (q_ref, rho, g, W, DLL, X_S).
    """
    import casadi as ca

    x, d = ca.SX.sym("x", 2), ca.SX.sym("d", len(_STAGE_DATA))
    q_ref, rho, gravity, weight, dll, xs = (d[i] for i in range(len(_STAGE_DATA)))
    q_start, q_end = (q_ref * x[i] ** (1.0 / form.power) for i in range(2))
    qt = staging.terminal_q(weight, staging.load_limited_drag_area(q_start, dll, xs))
    alpha = staging.alpha_from_q(q_start, qt, q_end)
    if form.objective == "altitude":
        cost = staging.stage_altitude(qt, alpha, rho, gravity)
    else:
        cost = staging.stage_time(q_start, qt, alpha, rho, gravity)
    hess = ca.hessian(cost, x)[0]
    grad = ca.gradient(cost, x)
    rows = (cost, grad[0], grad[1], hess[0, 0], hess[0, 1], hess[1, 1])
    return ca.Function("recopt_stage", [x, d], [ca.densify(r) for r in rows])


#: the data of one stage, in the stage Function's order (X_S last)
_STAGE_DATA = ("q_ref", "rho", "g", "W", "DLL", "xs")


def _stagewise(form):
    """The form's rows are linear in y and its objective a sum of stage costs."""
    return form.objective in MANY_OBJECTIVES and not (
        form.free_q0 or form.epigraph or form.altitude_limit or form.time_limit
        or form.cutter_limit)


class _Rows:
    """The rows' Jacobian J of K problems, shape (m, ny, K), through its nonzero pattern.

    Each staging row holds two coordinates, so J^T v, J v and J^T diag(w) J summed over
    the nonzero entries alone are a few vector operations (each over the K problems) per
    row, where a dense product would cost m x ny per problem.

    Parameters
    ----------
    jac : ndarray, shape (m, ny, K)
    pattern : ndarray of bool, shape (m, ny)
        Where J may be nonzero (for every problem).
    """

    def __init__(self, jac, pattern):
        self.m, ny = pattern.shape
        self.finite = np.isfinite(jac).all((0, 1))
        self.columns = []  # per variable: (its rows, J there)
        for j in range(ny):
            rows = np.flatnonzero(pattern[:, j])
            self.columns.append((rows, jac[rows, j]))
        self.pairs = []  # per pair a <= b of variables sharing rows: (a, b, rows, J_a J_b)
        for a in range(ny):
            for b in range(a, ny):
                rows = np.flatnonzero(pattern[:, a] & pattern[:, b])
                if rows.size:
                    self.pairs.append((a, b, rows, jac[rows, a] * jac[rows, b]))

    def transposed_product(self, v):
        """J^T v of v, shape (m, K): (ny, K)."""
        return np.stack([(column * v[rows]).sum(0) for rows, column in self.columns])

    def product(self, v):
        """J v of v, shape (ny, K): (m, K)."""
        out = np.zeros((self.m, v.shape[1]))
        for j, (rows, column) in enumerate(self.columns):
            out[rows] += column * v[j]
        return out

    def plus_gram(self, hess, w):
        """hess + J^T diag(w) J of hess (ny, ny, K) and w (m, K)."""
        out = hess.copy()
        for a, b, rows, product in self.pairs:
            term = (product * w[rows]).sum(0)
            out[a, b] += term
            if a != b:
                out[b, a] += term
        return out


class _Whole:
    """The whole program's Function of K problems as the iteration's evaluator.

    Every array with the problems on its last axis: y (ny, K), lam (m, K) -> f (K,),
    grad f (ny, K), g (m, K), jac g (m, ny, K), Hessian of the Lagrangian (ny, ny, K).
    """

    def __init__(self, form, data):
        self.ev = _Evaluator(form, data)
        self.pattern = np.ones((self.ev.m, self.ev.ny), bool)

    def __call__(self, y, lam):
        f, grad, g, jac, hess = self.ev(y.T, lam.T)
        return f, grad.T, g.T, jac.transpose(1, 2, 0), hess.transpose(1, 2, 0)

    def rows(self, jac):
        """The rows' Jacobian ``jac`` as :class:`_Rows`."""
        return _Rows(jac, self.pattern)


class _Stages:
    """f, grad f and the tridiagonal Hessian of K problems from their stage costs; g and
    jac g from the rows' constant Jacobian (every row is linear in y).

    The outputs of :class:`_Whole` (the Hessian is f's: linear rows add nothing), the
    Jacobian always the same array.

    Parameters
    ----------
    form : ConvexForm
    data : ndarray, shape (K, len(kkt data) + N)
    y, g, jac : ndarray, shapes (ny, K), (m, K), (m, ny, K)
        A point and the rows' values and Jacobian there (the whole program's Function).
    """

    def __init__(self, form, data, y, g, jac):
        key = (form.objective, form.power, "stage")
        fun = _EVALUATORS.get(key)
        if fun is None:
            fun = _EVALUATORS[key] = graph.ArrayFunction(_stage_function(form))
        self.fun = fun
        names = kkt.data_names()
        self.k, self.n = data.shape[0], form.stages
        column = {name: data[:, i] for i, name in enumerate(names)}
        xs = data[:, len(names):].T
        # (datum, stage, problem): one contiguous row per datum
        self.stage_data = np.stack([np.broadcast_to(column[name], xs.shape)
                                    for name in _STAGE_DATA[:-1]] + [xs]).reshape(
                                        len(_STAGE_DATA), -1)
        self.scale = 1.0 / column["f_ref"]
        self.jac = jac
        self._rows = _Rows(jac, (jac != 0.0).any(2))
        self.offset = g - self._rows.product(y)
        self.x = np.ones((2, self.n, self.k))  # (a, b) of every stage; v_0 = 1
        self.diagonal = np.arange(self.n)

    def __call__(self, y, lam):
        n, x, i = self.n, self.x, self.diagonal
        x[0, 1:] = y[:-1]
        x[1] = y
        cost, da, db, daa, dab, dbb = (out.reshape(n, self.k) * self.scale for out in
                                       self.fun(x.reshape(2, -1).T, self.stage_data.T))
        db[:-1] += da[1:]  # v_n closes stage n and opens stage n + 1
        hess = np.zeros((n, n, self.k))
        hess[i, i] = dbb
        hess[i[:-1], i[:-1]] += daa[1:]
        hess[i[:-1], i[1:]] = hess[i[1:], i[:-1]] = dab[1:]
        return cost.sum(0), db, self.offset + self._rows.product(y), self.jac, hess

    def rows(self, jac):
        """The rows' constant Jacobian as :class:`_Rows`."""
        return self._rows


def clear_cache() -> None:
    """Drop the cached evaluators."""
    _EVALUATORS.clear()


def _finite(*arrays):
    """Problems (last axis) whose entries in every array are finite."""
    ok = None
    for a in arrays:
        fin = np.isfinite(a).all(axis=tuple(range(a.ndim - 1)))
        ok = fin if ok is None else ok & fin
    return ok


def _dual_step(lam, dlam):
    """Largest step in [0, 1] keeping lam + step dlam >= 0 (per problem)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(dlam < 0.0, -lam / dlam, np.inf)
    return np.minimum(1.0, ratio.min(0))


def _residual(grad, g, rows, lam, t):
    """Stationarity and centrality residuals (grad f + J^T lam, -lam g - 1/t)."""
    return grad + rows.transposed_product(lam), -lam * g - 1.0 / t


def _norm(dual, cent):
    return np.sqrt((dual ** 2).sum(0) + (cent ** 2).sum(0))


def _solve(a, b):
    """x with a x = b for every problem: a (n, n, K), b (n, K).

    Gaussian elimination without pivoting, backward stable on the symmetric positive
    definite systems of the iteration (the barrier term J^T diag(lam / -g) J is positive
    definite: the alpha rows alone have full column rank); one vector operation over
    the problems per entry.
    """
    a, b = a.copy(), b.copy()
    n = b.shape[0]
    for j in range(n - 1):
        factor = a[j + 1:, j] / a[j, j]
        a[j + 1:, j + 1:] -= factor[:, None] * a[j, j + 1:]
        b[j + 1:] -= factor * b[j]
    x = np.empty_like(b)
    for j in range(n - 1, -1, -1):
        x[j] = (b[j] - (a[j, j + 1:] * x[j + 1:]).sum(0)) / a[j, j]
    return x


def solve_program(form, data, y0, max_iter=MAX_ITER, tol=TOLERANCE) -> Solution:
    """Solve the convex program of ``form`` for K problems at once.

    The primal-dual interior-point method of Boyd and Vandenberghe (Convex Optimization,
    Sec. 11.7): from a strictly feasible start, Newton steps on the modified KKT
    conditions grad f + J^T lam = 0, -lam g = 1/t with t = mu m / eta (eta = -g . lam, the
    surrogate duality gap; mu = 30), a backtracking line search that keeps lam >= 0, g < 0 and the
    closed form finite and decreases the residual norm. Every array holds the problems
    on its last axis, so that each step is a short list of vector operations over them
    (the Newton systems solved by :func:`_solve`).

    Parameters
    ----------
    form : ConvexForm
    data : ndarray, shape (K, len(kkt data) + N)
        Each problem's data row (:func:`recopt.optimizer.kkt.data_rows`).
    y0 : ndarray, shape (K, ny)
        Start; a problem whose start is not strictly feasible (g < 0 in every row) is
        not solved (``converged`` False).
    max_iter : int
        Iteration bound.
    tol : float
        Stopping tolerance of eta and of the stationarity residual (scaled objective);
        the latter is judged against the larger of tol and what rounding y to double
        precision leaves (|H_ii| eps |y_i|, 16 unit roundoffs).

    Returns
    -------
    Solution
    """
    k = data.shape[0]
    y = np.array(y0, dtype=float).T.copy()
    with np.errstate(all="ignore"):
        f, _, g, jac = _Evaluator(form, data, "first")(y.T)  # the start's multipliers need g
        g, jac = g.T, jac.transpose(1, 2, 0)
        alive = _finite(f, g, jac) & (g < 0.0).all(0)
        ev = _Stages(form, data, y, g, jac) if k > 1 and _stagewise(form) else \
            _Whole(form, data)
        m = g.shape[0]
        lam = np.where(alive, 1e-2 / np.maximum(-g, 1e-300), 1.0)
        f, grad, g, jac, hess = ev(y, lam)
        rows = ev.rows(jac)
        alive &= _finite(f, grad, g, hess) & rows.finite
        iterations = np.zeros(k, dtype=int)
        converged = np.zeros(k, dtype=bool)
        diagonal = np.arange(y.shape[0])
        for _ in range(max_iter + 1):
            eta = -(g * lam).sum(0)
            t = BARRIER_FACTOR * m / np.maximum(eta, 1e-300)
            dual, cent = _residual(grad, g, rows, lam, t)
            # stationarity is resolved down to what rounding y alone leaves,
            # |H_ii| eps |y_i| (far below tol unless an alpha is near ALPHA_MAX, where the
            # stage costs are steep)
            floor = ROUNDING * np.abs(hess[diagonal, diagonal] * y).max(0)
            converged |= alive & (eta <= tol) & (np.abs(dual).max(0) <= np.maximum(tol, floor))
            work = alive & ~converged
            if not work.any() or iterations.max() >= max_iter:
                break
            iterations += work
            inv_g = 1.0 / np.where(work, g, -1.0)
            hmat = rows.plus_gram(hess, -lam * inv_g)
            hmat[diagonal, diagonal] += 1e-14 * (1.0 + np.abs(hmat[diagonal, diagonal]).max(0))
            # finished problems take no step (whatever their system gives)
            dy = np.where(work, _solve(hmat, -dual - rows.transposed_product(cent * inv_g)),
                          0.0)
            dlam = np.where(work, (cent - lam * rows.product(dy)) * inv_g, 0.0)
            step = np.where(work, 0.99 * _dual_step(lam, dlam), 0.0)
            before = _norm(dual, cent)
            for _ in range(_MAX_HALVINGS):
                y_t = y + step * dy
                lam_t = lam + step * dlam
                out = ev(y_t, lam_t)
                rows_t = ev.rows(out[3])
                d_t, c_t = _residual(out[1], out[2], rows_t, lam_t, t)
                ok = _finite(out[0], out[1], out[2], out[4]) & rows_t.finite & \
                    (out[2] < 0.0).all(0) & (_norm(d_t, c_t) <= (1.0 - 0.01 * step) * before)
                bad = work & ~ok
                if not bad.any():
                    break
                step = np.where(bad, 0.5 * step, step)
            else:
                alive &= ~bad
            keep = ~(work & alive)
            y = np.where(keep, y, y_t)
            lam = np.where(keep, lam, lam_t)
            f, grad, g, jac, hess = (old if new is old else np.where(keep, old, new)
                                     for old, new in zip((f, grad, g, jac, hess), out))
            rows = ev.rows(jac)
    return Solution(y=np.ascontiguousarray(y.T), lam=np.ascontiguousarray(lam.T), f=f,
                    iterations=iterations, converged=converged)


# ---------------------------------------------------------------------------
# Columns of problems: start, solve, re-evaluate, re-check, certify
# ---------------------------------------------------------------------------


@dataclass
class ManyResult:
    """Optimal designs of many problems (one entry per problem in every array).

    Attributes
    ----------
    objective : str
    status : ndarray of str
        "optimal"; "infeasible" (converged and certified: the smallest value reachable
        misses the objective's own limit); "not_converged" (no answer: never feasible);
        "unsupported" (:func:`optimize_columns` only: a structure outside the convex forms).
    success : ndarray of bool
        Converged and every constraint met in the re-evaluated stage table.
    value : ndarray
        z_N [ft] or t_N [s] of the re-evaluated design (NaN without an answer).
    alpha, q_disreef : ndarray, shape (K, N_max)
        Per-stage alpha [-] and q_DRn [psf] (NaN beyond a problem's N).
    stages : ndarray of int
        N of each problem.
    total_time, altitude_loss, cutter_time : ndarray
        t_N [s], z_N [ft] and the longest reefing cutter delay [s] of the design.
    certified : ndarray of float
        1.0 / 0.0: the duality gap certifies / contradicts the value; NaN: not checked
        or not decided.
    gap : ndarray
        Relative duality gap (value - bound) / max(|value|, floor).
    iterations : ndarray of int
    solver : ndarray of str
        "interior", or the solver :func:`recopt.optimizer.optimize` used for a problem the
        batch path does not cover (:func:`optimize_many` only).
    elapsed : float
        Wall time of the call [s].
    """

    objective: str
    status: np.ndarray
    success: np.ndarray
    value: np.ndarray
    alpha: np.ndarray
    q_disreef: np.ndarray
    stages: np.ndarray
    total_time: np.ndarray
    altitude_loss: np.ndarray
    cutter_time: np.ndarray
    certified: np.ndarray
    gap: np.ndarray
    iterations: np.ndarray
    solver: np.ndarray
    elapsed: float = 0.0
    notes: list = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.status)

    @classmethod
    def empty(cls, objective, count, width):
        nan = np.full(count, np.nan)
        return cls(objective=objective, status=np.full(count, "not_converged", dtype=object),
                   success=np.zeros(count, bool), value=nan.copy(),
                   alpha=np.full((count, width), np.nan),
                   q_disreef=np.full((count, width), np.nan),
                   stages=np.zeros(count, int), total_time=nan.copy(),
                   altitude_loss=nan.copy(), cutter_time=nan.copy(), certified=nan.copy(),
                   gap=nan.copy(), iterations=np.zeros(count, int),
                   solver=np.full(count, "interior", dtype=object))

    def to_columns(self) -> dict:
        """Column name -> array (alpha_1 ... alpha_N per stage), e.g. for a DataFrame."""
        out = {"status": self.status, "success": self.success, "value": self.value,
               "stages": self.stages, "total_time": self.total_time,
               "altitude_loss": self.altitude_loss, "cutter_time": self.cutter_time,
               "certified": self.certified, "gap": self.gap, "iterations": self.iterations,
               "solver": self.solver}
        for n in range(self.alpha.shape[1]):
            out[f"alpha_{n + 1}"] = self.alpha[:, n]
        return out


def _column(value, count):
    if value is None:
        return None
    return np.broadcast_to(np.asarray(value, dtype=float), (count,)).copy()


def _stage_table(q0, alphas, cols, xs):
    return staging.stage_sequence(q0, list(alphas.T), cols["W"], cols["DLL"], list(xs.T),
                                  cols["rho"], cols["g"])


def _cutter_delays(seq, chutes):
    """Delay of the last reefed stage of each parachute stage (arrays over problems)."""
    out, first = [], 0
    for count in chutes:
        last = first + count - 1
        if count > 1:
            start = seq.t[first - 1] if first > 0 else 0.0
            out.append(seq.t[last - 1] - start)
        first = last + 1
    return out


def _within(value, limit, sense, rtol=FEASIBILITY_RTOL):
    """``value`` meets ``limit`` (sense "<=" or ">=") within rtol max(1, |limit|)."""
    slack = rtol * np.maximum(1.0, np.abs(limit))
    margin = limit - value if sense == "<=" else value - limit
    return np.isfinite(value) & (margin >= -slack)


def _recheck(seq, alphas, cols, chutes):
    """(every constraint met, only the objective's own limit missed) from the stage table.

    The constraints of :func:`recopt.procedure.design_constraints` for load-limited
    stages, judged with the optimizer's tolerance (:func:`recopt.optimizer.result.violated`).
    """
    ok = np.ones(len(cols["W"]), bool)
    for n in range(len(seq.alpha)):
        ok &= _within(seq.load[n], cols["DLL"], "<=")
        ok &= _within(alphas[:, n], 1.0 - 1e-6, "<=") & _within(alphas[:, n], 0.0, ">=")
        ok &= seq.drag_area[n] > 0.0
    first = 0
    for count in chutes:
        idx = range(first, first + count)
        for i, j in zip(idx[:-1], idx[1:]):
            ok &= _within(seq.drag_area[j], seq.drag_area[i], ">=")
        if count > 1 and cols.get("DAR") is not None:
            areas = np.array([seq.drag_area[i] for i in idx])
            ok &= _within(areas.min(0) / areas.max(0), cols["DAR"], ">=")
        first += count
    ok &= _within(seq.q_disreef[-1], cols["qF"], "<=")
    delays = _cutter_delays(seq, chutes)
    if cols.get("Tc") is not None and delays:
        ok &= _within(np.max(delays, axis=0), cols["Tc"], "<=")
    own = np.ones_like(ok)
    for key, value in (("Tmax", seq.t[-1]), ("Zmax", seq.z[-1])):
        if cols.get(key) is not None:
            own &= _within(value, cols[key], "<=")
    return ok, own


def optimize_columns(objective, stages_per_parachute, *, q0, final_q, weight,
                     design_limit_load, shock_factor, density, gravity,
                     min_drag_area_ratio=None, max_cutter_time=None, max_time=None,
                     altitude_limit=None, check=True, max_iter=MAX_ITER) -> ManyResult:
    """Optimal alphas of many load-limited problems of one structure, given as columns.

    Parameters
    ----------
    objective : {"altitude", "time"}
        Minimize z_N or t_N.
    stages_per_parachute : sequence of int
        The parachute assignment (its sum is N), the same for every problem.
    q0, final_q : float or array
        Deployment q_0 and the largest final q_F. [psf]
    weight, design_limit_load : float or array
        W_T and DLL. [lbf]
    shock_factor : float or array
        X_S: one value, one per stage (N,) or per problem and stage (K, N). [-]
    density : float or array
        rho. [slug/ft^3]
    gravity : float or array
        g. [ft/s^2]
    min_drag_area_ratio : float or array, optional
        DAR_min within each parachute stage. [-]
    max_cutter_time, max_time : float or array, optional
        Limits on the reefing cutter delays and on t_N. [s]
    altitude_limit : float or array, optional
        Largest z_N (the tighter of max_altitude_loss and ALT_0 - ALT_F). [ft]
    check : bool
        Certify every answer by the duality gap.
    max_iter : int
        Iteration bound of the interior point.

    Returns
    -------
    ManyResult
        Every problem "unsupported" when the structure is outside the convex forms
        (:func:`supported_form`).
    """
    t0 = time.perf_counter()
    chutes = tuple(int(c) for c in stages_per_parachute)
    n = sum(chutes)
    xs_in = np.asarray(shock_factor, dtype=float)
    sizes = [np.size(v) for v in (q0, final_q, weight, design_limit_load, density, gravity,
                                  min_drag_area_ratio, max_cutter_time, max_time,
                                  altitude_limit) if v is not None]
    k = max(sizes + [xs_in.shape[0] if xs_in.ndim == 2 else 1])
    xs = np.broadcast_to(xs_in if xs_in.ndim == 2 else xs_in.reshape(-1)[:n]
                         if xs_in.size > 1 else xs_in.reshape(1), (k, n)).astype(float)
    cols = {"q0": _column(q0, k), "qF": _column(final_q, k), "W": _column(weight, k),
            "DLL": _column(design_limit_load, k), "rho": _column(density, k),
            "g": _column(gravity, k), "DAR": _column(min_drag_area_ratio, k),
            "Tc": _column(max_cutter_time, k), "Tmax": _column(max_time, k),
            "Zmax": _column(altitude_limit, k)}
    out = ManyResult.empty(objective, k, n)
    out.stages[:] = n
    own_key = {"altitude": "Zmax", "time": "Tmax"}.get(objective)
    form = supported_form(objective, chutes, dar=cols["DAR"] is not None,
                          altitude_limit=cols["Zmax"] is not None and own_key != "Zmax",
                          time_limit=cols["Tmax"] is not None and own_key != "Tmax",
                          cutter_limit=cols["Tc"] is not None)
    if form is None:
        out.status[:] = "unsupported"
        out.elapsed = time.perf_counter() - t0
        return out
    p = form.power
    with np.errstate(all="ignore"):
        beta = cols["W"][:, None] * xs / cols["DLL"][:, None]
        a_eq = start_alpha(cols["q0"], cols["qF"], list(beta.T), ALPHA_MAX)
        start = _stage_table(cols["q0"], np.repeat(a_eq[:, None], n, 1), cols, xs)
        f_ref = np.asarray(start.z[-1] if objective == "altitude" else start.t[-1])
        f_ref = np.where(np.isfinite(f_ref) & (f_ref > 0.0), f_ref, 1.0)
        y0 = (np.column_stack(start.q_disreef) / cols["q0"][:, None]) ** p
        data = kkt.data_rows({"q_ref": cols["q0"], "rho": cols["rho"], "g": cols["g"],
                              "W": cols["W"], "DLL": cols["DLL"], "qF": cols["qF"],
                              "DAR": cols["DAR"] if cols["DAR"] is not None else 1.0,
                              "z_lim": 1.0, "t_lim": 1.0,
                              "c_lim": cols["Tc"] if cols["Tc"] is not None else 1.0,
                              "f_ref": f_ref, "alpha_max": ALPHA_MAX}, xs)
        sol = solve_program(form, data, y0, max_iter=max_iter)
        alphas, seq = _design(sol, cols, xs, p)
        feasible, own = _recheck(seq, alphas, cols, chutes)
        value = np.asarray(seq.z[-1] if objective == "altitude" else seq.t[-1], dtype=float)
        good = sol.converged & np.isfinite(value)
        out.success[:] = good & feasible & own
        out.status[:] = np.where(out.success, "optimal", "not_converged")
        if check:
            gap = _gap(form, data, seq, sol, cols, beta, f_ref, value, p)
            certified = np.where(np.abs(gap) <= CERTIFY_RTOL, 1.0,
                                 np.where(gap < -CERTIFY_RTOL, 0.0, np.nan))
            out.gap[:] = np.where(good, gap, np.nan)
            out.certified[:] = np.where(good & feasible, certified, np.nan)
            limit_only = good & feasible & ~own & (certified == 1.0)
            out.status[:] = np.where(limit_only, "infeasible", out.status)
        delays = _cutter_delays(seq, chutes)
        answered = good & feasible
        out.value[:] = np.where(answered, value, np.nan)
        out.alpha[:] = np.where(answered[:, None], alphas, np.nan)
        out.q_disreef[:] = np.where(answered[:, None], np.column_stack(seq.q_disreef), np.nan)
        out.total_time[:] = np.where(answered, seq.t[-1], np.nan)
        out.altitude_loss[:] = np.where(answered, seq.z[-1], np.nan)
        out.cutter_time[:] = np.where(answered, np.max(delays, axis=0) if delays else 0.0,
                                      np.nan)
    out.iterations[:] = sol.iterations
    out.elapsed = time.perf_counter() - t0
    return out


def _design(sol, cols, xs, power):
    """(alphas (K, N), re-evaluated stage table) of the interior point's q_DR0 .. q_DRN.

    Each alpha is Eq. (4) of its stage's three dynamic pressures; where the final-q row
    is active the last alpha is re-solved to end at q_F exactly (Eqs. 12, 18).
    """
    q0 = cols["q0"]
    q = q0[:, None] * np.maximum(sol.y, 0.0) ** (1.0 / power)
    q_start = np.column_stack([q0, q[:, :-1]])
    q_t = staging.terminal_q(cols["W"][:, None],
                             staging.load_limited_drag_area(q_start, cols["DLL"][:, None], xs))
    alphas = staging.alpha_from_q(q_start, q_t, q)
    final = staging.alpha_for_final_q(q_start[:, -1], q_t[:, -1], cols["qF"])
    at_final = q[:, -1] >= cols["qF"] * (1.0 - 1e-7)
    alphas[:, -1] = np.where(at_final, final, alphas[:, -1])
    alphas = np.clip(alphas, 0.0, ALPHA_MAX)
    return alphas, _stage_table(q0, alphas, cols, xs)


def _gap(form, data, seq, sol, cols, beta, f_ref, value, power):
    """Relative duality gap of each re-evaluated design with the interior point's lam."""
    y = (np.column_stack(seq.q_disreef) / cols["q0"][:, None]) ** power
    f, grad, g, jac = _Evaluator(form, data, "first")(y)
    box = kkt.box(form, y, cols["q0"], cols["qF"], ALPHA_MAX, beta)
    bound, _ = kkt.weak_duality_bound(f, grad, g, jac, sol.lam, y, box)
    return (value - bound * f_ref) / np.maximum(np.abs(value), 1e-12)


# ---------------------------------------------------------------------------
# Problems: grouped by structure, the rest through optimize()
# ---------------------------------------------------------------------------


def _assignment(problem, n, objective, stages_per_parachute):
    """Stages per parachute stage as :func:`recopt.optimizer.optimize` chooses them."""
    from recopt.optimizer.baseline import baseline_design
    from recopt.optimizer.formulation import parachute_assignment

    if stages_per_parachute is not None:
        return tuple(stages_per_parachute)
    spp = problem.design.stages_per_parachute
    if spp is not None and sum(spp) == n:
        return tuple(spp)
    if problem.max_parachute_stages == 1 or problem.min_drag_area_ratio is None:
        return (n,)
    base = baseline_design(problem, n, objective, False, None, False)
    return parachute_assignment(problem, n, base.stages_per_parachute)


def _columns_of(problems, n):
    def col(name):
        return np.array([getattr(p, name) for p in problems], dtype=float)

    def optional(values):
        if all(v is None for v in values):
            return None
        return np.array([np.nan if v is None else v for v in values], dtype=float)

    return dict(q0=col("deployment_q"), final_q=col("final_q"), weight=col("weight"),
                design_limit_load=col("design_limit_load"),
                shock_factor=np.array([p.shock_factors(n) for p in problems], dtype=float),
                density=col("density"), gravity=col("gravity"),
                min_drag_area_ratio=optional([p.min_drag_area_ratio for p in problems]),
                max_cutter_time=optional([p.max_cutter_time for p in problems]),
                max_time=optional([p.max_time for p in problems]),
                altitude_limit=optional([p.altitude_limit for p in problems]))


def _structure_key(problem, n, chutes):
    """What decides the form: N, assignment and which limits exist (None: unsupported)."""
    if problem.payload_drag_area != 0.0 or problem.final_drag_area is not None or \
            problem.computed_shock_factor:
        return None
    return (n, chutes, problem.min_drag_area_ratio is not None,
            problem.max_cutter_time is not None, problem.max_time is not None,
            problem.altitude_limit is not None)


def optimize_many(problems, objective="altitude", stages=None, stages_per_parachute=None,
                  check=True, max_iter=MAX_ITER, fallback=True, others=True) -> ManyResult:
    """Optimal alphas of many problems: the batch interior point where it applies.

    Problems with load-limited stages, no payload drag, no existing canopy and limits
    convex in the objective's coordinates are grouped by structure (N, parachute
    assignment, which limits exist) and each group is solved at once
    (:func:`optimize_columns`); every other problem, and with ``fallback`` every one the
    interior point leaves ``not_converged``, is solved by :func:`recopt.optimizer.optimize`
    (FATROP / IPOPT; ``solver`` then names its solver).

    Parameters
    ----------
    problems : sequence of Problem
    objective : {"altitude", "time"}
    stages : int, optional
        N of every problem; default each problem's as in :func:`recopt.optimizer.optimize`
        (``[design] operating_stages``, else the fewest that reach q_F).
    stages_per_parachute : sequence of int, optional
        One assignment for every problem; default each problem's, as ``optimize`` does.
    check : bool
        Certify every answer (the duality gap; ``optimize``'s default check for the rest).
    max_iter : int
        Iteration bound of the interior point.
    fallback : bool
        Solve the problems the interior point does not converge on (no strictly feasible
        equal-alpha start, or infeasible) by ``optimize()`` instead of reporting them
        ``not_converged``.
    others : bool
        Solve the problems outside the batch forms by ``optimize()``; False leaves them
        "unsupported" (for a caller that solves them its own way).

    Returns
    -------
    ManyResult
        One entry per problem, in order.
    """
    from recopt.optimizer.formulation import default_stages
    from recopt.procedure import check_stage_count

    if objective not in MANY_OBJECTIVES:
        raise ProblemError("objective", objective, "the batch optimizer minimizes "
                           f"{' or '.join(MANY_OBJECTIVES)}")
    if not is_whole(max_iter) or not 1 <= max_iter <= MAX_ITER_LIMIT:
        raise ProblemError("max_iter", max_iter, f"a whole number from 1 to {MAX_ITER_LIMIT:,}")
    t0 = time.perf_counter()
    try:
        problems = list(problems)
    except TypeError:
        raise ProblemError("problems", problems, "a sequence of Problem (one problem: "
                           "[problem])") from None
    problems = [check_problem(p, f"problems[{i}]") for i, p in enumerate(problems)]
    stages = check_stage_count(stages, "stages")
    counts = [stages if stages is not None else default_stages(p, objective)
              for p in problems]
    groups: dict = {}
    rest, unsupported = [], []
    for i, (p, n) in enumerate(zip(problems, counts)):
        chutes = _assignment(p, n, objective, stages_per_parachute) \
            if _structure_key(p, n, (n,)) is not None else None
        key = None if chutes is None else _structure_key(p, n, chutes)
        form = None if key is None else supported_form(
            objective, chutes, dar=key[2], cutter_limit=key[3],
            time_limit=key[4] and objective != "time",
            altitude_limit=key[5] and objective != "altitude")
        if form is None:
            if others:
                rest.append(i)
            else:
                unsupported.append(i)
        else:
            groups.setdefault(key, []).append(i)
    out = ManyResult.empty(objective, len(problems), max(counts, default=0))
    out.stages[:] = counts
    out.status[unsupported] = "unsupported"
    for key, idx in groups.items():
        n, chutes = key[0], key[1]
        part = optimize_columns(objective, chutes, check=check, max_iter=max_iter,
                                **_columns_of([problems[i] for i in idx], n))
        _scatter(out, idx, part, n)
        if fallback:
            rest += [i for i, status in zip(idx, part.status) if status == "not_converged"]
    for i in rest:
        _scatter_one(out, i, problems[i], objective, counts[i], stages_per_parachute, check)
    out.elapsed = time.perf_counter() - t0
    return out


def _scatter(out, idx, part, n):
    idx = np.asarray(idx)
    for name in ("status", "success", "value", "total_time", "altitude_loss", "cutter_time",
                 "certified", "gap", "iterations", "solver"):
        getattr(out, name)[idx] = getattr(part, name)
    out.alpha[idx, :n] = part.alpha
    out.q_disreef[idx, :n] = part.q_disreef


def _scatter_one(out, i, problem, objective, n, stages_per_parachute, check):
    from recopt.optimizer.solve import optimize

    r = optimize(problem, objective, stages=n, stages_per_parachute=stages_per_parachute,
                 check=check, diagnose=False)
    d = r.design
    answered = r.x is not None and math.isfinite(r.value)
    out.status[i] = r.status
    out.success[i] = r.success
    out.value[i] = r.value
    out.solver[i] = r.solver
    out.iterations[i] = r.iterations
    out.certified[i] = math.nan if r.certified is None else float(r.certified)
    out.gap[i] = (r.check or {}).get("gap", math.nan)
    if answered and r.success:
        out.alpha[i, :n] = d.stages.alpha
        out.q_disreef[i, :n] = d.stages.q_disreef
        out.total_time[i], out.altitude_loss[i] = d.total_time, d.altitude_loss
        out.cutter_time[i] = d.cutter_time
