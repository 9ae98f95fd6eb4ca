"""The result of the dynamic-programming check and the certificate built on it."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from recopt.units import Message, Quantity

__all__ = ["DPResult", "certify", "in_bracket"]


@dataclass
class DPResult:
    """Global optimum of the load-limited staging problem by dynamic programming.

    Attributes
    ----------
    value : float
        Objective of the best design found (polished DP path), re-evaluated by
        :func:`recopt.procedure.evaluate`. [ft], [s], or weighted
    alphas : list of float
        alpha_n of that design. [-]
    q_disreef : list of float
        q_DRn of that design. [psf]
    success : bool
        True only if the problem is in the supported class and the design meets every
        constraint of the problem.
    message : str
        What was solved, or why not.
    resolution : float
        Grid step in ln q (relative step in q). [-]
    objective : str
    stages : int
        N.
    grid_value : float
        Optimum over the grid (a feasible design: an upper bound). [objective unit]
    lower_bound, upper_bound : float
        Bracket for the global optimum over load-limited designs: ``upper_bound`` =
        ``value`` (a feasible design), ``lower_bound`` = ``grid_value`` minus the
        rounding-error estimate ``error_estimate``.
    error_estimate : float
        Estimated cost of rounding the continuous optimum to the grid: sum |g_i| h +
        (h/2)^2/2 sum |H_ij| of the objective over the interior ln q nodes at the
        polished design (g = 0 at an interior optimum, so the error is O(h^2); g is
        nonzero only where a DAR constraint is active, and the error is then O(h)).
        A second-order Taylor estimate, not a proof.
    grid_points : int
    stages_per_parachute : list of int or None
        The parachute assignment of the optimum (None: no DAR block imposed).
    design : recopt.procedure.Design or None
        The independent re-evaluation of the design.
    timed_out : bool
        The call stopped at its ``time_limit`` (``success`` False, no bound).
    """

    value: float
    alphas: list
    q_disreef: list
    success: bool
    message: str
    resolution: float
    objective: str = "altitude"
    stages: int = 0
    grid_value: float = math.nan
    lower_bound: float = math.nan
    upper_bound: float = math.nan
    error_estimate: float = math.nan
    grid_points: int = 0
    stages_per_parachute: list | None = None
    design: object = field(default=None, repr=False)
    timed_out: bool = False

    @property
    def gap(self) -> float:
        """upper_bound - lower_bound, the width of the bracket. [objective unit]"""
        return self.upper_bound - self.lower_bound


def fail(message, objective, stages, points=0, resolution=math.nan):
    return DPResult(math.nan, [], [], False, message, resolution, objective, stages,
                    grid_points=points)


def grid_lower_bound(value, grid_value, err, notes):
    """grid_value - err (the bracket's lower end), never above the polished ``value``."""
    lower = grid_value - err if np.isfinite(err) else math.nan
    if np.isfinite(lower) and value < lower:
        notes.append(f"warning: polished value {value:.10g} below the grid bound {lower:.10g}; "
                     "the rounding estimate is too small")
        lower = value
    return lower


def make_dp_result(chosen, value, lower, success, notes, step, objective, n, grid_value, err,
                   points, counts):
    return DPResult(
        value=float(value), alphas=list(chosen.stages.alpha),
        q_disreef=list(chosen.stages.q_disreef), success=bool(success),
        message=Message.join("; ", notes), resolution=step, objective=objective, stages=n,
        grid_value=float(grid_value), lower_bound=float(lower), upper_bound=float(value),
        error_estimate=float(err), grid_points=points,
        stages_per_parachute=None if counts is None else list(counts), design=chosen)


def verdict(chosen, check_limits, notes, violates, relaxed=None) -> bool:
    """Whether a DP's design succeeds: it meets every constraint, or (``check_limits``
    False) the staging constraints. ``notes`` gain what it violates (after ``violates``,
    marked "(ignored)" where the limits are not checked) and, when a staging constraint the
    DP relaxed is violated, the sentence ``relaxed``."""
    feasible = chosen.feasible  # a property that judges every constraint: asked once
    if not feasible:
        notes.append(("" if check_limits else "(ignored) ") + violates
                     + "; ".join(chosen.violations))
    staging = None if feasible else chosen.staging_met  # feasible implies the staging
    if staging is False and relaxed:
        notes.append(relaxed)
    return feasible or (not check_limits and staging)


def objective_of(design, objective, weights):
    if objective == "altitude":
        return design.altitude_loss
    if objective == "time":
        return design.total_time
    return weights[0] * design.altitude_loss + weights[1] * design.total_time


def certify(value, dp: DPResult, rtol=1e-6, kind="dimensionless") -> tuple:
    """Is a local optimum's ``value`` globally optimal according to ``dp``?

    ``kind`` is the unit kind of ``value`` (recopt.units), for the sentence.

    Returns
    -------
    (bool, str)
        True when lower_bound - tol <= value <= upper_bound + tol, tol = rtol |upper|:
        the local solver is at least as good as the best DP design and not better than
        the DP's lower bound (which would mean one of the two is wrong).
    """
    if not dp.success or not np.isfinite(dp.lower_bound):
        return False, Message("no DP certificate: {m}", m=dp.message)
    if not math.isfinite(value):
        return False, Message("no DP certificate: the value {v} is not finite", v=value)
    q = dict(value=Quantity(value, kind), lo=Quantity(dp.lower_bound, kind),
             hi=Quantity(dp.upper_bound, kind))
    if in_bracket(value, dp.lower_bound, dp.upper_bound, rtol):
        return True, Message("certified global: {value:.8g} in the DP bracket [{lo:.8g~}, "
                             "{hi:.8g~}] {hi:unit}", **q)
    if value > dp.upper_bound + rtol * abs(dp.upper_bound):
        return False, Message("not optimal: DP found {hi:.8g} < {value:.8g} ({pct:.3g} % "
                              "worse)", pct=(value / dp.upper_bound - 1) * 100, **q)
    return False, Message("inconsistent: {value:.8g} below the DP lower bound {lo:.8g}", **q)


def in_bracket(value, lower, upper, rtol) -> bool:
    """:func:`certify`'s test: lower - tol <= value <= upper + tol, tol = rtol |upper|
    (False for a value that is not a number)."""
    tol = rtol * abs(upper)
    return lower - tol <= value <= upper + tol
