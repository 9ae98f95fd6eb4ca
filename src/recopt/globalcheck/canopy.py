"""An exact lower bound for load-limited reefed stages ahead of an existing final canopy.

Without payload drag a load-limited stage's terminal q is beta q_s (Eq. 2, 3), so its
altitude loss is the perspective q_s phi(q_DR / q_s) of a convex phi, and its time the
perspective u_s psi(u_DR / u_s) of a convex psi with u = sqrt q: the reefed stages are
jointly convex in y = q (altitude) or y = sqrt q (time). The canopy stage (fixed area,
from its opening q to q_F) is concave in its opening y. For N = 2 or 3 the problem is
then min over s (the canopy's opening y) of V(s) + c(s), V the convex cost of the reefed
stages ending at s (minimized over the one reefed q between, for N = 3), c concave: on an
interval of s a tangent plane of the reefed stages and the chord of c bound the cost from
below, and a branch and bound over s proves a lower bound of the whole problem. The
limits on altitude, time and cutter delay, the DAR and the coupling of neighbouring
nodes by alpha <= ALPHA_MAX are left out (a relaxation: the bound stays valid). See
docs/theory.md, "An exact bound for a final canopy".
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

from recopt.core import staging
from recopt.globalcheck.branch import branch_and_bound

__all__ = ["CanopyBound", "applies", "canopy_bound", "model", "MAX_NODES"]

#: intervals of s the branch and bound may examine before it gives up (no bound)
MAX_NODES = 64
#: Newton steps of the reefed q between the first and the last reefed stage (N = 3)
_NEWTON_STEPS = 8


@dataclass(frozen=True)
class CanopyBound:
    """A proven lower bound of the objective (``bound``; -inf when none was proven within
    :data:`MAX_NODES` intervals), with the intervals examined (``nodes``)."""

    bound: float
    nodes: int
    tangents: int
    space: str


def applies(problem, n, objective) -> bool:
    """True where :func:`canopy_bound` serves: altitude or time, N = 2 or 3, an existing
    final canopy, no payload drag."""
    p = problem
    return (objective in ("altitude", "time") and n in (2, 3)
            and p.final_drag_area is not None and p.payload_drag_area == 0.0
            and p.final_q < p.deployment_q)


@functools.lru_cache(maxsize=256)
def _stages(problem, n, objective):
    """The :class:`_Stages` of a problem (its constants, made once per problem)."""
    return _Stages(problem, n, objective)


class _Stages:
    """The stage costs in the convex coordinate y and their derivatives."""

    def __init__(self, p, n, objective):
        xs = p.shock_factors(n)
        self.time = objective == "time"
        self.betas = [staging.load_ratio(1.0, p.weight, p.design_limit_load, x) for x in xs[:-1]]
        g, rho = p.gravity, p.density
        # cost = scale * y_s * psi(y_e / y_s); b: beta (altitude) or sqrt beta (time)
        if self.time:
            self.bs = [math.sqrt(b) for b in self.betas]
            self.scales = [math.sqrt(2.0 * b / rho) / (2.0 * g) for b in self.betas]
            self.const = [math.log((1.0 - b) / (1.0 + b)) for b in self.bs]
        else:
            self.bs = list(self.betas)
            self.scales = [b / (rho * g) for b in self.betas]
            self.const = [math.log(1.0 - b) for b in self.bs]
        q_t = staging.terminal_q(p.weight, p.final_drag_area)
        self.y_t = self.y(q_t)
        self.y_f = self.y(p.final_q)
        self.y0 = self.y(p.deployment_q)
        self.canopy_scale = (math.sqrt(2.0 * q_t / rho) / (2.0 * g) if self.time
                             else q_t / (rho * g))
        self.canopy_at_f = self._canopy_log(self.y_f)

    def y(self, q):
        return math.sqrt(q) if self.time else q

    def psi(self, k, r):
        """(psi, psi', psi'') of reefed stage k at r = y_e / y_s (inf where r <= b)."""
        b = self.bs[k]
        if r <= b:
            return math.inf, -math.inf, math.inf
        if self.time:
            d = r * r - b * b
            return (self.const[k] + math.log((r + b) / (r - b)), -2.0 * b / d,
                    4.0 * b * r / (d * d))
        return self.const[k] - math.log(r - b), -1.0 / (r - b), 1.0 / ((r - b) ** 2)

    def _canopy_log(self, y):
        if self.time:
            return math.log((y - self.y_t) / (y + self.y_t))
        return math.log(y - self.y_t)

    def canopy(self, s):
        """Cost of the canopy stage opening at s and ending at min(s, y_F)."""
        if s <= self.y_f:
            return 0.0
        return self.canopy_scale * (self._canopy_log(s) - self.canopy_at_f)

    def reefed(self, y1, s):
        """(G, dG/dy1, dG/ds, d2G/dy1^2) of the reefed stages: the first from y0 to y1,
        the second from y1 to s (N = 3); for N = 2 y1 is unused, G the first from y0 to s."""
        if y1 is None:
            f, d1, _ = self.psi(0, s / self.y0)
            return self.scales[0] * self.y0 * f, 0.0, self.scales[0] * d1, 0.0
        c0, c1 = self.scales
        f0, d0, h0 = self.psi(0, y1 / self.y0)
        r = s / y1
        f1, d1, h1 = self.psi(1, r)
        if not (math.isfinite(f0) and math.isfinite(f1)):
            return math.inf, 0.0, 0.0, 0.0
        value = c0 * self.y0 * f0 + c1 * y1 * f1
        return (value, c0 * d0 + c1 * (f1 - r * d1), c1 * d1,
                c0 * h0 / self.y0 + c1 * h1 * r * r / y1)


def _inner(st, s, lo, hi, start=None):
    """(y1, G and its derivatives there, :meth:`_Stages.reefed`) for the reefed y1 in
    [lo, hi] that (nearly) minimizes G(., s), G convex in y1: Newton from ``start`` where
    it lies inside, else lo where G rises there, else Newton from the geometric mean of
    the ends; kept inside the domain (y1 > b0 y0, y1 < s / b1), until its step is below
    round-off (a step to lo where G rises there is the last). None where that domain is
    empty. Any y1 gives a valid bound; a better one a tighter bound."""
    # conditional expressions rather than min / max, which cost several times as much
    # (the bound runs on every warm optimize call): the same picks, NaN included
    top = s / st.bs[1] * (1.0 - 1e-12)
    hi = top if top < hi else hi
    bottom = st.bs[0] * st.y0 * (1.0 + 1e-12)
    lo = bottom if bottom > lo else lo
    if lo >= hi:
        return None
    if start is not None and lo < start < hi:
        y1 = start
    else:
        at = st.reefed(lo, s)
        if at[1] >= 0.0:
            return lo, at
        y1 = math.sqrt(lo * hi)
    at = st.reefed(y1, s)
    for _ in range(_NEWTON_STEPS):
        _, g1, _, h = at
        new = y1
        if h > 0.0:  # the Newton step, kept within [lo, hi]
            new = y1 - g1 / h
            new = lo if lo > new else new
            new = hi if hi < new else new
        if abs(new - y1) <= 1e-13 * y1:
            break
        y1, at = new, st.reefed(new, s)
    return y1, at


class _Tangents:
    """Lines below V: at s = t, T_t(s) = V_t + slope_t (s - t), V_t <= V(t) (a tangent
    plane of the jointly convex reefed stages at (y1, t), minimized over the box of y1)."""

    def __init__(self, st, box, start):
        self.st, self.box, self.lines, self.count = st, box, {}, 0
        self.start = start  # (y1, s) of a design near the optimum, or None

    def at(self, t):
        line = self.lines.get(t)
        if line is None:
            line = self.lines[t] = self._line(t)
        return line

    def _line(self, t):
        st, box = self.st, self.box
        self.count += 1
        if box is None:
            value, _, slope, _ = st.reefed(None, t)
            return (value, slope) if math.isfinite(value) else None
        # the design's y1, moved as the geometric mean of y0 and s moves (N = 3)
        start = None if self.start is None else self.start[0] * math.sqrt(t / self.start[1])
        found = _inner(st, t, box[0], box[1], start)
        if found is None:
            return None
        y1, (value, g1, slope, _) = found
        if not math.isfinite(value):
            return None
        low, high = g1 * (box[0] - y1), g1 * (box[1] - y1)
        return value + (high if high < low else low), slope


def _node(st, lines, a, b):
    """(lower bound of V + c on [a, b], where to divide it): the larger of the lines at a
    and b plus the chord of c (concave on [a, b]: intervals are split at its kink y_F),
    piecewise linear, so smallest at an end or where the two lines cross."""
    la, lb = lines.at(a), lines.at(b)
    mid = 0.5 * (a + b)
    if la is None and lb is None:
        return -math.inf, mid
    ca, cb = st.canopy(a), st.canopy(b)

    def low(s):
        v = -math.inf if la is None else la[0] + la[1] * (s - a)
        if lb is not None:
            w = lb[0] + lb[1] * (s - b)
            if w > v:  # the larger line (the first where they tie or one is NaN)
                v = w
        return v + ca + (cb - ca) * (s - a) / (b - a)

    least, at_b = low(a), low(b)
    least = at_b if at_b < least else least
    cross = mid
    if la is not None and lb is not None and lb[1] != la[1]:
        cross = (la[0] - lb[0] + lb[1] * b - la[1] * a) / (lb[1] - la[1])
        if a < cross < b:
            at_cross = low(cross)
            least = at_cross if at_cross < least else least
        # kept 5 % of the interval away from its ends
        inner, outer = a + 0.05 * (b - a), b - 0.05 * (b - a)
        cross = inner if inner > cross else cross
        cross = outer if outer < cross else cross
    return least, cross


def canopy_bound(problem, n, objective, target, rtol, box_q=None, s_range_q=None,
                 start_q=None):
    """A proven lower bound of the objective (:class:`CanopyBound`) of at least ``target``
    (1 - ``rtol``), or -inf where the search proves none within :data:`MAX_NODES`
    intervals (``target`` then may not be optimal).

    Parameters
    ----------
    problem : Problem
    n : int
        Operating stages (2 or 3: :func:`applies`).
    objective : str
        "altitude" [ft] or "time" [s].
    target : float
        The value to prove (a feasible design's): intervals whose bound is within
        ``rtol`` of it are not divided further.
    rtol : float
    box_q : (float, float), optional
        Bounds of the reefed q between the two reefed stages (N = 3) [psf].
    s_range_q : (float, float)
        Bounds of the canopy's opening q [psf]: the terminal q of the canopy (it must
        decelerate) and the q at which its opening load is the design limit load.
    start_q : (float, float), optional
        The reefed q between the reefed stages and the canopy's opening q of a design
        near the optimum (N = 3) [psf]: where the Newton solves of the reefed q start.
        Only the bound's tightness, never its validity, depends on it.
    """
    return model(problem, n, objective, box_q, s_range_q).bound(target, rtol, start_q)


def model(problem, n, objective, box_q=None, s_range_q=None):
    """The bound's constants for a problem, N, objective, box and range of the canopy's
    opening q (:func:`canopy_bound`'s arguments but the value): its method
    ``bound(target, rtol, start_q)`` is :func:`canopy_bound`'s."""
    try:
        st = _stages(problem, n, objective)
    except TypeError:  # an unhashable problem: not kept
        st = _Stages(problem, n, objective)
    return _Canopy(st, n, box_q, s_range_q)


class _Canopy:
    """The intervals of s that :func:`canopy_bound` starts from, and the box of y1, in the
    convex coordinate."""

    __slots__ = ("st", "n", "space", "box", "intervals")

    def __init__(self, st, n, box_q, s_range_q):
        self.st, self.n = st, n
        self.space = "sqrt q" if st.time else "q"
        lo_s, hi_s = (st.y(v) for v in s_range_q)
        box = self.box = None if n == 2 else (st.y(box_q[0]), st.y(box_q[1]))
        # below b0 y0 (N = 2) or b1 max(box, b0 y0) (N = 3) no reefed stage reaches s
        reach = st.bs[0] * st.y0 if n == 2 else st.bs[1] * max(box[0], st.bs[0] * st.y0)
        lo_s = max(lo_s, reach)
        pending = [(lo_s, min(st.y_f, hi_s))] if lo_s < st.y_f else []
        pending.append((max(lo_s, st.y_f), hi_s))
        self.intervals = tuple(pending)

    def bound(self, target, rtol, start_q=None):
        """:func:`canopy_bound` of this problem."""
        st = self.st
        goal = target - rtol * abs(target)
        lines = _Tangents(st, self.box, None if start_q is None or self.n == 2
                          else (st.y(start_q[0]), st.y(start_q[1])))

        def node(a, b):
            low, split = _node(st, lines, a, b)
            return low, [(a, split), (split, b)]

        bound, nodes = branch_and_bound(self.intervals, node, goal, MAX_NODES)
        return CanopyBound(bound, nodes, lines.count, self.space)
