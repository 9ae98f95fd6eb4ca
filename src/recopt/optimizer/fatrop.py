"""The staging NLP as an optimal-control problem (multiple shooting) for FATROP.

States x_k = [ln(q_k/q_ref), t_k/t_ref, z_k/z_ref, t at the opening of the current
parachute stage/t_ref, ln(q at that opening/q_ref)] (and, for the cutter_time
objective, tau: the epigraph variable of the longest cutter delay, carried unchanged
from stage to stage), control u_k = w_k = -ln(1 - alpha_k); the dynamics are one stage
of :func:`recopt.core.staging.stage_sequence` (Eqs. 2-5, 51, 55, Appendix), with the
existing canopy's drag area (a data entry) as the last stage's where the structure has
one. Every constraint of the single-shooting NLP becomes stage-local: the cutter delay of
the last reefed stage of a parachute stage is t_k + dt_k - (its chute's opening time),
the DAR of a parachute stage compares the load-limited drag area at the chute's opening q
with the last stage's (load-limited at its q, or the canopy), the canopy's opening load
and terminal q are constraints of its stage, and the area growth into the canopy is a
constraint of the stage before it. Free drag areas are left to IPOPT (a control per stage
and constraints coupling neighbouring stages' areas: possible, not done).
"""

from __future__ import annotations

import math

from recopt.core import staging
from recopt.optimizer.constants import ALPHA_MAX, PAYLOAD_LOAD_MARGIN
from recopt.optimizer.formulation import (
    PARAM_INDEX,
    PARAM_NAMES,
    ConstraintInfo,
    Layout,
    Structure,
)
from recopt.procedure import Design

__all__ = ["BACKOFF", "OPTIONS", "SCALE_LIMIT", "DATA_RANGE", "data_in_range", "build",
           "supports", "initial_guess", "initial_violation", "clear_checks", "snap_final_q"]

BACKOFF = 3e-8  #: inequality back-off of the FATROP path (scaled constraints)
OCP_STATES = 5  # ln(q/q_ref), t/t_ref, z/z_ref, t at chute opening/t_ref, ln(q at opening)
#: FATROP options of every structure (solver_options add to them)
OPTIONS = {"print_time": False, "structure_detection": "auto", "fatrop.print_level": 0,
           "fatrop.tol": 1e-8, "debug": False, "fatrop.max_iter": 200,
           "show_eval_warnings": False}
#: largest scaled constraint violation at the initial guess that FATROP is given. The
#: rows are scaled to O(1) at the equal-alpha design, so a violation beyond this at the
#: start means data far outside that scaling (a canopy of 5.8e12 ft^2 starts 6e7 off),
#: on which FATROP's inertia correction is likely to loop until its time-out
#: (docs/theory.md); those go to IPOPT at once. A time saver, not the bound: that is
#: recopt.optimizer.watchdog
SCALE_LIMIT = 1e3
#: magnitudes of the NLP's data FATROP is given (zeros aside), for the same reason: an
#: air density of 1e308 slug/ft^3 starts within SCALE_LIMIT, but its Hessian of the
#: Lagrangian is NaN there; the bundled problems' data lie within 1.7e-3..6.4e4
DATA_RANGE = (1e-9, 1e9)


def supports(s: Structure) -> bool:
    """FATROP path: alpha (and q0) free; load-limited stages or the existing canopy last."""
    return not s.free_area


def state_count(s: Structure) -> int:
    """States per stage: the five above, plus tau (the cutter-time epigraph) for cutter_time."""
    return OCP_STATES + (1 if s.objective == "cutter_time" else 0)


class _Rows:
    """Constraint rows as they are added: expressions, equality flags, ConstraintInfo."""

    def __init__(self):
        self.g, self.equality, self.info = [], [], []

    def add(self, expr, info=None, equality=False):
        """One expression (rows: its length); ``info`` None for dynamics rows."""
        self.g.append(expr)
        self.equality.extend([equality] * expr.shape[0])
        self.info.extend([info] * expr.shape[0] if info is None else [info])


