"""A duality-gap certificate of a staging optimum, in the coordinates where it is convex.

For load-limited stages without payload drag or an existing final canopy (the cases of
:func:`recopt.globalcheck.convex.convex_optimum`), the staging problem is convex in known
coordinates (docs/certificate.md): the altitude loss in v = q / q_ref, the total time
and every cutter delay in v = u / u_ref = sqrt(q / q_ref) (u = sqrt(2 q / rho)), and the
staging constraints are linear in either. A local optimum of the NLP, mapped into those
coordinates, is then checked by weak duality, without a second solver:

For any multipliers lam >= 0 the Lagrangian L(y) = f(y) + lam . g(y) is convex, so every
feasible y' in a box B that holds all feasible points obeys

    f(y') >= L(y') >= L(y) + grad L(y) . (y' - y) >= L(y) + min over B of grad L(y) . (y' - y)

and the right side, LB, is a lower bound of the convex program's optimum (of the
problem's, too: the program leaves out only limits that are not convex in its
coordinates, a relaxation). The value of the NLP's re-evaluated design minus LB is the
certified gap. The multipliers are recovered at the point by least squares on the
active constraints' gradients (clipped to lam >= 0): any lam >= 0 gives a valid bound,
good ones give a tight one.

The functions are the closed form of :func:`recopt.core.staging.stage_sequence` traced in
CasADi (exact derivatives); one CasADi Function per structure is built and cached, the
problem data are its parameters.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from recopt.core import staging
from recopt.optimizer.constants import OBJECTIVE_KINDS
from recopt.units import Message, Quantity
from recopt.util import buildcache

__all__ = ["ConvexForm", "Certificate", "kkt_certificate", "convex_form_applies",
           "MANY_OBJECTIVES", "supported_form", "clear_cache", "functions", "data_names",
           "verdict", "judgement", "data_rows", "problem_data", "box", "weak_duality_bound"]

#: problem data passed to the cached CasADi Function, in this order (then X_S per stage)
_DATA = ("q_ref", "rho", "g", "W", "DLL", "qF", "DAR", "z_lim", "t_lim", "c_lim",
         "f_ref", "alpha_max")
#: scaled constraint value above which a constraint enters the multiplier fit
_ACTIVE = 1e-6
_CACHE: dict = {}
_BUFFERS: dict = {}


def clear_cache() -> None:
    """Drop every cached certificate Function."""
    _CACHE.clear()
    _BUFFERS.clear()


class ConvexForm(NamedTuple):
    """Structure of one convex program (the cache key of its Function).

    Attributes
    ----------
    stages : int
        N.
    objective : str
        "altitude", "time", "cutter_time" or "q0".
    space : str
        "q" (v = q / q_ref) or "u" (v = sqrt(q / q_ref)).
    chutes : tuple of int
        Stages per parachute stage.
    dar : bool
        A minimum drag-area ratio is given.
    altitude_limit, time_limit, cutter_limit : bool
        The limits convex in ``space`` that are present (altitude in q, time and cutter
        delays in u).
    """

    stages: int
    objective: str
    space: str
    chutes: tuple
    dar: bool
    altitude_limit: bool
    time_limit: bool
    cutter_limit: bool

    @property
    def power(self) -> float:
        """v = (q / q_ref) ** power."""
        return 1.0 if self.space == "q" else 0.5

    @property
    def free_q0(self) -> bool:
        """q0 is a variable (objective q0): y = (v_0, v_1, ..., v_N)."""
        return self.objective == "q0"

    @property
    def epigraph(self) -> bool:
        """y ends with tau, the bound of every cutter delay (objective cutter_time)."""
        return self.objective == "cutter_time"

    def blocks(self):
        """(first, last) 0-based stage index of each parachute stage."""
        out, start = [], 0
        for count in self.chutes:
            out.append((start, start + count - 1))
            start += count
        return out


class Certificate(NamedTuple):
    """Outcome of :func:`kkt_certificate`.

    Attributes
    ----------
    certified : bool or None
        True: the value lies within ``rtol`` of the proven bound. False: the value is
        better than the proven bound by more than ``rtol`` (the value and the program
        disagree). None: the bound is too loose to decide (a wrong point, or an active
        limit the convex program leaves out); nothing is claimed.
    value : float
        The objective judged (z_N [ft], t_N [s], cutter time [s] or q0 [psf]).
    bound : float
        Proven lower bound of the minimum (upper bound of the largest q0), same units.
    gap : float
        (value - bound) / scale, scale = max(|value|, floor) (for q0: bound - value).
    space : str
        The coordinates of the program ("q" or "u"; "q+u" for q0 with both kinds).
    stationarity : float
        Largest |d L / d y| of the fitted multipliers at the point.
    multipliers : dict
        Constraint name -> lam (of the fit, scaled constraints).
    message : str
    """

    certified: bool | None
    value: float
    bound: float
    gap: float
    space: str
    stationarity: float
    multipliers: dict
    message: str


#: objectives the batch optimizer solves (minimized in their convex coordinates)
MANY_OBJECTIVES = ("altitude", "time")


def supported_form(objective, stages_per_parachute, *, dar, altitude_limit, time_limit,
                   cutter_limit, payload_drag_area=0.0, canopy=False):
    """The :class:`~recopt.optimizer.kkt.ConvexForm` the batch optimizer solves, or None.

    Parameters
    ----------
    objective : str
    stages_per_parachute : sequence of int
    dar : bool
        A minimum drag-area ratio is given.
    altitude_limit, time_limit, cutter_limit : bool
        Which limits the problem has besides the objective's own (an altitude limit for
        objective "altitude" and a time limit for "time" are left out: they cannot change
        the minimum and are judged afterwards).
    payload_drag_area : float
        (C_D S)_M/S [ft^2]; the forms need 0.
    canopy : bool
        An existing final canopy (not convex).

    Returns
    -------
    ConvexForm or None
        None unless every constraint is convex in the objective's coordinates: altitude
        with no time or cutter limit, time with no altitude limit.
    """
    chutes = tuple(int(c) for c in stages_per_parachute)
    n = sum(chutes)
    if objective not in MANY_OBJECTIVES or payload_drag_area != 0.0 or canopy or n < 1:
        return None
    cutter_limit = bool(cutter_limit) and n > 1
    if objective == "altitude":
        if time_limit or cutter_limit:
            return None
        return ConvexForm(stages=n, objective=objective, space="q", chutes=chutes,
                              dar=bool(dar), altitude_limit=False, time_limit=False,
                              cutter_limit=False)
    if altitude_limit:
        return None
    return ConvexForm(stages=n, objective=objective, space="u", chutes=chutes,
                          dar=bool(dar), altitude_limit=False, time_limit=False,
                          cutter_limit=cutter_limit)


def convex_form_applies(problem, objective: str, free_area: bool, free_q0: bool,
                        canopy: bool) -> str | None:
    """Why the convex forms do not apply (a sentence), or None when they do."""
    if objective not in ("altitude", "time", "cutter_time", "q0"):
        return f"objective {objective!r} is not convex in q or sqrt q"
    if free_area:
        return "free drag areas fall outside the convex forms"
    if free_q0 and objective != "q0":
        return "q0 free with another objective falls outside the convex forms"
    if canopy or problem.final_drag_area is not None:
        return "an existing final canopy makes the last stage's cost non-convex"
    if problem.payload_drag_area != 0.0:
        return "payload drag makes q_T / q_DR(n-1) depend on q (not convex)"
    return None


def _forms(problem, objective, chutes):
    z_lim, t_lim, c_lim = _limits(problem)
    common = dict(stages=sum(chutes), objective=objective, chutes=tuple(chutes),
                  dar=problem.min_drag_area_ratio is not None)
    q_form = ConvexForm(space="q", altitude_limit=z_lim is not None, time_limit=False,
                        cutter_limit=False, **common)
    u_form = ConvexForm(space="u", altitude_limit=False, time_limit=t_lim is not None,
                        cutter_limit=c_lim is not None and sum(chutes) > 1, **common)
    if objective == "altitude":
        return [q_form]
    if objective in ("time", "cutter_time"):
        return [u_form]
    forms = ([q_form] if z_lim is not None else []) + \
        ([u_form] if t_lim is not None or c_lim is not None else [])
    return forms or [q_form]


def _limits(p):
    return p.altitude_limit, p.max_time, p.max_cutter_time


class _Functions:
    """The CasADi Functions of one form and its constraint names (rows of g).

    ``first`` is built (or loaded from the build cache) with the form; ``hess`` and
    ``every`` hold the Hessian, most of the form's instructions, and are built (or
    loaded) on first use: a duality gap that the first multipliers close never needs
    them, so a process that only certifies neither builds nor stores them.
    """

    def __init__(self, form, first, names):
        self.form = form
        self.first = first  #: (y, data) -> (f, grad f, g, jac g)
        self.names = names
        self._second = None

    @property
    def hess(self):
        """(y, lam, data) -> Hessian of the Lagrangian."""
        return self._second_order()[0]

    @property
    def every(self):
        """(y, lam, data) -> (f, grad f, g, jac g, Hessian): one call per step."""
        return self._second_order()[1]

    def _second_order(self):
        if self._second is None:  # two threads may both build it: the same Functions
            self._second = buildcache.built("kkt_second_order", self.form,
                                            lambda: _build_second_order(self.form))
        return self._second


def _trace(form: ConvexForm):
    """(y, data, lam symbols, [f, grad f, g, jac g], constraint names) of the form's
    program, the closed form traced in CasADi."""
    import casadi as ca

    n = form.stages
    ny = n + (1 if form.free_q0 else 0) + (1 if form.epigraph else 0)
    y = ca.SX.sym("y", ny)
    d = ca.SX.sym("d", len(_DATA) + n)
    sym = _Symbols(form, y, d)
    rows = _Rows()
    delays = _staging_rows(form, sym, rows)
    _limit_rows(form, sym, delays, rows)
    f = _objective(form, sym, delays, rows)
    gv = ca.vertcat(*rows.exprs)
    lam = ca.SX.sym("lam", gv.shape[0])
    parts = [ca.densify(e) for e in (f, ca.gradient(f, y), gv, ca.jacobian(gv, y))]
    return y, d, lam, parts, rows.names


def _build(form: ConvexForm):
    """(the form's ``first`` Function, its constraint names)."""
    import casadi as ca

    y, d, _, parts, names = _trace(form)
    return ca.Function("recopt_kkt", [y, d], parts), names


def _build_second_order(form: ConvexForm):
    """(the form's ``hess`` Function, its ``every`` Function)."""
    import casadi as ca

    y, d, lam, parts, _ = _trace(form)
    f, gv = parts[0], parts[2]
    hessian = ca.densify(ca.hessian(f + ca.dot(lam, gv), y)[0])
    hess = ca.Function("recopt_kkt_hess", [y, lam, d], [hessian])
    every = ca.Function("recopt_kkt_all", [y, lam, d], parts + [hessian])
    return hess, every


class _Symbols:
    """The symbols of one form's program: data, coordinates v_0..v_N, q and the closed form.

    ``datum`` maps each :data:`_DATA` name to its symbol, ``xs`` holds X_S of each stage,
    ``v`` the coordinates (v_0 = 1 unless q0 is free), ``seq`` the stage sequence of
    :func:`recopt.core.staging.stage_sequence` with alpha_n from Eq. (4).
    """

    def __init__(self, form, y, d):
        import casadi as ca

        n = form.stages
        self.y = y
        self.datum = {name: d[i] for i, name in enumerate(_DATA)}
        self.xs = [d[len(_DATA) + k] for k in range(n)]
        shift = 1 if form.free_q0 else 0
        self.v = ([y[0]] if form.free_q0 else [ca.SX(1.0)]) + [y[k + shift] for k in range(n)]
        dat = self.datum
        q = [dat["q_ref"] * vk ** (1.0 / form.power) for vk in self.v]
        alphas = []
        for k in range(n):
            area = staging.load_limited_drag_area(q[k], dat["DLL"], self.xs[k])
            alphas.append(staging.alpha_from_q(q[k], staging.terminal_q(dat["W"], area),
                                               q[k + 1]))
        self.seq = staging.stage_sequence(q[0], alphas, dat["W"], dat["DLL"], self.xs,
                                          dat["rho"], dat["g"])


class _Rows:
    """The program's rows g <= 0 and their names, in order."""

    def __init__(self):
        self.exprs, self.names = [], []

    def add(self, expr, name):
        self.exprs.append(expr)
        self.names.append(name)


def _staging_rows(form, sym, rows):
    """q_F, the alpha bounds, growing areas and the DAR (all linear in v); returns the
    (parachute stage, cutter delay) of every parachute stage with reefed stages."""
    p, dat, v, xs = form.power, sym.datum, sym.v, sym.xs
    n = form.stages
    rows.add(v[n] - (dat["qF"] / dat["q_ref"]) ** p, "final_q")
    for k in range(n):
        beta = dat["W"] * xs[k] / dat["DLL"]
        floor = beta + (1.0 - dat["alpha_max"]) * (1.0 - beta)
        rows.add(v[k + 1] - v[k], f"alpha_min_{k + 1}")
        rows.add(floor ** p * v[k] - v[k + 1], f"alpha_max_{k + 1}")
    delays = []
    for m, (first, last) in enumerate(form.blocks(), start=1):
        for k in range(first, last):
            rows.add(xs[k + 1] ** p * v[k + 1] - xs[k] ** p * v[k],
                     f"increasing_drag_area_{k + 2}")
        if last > first and form.dar:
            rows.add(dat["DAR"] ** p * xs[first] ** p * v[first] - xs[last] ** p * v[last],
                     f"min_drag_area_ratio_{m}")
        if last > first:
            start = sym.seq.t[first - 1] if first > 0 else 0.0
            delays.append((m, sym.seq.t[last - 1] - start))
    return delays


def _limit_rows(form, sym, delays, rows):
    """The limits convex in the form's coordinates (altitude, time, cutter delays)."""
    dat, seq = sym.datum, sym.seq
    if form.altitude_limit:
        rows.add(seq.z[-1] / dat["z_lim"] - 1.0, "max_altitude")
    if form.time_limit:
        rows.add(seq.t[-1] / dat["t_lim"] - 1.0, "max_time")
    if form.cutter_limit:
        for m, delay in delays:
            rows.add(delay / dat["c_lim"] - 1.0, f"max_cutter_time_{m}")


def _objective(form, sym, delays, rows):
    """The scaled objective (the cutter time's epigraph rows added to ``rows``)."""
    dat, seq, y = sym.datum, sym.seq, sym.y
    if form.objective == "altitude":
        return seq.z[-1] / dat["f_ref"]
    if form.objective == "time":
        return seq.t[-1] / dat["f_ref"]
    if form.epigraph:
        tau = y[y.shape[0] - 1]
        for m, delay in delays:
            rows.add(delay / dat["f_ref"] - tau, f"cutter_epigraph_{m}")
        return tau
    return -y[0]


def functions(form: ConvexForm) -> _Functions:
    """The cached CasADi Functions of ``form`` (built on first use)."""
    hit = _CACHE.get(form)
    if hit is None:
        hit = _CACHE[form] = _Functions(form, *buildcache.built("kkt", form,
                                                                lambda: _build(form)))
    return hit


def _buffer(form: ConvexForm, part: str):
    """One of the form's Functions for one point, through CasADi's buffer interface."""
    from recopt.optimizer.graph import BufferFunction

    key = (form, part)
    hit = _BUFFERS.get(key)
    if hit is None:
        hit = _BUFFERS[key] = BufferFunction(getattr(functions(form), part))
    return hit


def _point(form, design, q_ref, t_scale):
    """The design's q_DR0 .. q_DRN (and its cutter time) as the program's y."""
    p = form.power
    v = [(float(q) / q_ref) ** p for q in [design.q0] + list(design.stages.q_disreef)]
    y = v if form.free_q0 else v[1:]
    if form.epigraph:
        y = y + [max(design.cutter_time, 0.0) / t_scale]
    return np.array(y)


def box(form, y, q_ref, qf, alpha_max, beta, q0_range=None):
    """Bounds holding every feasible y' (and, for tau, every one as good as y).

    Works on one problem (``y`` of shape (ny,), ``beta`` (N,)) or many at once (leading
    axis of ``y``, ``beta``, ``q_ref`` and ``q0_range``'s entries: one per problem).
    """
    p = form.power
    y = np.asarray(y, dtype=float)
    ones = np.ones(y.shape[:-1] + (1,))
    if form.free_q0:
        v0_lo, v0_hi = ((np.asarray(q, dtype=float)[..., None] / np.asarray(q_ref)[..., None])
                        ** p * ones for q in q0_range)
    else:
        v0_lo = v0_hi = ones
    floors = (beta + (1.0 - alpha_max) * (1.0 - beta)) ** p
    lo = v0_lo * np.cumprod(floors, axis=-1)
    # from the top: v_N <= (q_F / q_ref)^p, and each alpha_max row v_k >= floor v_(k-1)
    # bounds v_(k-1) by v_k / floor; where q_F is barely reachable (every alpha near
    # alpha_max) this box is thin, so that a small stationarity residual costs little
    top = (np.asarray(qf, dtype=float) / np.asarray(q_ref, dtype=float))[..., None] ** p
    after = np.concatenate([np.cumprod(floors[..., ::-1], axis=-1)[..., ::-1],
                            np.ones(floors.shape[:-1] + (1,))], -1)
    chain = top / after
    hi = np.minimum(v0_hi, chain[..., 1:])
    if form.free_q0:
        lo = np.concatenate([v0_lo, lo], -1)
        hi = np.concatenate([np.minimum(v0_hi, chain[..., :1]), hi], -1)
    if form.epigraph:
        lo = np.concatenate([lo, 0.0 * ones], -1)
        hi = np.concatenate([hi, 2.0 * np.maximum(y[..., -1:], 1e-12)], -1)
    return lo, hi


def weak_duality_bound(f, grad, gval, jac, lam, y, box):
    """(lower bound of min f over the box, stationarity) of multipliers ``lam`` >= 0 at y.

    f + lam . g(y) + min over the box of (grad f + jac^T lam) . (y' - y) (module
    docstring). One problem (``jac`` of shape (m, ny)) or many (a leading axis on every
    argument).
    """
    r = grad + np.einsum("...mj,...m->...j", jac, lam)
    lo, hi = box
    linear = np.minimum(r * (lo - y), r * (hi - y)).sum(-1)
    stat = np.abs(r).max(-1) if r.shape[-1] else np.zeros(r.shape[:-1])
    return f + (lam * gval).sum(-1) + linear, stat


def _multipliers(grad, gval, jac):
    """lam >= 0 on the active rows minimizing |grad + jac^T lam| (a few active-set passes)."""
    active = np.flatnonzero(gval > -_ACTIVE)
    lam = np.zeros(len(gval))
    for _ in range(len(active) + 1):
        if len(active) == 0:
            break
        sol = np.linalg.lstsq(jac[active].T, -grad, rcond=None)[0]
        if (sol >= 0.0).all():
            lam[active] = sol
            break
        active = active[sol > 0.0]
    return lam


def _bound_at(form, data, y, box, lam=None):
    """(lower bound of min f, stationarity, lam, (grad, g, jac)) at y.

    ``lam``: multipliers to use (e.g. an interior-point solver's own); fitted at y when
    None.
    """
    f, grad, gval, jac = (o[0] for o in _buffer(form, "first")(y[None], data[None]))
    f, grad, gval = float(f[0, 0]), grad[:, 0], gval[:, 0]
    if lam is None:
        lam = _multipliers(grad, gval, jac)
    bound, stat = weak_duality_bound(f, grad, gval, jac, lam, y, box)
    return float(bound), float(stat), lam, (grad, gval, jac)


def _newton(y, lam, parts, hess):
    """One Newton step on the KKT equations of the constraints with lam > 0."""
    grad, gval, jac = parts
    act = np.flatnonzero(lam > 0.0)
    ny = len(y)
    kkt = np.zeros((ny + len(act), ny + len(act)))
    kkt[:ny, :ny] = hess
    kkt[:ny, ny:] = jac[act].T
    kkt[ny:, :ny] = jac[act]
    rhs = -np.concatenate([grad, gval[act]])
    step = np.linalg.lstsq(kkt, rhs, rcond=None)[0]
    return y + step[:ny]


def _bound(form, data, y, box, target, passes=3, lam_given=None):
    """Best proven lower bound of min f from y and up to ``passes`` Newton polishes.

    The bound holds at any point of the functions' domain, feasible or not: polishing
    the NLP's point (accurate in its own coordinates to the solver's tolerance) only
    tightens it. Stops once the bound is within ``target`` (f value, gap) of f.
    ``lam_given`` (multipliers of the program's rows, >= 0) is tried first, at y.
    """
    names = functions(form).names
    best, stat, lam_best = -math.inf, math.nan, np.zeros(len(names))
    f_value, tol = target
    for i in range(passes + 1):
        given = lam_given if i == 0 else None
        bound, s, lam, parts = _bound_at(form, data, y, box, given)
        if given is not None and not (f_value - bound <= tol):
            bound, s, lam, parts = _bound_at(form, data, y, box)
        if not math.isfinite(bound):
            break
        if bound > best:
            best, stat, lam_best = bound, s, lam
        if f_value - best <= tol or not (lam > 0.0).any():
            break
        hess = _buffer(form, "hess")(y[None], lam[None], data[None])[0][0]
        if not (np.isfinite(hess).all() and all(np.isfinite(a).all() for a in parts)):
            break
        y = _newton(y, lam, parts, hess)
    lam_named = {nm: float(v) for nm, v in zip(names, lam_best) if v > 0.0}
    return best, stat, lam_named


def data_rows(columns, shock_factors):
    """Data of the forms' CasADi Functions, one row per problem.

    ``columns``: :data:`_DATA` name -> value or array (one entry per problem);
    ``shock_factors``: X_S of each stage, shape (N,) or (K, N). Returns (K, len + N).
    """
    xs = np.atleast_2d(np.asarray(shock_factors, dtype=float))
    k = max([xs.shape[0]] + [np.size(columns[name]) for name in _DATA])
    cols = [np.broadcast_to(np.asarray(columns[name], dtype=float), (k,)) for name in _DATA]
    return np.column_stack(cols + [np.broadcast_to(xs, (k, xs.shape[1]))])


def data_names() -> tuple:
    """Names of the problem data the forms' Functions take, in order (then X_S per stage)."""
    return _DATA


def problem_data(problem, form, q_ref, f_ref, alpha_max):
    """The data row of ``problem`` for the Functions of ``form``.

    Parameters
    ----------
    problem : Problem
    form : ConvexForm
    q_ref : float
        Reference dynamic pressure of the coordinates (the design's q_0). [psf]
    f_ref : float
        Scale of the objective (the program minimizes f / f_ref), in its units.
    alpha_max : float
        Upper bound of every alpha. [-]

    Returns
    -------
    ndarray
        :func:`data_names` entries, then X_S of each stage.
    """
    z_lim, t_lim, c_lim = _limits(problem)
    vals = {"q_ref": q_ref, "rho": problem.density, "g": problem.gravity,
            "W": problem.weight, "DLL": problem.design_limit_load, "qF": problem.final_q,
            "DAR": problem.min_drag_area_ratio or 1.0, "z_lim": z_lim or 1.0,
            "t_lim": t_lim or 1.0, "c_lim": c_lim or 1.0, "f_ref": f_ref,
            "alpha_max": alpha_max}
    return np.array([float(vals[k]) for k in _DATA] +
                    [float(x) for x in problem.shock_factors(form.stages)])


def kkt_certificate(problem, design, objective, stages_per_parachute, alpha_max,
                    value=None, rtol=1e-6, floor=1e-12, q0_range=None,
                    multipliers=None) -> Certificate:
    """Certify a design as the global optimum of its convex staging program.

    Parameters
    ----------
    problem : Problem
        Load-limited stages, no payload drag, no existing canopy
        (:func:`convex_form_applies`).
    design : Design
        The point to judge: its q_DR0 .. q_DRN (and cutter time) are mapped into the
        convex coordinates.
    objective : {"altitude", "time", "cutter_time", "q0"}
    stages_per_parachute : sequence of int
    alpha_max : float
        Upper bound of every alpha, as in the NLP. [-]
    value : float, optional
        Objective value to judge (default the design's): z_N [ft], t_N [s], cutter time
        [s] or q0 [psf].
    rtol : float
        Relative gap that certifies.
    floor : float
        Smallest scale of the relative gap (the objective's unit in the NLP).
    q0_range : (float, float), optional
        Bounds of q0 [psf] for objective q0 (the NLP's); default (q_F, 64 q0).
    multipliers : dict, optional
        :class:`ConvexForm` -> multipliers of its rows for the unscaled objective (in
        objective units per unit of each scaled row; e.g. those of
        :mod:`recopt.optimizer.interior`), tried before fitting multipliers at the point.

    Returns
    -------
    Certificate
    """
    chutes = tuple(stages_per_parachute)
    n = sum(chutes)
    q_ref = float(design.q0)
    if q0_range is None:
        q0_range = (problem.final_q, 64.0 * problem.deployment_q)
    beta = np.array([problem.weight * x / problem.design_limit_load
                     for x in problem.shock_factors(n)])
    own = {"altitude": design.altitude_loss, "time": design.total_time,
           "cutter_time": design.cutter_time, "q0": design.q0}[objective]
    value = own if value is None else float(value)
    f_ref = max(abs(own), floor) if objective != "q0" else 1.0
    bounds, spaces = [], []
    stat, lam = 0.0, {}
    with np.errstate(all="ignore"):
        for form in _forms(problem, objective, chutes):
            t_scale = f_ref
            y = _point(form, design, q_ref, t_scale)
            bounds_box = box(form, y, q_ref, problem.final_q, alpha_max, beta, q0_range)
            data = problem_data(problem, form, q_ref, f_ref, alpha_max)
            if objective == "q0":
                target = (-((value / q_ref) ** form.power), 0.1 * rtol * form.power)
            else:
                target = (value / f_ref, 0.1 * rtol * max(abs(value), floor) / f_ref)
            given = (multipliers or {}).get(form)
            lb, s, lm = _bound(form, data, y, bounds_box, target,
                               lam_given=None if given is None else np.asarray(given) / f_ref)
            if objective == "q0":  # lb bounds -v0: q0 <= q_ref (-lb) ** (1 / power)
                lb = q_ref * max(-lb, 0.0) ** (1.0 / form.power)
            else:
                lb *= f_ref
            bounds.append(lb)
            spaces.append(form.space)
            stat, lam = max(stat, s), {**lam, **lm}
    bound = min(bounds) if objective == "q0" else max(bounds)
    return verdict(objective, value, own, bound, rtol, floor, "+".join(spaces), stat, lam)


def verdict(objective, value, own, bound, rtol, floor, space, stat, lam):
    """Judge ``value`` against the proven bound and the point's own (feasible) value.

    Parameters
    ----------
    objective : str
    value : float
        The value judged (objective units).
    own : float
        The value of the feasible point the bound was taken at.
    bound : float
        Proven lower bound of the minimum (upper bound of the largest q0).
    rtol, floor : float
        Relative gap that certifies, and the smallest scale of the gap.
    space : str
        The coordinates ("q", "u" or "q+u").
    stat : float
        Stationarity of the multipliers.
    lam : dict
        Row name -> multiplier.

    Returns
    -------
    Certificate
    """
    certified, case, gap, own_gap = judgement(objective, value, own, bound, rtol, floor)
    if case == "unbounded":
        return Certificate(certified, value, bound, gap, space, stat, lam,
                           "the bound is not finite (the point is outside the domain)")
    # the objective's own units, so that --units si shows the sentence in SI
    kind = OBJECTIVE_KINDS[objective]
    fields = dict(value=Quantity(value, kind), own=Quantity(own, kind),
                  bound=Quantity(bound, kind), rtol=rtol, gap=gap,
                  own_gap=max(own_gap, 0.0), space="q" if space == "q" else
                  "sqrt q" if space == "u" else "q and sqrt q")
    if case == "not optimal":
        text = Message("not optimal: the design reaches {own:.10g}, within {own_gap:.1e} of the "
                       "proven bound {bound:.10g}, better than {value:.10g}", **fields)
    elif case == "inconsistent":
        text = Message("inconsistent: {value:.10g} is better than the proven bound "
                       "{bound:.10g} (relative {neg_gap:.1e} > {rtol:g})", neg_gap=-gap,
                       **fields)
    elif case == "certified":
        text = Message("certified global: duality gap {pos_gap:.1e} <= {rtol:g} (value "
                       "{value:.10g}, bound {bound:.10g}, convex in {space})",
                       pos_gap=max(gap, 0.0), **fields)
    else:
        text = Message("not certified: duality gap {gap:.1e} > {rtol:g} (value {value:.10g}, "
                       "bound {bound:.10g})", **fields)
    return Certificate(certified, value, bound, gap, space, stat, lam, text)


def judgement(objective, value, own, bound, rtol, floor):
    """(certified, case, gap, own gap) of :func:`verdict`, without its sentence.

    ``case`` is "unbounded", "not optimal", "inconsistent", "certified" or "loose";
    ``certified`` True, False or None as :attr:`Certificate.certified`.
    """
    scale = max(abs(value), floor)
    sign = -1.0 if objective == "q0" else 1.0
    gap = sign * (value - bound) / scale
    own_gap = sign * (own - bound) / max(abs(own), floor)
    if not math.isfinite(gap):
        return None, "unbounded", gap, own_gap
    if sign * (value - own) / scale > rtol and own_gap <= rtol:
        return False, "not optimal", gap, own_gap
    if gap < -rtol:
        return False, "inconsistent", gap, own_gap
    if gap <= rtol:
        return True, "certified", gap, own_gap
    return None, "loose", gap, own_gap
