"""Designs robust by construction: ``recopt optimize --robust P``.

The optimizer's limits are backed off by margins found from the Monte Carlo, and the
back-off is iterated to a fixed point: optimize with the backed-off limits, fly the
optimum's hardware under the dispersions, and rescale each limit by the ratio of its
quantity's P-quantile (an upper confidence bound of it) to the true limit, until that
ratio is 1. The robust optimum is then flown again with a fresh seed, and its
exceedance of each limit is reported with its Wilson interval.

Limit kinds: the opening loads (DLL, one back-off for every stage: the largest load
ratio of a flight), the altitude (max_altitude_loss and ALT_F) and the total time
(max_time). With K kinds dispersed, each gets the level 1 - (1 - P)/K (Bonferroni), so
that all limits hold together with probability >= P. Samples with a drawn failure
(stage skipped, cutter never fires) are not part of P: a robust design against failures
is another question.

Two models, each optimized and flown by its own tools: the closed form
(:func:`recopt.optimizer.optimize`, flights by Eqs. 43-45), or the trajectory
(:func:`recopt.trajopt.optimize_trajectory` at a dive angle and atmosphere, flights by
the batch simulator).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from recopt.errors import ProblemError, check_count
from recopt.montecarlo import flight as _flight
from recopt.montecarlo.sampling import check_dispersions, draw
from recopt.montecarlo.stats import wilson_interval
from recopt.problem import check_problem
from recopt.units import Message, Quantity

__all__ = ["robust_optimize", "RobustResult", "DEFAULT_ROBUST_SAMPLES", "DEFAULT_SAMPLES",
           "MAX_ITERATIONS", "robust_hint", "breaks_a_limit"]

DEFAULT_ROBUST_SAMPLES = 20_000
#: default samples per iteration by model (a trajectory sample costs far more than a
#: closed-form one)
DEFAULT_SAMPLES = {"closed-form": DEFAULT_ROBUST_SAMPLES, "trajectory": 4_000}
MAX_ITERATIONS = 16
#: most flights per iteration: each of up to MAX_ITERATIONS iterations and the check flies
#: them all
MAX_SAMPLES = 10_000_000
_RTOL = 1e-3  #: the fixed point: every backed-off quantile within 0.1 % of its limit
#: or, where a quantile is steep or jumps across its limit, the factor bracketed to 1 %
_BRACKET_RTOL = 1e-2
_FRESH = 1_000_003  #: the check's seed is the iterations' plus this (other streams)


@dataclass
class RobustResult:
    """A robust optimum beside the nominal one (report units)."""

    success: bool
    status: str  #: "robust", "infeasible", "not_converged", "not_robust"
    message: str
    probability: float  #: P
    result: object  #: OptimizationResult of the last backed-off problem
    design: object  #: the robust design, evaluated on the true problem
    nominal: object  #: OptimizationResult of the nominal problem
    factors: dict  #: limit kind -> back-off factor (limit divided by it)
    iterations: list = field(default_factory=list)
    check: dict = field(default_factory=dict)  #: fresh-seed Monte Carlo of the design
    samples: int = 0
    seed: int = 0
    model: str = "closed-form"
    settings: dict = field(default_factory=dict)  #: dive_angle [deg], atmosphere
    backed_off: object = None  #: the Problem with the backed-off limits of ``result``

    def price(self) -> dict:
        """The robust optimum against the nominal one: q0, altitude loss, total time.

        Closed form: the designs' own q0, altitude loss and time; trajectory: each
        optimum's re-flight (the hardware's flight does not depend on the limits).
        """
        nominal, robust = _measures(self.model, self.nominal), _measures(self.model, self.result)
        if self.design is None:
            robust = {}
        out = {}
        for key in ("q0", "altitude_loss", "total_time"):
            nom, rob = nominal.get(key), robust.get(key)
            out[key] = {"nominal": nom, "robust": rob,
                        "change_percent": 100.0 * (rob - nom) / nom
                        if nom and rob is not None else None}
        return out

    def to_dict(self) -> dict:
        """The ``robust`` object of ``recopt optimize --robust P --json``."""
        return {"probability": self.probability, "success": self.success,
                "status": self.status, "message": self.message, "samples": self.samples,
                "seed": self.seed, "model": self.model, **self.settings,
                "factors": self.factors, "limits": self.limits(),
                "iterations": self.iterations, "check": self.check, "price": self.price()}

    def limits(self) -> dict:
        """The backed-off limits the robust optimum was found with."""
        p = self.backed_off
        if p is None:
            return {}
        return {"design_limit_load": p.design_limit_load,
                "max_altitude_loss": p.max_altitude_loss, "final_altitude": p.final_altitude,
                "max_time": p.max_time}


def _measures(model, result):
    """q0 [psf], altitude loss [ft] and total time [s] of an optimization result."""
    if result is None:
        return {}
    if model == "trajectory":
        v = result.verification
        return {"q0": float(result.q0), "altitude_loss": v.get("altitude_loss"),
                "total_time": v.get("total_time")}
    d = result.design
    return {"q0": d.q0, "altitude_loss": d.altitude_loss, "total_time": d.total_time}


def _kinds(problem):
    kinds = ["load"]
    if problem.max_altitude_loss is not None or problem.final_altitude is not None:
        kinds.append("altitude")
    if problem.max_time is not None:
        kinds.append("time")
    return kinds


def _backed_off(problem, factors):
    """The problem with every limit kind divided by its factor (the budget shrunk)."""
    changes = {"design_limit_load": problem.design_limit_load / factors["load"]}
    f = factors.get("altitude")
    if f is not None:
        if problem.max_altitude_loss is not None:
            changes["max_altitude_loss"] = problem.max_altitude_loss / f
        if problem.final_altitude is not None:
            budget = problem.deployment_altitude - problem.final_altitude
            changes["final_altitude"] = problem.deployment_altitude - budget / f
    if factors.get("time") is not None:
        changes["max_time"] = problem.max_time / factors["time"]
    return problem.with_values(**changes)


def _ratio_task(shared, chunk):
    """One chunk's limit ratios (module level: it runs in a worker)."""
    problem, nominal, dispersions, samples, seed, chunk_size = shared
    count = min(chunk_size, samples - chunk * chunk_size)
    s = draw(nominal, dispersions, seed, chunk, count)
    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
        f = _flight.fly(nominal, s)
    keep = ~(s["stage_skipped"].any(axis=1) | s["cutter_never_fires"].any(axis=1))
    lost = np.where(f.reached, f.altitude_loss, np.inf)[keep]
    out = {"load": f.load.max(axis=1)[keep] / problem.design_limit_load}
    if "altitude" in _kinds(problem):
        parts = []
        if problem.max_altitude_loss is not None:
            parts.append(lost / problem.max_altitude_loss)
        if problem.final_altitude is not None:
            parts.append(lost / (s["altitude"][keep] - problem.final_altitude))
        out["altitude"] = np.maximum.reduce(parts)
    if "time" in _kinds(problem):
        out["time"] = np.where(f.reached, f.total_time, np.inf)[keep] / problem.max_time
    return chunk, out