class _OCP:
    """The symbols of one structure's stage-wise NLP while it is being written."""

    def __init__(self, s: Structure, ca):
        self.s, self.ca = s, ca
        self.ns = state_count(s)
        self.data = ca.SX.sym("data", len(PARAM_NAMES) + s.n)
        self.xs = [ca.SX.sym(f"x{k}", self.ns) for k in range(s.n + 1)]
        self.us = [ca.SX.sym(f"u{k}", 1) for k in range(s.n)]
        self.chutes = list(s.chute_ranges())
        self.rows = _Rows()

    def par(self, name):
        """A data entry by name."""
        return self.data[PARAM_INDEX[name]]

    def shock(self, k):
        """X_S of stage k (0-based)."""
        return self.data[len(PARAM_NAMES) + k]

    def stage(self, k):
        """Dynamics of stage k and its local constraints."""
        ca, s, par = self.ca, self.s, self.par
        lq, t, z, tc, lqc = (self.xs[k][i] for i in range(OCP_STATES))
        alpha = 1.0 - ca.exp(-self.us[k][0])
        canopy_k = s.canopy and k == s.n - 1
        seq = staging.stage_sequence(par("q_ref") * ca.exp(lq), [alpha], par("W"), par("DLL"),
                                     [self.shock(k)], par("rho"), par("g"), par("payload"),
                                     [par("canopy")] if canopy_k else None)
        t_end = t + seq.dt[0] / par("t_ref")
        lq_end = ca.log(seq.q_disreef[0] / par("q_ref"))
        new_chute = any(ks[0] == k + 1 for ks in self.chutes)
        nxt = [lq_end, t_end, z + seq.dz[0] / par("z_ref"),
               t_end if new_chute else tc, lq_end if new_chute else lqc]
        if s.objective == "cutter_time":
            nxt.append(self.xs[k][OCP_STATES])  # tau is the same at every stage
        self.rows.add(self.xs[k + 1] - ca.vertcat(*nxt), equality=True)
        if not canopy_k:  # load-limited: its area is positive while q (C_D S)_M/S < DLL
            self.rows.add(par("q_ref") * ca.exp(lq) * par("payload") / par("DLL")
                          - (1.0 - PAYLOAD_LOAD_MARGIN),
                          ConstraintInfo(f"drag_area_{k + 1}", "drag_area",
                                         f"drag area, stage {k + 1} (must be above 0)", "area",
                                         k + 1))
        if k == 0:
            init = [t, z, tc, lqc - lq] + ([] if s.free_q0 else
                                           [lq - ca.log(par("q0") / par("q_ref"))])
            self.rows.add(ca.vertcat(*init), equality=True)
        if canopy_k:
            self._canopy(k, seq)
        if s.canopy and k == s.n - 2 and self._chute(k) == self._chute(s.n - 1):
            self.rows.add((seq.drag_area[0] - par("canopy")) / par("a_ref"),
                          ConstraintInfo(f"increasing_drag_area_{s.n}", "increasing_drag_area",
                                         f"drag area grows within parachute stage "
                                         f"{self._chute(k)} (stage {s.n} over stage "
                                         f"{s.n - 1})", "area", s.n))
        self._cutter(k, t_end - tc)
        self._dar(k, lqc, seq)

    def _chute(self, k):
        return next(m for m, ks in enumerate(self.chutes, start=1) if k in ks)

    def _canopy(self, k, seq):
        """The existing canopy: its opening load (Eq. 1) and q_T below its opening q."""
        par = self.par
        self.rows.add((seq.load[0] - par("DLL")) / par("DLL"),
                      ConstraintInfo(f"design_limit_load_{k + 1}", "design_limit_load",
                                     f"opening load, stage {k + 1}", "force", k + 1, "DLL"))
        self.rows.add((seq.q_terminal[0] - seq.q_start[0]) / seq.q_start[0],
                      ConstraintInfo(f"terminal_q_{k + 1}", "terminal_q",
                                     f"terminal q below opening (and disreef) q, stage {k + 1}",
                                     "pressure", k + 1))

    def _cutter(self, k, delay):
        """Cutter delay of the last reefed stage of a parachute stage (scaled by t_ref)."""
        s, par = self.s, self.par
        chute = [m for m, ks in enumerate(self.chutes, start=1) if len(ks) > 1 and ks[-2] == k]
        if not chute or not (s.cutter or s.objective == "cutter_time"):
            return
        m = chute[0]
        if s.objective == "cutter_time":
            self.rows.add(delay - self.xs[k][OCP_STATES],
                          ConstraintInfo(f"cutter_epigraph_{m}", "cutter_time",
                                         f"reefing cutter delay, stage {k + 1} (objective "
                                         "bound)", "time", k + 1))
        else:
            self.rows.add((delay * par("t_ref") - par("Tc")) / par("Tc"),
                          ConstraintInfo(f"max_cutter_time_{m}", "max_cutter_time",
                                         f"reefing cutter delay, stage {k + 1} (parachute "
                                         f"stage {m})", "time", k + 1, "Tc"))

    def _dar(self, k, lqc, seq):
        """DAR of the parachute stage that ends with stage k."""
        ends = [(m, ks) for m, ks in enumerate(self.chutes, start=1) if ks[-1] == k]
        if not ends or len(ends[0][1]) < 2 or not self.s.dar:
            return
        m, ks = ends[0]
        par = self.par
        a_first = staging.load_limited_drag_area(par("q_ref") * self.ca.exp(lqc), par("DLL"),
                                                 self.shock(ks[0]), par("payload"))
        self.rows.add(par("DAR") - a_first / seq.drag_area[0],
                      ConstraintInfo(f"min_drag_area_ratio_{m}", "min_drag_area_ratio",
                                     f"drag area ratio DAR, parachute stage {m}",
                                     "dimensionless", m, "DAR"))

    def terminal(self):
        """q_DRN <= q_F and the time and altitude limits on the last state."""
        s, par, ca = self.s, self.par, self.ca
        lq, t, z = self.xs[s.n][0], self.xs[s.n][1], self.xs[s.n][2]
        self.rows.add((par("q_ref") * ca.exp(lq) - par("qF")) / par("qF"),
                      ConstraintInfo("final_q", "final_q", "final dynamic pressure q_DRN",
                                     "pressure", None, "qF"))
        if s.tmax and s.objective != "time":
            self.rows.add((t * par("t_ref") - par("Tmax")) / par("Tmax"),
                          ConstraintInfo("max_time", "max_time", "total time t_N", "time",
                                         None, "Tmax"))
        if s.zmax and s.objective != "altitude":
            self.rows.add((z * par("z_ref") - par("Zmax")) / par("Zmax"),
                          ConstraintInfo("max_altitude", "max_altitude_loss",
                                         "altitude loss z_N (the tighter of max_altitude_loss "
                                         "and ALT_0 - ALT_F)", "length", None, "Zmax"))

    def objective(self):
        """The scaled objective on the states."""
        s, par = self.s, self.par
        t, z = self.xs[s.n][1], self.xs[s.n][2]
        if s.objective == "altitude":
            return z
        if s.objective == "time":
            return t
        if s.objective == "q0":
            return -self.xs[0][0]
        if s.objective == "cutter_time":
            return self.xs[0][OCP_STATES]
        return par("w_t") * t + par("w_z") * z

    def layout(self) -> Layout:
        stride, n = self.ns + 1, self.s.n
        cutter = self.s.objective == "cutter_time"
        return Layout(alpha=[k * stride + self.ns for k in range(n)], area={},
                      q0=0 if self.s.free_q0 else None, tau=None, size=n * stride + self.ns,
                      ocp=True, equality=self.rows.equality, stride=stride, states=self.ns,
                      tau_ocp=[k * stride + OCP_STATES for k in range(n + 1)] if cutter
                      else [])


