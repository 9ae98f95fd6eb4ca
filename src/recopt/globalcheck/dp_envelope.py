"""The largest deployment q_0 that meets every limit, bracketed by dynamic programming."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from recopt.core.bisection import bisect
from recopt.globalcheck.deadline import DEFAULT_TIME_LIMIT, _bounded, _check_time, _TimeUp
from recopt.globalcheck.dp import dp_optimum
from recopt.units import Message, Quantity

__all__ = ["DeploymentQBracket", "dp_max_deployment_q"]


@dataclass
class DeploymentQBracket:
    """Bracket for the largest deployment q_0 that meets every constraint.

    Attributes
    ----------
    success : bool
        True when a feasible q_0 was found and the bracket closed to ``rtol`` or to the
        DP's resolution (every step of the bisection was decided).
    feasible_q0 : float
        Largest q_0 with a design meeting every constraint (the DP's design). [psf]
    infeasible_q0 : float
        Smallest q_0 tried above it at which no design can meet the limits: the DP's lower
        bound of z_N (or t_N) exceeds the limit, or the staging is impossible. [psf]
    design : recopt.procedure.Design or None
        The feasible design at ``feasible_q0``.
    message : str
    evaluations : int
        DP solves used.
    timed_out : bool
        The call stopped at its ``time_limit`` (``success`` False).
    """

    success: bool
    feasible_q0: float
    infeasible_q0: float
    design: object = field(default=None, repr=False)
    message: str = ""
    evaluations: int = 0
    timed_out: bool = False

    def contains(self, q0, rtol=1e-6) -> bool:
        """True if ``q0`` lies in [feasible_q0, infeasible_q0] widened by ``rtol``."""
        return self.feasible_q0 * (1 - rtol) <= q0 <= self.infeasible_q0 * (1 + rtol)


def dp_max_deployment_q(problem, stages, stages_per_parachute="auto", grid=1000, rtol=1e-6,
                        q_max=None, q_start=None, step=None,
                        max_evaluations=None, time_limit=DEFAULT_TIME_LIMIT) -> DeploymentQBracket:
    """Bracket the largest q_0 that meets every constraint, by bisection over DP solves.

    At each trial q_0 the DP minimises the altitude loss (or the time, when only a time
    limit is given) with the limits relaxed. The trial is *feasible* if that design meets
    every constraint, *infeasible* if the staging is impossible or the DP's lower bound
    exceeds the limit (for altitude and time limits both when both are given), and
    undecided otherwise (the bisection then stops). Starts at the file's q_0 and walks up
    (x2) or down (x0.8) to a feasible / not feasible pair, then bisects; this assumes the
    feasible q_0 form an interval (a higher q_0 is harder for the limits and the staging;
    a much lower one may break the area growth into an existing canopy). The bracket
    cannot close below the DP's resolution (``lower_bound`` to
    ``upper_bound``, about 1e-4 of the value on 1000 nodes).

    Parameters
    ----------
    problem : recopt.problem.Problem
        Needs a time or an altitude limit (else the supremum needs alpha -> 1).
    stages : int
    stages_per_parachute, grid
        As in :func:`dp_optimum`.
    rtol : float
        Relative width at which to stop.
    q_max : float, optional
        Upper end of the search [psf]; default 64 q_0 of the file.
    q_start : float, optional
        First trial q_0 [psf]; default the file's q_0.
    step : float, optional
        Relative first step of the walk: up by the factor (1 + step), down by
        1/(1 + step), each later step squaring the factor (up to x2 up, x0.8 down), so a
        good ``q_start`` (e.g. a local optimizer's answer) is bracketed by two DP solves
        per limit kind. Default: the x2 / x0.8 walk.
    max_evaluations : int, optional
        Stop (``success=False``) before the DP solve that would exceed this many.
    time_limit : float, optional
        Wall-time limit of the whole search [s] (default :data:`DEFAULT_TIME_LIMIT`; every
        trial's DP shares it): past it ``success`` is False and ``timed_out`` True.

    Only decided trials move the ends: ``feasible_q0`` always has a DP design meeting
    every constraint and ``infeasible_q0`` is always a q_0 where the DP's lower bound
    exceeds a limit (or the staging is impossible); an undecided trial (the DP bracket
    straddles the limit) during the walk is passed over, during the bisection it stops it.
    """
    def stopped(text):
        return DeploymentQBracket(False, math.nan, math.nan, message=text, timed_out=True)

    return _bounded(lambda: _dp_max_deployment_q(problem, stages, stages_per_parachute, grid,
                                                 rtol, q_max, q_start, step, max_evaluations),
                    time_limit, stopped)


def _dp_max_deployment_q(problem, stages, stages_per_parachute, grid, rtol, q_max, q_start,
                         step, max_evaluations) -> DeploymentQBracket:
    p = problem
    z_lim = p.altitude_limit
    t_lim = p.max_time
    if z_lim is None and t_lim is None:
        return DeploymentQBracket(False, math.nan, math.nan, message=(
            "no altitude or time limit: the largest q_0 is the staging supremum (alpha -> 1);"
            " see recopt.globalcheck.convex.max_deployment_q_bound"))
    count = 0

    def trial(q0):
        nonlocal count
        if max_evaluations is not None and count >= max_evaluations:
            raise _OutOfBudget
        pq = p.with_values(deployment_q=q0)
        objs = (["altitude"] if z_lim is not None else []) + (["time"] if t_lim is not None
                                                              else [])
        verdict, design = "unknown", None
        for obj in objs:
            _check_time()
            count += 1
            r = dp_optimum(pq, stages, obj, grid=grid, stages_per_parachute=stages_per_parachute)
            if r.timed_out:
                raise _TimeUp
            if r.success:
                return "feasible", r.design
            if not math.isfinite(r.value):  # staging impossible (or unsupported)
                return ("infeasible" if "infeasible" in r.message or "no grid path"
                        in r.message else "unsupported:" + r.message), None
            limit = z_lim if obj == "altitude" else t_lim
            if math.isfinite(r.lower_bound) and r.lower_bound > limit:
                return "infeasible", None
        return verdict, design

    def search():
        top = q_max or 64.0 * p.deployment_q
        q = min(p.deployment_q if q_start is None else q_start, top)
        up, down = (2.0, 0.8) if step is None else (1.0 + step, 1.0 / (1.0 + step))
        v, d = trial(q)
        if v.startswith("unsupported"):
            return DeploymentQBracket(False, math.nan, math.nan, message=v, evaluations=count)
        if v == "feasible":  # walk up to the first q_0 that is proven infeasible
            lo, d_lo, hi = q, d, None
            while hi is None:
                if lo >= top:
                    return DeploymentQBracket(False, lo, math.inf, d_lo,
                                          Message("feasible up to q_max = {q:g}",
                                                  q=Quantity(top, "pressure")), count)
                q = min(up * q, top)  # from the last trial (feasible or undecided)
                up = min(up * up, 2.0) if step is not None else up
                v, d = trial(q)
                if v == "feasible":
                    lo, d_lo = q, d
                elif v == "infeasible":
                    hi = q
                elif q >= top:
                    return DeploymentQBracket(False, lo, math.inf, d_lo, Message(
                        "feasible at {lo:.8g}, undecided up to q_max = {top:g}",
                        lo=Quantity(lo, "pressure"), top=Quantity(top, "pressure")), count)
        else:  # walk down to the first feasible q_0 (the feasible set is taken as an interval)
            hi = q if v == "infeasible" else None
            lo = None
            while lo is None:
                q_prev, q = q, down * q
                down = max(down * down, 0.8) if step is not None else down
                if q <= p.final_q:
                    return DeploymentQBracket(
                        False, math.nan, math.inf if hi is None else hi, message=Message(
                            "no q_0 between q_F and {q:.6g} meets the limits with N = {n}",
                            q=Quantity(q_prev, "pressure"), n=stages), evaluations=count)
                v, d = trial(q)
                if v == "feasible":
                    lo, d_lo = q, d
                elif v == "infeasible":
                    hi = q
            if hi is None:
                return DeploymentQBracket(False, lo, math.inf, d_lo, Message(
                    "feasible at {lo:.8g}; every trial above it was undecided (the DP bracket "
                    "straddles the limit): no proven infeasible q_0",
                    lo=Quantity(lo, "pressure")), count)
        at_lo = [d_lo]  # the last feasible trial is the design at the bracket's lo

        def feasible(q):
            v, d = trial(q)
            if v == "feasible":
                at_lo[0] = d
            return {"feasible": True, "infeasible": False}.get(v)

        edge = bisect(feasible, lo, hi, rtol=rtol, geometric=True)
        lo, hi, d_lo, closed = edge.lo, edge.hi, at_lo[0], edge.closed
        note = ("" if edge.undecided is None else
                Message("; undecided at q_0 = {q:.8g}: the DP bracket straddles the limit (its "
                        "resolution)", q=Quantity(edge.undecided, "pressure")))
        return DeploymentQBracket(
            True, lo, hi, d_lo,
            Message("largest q_0 in [{lo:.8g}, {hi:.8g}] with N = {n} (bisection on DP solves, "
                    "{grid} nodes{stop}){note}", lo=Quantity(lo, "pressure"),
                    hi=Quantity(hi, "pressure"), n=stages, grid=grid,
                    stop="" if closed else ", stopped at the DP resolution", note=note), count)

    try:
        return search()
    except _OutOfBudget:
        return DeploymentQBracket(False, math.nan, math.nan, message=(
            f"stopped after {count} DP solves (max_evaluations)"), evaluations=count)


class _OutOfBudget(Exception):
    """dp_max_deployment_q used its max_evaluations."""