def _ratios(problem, nominal, dispersions, samples, seed, workers=0):
    """Per flight, each limit kind's quantity over its true limit (inf: never reaches q_F).

    Chunks of the model's size (:func:`recopt.montecarlo.run.chunk_size_for`) on
    ``workers`` local processes (0: this one), taken in chunk order.
    """
    from recopt.batch import run_chunks
    from recopt.montecarlo.run import chunk_size_for

    chunk_size = chunk_size_for(nominal.model)
    parts = {}
    shared = (problem, nominal, dispersions, samples, seed, chunk_size)
    run_chunks(_ratio_task, shared, range(math.ceil(samples / chunk_size)),
               lambda r: parts.__setitem__(r[0], r[1]), workers=workers,
               preload=["recopt.montecarlo.robust"])
    ratios = {k: np.concatenate([parts[c][k] for c in sorted(parts)]) for k in _kinds(problem)}
    return ratios, ratios["load"].size


#: confidence with which each limit kind's quantile is bounded from above
BOUND_CONFIDENCE = 0.975


def bound_rank(n, level, confidence=BOUND_CONFIDENCE):
    """Smallest rank whose order statistic bounds the ``level`` quantile from above.

    Of ``n`` flights, the number below the true quantile is binomial(n, level), so the
    order statistic of rank r (1-based) lies at or above the quantile with probability
    P(Binomial(n, level) <= r - 1), the regularized incomplete beta function
    I_{1-level}(n - r + 1, r). Returns the smallest r where that reaches ``confidence``,
    or None when even the largest flight does not (1 - level^n < confidence): then no
    order statistic is such a bound.
    """
    from scipy.special import betainc

    def covered(k):  # P(Binomial(n, level) <= k), 0 <= k < n
        return float(betainc(n - k, k + 1, 1.0 - level))

    if n < 1 or covered(n - 1) < confidence:
        return None
    lo, hi = 0, n - 1  # the smallest k with covered(k) >= confidence, in log2(n) steps
    while lo < hi:
        mid = (lo + hi) // 2
        if covered(mid) >= confidence:
            hi = mid
        else:
            lo = mid + 1
    return lo + 1