def build(s: Structure):
    """(FATROP nlpsol, ConstraintInfo or None of each row, Layout), stage-wise x."""
    import casadi as ca

    ocp = _OCP(s, ca)
    for k in range(s.n):
        ocp.stage(k)
    ocp.terminal()
    x = []
    for k in range(s.n):
        x += [ocp.xs[k], ocp.us[k]]
    x.append(ocp.xs[s.n])
    nlp = {"x": ca.vertcat(*x), "p": ocp.data, "f": ocp.objective(),
           "g": ca.vertcat(*ocp.rows.g)}
    options = dict(OPTIONS, equality=ocp.rows.equality)
    options.update({k: v for k, v in s.options if not k.startswith("ipopt.")})
    solver = ca.nlpsol("recopt_fatrop_" + s.objective, "fatrop", nlp, options)
    return solver, ocp.rows.info, ocp.layout()


_CHECKS: dict = {}  # id(solver) -> (solver, its NLP function's buffer, trigger, f, g)


def clear_checks() -> None:
    """Drop the cached evaluators of :func:`initial_violation` (with the solver cache)."""
    _CHECKS.clear()


def data_in_range(data) -> bool:
    """True if every nonzero datum of the NLP lies within :data:`DATA_RANGE` in magnitude."""
    low, high = DATA_RANGE
    # a few dozen floats: a generator beats numpy's array set-up (NaN fails "> 0" and is
    # skipped, as zeros are)
    return all(low <= size <= high for size in map(abs, data) if size > 0.0)


