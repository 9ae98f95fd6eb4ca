"""Multi-start from spread initial alphas: evidence of a global optimum where the DP and
the convex program do not apply (not a certificate).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from recopt.core import staging

__all__ = ["MultistartResult", "multistart", "alpha_starts"]


@dataclass
class MultistartResult:
    """Results of a local solver run from several starts.

    Attributes
    ----------
    best : object or None
        The successful result with the lowest value (None if none succeeded).
    results : list
        Every result, in the order of the starts.
    values : list of float
        Value of each result (NaN for a failed one).
    successes : int
    agree : bool
        True if at least two starts succeeded and every successful value lies within
        ``rtol`` of the best (no start found a different, better basin).
    spread : float
        (worst - best) / |best| over the successful starts. [-]
    """

    best: object
    results: list
    values: list
    successes: int
    agree: bool
    spread: float


def multistart(solve, starts, value=lambda r: r.value, success=lambda r: r.success,
               rtol=1e-6) -> MultistartResult:
    """Run ``solve(start)`` for each start and compare the local optima.

    Parameters
    ----------
    solve : callable
        ``solve(start) -> result``; exceptions count as failures.
    starts : iterable
    value, success : callable, optional
        How to read a result's objective and success flag.
    rtol : float, optional
        Relative agreement asked of the successful values.
    """
    results, values = [], []
    for s in starts:
        try:
            r = solve(s)
        except Exception as exc:  # noqa: BLE001 - a failed start is data, not an error
            r = exc
        results.append(r)
        ok = not isinstance(r, Exception) and bool(success(r))
        values.append(float(value(r)) if ok else math.nan)
    good = [(v, r) for v, r in zip(values, results) if np.isfinite(v)]
    if not good:
        return MultistartResult(None, results, values, 0, False, math.nan)
    vbest, rbest = min(good, key=lambda t: t[0])
    worst = max(v for v, _ in good)
    spread = (worst - vbest) / max(abs(vbest), 1e-300)
    return MultistartResult(rbest, results, values, len(good), len(good) >= 2 and spread <= rtol,
                            spread)


def alpha_starts(problem, stages, count=8, seed=0) -> list:
    """Random feasible alpha lists for load-limited stages from q_0 to exactly q_F.

    The log-q decay ln(q_0/q_F) is split among the stages: a random (Dirichlet) split,
    pulled toward the split proportional to each stage's largest decay ln(DLL/(W_T X_S))
    until every share is below 0.99 of that largest decay; alphas follow from Eq. (4)
    with the load-limited q_T (payload drag included, Appendix). Starts that cannot be
    made feasible (e.g. N too small) are skipped, so fewer than ``count`` may be returned.
    """
    p = problem
    rng = np.random.default_rng(seed)
    xs = p.shock_factors(stages)
    total = math.log(p.deployment_q / p.final_q)
    cap = np.array([-math.log(p.weight * x / p.design_limit_load) if p.weight * x
                    < p.design_limit_load else 0.0 for x in xs])
    out = []
    if cap.sum() * 0.99 <= total:
        return out
    proportional = total * cap / cap.sum()
    for _ in range(20 * count):
        if len(out) >= count:
            break
        share = rng.dirichlet(np.ones(stages)) * total
        for mix in (1.0, 0.7, 0.5, 0.3, 0.1, 0.0):
            trial = mix * share + (1.0 - mix) * proportional
            if (trial < 0.99 * cap).all():
                break
        alphas = _alphas_for_shares(p, xs, trial)
        if alphas is not None:
            out.append(alphas)
    return out


def _alphas_for_shares(p, xs, shares):
    q, alphas = p.deployment_q, []
    for n, share in enumerate(shares):
        q_end = p.final_q if n == len(shares) - 1 else q * math.exp(-share)
        area = staging.load_limited_drag_area(q, p.design_limit_load, xs[n], p.payload_drag_area)
        if area <= 0:
            return None
        qt = staging.terminal_q(p.weight, area, p.payload_drag_area)
        a = float(staging.alpha_from_q(q, qt, q_end))
        if not 0.0 <= a < 0.9999:
            return None
        alphas.append(a)
        q = q_end
    return alphas