def minimum_samples(level, confidence=BOUND_CONFIDENCE):
    """Fewest flights whose largest bounds the ``level`` quantile with ``confidence``.

    The largest of n flights lies above the quantile with probability 1 - level^n.
    """
    n = max(1, math.ceil(math.log1p(-confidence) / math.log(level)))
    while -math.expm1(n * math.log(level)) < confidence:  # rounding of the logarithms
        n += 1
    return n


def _upper_quantile(values, level):
    """An upper 97.5 % confidence bound of the ``level`` quantile (an order statistic).

    The exact binomial rank of :func:`bound_rank`; None when the flights are too few
    for any order statistic to be one.
    """
    rank = bound_rank(values.size, level)
    if rank is None:
        return None
    return float(np.partition(values, rank - 1)[rank - 1])


def _update_brackets(factors, quantiles, brackets):
    """Record each kind's factor as too lax (quantile above 1) or safe (at or below 1).

    A larger factor tightens the limit, so the quantile falls as the factor grows: the
    bracket is the largest lax factor and the smallest safe one, each kept with the other
    kinds' factors it was found at (the kinds interact: a tighter altitude budget lowers
    the loads too). An end no longer on its side of the newest gives way to it.
    """
    for k, q in quantiles.items():
        f = factors[k]
        found = (f, {j: v for j, v in factors.items() if j != k})
        lax, safe = brackets[k]
        if q > 1.0:
            lax = found if lax is None or f > lax[0] else lax
            safe = safe if safe is None or safe[0] > f else None
        else:
            safe = found if safe is None or f < safe[0] else safe
            lax = lax if lax is None or lax[0] < f else None
        brackets[k] = [lax, safe]


def _narrow(bracket, factors, k):
    """The bracket's ends are within _BRACKET_RTOL and both were found at the other kinds'
    present factors (to _RTOL)."""
    lax, safe = bracket
    if lax is None or safe is None or safe[0] / lax[0] - 1.0 > _BRACKET_RTOL:
        return False
    return all(abs(end[1][j] / factors[j] - 1.0) <= _RTOL
               for end in bracket for j in end[1])


def _at_a_jump(factors, k, q, bracket):
    """True at the safe end of a narrow bracket (:func:`_narrow`) where the ratio step
    would leave it: the quantile jumps across 1 there (a few flights that barely reach
    q_F), so no factor gives 1 within _RTOL."""
    lax, safe = bracket
    f = factors[k]
    return q <= 1.0 and _narrow(bracket, factors, k) and f == safe[0] and f * q <= lax[0]


def _next_factors(factors, quantiles, brackets):
    """The next back-off factors: the ratio update f q, safeguarded by the bracket.

    Where the ratio update leaves a kind's bracket (it overshoots where the quantile is
    steep or jumps) the bracket is halved instead (geometric mean of its ends), or, once
    it is narrow (:func:`_narrow`), the factor goes to its safe end. A narrow bracket
    found at other factors of the other kinds does not hold the ratio step back: its end
    on the far side of the step is dropped.
    """
    out = {}
    for k, q in quantiles.items():
        step = max(1.0, factors[k] * q)  # a limit with margin to spare is not backed off
        lax, safe = brackets[k]
        if lax is not None and safe is not None and not lax[0] < step < safe[0]:
            if _narrow(brackets[k], factors, k):
                step = safe[0]
            elif safe[0] / lax[0] - 1.0 <= _BRACKET_RTOL:
                brackets[k] = [None, safe] if step <= lax[0] else [lax, None]
            else:
                step = math.sqrt(lax[0] * safe[0])
        out[k] = step
    return out