def initial_violation(solver, x0, data, lbg, ubg) -> float:
    """Largest violation of the scaled constraint rows at ``x0`` (inf if any is not finite).

    One evaluation of the solver's NLP function (through a CasADi buffer: microseconds),
    the pre-check of :data:`SCALE_LIMIT`.
    """
    import numpy as np

    hit = _CHECKS.get(id(solver))
    if hit is None:
        oracle = solver.oracle()
        buf, trigger = oracle.buffer()
        f, g = np.zeros(1), np.zeros(oracle.size1_out(1))
        buf.set_res(0, memoryview(f))
        buf.set_res(1, memoryview(g))
        hit = _CHECKS[id(solver)] = (solver, buf, trigger, f, g)
    _, buf, trigger, _, g = hit
    x = np.asarray(x0, dtype=float)
    p = np.asarray(data, dtype=float)
    buf.set_arg(0, memoryview(x))
    buf.set_arg(1, memoryview(p))
    trigger()
    rows = g.tolist()
    if not math.isfinite(sum(rows)):  # a row that is not finite (or an overflow)
        worst = float(np.max(np.maximum(g - np.asarray(ubg), np.asarray(lbg) - g),
                             initial=0.0))
        return worst if math.isfinite(worst) else math.inf
    # a few dozen finite rows: in floats, as numpy's maximum of both differences would
    return max([0.0] + [max(v - upper, lower - v) for v, lower, upper in zip(rows, lbg, ubg)])


def initial_guess(s: Structure, lay: Layout, d: Design, values: dict, start_alphas=None):
    """Stage-wise initial guess: the baseline's (or a start's) states and controls."""
    p = d.problem
    alphas = [min(max(float(a), 0.0), ALPHA_MAX)
              for a in (start_alphas if start_alphas is not None else d.stages.alpha)]
    if start_alphas is None and alphas == [float(a) for a in d.stages.alpha]:
        seq = d.stages  # the baseline's own stage table: nothing to recompute
    else:
        areas = [None] * (s.n - 1) + [p.final_drag_area] if s.canopy else None
        seq = staging.stage_sequence(d.q0, alphas, p.weight, p.design_limit_load,
                                     p.shock_factors(s.n), p.density, p.gravity,
                                     p.payload_drag_area, areas)
    x0, stride, ns = [0.0] * lay.size, lay.stride, lay.states
    q_ref, t_ref, z_ref = values["q_ref"], values["t_ref"], values["z_ref"]
    qs = [float(q) for q in seq.q_start] + [float(seq.q_disreef[-1])]
    ts = [0.0] + [float(t) for t in seq.t]
    zs = [0.0] + [float(z) for z in seq.z]
    starts = {ks[0] for ks in s.chute_ranges()}
    tc, qc = 0.0, qs[0]
    for k in range(s.n + 1):
        if k in starts:
            tc, qc = ts[k], qs[k]
        base = k * stride
        x0[base:base + OCP_STATES] = [math.log(qs[k] / q_ref), ts[k] / t_ref, zs[k] / z_ref,
                                       tc / t_ref, math.log(qc / q_ref)]
        if k < s.n:
            x0[base + ns] = -math.log1p(-alphas[k])
    if lay.tau_ocp:  # the longest cutter delay of the start
        tau = max((seq.t[ks[-2]] - (seq.t[ks[0] - 1] if ks[0] > 0 else 0.0)
                   for ks in s.chute_ranges() if len(ks) > 1), default=0.0)
        for i in lay.tau_ocp:
            x0[i] = max(float(tau), 0.0) / t_ref
    return x0


def snap_final_q(problem, alphas, seq):
    """alpha_N with q_DRN = q_F exactly when the FATROP answer ends just below q_F.

    FATROP meets the stage dynamics to ~1e-8 only, so q_DRN <= q_F is backed off by
    3e-8 like every inequality, and its answer ends ~3e-8 below q_F in the closed form.
    Ending below costs objective lambda_F x (the shortfall) (envelope theorem), and
    lambda_F grows like q_F/(q_F - q_TN) when the last stage ends near its terminal q
    (enough, on a random problem, to leave the answer worse than the equal-alpha
    design). Eqs. (12)/(18) solved for the last alpha (``staging.alpha_for_final_q``)
    end exactly at q_F with a *smaller* alpha_N, which only shortens the last stage
    (less time and altitude); no opening load, cutter delay or DAR involves it. An answer
    ending above q_F is left alone: a larger alpha_N would lengthen the last stage, by
    as much as 1e-6 of t_N when it ends near its terminal q, against a time limit.
    ``seq``: the stage table at ``alphas`` (the closed form's).
    """
    p = problem
    q_end = float(seq.q_disreef[-1])
    if not 0.0 < 1.0 - q_end / p.final_q <= 1e-6:
        return alphas, False
    a_n = float(staging.alpha_for_final_q(seq.q_start[-1], seq.q_terminal[-1], p.final_q))
    if not 0.0 <= a_n <= alphas[-1]:
        return alphas, False
    return list(alphas[:-1]) + [a_n], True


