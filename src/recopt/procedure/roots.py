"""The alphas of load-limited stages that end exactly at q_F (Eq. 19, or its root with
payload drag or per-stage shock factors), and the monotone root finder they use."""

from __future__ import annotations

import math

from recopt.core import staging
from recopt.core.bisection import bisect
from recopt.procedure.stage_count import uniform_shock_factor

#: |fn| beyond which the sign of a root's function is taken as settled: rounding moves
#: the logarithms monotone_root is given by about 1e-15
_SETTLED = 1e-12

#: half width, relative to the guess, of the bracket tried first around a guess of the root
NEAR = 1e-6


def monotone_root(fn, lo, hi, tol=1e-13, near=None):
    """Root of a monotone function on [lo, hi] (fn(lo), fn(hi) of opposite sign).

    The bisection's answer, found with fewer evaluations of ``fn``: a few steps of the
    Illinois method first bracket the root between points where ``fn`` is evaluated and
    clearly nonzero, and the bisection then decides every trial outside that bracket by
    monotonicity, without evaluating ``fn`` there. The trials, and so the result, are
    those of the plain bisection. ``near``, a guess of the root, only saves evaluations:
    the Illinois steps start from :data:`NEAR` either side of it where that brackets
    the root, else from [lo, hi].
    """
    f_lo = fn(lo)
    lo_positive = f_lo > 0
    known = _settled_bracket(fn, lo, hi, f_lo, near)
    return bisect(lambda x: (fn(x) > 0) == lo_positive, lo, hi, xtol=tol, rtol=tol,
                  decided=known).middle

def _settled_bracket(fn, lo, hi, f_lo, near=None, steps=12):
    """(a, b): fn has lo's sign at and below a, hi's at and above b (lo, hi at worst).

    Illinois steps from [lo, hi] (or from :data:`NEAR` either side of ``near``, where fn
    has lo's sign, clearly, below and the other above) to a point where |fn| <=
    _SETTLED, then one trial each side of it, a few times that far by the secant's slope;
    a point counts only where |fn| > _SETTLED, so that its sign is not rounding's. Where
    ``fn`` fails or is not finite (the bisection itself may never try that point) the
    bracket stays as it is.
    """

    def value(x):
        try:
            fx = fn(x)
        except (ArithmeticError, ValueError):
            return None
        return fx if math.isfinite(fx) else None

    if not math.isfinite(f_lo):
        return lo, hi
    start = None if near is None else _near_bracket(value, lo, hi, f_lo, near)
    if start is None:
        f_hi = value(hi)
        if f_hi is None or (f_lo > 0) == (f_hi > 0):
            return lo, hi
        start = (lo, f_lo, hi, f_hi)
    a, fa, b, fb = start
    known = [a, b]
    last = 0
    slope = (fb - fa) / (b - a)

    def classify(x, fx):
        if abs(fx) > _SETTLED:
            side = 0 if (fx > 0) == (f_lo > 0) else 1
            known[side] = max(known[0], x) if side == 0 else min(known[1], x)

    for _ in range(steps):
        c = (a * fb - b * fa) / (fb - fa)
        if not a < c < b:
            return known[0], known[1]
        fc = value(c)
        if fc is None:
            return known[0], known[1]
        classify(c, fc)
        if abs(fc) <= _SETTLED:
            width = 8.0 * _SETTLED / abs(slope)
            for x in (c - width, c + width):
                fx = value(x) if known[0] < x < known[1] else None
                if fx is not None:
                    classify(x, fx)
            break
        slope = (fc - fa) / (c - a) if (fc > 0) == (f_lo > 0) else (fb - fc) / (b - c)
        if (fc > 0) == (f_lo > 0):
            a, fa = c, fc
            if last == 1:
                fb *= 0.5
            last = 1
        else:
            b, fb = c, fc
            if last == -1:
                fa *= 0.5
            last = -1
    return known[0], known[1]

def _near_bracket(value, lo, hi, f_lo, near):
    """(a, f(a), b, f(b)) :data:`NEAR` either side of ``near`` (within [lo, hi]) where f
    is clearly (beyond _SETTLED) of lo's sign at a and of the other at b, else None."""
    width = NEAR * max(abs(near), 1e-300)
    a, b = max(near - width, lo), min(near + width, hi)
    if not lo < a < b < hi:
        return None
    fa, fb = value(a), value(b)
    if fa is None or fb is None or abs(fa) <= _SETTLED or abs(fb) <= _SETTLED \
            or (fa > 0) != (f_lo > 0) or (fb > 0) == (f_lo > 0):
        return None
    return a, fa, b, fb

def final_q_load_limited(problem, q0, alphas, shock_factors=None):
    """q_DRN of load-limited stages (Appendix product q0 K1...KN).

    ``shock_factors``: X_S of these stages when they are the first ones of a longer
    design (default the problem's, one per alpha).
    """
    p = problem
    q = q0
    xs_all = p.shock_factors(len(alphas)) if shock_factors is None else shock_factors
    for a, xs in zip(alphas, xs_all):
        q = q * staging.decay_factor(a, q, p.weight, p.design_limit_load, xs, p.payload_drag_area)
    return q

def solve_equal_alpha(problem, q0, stages, near=None):
    """Equal alpha that takes load-limited stages from q0 exactly to q_F (``near``: a
    guess of it, which saves evaluations, :func:`monotone_root`)."""
    p = problem
    xs = uniform_shock_factor(p, stages)
    if p.payload_drag_area == 0.0 and xs is not None:
        return float(staging.equal_alpha(q0, p.final_q, stages, p.weight, xs, p.design_limit_load))
    target = math.log(p.final_q)
    per_stage = p.shock_factors(stages)  # read once, not at every trial

    def excess(a):
        return math.log(final_q_load_limited(p, q0, [a] * stages, per_stage)) - target

    top = 1.0 - 1e-15
    try:
        unreachable = excess(top) > 0.0
    except (ArithmeticError, ValueError):  # left to the root's own handling, as before
        unreachable = False
    if unreachable:
        # even alpha -> 1 ends above q_F: no alpha of [0, 1) reaches it. 1, not the top of
        # the bracket, so that the stages end at their terminal q after an unbounded time,
        # as Eq. (19)'s alpha above 1 says without payload drag
        return 1.0
    return monotone_root(excess, 0.0, top, near=near)

def solve_reefed_alpha(problem, q0, stages, last_alpha):
    """Equal alpha of the first N-1 load-limited stages that, followed by ``last_alpha``,
    ends exactly at q_F (alpha -> 1, or 0, where q_F is out of reach either way: the
    constraints then say so)."""
    target = math.log(problem.final_q)
    return monotone_root(lambda a: math.log(final_q_load_limited(
        problem, q0, [a] * (stages - 1) + [last_alpha])) - target, 0.0, 1.0 - 1e-15)