class _Solver:
    """The optimizer of one model, and the design of its result on the true problem."""

    def __init__(self, problem, model, objective, free, dive_angle, atmosphere, kwargs):
        self.problem, self.model, self.objective, self.free = problem, model, objective, free
        self.dive_angle = float(dive_angle)
        self.atmosphere, self.kwargs = atmosphere, kwargs
        self.settings = ({} if model == "closed-form" else
                         {"dive_angle": self.dive_angle, "atmosphere": atmosphere})

    def solve(self, problem, stages):
        if self.model == "trajectory":
            from recopt.trajopt import optimize_trajectory

            return optimize_trajectory(problem, self.objective, self.free, stages,
                                       dive_angle=self.dive_angle, atmosphere=self.atmosphere,
                                       check=False)
        from recopt.optimizer import optimize

        return optimize(problem, self.objective, self.free, stages=stages, **self.kwargs)

    def stages(self, result):
        return len(result.drag_areas) if self.model == "trajectory" else result.stages

    def design(self, result):
        """The optimum's hardware evaluated against the true limits."""
        if self.model == "trajectory":
            from recopt.montecarlo.run import trajectory_hardware

            return trajectory_hardware(self.problem, result)
        from recopt.procedure import evaluate

        d = result.design
        return evaluate(self.problem, d.q0, d.stages.alpha, d.stages.drag_area,
                        d.stages_per_parachute, method="robust optimum")


def robust_optimize(problem, probability, dispersions=None, objective="altitude",
                    free=("alpha",), stages=None, *, samples=None, seed=0,
                    max_iterations=MAX_ITERATIONS, model="closed-form", dive_angle=90.0,
                    atmosphere="constant", workers=None, **optimize_kwargs) -> RobustResult:
    """The best design whose limits hold with probability >= ``probability``.

    Parameters
    ----------
    problem : Problem
    probability : float
        P in (0, 1), e.g. 0.99865 (3 sigma one-sided).
    dispersions : Dispersions, optional
        Default the problem's ``[dispersions]``.
    objective, free, stages
        As :func:`recopt.optimizer.optimize` (closed form) or
        :func:`recopt.trajopt.optimize_trajectory` (trajectory; ``free`` None is its
        default, drag areas and cutter delays).
    samples : int, optional
        Monte Carlo samples per iteration and of the check (default 20,000 closed form,
        4,000 trajectory, raised to :func:`minimum_samples` of each kind's level; fewer
        given is a ProblemError).
    seed : int
        Seed of the iterations' Monte Carlo; the check uses a fresh one (``seed +
        1,000,003``, other streams).
    max_iterations : int
        Bound on the fixed-point iterations.
    model : {"closed-form", "trajectory"}
        What is optimized and flown.
    dive_angle : float
        theta_0 [deg] (trajectory).
    atmosphere : {"constant", "standard"}
        Density model (trajectory).
    workers : int, optional
        Local processes of the trajectory Monte Carlo (default the cores; the closed
        form runs in this process).
    **optimize_kwargs
        Passed to :func:`recopt.optimizer.optimize` (closed form only).

    Returns
    -------
    RobustResult
        ``success`` needs a converged fixed point, a successful optimization and a check
        whose exceedance of every limit is at most 1 - P within its Wilson interval.
    """
    check_problem(problem)
    given = samples
    samples = _check_arguments(probability, samples, seed, max_iterations, model, dive_angle,
                               atmosphere, optimize_kwargs)
    seed, max_iterations = int(seed), int(max_iterations)  # numpy's whole numbers too
    level = 1.0 - (1.0 - probability) / len(_kinds(problem))
    samples = _enough_samples(samples, given is None, probability, level, len(_kinds(problem)))
    dispersions = _dispersions_of(problem, dispersions, probability)
    solver = _Solver(problem, model, objective, free, dive_angle, atmosphere, optimize_kwargs)
    search = _Search(problem, solver, dispersions, samples, seed, level=level,
                     workers=0 if model == "closed-form" else workers)
    nominal_res = solver.solve(problem, stages)

    def answer(ok, status, message, fixed, check=None):
        return RobustResult(ok, status, message, probability, fixed.result, fixed.design,
                            nominal_res, dict(fixed.factors), list(fixed.iterations),
                            check or {}, samples, seed, model, solver.settings,
                            fixed.backed_off)

    if not nominal_res.success:
        return answer(False, "infeasible",
                      Message("the nominal problem has no optimum: {why}",
                              why=nominal_res.message),
                      _FixedPoint({k: 1.0 for k in _kinds(problem)}, backed_off=None))
    fixed = search.iterate(nominal_res, max_iterations)
    if fixed.stop is not None:
        return answer(False, *fixed.stop, fixed)
    check = _check(problem, fixed.design, dispersions, samples, seed, probability,
                   fixed.nominal, search.workers)
    ok = fixed.converged and check["met"]
    status = "robust" if ok else ("not_converged" if not fixed.converged else "not_robust")
    return answer(ok, status, _verdict(ok, status, probability, check, fixed, max_iterations),
                  fixed, check)


