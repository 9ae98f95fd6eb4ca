"""An exact lower bound for two operating stages, payload drag included: one scalar.

With N = 2 the first stage opens at q_0 with its load-limited area and disreefs at x; the
second opens at x (its load-limited area, or an existing canopy's) and ends at q_F. The
design is the one number x, and the objective (altitude loss or time) is
f(x) = g(x) + h(x): g, the first stage's cost, falls as x rises (it ends earlier), h, the
second's, rises with x (it starts faster and, load-limited, with a smaller area, so a
higher terminal q). On an interval [a, b] of x, f >= g(b) + h(a), and f >= f(a) +
min(0, m) (b - a) with m a lower bound of f' on [a, b]; a branch and bound over x divides
intervals until each bound is within ``rtol`` of the value to prove. Every number is an
interval evaluation with outward rounding, so the bound is a proof in floating point. The
limits on altitude, time and cutter delay, the growth of the drag areas and
alpha <= ALPHA_MAX are left out (a relaxation: the bound stays valid). See docs/theory.md,
"An exact bound for two stages".
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from recopt.globalcheck.branch import branch_and_bound

__all__ = ["PairBound", "applies", "model", "pair_bound", "MAX_NODES"]

#: intervals of x the branch and bound may examine before it gives up (no bound)
MAX_NODES = 64
# Rounding. Every enclosure end below is a chain of at most 8 roundings of + - * / sqrt
# (IEEE 754 round to nearest: each within 2^-53 relative of the exact result of its float
# operands), log counted as two (glibc: within 1 ulp), whose operands are positive and
# whose subtractions take ends already rounded outward, so the computed value lies within
# (1 + 2^-53)^8 - 1 < 2^-49 relative of the exact value of those ends; one more product
# with 1 -/+ 2^-48 (itself rounded) then lies below / above it. The problem's numbers are
# of physical size, far from underflow and overflow.
_DN = 1.0 - 2.0 ** -48
_UP = 1.0 + 2.0 ** -48


def _dn(v):
    """A value below v of either sign computed by one rounding (its own chain)."""
    return v * _DN if v > 0.0 else v * _UP


@dataclass(frozen=True)
class PairBound:
    """A proven lower bound of the objective (``bound``; -inf when none was proven within
    :data:`MAX_NODES` intervals), with the intervals examined (``nodes``)."""

    bound: float
    nodes: int
    space: str = "q"


def applies(problem, n, objective) -> bool:
    """True where :func:`pair_bound` serves: altitude or time, N = 2, a deployment q above
    q_F, shock factors >= 1."""
    p = problem
    return (objective in ("altitude", "time") and n == 2 and p.final_q < p.deployment_q
            and min(p.shock_factors(2)) >= 1.0)


def model(problem, objective, dar=None):
    """The bound's constants for a problem (made once per problem): its method
    ``bound(target, rtol, start)`` is :func:`pair_bound`'s."""
    try:
        return _model(problem, objective, dar)
    except TypeError:  # an unhashable problem: not kept
        return _Pair(problem, objective, dar)


@functools.lru_cache(maxsize=256)
def _model(problem, objective, dar_first):
    return _Pair(problem, objective, dar_first)


class _Point:
    """Enclosure ends at one x: the second stage's terminal q (t_lo, t_hi), u = sqrt(2 x /
    rho) (u_lo, u_hi) and u_T of the second stage (ut_lo, ut_hi, time only), lower bounds
    of g(x), h(x), f(x) and bounds of -g'(x), the first stage's slope: above (its steepest
    on [x, b] is at x) and below (its least on [a, x] is at x)."""

    __slots__ = ("t_lo", "t_hi", "u_lo", "u_hi", "ut_lo", "ut_hi", "g_lo", "h_lo", "f_lo",
                 "dg_hi", "dg_lo")


