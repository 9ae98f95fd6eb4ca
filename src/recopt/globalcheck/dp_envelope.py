"""The largest deployment q_0 that meets every limit, bracketed by dynamic programming."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from recopt.core.bisection import bisect
from recopt.globalcheck.deadline import DEFAULT_TIME_LIMIT, TimeUp, bounded, check_time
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

    return bounded(lambda: _dp_max_deployment_q(problem, stages, stages_per_parachute, grid,
                                                rtol, q_max, q_start, step, max_evaluations),
                   time_limit, stopped)


def _dp_max_deployment_q(problem, stages, stages_per_parachute, grid, rtol, q_max, q_start,
                         step, max_evaluations) -> DeploymentQBracket:
    p = problem
    if p.altitude_limit is None and p.max_time is None:
        return DeploymentQBracket(False, math.nan, math.nan, message=(
            "no altitude or time limit: the largest q_0 is the staging supremum (alpha -> 1);"
            " see recopt.globalcheck.convex.max_deployment_q_bound"))
    trials = _Trials(p, stages, stages_per_parachute, grid, max_evaluations)
    try:
        return _search(trials, rtol, q_max, q_start, step)
    except _OutOfBudget:
        return DeploymentQBracket(False, math.nan, math.nan, message=(
            f"stopped after {trials.count} DP solves (max_evaluations)"),
            evaluations=trials.count)


@dataclass
class _Trials:
    """The DP solves of one search: the verdict at each trial q_0, counted."""

    problem: object
    stages: int
    stages_per_parachute: object
    grid: int
    max_evaluations: int | None
    count: int = 0  #: DP solves so far
    #: the design of the last feasible trial of the bisection (the design at its lo)
    at_lo: object = None

    def __call__(self, q0):
        """(verdict, design) at ``q0``: "feasible" (with the DP's design), "infeasible",
        "unknown" (the DP's bracket straddles a limit) or "unsupported:" and why."""
        if self.max_evaluations is not None and self.count >= self.max_evaluations:
            raise _OutOfBudget
        p = self.problem
        pq = p.with_values(deployment_q=q0)
        limits = [(obj, limit) for obj, limit in (("altitude", p.altitude_limit),
                                                  ("time", p.max_time)) if limit is not None]
        for obj, limit in limits:
            check_time()
            self.count += 1
            r = dp_optimum(pq, self.stages, obj, grid=self.grid,
                           stages_per_parachute=self.stages_per_parachute)
            verdict = _verdict(r, limit)
            if verdict is not None:
                return verdict, r.design if verdict == "feasible" else None
        return "unknown", None

    def feasible(self, q0):
        """True, False or None (undecided) at ``q0``, for the bisection."""
        v, d = self(q0)
        if v == "feasible":
            self.at_lo = d
        return {"feasible": True, "infeasible": False}.get(v)


def _verdict(r, limit):
    """A DP solve's verdict on its trial q_0, or None where its bracket straddles ``limit``."""
    if r.timed_out:
        raise TimeUp
    if r.success:
        return "feasible"
    if not math.isfinite(r.value):  # staging impossible (or unsupported)
        return ("infeasible" if "infeasible" in r.message or "no grid path" in r.message
                else "unsupported:" + r.message)
    if math.isfinite(r.lower_bound) and r.lower_bound > limit:
        return "infeasible"
    return None


def _search(trials, rtol, q_max, q_start, step) -> DeploymentQBracket:
    """Walk from the first trial to a feasible / infeasible pair, then bisect between them."""
    p = trials.problem
    top = q_max or 64.0 * p.deployment_q
    q = min(p.deployment_q if q_start is None else q_start, top)
    v, d = trials(q)
    if v.startswith("unsupported"):
        return DeploymentQBracket(False, math.nan, math.nan, message=v, evaluations=trials.count)
    if v == "feasible":
        found = _walk_up(trials, q, d, 2.0 if step is None else 1.0 + step, step is not None,
                         top)
    else:
        found = _walk_down(trials, q, v, 0.8 if step is None else 1.0 / (1.0 + step),
                           step is not None)
    if isinstance(found, DeploymentQBracket):
        return found
    return _bisected(trials, *found, rtol)


def _walk_up(trials, q, d, up, growing, top):
    """(lo, its design, hi): up from a feasible ``q`` to the first q_0 proven infeasible
    (the factor ``up`` squared at each step while ``growing``, up to 2), or the answer
    that none is below ``top``."""
    lo, d_lo = q, d
    while True:
        if lo >= top:
            return DeploymentQBracket(False, lo, math.inf, d_lo,
                                      Message("feasible up to q_max = {q:g}",
                                              q=Quantity(top, "pressure")), trials.count)
        q = min(up * q, top)  # from the last trial (feasible or undecided)
        up = min(up * up, 2.0) if growing else up
        v, d = trials(q)
        if v == "feasible":
            lo, d_lo = q, d
        elif v == "infeasible":
            return lo, d_lo, q
        elif q >= top:
            return DeploymentQBracket(False, lo, math.inf, d_lo, Message(
                "feasible at {lo:.8g}, undecided up to q_max = {top:g}",
                lo=Quantity(lo, "pressure"), top=Quantity(top, "pressure")), trials.count)


def _walk_down(trials, q, v, down, growing):
    """(lo, its design, hi): down from a trial that is not feasible (verdict ``v``) to the
    first feasible q_0 (the feasible set is taken as an interval), or the answer that
    there is none above q_F, or no proven infeasible q_0 above it."""
    p = trials.problem
    hi = q if v == "infeasible" else None
    while True:
        q_prev, q = q, down * q
        down = max(down * down, 0.8) if growing else down
        if q <= p.final_q:
            return DeploymentQBracket(
                False, math.nan, math.inf if hi is None else hi, message=Message(
                    "no q_0 between q_F and {q:.6g} meets the limits with N = {n}",
                    q=Quantity(q_prev, "pressure"), n=trials.stages), evaluations=trials.count)
        v, d = trials(q)
        if v == "feasible":
            break
        if v == "infeasible":
            hi = q
    if hi is None:
        return DeploymentQBracket(False, q, math.inf, d, Message(
            "feasible at {lo:.8g}; every trial above it was undecided (the DP bracket "
            "straddles the limit): no proven infeasible q_0",
            lo=Quantity(q, "pressure")), trials.count)
    return q, d, hi


def _bisected(trials, lo, d_lo, hi, rtol) -> DeploymentQBracket:
    """The bracket bisected from [lo, hi] (feasible, infeasible) to ``rtol`` or to the
    DP's resolution."""
    trials.at_lo = d_lo  # the last feasible trial is the design at the bracket's lo
    edge = bisect(trials.feasible, lo, hi, rtol=rtol, geometric=True)
    note = ("" if edge.undecided is None else
            Message("; undecided at q_0 = {q:.8g}: the DP bracket straddles the limit (its "
                    "resolution)", q=Quantity(edge.undecided, "pressure")))
    return DeploymentQBracket(
        True, edge.lo, edge.hi, trials.at_lo,
        Message("largest q_0 in [{lo:.8g}, {hi:.8g}] with N = {n} (bisection on DP solves, "
                "{grid} nodes{stop}){note}", lo=Quantity(edge.lo, "pressure"),
                hi=Quantity(edge.hi, "pressure"), n=trials.stages, grid=trials.grid,
                stop="" if edge.closed else ", stopped at the DP resolution", note=note),
        trials.count)


class _OutOfBudget(Exception):
    """dp_max_deployment_q used its max_evaluations."""