def _check_arguments(probability, samples, seed, max_iterations, model, dive_angle,
                     atmosphere, optimize_kwargs) -> int:
    """ProblemError for an argument of :func:`robust_optimize` out of range; the samples."""
    from recopt.montecarlo.flight import MODELS

    if model not in MODELS:
        raise ProblemError("--model", model, f"one of {', '.join(MODELS)}")
    if samples is None:
        samples = DEFAULT_SAMPLES[model]
    if isinstance(probability, bool) or not isinstance(probability, (int, float)) or \
            not 0.0 < probability < 1.0:
        raise ProblemError("--robust", probability, "a probability P in (0, 1), e.g. 0.99865")
    for name, value, low, high in (("--robust-samples", samples, 100, MAX_SAMPLES),
                                   ("--seed", seed, 0, None),
                                   ("max_iterations", max_iterations, 1, None)):
        check_count(name, value, low, high)
    if model == "closed-form" and (float(dive_angle) != 90.0 or atmosphere != "constant"):
        raise ProblemError("--robust", probability,
                           "the closed form is vertical with constant density: --dive-angle "
                           "and --atmosphere standard need --model trajectory")
    if model == "trajectory" and optimize_kwargs:
        raise ProblemError("--robust", probability, "the trajectory optimizer takes no "
                           f"{', '.join(sorted(optimize_kwargs))}")
    return int(samples)


def _enough_samples(samples, default, probability, level, kinds) -> int:
    """The flights per iteration: enough for an order statistic to bound each quantile.

    A default count is raised to that minimum; a count given below it is a ProblemError.
    """
    need = minimum_samples(level)
    if need > MAX_SAMPLES:
        raise ProblemError("--robust", probability,
                           f"a P that {MAX_SAMPLES:,} flights can bound: each of the {kinds} "
                           f"limit kind(s) needs its {level:.10g}-quantile bounded from above "
                           f"with {100 * BOUND_CONFIDENCE:g} % confidence, which takes "
                           f"{need:,} flights")
    if default:
        return max(samples, need)
    if samples < need:
        raise ProblemError("--robust-samples", samples,
                           f"at least {need:,} for P = {probability:g} over {kinds} limit "
                           f"kind(s): with fewer flights not even the largest bounds each "
                           f"kind's {level:.6g}-quantile from above with "
                           f"{100 * BOUND_CONFIDENCE:g} % confidence")
    return samples


def _dispersions_of(problem, dispersions, probability):
    """The dispersions given, else the problem's; ProblemError if none is dispersed."""
    from recopt.montecarlo.dispersions import Dispersions, check_given

    dispersions = check_given(dispersions) or problem.dispersions or Dispersions()
    if not dispersions.items or all(d.is_zero for d in dispersions.items.values()):
        raise ProblemError("--robust", probability,
                           "needs dispersions ([dispersions] in the problem file, or "
                           "--dispersions FILE): without them the nominal optimum is robust")
    return dispersions


@dataclass
class _FixedPoint:
    """Where the back-off iteration stands (or stopped)."""

    factors: dict  #: limit kind -> back-off factor
    iterations: list = field(default_factory=list)  #: one record per iteration
    result: object = None  #: OptimizationResult of the backed-off problem
    backed_off: object = None  #: that Problem
    design: object = None  #: its hardware on the true problem
    nominal: object = None  #: the design's nominal flight model
    converged: bool = False
    jumps: list = field(default_factory=list)  #: kinds settled at a bracketed jump
    stop: tuple | None = None  #: (status, message) of an iteration that ends the search