class _Pair:
    """Lower bounds of the two stage costs at a point and of f' on an interval (each end
    a rounding chain: module comment)."""

    def __init__(self, p, objective, dar_first):
        self.time = objective == "time"
        x1, x2 = p.shock_factors(2)
        w, dll, am = p.weight, p.design_limit_load, p.payload_drag_area
        self.qf, self.rho, self.g = p.final_q, p.density, p.gravity
        q0, rho, g = p.deployment_q, p.density, p.gravity
        self.dll = dll
        # q_T of a load-limited stage opening at x (Eqs. 2, 3, Appendix):
        # W_T X_S x / (DLL + (C_D S)_M/S (X_S - 1) x), every term >= 0
        self.wx = (w * x2 * _DN, w * x2 * _UP)
        self.c2 = (am * (x2 - 1.0) * _DN, am * (x2 - 1.0) * _UP)
        c1 = (am * (x1 - 1.0) * _DN, am * (x1 - 1.0) * _UP)
        self.qt1 = (w * x1 * q0 / (dll + c1[1] * q0) * _DN,
                    w * x1 * q0 / (dll + c1[0] * q0) * _UP)
        self.canopy = None
        if p.final_drag_area is not None:
            area = p.final_drag_area + am
            self.canopy = (w / area * _DN, w / area * _UP)
        self.rg = (rho * g * _DN, rho * g * _UP)
        self.q0 = q0
        self.num1 = (q0 - self.qt1[1]) * _DN  # q_0 - q_T1
        self.k1 = self.qt1[0] / self.rg[1] * _DN  # q_T1 / (rho g)
        self.uf = self._u(self.qf)
        if self.time:
            u0, ut1 = self._u(q0), (math.sqrt(2.0 * self.qt1[0] / rho) * _DN,
                                    math.sqrt(2.0 * self.qt1[1] / rho) * _UP)
            self.ut1 = ut1
            self.t_num1 = (u0[0] - ut1[1]) * _DN  # u_0 - u_T1
            self.t_den1 = (u0[1] + ut1[1]) * _UP  # u_0 + u_T1
            self.k1 = ut1[0] / (2.0 * g) * _DN  # u_T1 / (2 g)
        # the domain of x: above the first stage's terminal q; at or above where the
        # second's load-limited area is the first's over the DAR (one parachute stage);
        # at or below q_0 and, with a canopy, the q of its opening load at the DLL
        lo, hi = self.qt1[0], q0
        if dar_first is not None and self.canopy is None:
            a1_hi = (dll / q0 - am) * _UP / x1 * _UP
            lo = max(lo, dll / ((a1_hi / dar_first * x2 + am) * _UP) * _DN)
        if self.canopy is not None:
            hi = min(hi, dll / ((x2 * p.final_drag_area + am) * _DN) * _UP)
        self.domain = (lo, hi)

    def bound(self, target, rtol, start=None):
        """:func:`pair_bound` of this problem."""
        return _search(self, target, rtol, start)

    def _u(self, q):
        """Ends of u = sqrt(2 q / rho) at a float q."""
        u = math.sqrt(2.0 * q / self.rho)
        return u * _DN, u * _UP

    def point(self, x):
        """The :class:`_Point` of x (a float in the domain)."""
        pt = _Point()
        if self.canopy is not None:
            pt.t_lo, pt.t_hi = self.canopy
        else:
            pt.t_lo = self.wx[0] * x / (self.dll + self.c2[1] * x) * _DN
            pt.t_hi = self.wx[1] * x / (self.dll + self.c2[0] * x) * _UP
        pt.u_lo, pt.u_hi = self._u(x) if self.time else (x, x)
        qt1 = self.qt1[1]
        if self.time:
            ut = (math.sqrt(2.0 * pt.t_lo / self.rho) * _DN,
                  math.sqrt(2.0 * pt.t_hi / self.rho) * _UP)
            pt.ut_lo, pt.ut_hi = ut
            run = pt.u_hi - self.ut1[0]
            ratio = (self.t_num1 * (pt.u_lo + self.ut1[0]) / (self.t_den1 * run) * _DN
                     if run > 0.0 else math.inf)  # x <= q_T1: no alpha < 1 reaches x
            slope = self.rg[0] * pt.u_lo * (x - qt1)  # -g' = q_T1 / (rho g u (x - q_T1))
            steep = self.rg[1] * pt.u_hi * (x - self.qt1[0])
        else:
            run = x - self.qt1[0]
            ratio = self.num1 / run * _DN if run > 0.0 else math.inf  # as above
            slope = self.rg[0] * (x - qt1)  # -g' = q_T1 / (rho g (x - q_T1))
            steep = self.rg[1] * run
        pt.g_lo = self.k1 * (math.log(ratio) * _DN) * _DN if ratio > 1.0 else 0.0
        pt.dg_hi = qt1 / (slope * _DN) * _UP if slope > 0.0 else math.inf
        pt.dg_lo = self.qt1[0] / (steep * _UP) * _DN if steep > 0.0 else math.inf
        pt.h_lo = self._second_lo(x, pt)
        pt.f_lo = (pt.g_lo + pt.h_lo) * _DN
        return pt

    def _second_lo(self, x, pt):
        """Lower bound of h(x), the second stage from x to q_F: 0 for x <= q_F (it need
        not decelerate), +inf where its terminal q is surely q_F or more."""
        if x <= self.qf:
            return 0.0
        gap = self.qf - pt.t_lo
        if gap <= 0.0:
            return math.inf
        if self.time:
            uf = self.uf
            ratio = ((pt.u_lo - pt.ut_hi) * (uf[0] + pt.ut_lo)
                     / ((pt.u_hi + pt.ut_hi) * (uf[1] - pt.ut_lo)) * _DN)
            scale = pt.ut_lo / (2.0 * self.g)
        else:
            ratio = (x - pt.t_hi) / gap * _DN
            scale = pt.t_lo / self.rg[1]
        if not ratio > 1.0:
            return 0.0
        return scale * (math.log(ratio) * _DN) * _DN

    def second_slope_lo(self, a, b, pa, pb):
        """Lower bound of h' on [a, b], q_F <= a < b (:meth:`_second_slope`)."""
        return self._second_slope(a, b, pa, pb, upper=False)

    def second_slope_hi(self, a, b, pa, pb):
        """Upper bound of h' on [a, b], q_F <= a < b (:meth:`_second_slope`; +inf where the
        second stage may stall)."""
        return self._second_slope(a, b, pa, pb, upper=True)

    def _second_slope(self, a, b, pa, pb, upper):
        """A bound of h' on [a, b], q_F <= a < b, below or (``upper``) above: h' = dc/dq_s +
        dc/dq_T q_T', each factor positive and monotone in x (docs/theory.md), so bounded
        by its value at the end where it is smallest (below) or largest (above).

        ``i`` indexes the enclosure end toward the bound (lo below, hi above), ``j`` the
        other; ``p`` is the end of x where the log and the bracket are bounded (a below, b
        above), ``q`` the end where dc/dq_s and q_T' are.
        """
        i, j = (1, 0) if upper else (0, 1)
        out, inn = (_UP, _DN) if upper else (_DN, _UP)  # rounding toward the bound, away
        p, q, xq = (pb, pa, a) if upper else (pa, pb, b)
        pt, qt = (p.t_lo, p.t_hi), (q.t_lo, q.t_hi)
        near = (a - pa.t_hi) * _DN  # x - q_T, rising: smallest at a
        gap = (self.qf - pt[i]) * inn  # q_F - q_T, falling
        if near <= 0.0 or gap <= 0.0:
            return math.inf if upper else 0.0
        far = (b - pb.t_lo) * _UP  # x - q_T: largest at b
        run, reach = (far, near) if upper else (near, far)
        tprime = 0.0  # q_T' = q_T^2 DLL / (W_T X_S x^2), falling; 0 for a canopy
        if self.canopy is None:
            tprime = qt[i] * qt[i] * self.dll / (self.wx[j] * xq * xq) * out
        if self.time:
            return self._second_slope_time(p, q, i, j, upper, run, reach, gap, tprime)
        d_qs = qt[i] / (self.rg[j] * reach) * out  # q_T / (x - q_T) falls
        ratio = run / gap * out
        log = math.log(ratio) * out if ratio > 1.0 else 0.0
        bracket = 1.0 / gap * out - 1.0 / run * inn  # 1/(q_F - q_T) - 1/(x - q_T), rising
        bracket = bracket * out if bracket > 0.0 else 0.0
        d_qt = (log + pt[i] * bracket) / self.rg[j] * out
        return (d_qs + d_qt * tprime) * out

    def _second_slope_time(self, p, q, i, j, upper, run, reach, gap, tprime):
        """The time form of :meth:`_second_slope` (u = sqrt(2 q / rho)), its ends alike."""
        uf, rho, g = self.uf, self.rho, self.g
        out, inn = (_UP, _DN) if upper else (_DN, _UP)
        pu, put = (p.u_lo, p.u_hi), (p.ut_lo, p.ut_hi)
        qt, qu, qut = (q.t_lo, q.t_hi), (q.u_lo, q.u_hi), (q.ut_lo, q.ut_hi)
        if uf[j] - put[i] <= 0.0:  # u_T may reach u_F (above; below, gap > 0 excludes it)
            return math.inf if upper else 0.0
        d_qs = qt[i] / (self.rg[j] * reach * qu[j]) * out
        # Lambda(u) - Lambda(u_F): u - u_T and u_F + u_T rise, u + u_T rises, u_F - u_T falls
        ratio = ((pu[i] - put[j]) * (uf[i] + put[i])
                 / ((qu[j] + qut[j]) * (uf[j] - put[i])) * out)
        log = math.log(ratio) * out if ratio > 1.0 else 0.0
        # u_F / (u_F^2 - u_T^2) - u / (u^2 - u_T^2), u^2 - u_T^2 = 2 (q - q_T) / rho: rising
        bracket = uf[i] * rho / (2.0 * gap) * out - pu[j] * rho / (2.0 * run) * inn
        bracket = bracket * out if bracket > 0.0 else 0.0
        d_ut = (log / (2.0 * g) + put[i] * bracket / g) * out
        return (d_qs + d_ut * (tprime / (rho * qut[j]) * out)) * out

    def interval_lo(self, a, b, pa, pb):
        """Lower bound of f on [a, b] (within the domain; q_F not inside): f(a) where f
        rises on [a, b], f(b) where it falls, else the larger of g(b) + h(a) and
        f(a) + min(0, m) (b - a), m a lower bound of f' there."""
        if a > self.qf and pa.t_lo >= self.qf:
            return math.inf  # the second stage stalls above q_F from a on
        monotone = (pb.g_lo + pa.h_lo) * _DN
        rise = self.second_slope_lo(a, b, pa, pb) if a >= self.qf else 0.0
        if rise >= pa.dg_hi:  # f' >= 0 on [a, b]
            return max(monotone, pa.f_lo)
        if a >= self.qf and self.second_slope_hi(a, b, pa, pb) <= pb.dg_lo:  # f' <= 0
            return max(monotone, pb.f_lo)
        if pa.dg_hi == math.inf:
            return monotone
        drop = (pa.dg_hi - rise) * (b - a) * _UP
        return max(monotone, _dn(pa.f_lo - drop))