@dataclass
class _Search:
    """The back-off fixed point of one robust optimization."""

    problem: object
    solver: _Solver
    dispersions: object
    samples: int
    seed: int
    level: float  #: each limit kind's quantile level (Bonferroni)
    workers: object  #: local processes of the flights (0: this one)

    def iterate(self, nominal_res, max_iterations) -> _FixedPoint:
        """Back off the limits until every quantile settles (or a stop, or the bound)."""
        kinds = _kinds(self.problem)
        fixed = _FixedPoint({k: 1.0 for k in kinds}, result=nominal_res,
                            backed_off=self.problem)
        brackets = {k: [None, None] for k in kinds}  # per kind: largest lax, smallest safe
        n_stages = self.solver.stages(nominal_res)
        for it in range(max_iterations):
            if it and not self._solve_backed_off(fixed, it, n_stages):
                return fixed
            quantiles = self._quantiles(fixed)
            if quantiles is None:
                return fixed
            _update_brackets(fixed.factors, quantiles, brackets)
            if all(_settled(fixed.factors, k, q, brackets[k]) for k, q in quantiles.items()):
                fixed.converged = all(math.isfinite(q) for q in quantiles.values())
                fixed.jumps = [k for k, q in quantiles.items() if abs(q - 1.0) > _RTOL
                               and _at_a_jump(fixed.factors, k, q, brackets[k])]
                return fixed
            for k, q in quantiles.items():
                if not math.isfinite(q):
                    fixed.stop = ("not_robust", _never_reached(self.problem, fixed.design, k))
                    return fixed
            fixed.factors = _next_factors(fixed.factors, quantiles, brackets)
        return fixed

    def _solve_backed_off(self, fixed, it, n_stages) -> bool:
        """Optimize with the limits backed off by the present factors; False if none."""
        fixed.backed_off = _backed_off(self.problem, fixed.factors)
        fixed.result = self.solver.solve(fixed.backed_off, n_stages)
        if fixed.result.success:
            return True
        fixed.design = None
        fixed.stop = ("infeasible", Message(
            "no design meets the backed-off limits (iteration {it}, factors {factors}): "
            "{why}", it=it, factors=dict(fixed.factors), why=fixed.result.message))
        return False

    def _quantiles(self, fixed) -> dict:
        """Fly the optimum's hardware: each kind's upper quantile of its limit ratio.

        None (with ``fixed.stop`` saying why) when too few flights are left to bound them.
        """
        fixed.design = self.solver.design(fixed.result)
        fixed.nominal = _flight.nominal_from_design(
            fixed.design, self.solver.model, self.solver.dive_angle, self.solver.atmosphere,
            end_q=self.problem.final_q)
        check_dispersions(fixed.nominal, self.dispersions)
        ratios, _ = _ratios(self.problem, fixed.nominal, self.dispersions, self.samples,
                            self.seed, self.workers)
        quantiles = {k: _upper_quantile(v, self.level) for k, v in ratios.items()}
        if any(q is None for q in quantiles.values()):
            used = min(v.size for v in ratios.values())
            fixed.stop = ("not_robust", Message(
                "only {used} of {n} flights are without a drawn failure: too few for any of "
                "them to bound the {level}-quantile from above with {conf} % confidence",
                used=used, n=self.samples, level=f"{self.level:.6g}",
                conf=f"{100 * BOUND_CONFIDENCE:g}"))
            return None
        fixed.iterations.append({"factors": dict(fixed.factors), "quantiles": quantiles,
                                 "q0": fixed.design.q0, "value": fixed.result.value})
        return quantiles


def _never_reached(problem, design, kind) -> Message:
    """Why no back-off helps when too many flights never reach q_F, and what would: their
    last canopy's terminal q, W_T / ((C_D S)_N + (C_D S)_M/S) (the same at any density),
    lies above q_F."""
    area = float(design.stages.drag_area[-1]) + problem.payload_drag_area
    q_t = problem.weight / area
    # the formula of the number shown: the payload's drag is in it where there is some
    formula = ("W_T / ((C_D S)_N + (C_D S)_M/S)" if problem.payload_drag_area > 0.0
               else "W_T / (C_D S)_N")
    return Message("more than 1 - P of the flights never reach q_F: the last canopy's "
                   "terminal q " + formula + " = {q_t:.4g} is only {margin} below q_F = "
                   "{q_f:g}, within what the dispersions of its drag area and W_T move it; "
                   "no back-off of the {kind} limit helps: a larger last canopy, a higher "
                   "q_F or narrower dispersions would",
                   q_t=Quantity(q_t, "pressure"), q_f=Quantity(problem.final_q, "pressure"),
                   margin=f"{100 * (1 - q_t / problem.final_q):.2g} %", kind=kind)