def pair_bound(problem, objective, target, rtol, dar=None, start=None):
    """A proven lower bound of the objective (:class:`PairBound`) of at least ``target``
    (1 - ``rtol``), or -inf where the search proves none within :data:`MAX_NODES`
    intervals (``target`` then may not be optimal).

    Parameters
    ----------
    problem : Problem
        N = 2 (:func:`applies`); with ``final_drag_area`` the second stage is that canopy.
    objective : str
        "altitude" [ft] or "time" [s].
    target : float
        The value to prove (a feasible design's).
    rtol : float
    dar : float, optional
        DAR_min_a where both stages share one parachute stage (a lower bound of x).
    start : float, optional
        The disreef q of a design near the optimum [psf]: the first division of x (the
        bound's cost, never its validity, depends on it).
    """
    return model(problem, objective, dar).bound(target, rtol, start)


def _search(m, target, rtol, start):
    """The branch and bound of :func:`pair_bound` over the domain of ``m`` (a
    :class:`_Pair`)."""
    lo, hi = m.domain
    goal = target - rtol * abs(target)
    cuts = {lo, hi} | ({m.qf} if lo < m.qf < hi else set())
    margin = 1e-4 * (hi - lo)  # a design at an end of x: the slope test serves alone
    if start is not None and lo + margin < start < hi - margin:
        cuts.add(start)
    cuts = sorted(cuts)
    points = {}

    def node(a, b):
        pa, pb = points.get(a), points.get(b)
        if pa is None:
            pa = points[a] = m.point(a)
        if pb is None:
            pb = points[b] = m.point(b)
        low = m.interval_lo(a, b, pa, pb)
        return low, _children(a, b, low, target, rtol, start)

    intervals = list(zip(cuts[:-1], cuts[1:]))[::-1]  # q_F: the kink of h
    return PairBound(*branch_and_bound(intervals, node, goal, MAX_NODES))


def _children(a, b, low, target, rtol, start):
    """The intervals that replace [a, b] (its bound ``low`` short of ``target``).

    Where [a, b] ends at the optimizer's x, the minimum, its bound's error is of second
    order in its width, so an interval of about w sqrt(e / error) at x meets the goal
    (e: half the error allowed); the cuts are there and at 2, 4, 8 ... times that
    distance from x, each interval about as wide as its distance from x, where the slope
    tests prove f monotone in one interval each. Elsewhere [a, b] is halved.
    """
    mid = 0.5 * (a + b)
    halves = [(mid, b), (a, mid)]
    error, allowed = target - low, 0.5 * rtol * abs(target)
    if start not in (a, b) or not allowed < error < math.inf:
        return halves
    step = (b - a) * math.sqrt(allowed / error)
    if not step < 0.5 * (b - a):
        return halves
    cuts = []
    while step < b - a:
        cuts.append(b - step if b == start else a + step)
        step *= 2.0
    ends = sorted([a, b] + cuts)
    return list(zip(ends[:-1], ends[1:]))