def _settled(factors, k, q, bracket) -> bool:
    """Kind ``k``'s quantile ratio ``q`` is at its limit, safely below an unused one, or
    at a bracketed jump."""
    return (abs(q - 1.0) <= _RTOL or (q < 1.0 and factors[k] == 1.0)
            or _at_a_jump(factors, k, q, bracket))


def _verdict(ok, status, probability, check, fixed, max_iterations) -> str:
    """The message of a finished search."""
    if not ok:
        return f"{status.replace('_', ' ')}: " + (
            f"the back-off did not settle in {max_iterations} iterations"
            if not fixed.converged else "the fresh-seed Monte Carlo exceeds 1 - P")
    jumped = (f"; the {' and '.join(fixed.jumps)} back-off is bracketed to "
              f"{100 * _BRACKET_RTOL:g} % and its safe end kept (the quantile is steep or "
              f"jumps across the limit there, e.g. where a few flights barely reach q_F)"
              if fixed.jumps else "")
    return (f"robust optimum: every limit holds with probability >= {probability:g} "
            f"(fresh-seed Monte Carlo of {check['samples']:,} flights){jumped}")


def _check(problem, design, dispersions, samples, seed, probability, nominal, workers):
    """The robust design flown with a fresh seed: exceedance of the limits, jointly."""
    from recopt.montecarlo.run import run_montecarlo

    fresh = seed + _FRESH
    r = run_montecarlo(design, dispersions, samples=samples, seed=fresh, workers=workers,
                       model=nominal.model, dive_angle=nominal.dive_angle,
                       atmosphere=nominal.atmosphere, end_q=problem.final_q)
    ratios, used = _ratios(problem, nominal, dispersions, samples, fresh, workers)
    bad = np.zeros(used, dtype=bool)
    for v in ratios.values():
        bad |= v > 1.0 + 1e-9
    k = int(bad.sum())
    ci = wilson_interval(k, used)
    return {"samples": used, "seed": fresh, "p_exceed": k / used,
            "p_exceed_ci": list(ci), "target": 1.0 - probability,
            "met": ci[0] <= 1.0 - probability,
            "stages": r.stages, "limits": r.limits}


def breaks_a_limit(run: dict) -> bool:
    """Whether some dispersed sample of a run (its JSON: ``stages`` and ``limits``, each
    with ``p_exceed``) breaks a limit."""
    return any(x["p_exceed"] > 0.0 for x in (*run["stages"], *run["limits"].values()))


def robust_hint(problem_path, objective=None, free=None, dispersions=None, overrides=(),
                model="closed-form", dive_angle=90.0, atmosphere="constant") -> str:
    """The sentence a Monte Carlo whose dispersed samples break a limit ends with: the
    ``recopt optimize --robust P`` that designs for the same problem, choices and
    dispersions (``dispersions``: the file given, None for the problem's own)."""
    import shlex

    parts = ["recopt optimize", shlex.quote(str(problem_path)), "--robust P"]
    for flag, value in (("--objective", objective), ("--free", free),
                        ("--dispersions", dispersions)):
        if value is not None:
            parts += [flag, shlex.quote(str(value))]
    parts += [f"--set {shlex.quote(o)}" for o in overrides]
    if model == "trajectory":
        parts += ["--model trajectory", f"--dive-angle {dive_angle:g}",
                  f"--atmosphere {atmosphere}"]
    tail = ""
    if objective is None:
        # optimize's default objective keeps the file's q0, at which the margins may not fit
        parts.append("[--objective q0]")
        tail = "; --objective q0 lowers the deployment q0 where no design meets them at the file's"
    return (f"to meet every limit with probability P under these dispersions: "
            f"{' '.join(parts)}, e.g. P = 0.99865 (one-sided 3 sigma){tail}")
