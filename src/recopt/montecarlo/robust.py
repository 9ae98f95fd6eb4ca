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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from recopt.errors import ProblemError
from recopt.montecarlo import flight as _flight
from recopt.montecarlo.sampling import check_dispersions, draw
from recopt.montecarlo.stats import Z95, wilson_interval

__all__ = ["robust_optimize", "RobustResult", "DEFAULT_ROBUST_SAMPLES", "MAX_ITERATIONS"]

DEFAULT_ROBUST_SAMPLES = 20_000
MAX_ITERATIONS = 8
_RTOL = 1e-3  #: the fixed point: every backed-off quantile within 0.1 % of its limit
_CHUNK = 100_000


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

    def price(self) -> dict:
        """The robust optimum against the nominal one: q0, altitude loss, total time."""
        out = {}
        for key, attr in (("q0", "q0"), ("altitude_loss", "altitude_loss"),
                          ("total_time", "total_time")):
            nom = getattr(self.nominal.design, attr)
            rob = getattr(self.design, attr) if self.design is not None else None
            out[key] = {"nominal": nom, "robust": rob,
                        "change_percent": 100.0 * (rob - nom) / nom
                        if nom and rob is not None else None}
        return out

    def to_dict(self) -> dict:
        """The ``robust`` object of ``recopt optimize --robust P --json``."""
        return {"probability": self.probability, "success": self.success,
                "status": self.status, "message": self.message, "samples": self.samples,
                "seed": self.seed, "factors": self.factors, "limits": self.limits(),
                "iterations": self.iterations, "check": self.check, "price": self.price()}

    def limits(self) -> dict:
        """The backed-off limits the robust optimum was found with."""
        p = self.result.design.problem if self.result is not None else None
        if p is None:
            return {}
        return {"design_limit_load": p.design_limit_load,
                "max_altitude_loss": p.max_altitude_loss, "final_altitude": p.final_altitude,
                "max_time": p.max_time}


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


def _ratios(problem, nominal, dispersions, samples, seed):
    """Per flight, each limit kind's quantity over its true limit (inf: never reaches q_F)."""
    out = {k: [] for k in _kinds(problem)}
    chunks = math.ceil(samples / _CHUNK)
    for c in range(chunks):
        count = min(_CHUNK, samples - c * _CHUNK)
        s = draw(nominal, dispersions, seed, c, count)
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            f = _flight.fly(nominal, s)
        keep = ~(s["stage_skipped"].any(axis=1) | s["cutter_never_fires"].any(axis=1))
        lost = np.where(f.reached, f.altitude_loss, np.inf)[keep]
        out["load"].append(f.load.max(axis=1)[keep] / problem.design_limit_load)
        if "altitude" in out:
            parts = []
            if problem.max_altitude_loss is not None:
                parts.append(lost / problem.max_altitude_loss)
            if problem.final_altitude is not None:
                parts.append(lost / (s["altitude"][keep] - problem.final_altitude))
            out["altitude"].append(np.maximum.reduce(parts))
        if "time" in out:
            out["time"].append(np.where(f.reached, f.total_time, np.inf)[keep]
                               / problem.max_time)
    ratios = {k: np.concatenate(v) for k, v in out.items()}
    reached = ratios["load"].size
    return ratios, reached


def _upper_quantile(values, level):
    """An upper 97.5 % confidence bound of the ``level`` quantile (an order statistic).

    The number of samples below the true quantile is binomial(n, level): the order
    statistic of rank n level + 1.96 sqrt(n level (1 - level)) lies above the quantile
    with probability ~97.5 %.
    """
    n = values.size
    rank = math.ceil(n * level + Z95 * math.sqrt(n * level * (1.0 - level)))
    rank = min(max(rank, 1), n) - 1
    return float(np.partition(values, rank)[rank])


def robust_optimize(problem, probability, dispersions=None, objective="altitude",
                    free=("alpha",), stages=None, *, samples=DEFAULT_ROBUST_SAMPLES, seed=0,
                    max_iterations=MAX_ITERATIONS, **optimize_kwargs) -> RobustResult:
    """The best design whose limits hold with probability >= ``probability``.

    Parameters
    ----------
    problem : Problem
    probability : float
        P in (0, 1), e.g. 0.99865 (3 sigma one-sided).
    dispersions : Dispersions, optional
        Default the problem's ``[dispersions]``.
    objective, free, stages
        As :func:`recopt.optimizer.optimize`.
    samples : int
        Monte Carlo samples per iteration (closed-form model).
    seed : int
        Seed of the iterations' Monte Carlo; the check uses a fresh one (``seed + 1``
        in another stream family).
    max_iterations : int
        Bound on the fixed-point iterations.
    **optimize_kwargs
        Passed to :func:`recopt.optimizer.optimize`.

    Returns
    -------
    RobustResult
        ``success`` needs a converged fixed point, a successful optimization and a check
        whose exceedance of every limit is at most 1 - P within its Wilson interval.
    """
    from recopt.montecarlo.dispersions import Dispersions
    from recopt.optimizer import optimize
    from recopt.procedure import evaluate

    if isinstance(probability, bool) or not isinstance(probability, (int, float)) or \
            not 0.0 < probability < 1.0:
        raise ProblemError("--robust", probability, "a probability P in (0, 1), e.g. 0.99865")
    for name, value, low in (("--robust-samples", samples, 100), ("--seed", seed, 0)):
        if isinstance(value, bool) or not isinstance(value, int) or value < low:
            raise ProblemError(name, value, f"a whole number >= {low}")
    dispersions = dispersions or problem.dispersions or Dispersions()
    if not dispersions.items or all(d.is_zero for d in dispersions.items.values()):
        raise ProblemError("--robust", probability,
                           "needs dispersions ([dispersions] in the problem file, or "
                           "--dispersions FILE): without them the nominal optimum is robust")
    kinds = _kinds(problem)
    level = 1.0 - (1.0 - probability) / len(kinds)
    nominal_res = optimize(problem, objective, free, stages=stages, **optimize_kwargs)
    if not nominal_res.success:
        return RobustResult(False, "infeasible", "the nominal problem has no optimum: "
                            f"{nominal_res.message}", probability, None, None, nominal_res,
                            {k: 1.0 for k in kinds}, samples=samples, seed=seed)
    factors = {k: 1.0 for k in kinds}
    iterations, res, robust_design = [], nominal_res, nominal_res.design
    converged = False
    n_stages = nominal_res.stages
    for it in range(max_iterations):
        if it:
            res = optimize(_backed_off(problem, factors), objective, free, stages=n_stages,
                           **optimize_kwargs)
            if not res.success:
                return RobustResult(False, "infeasible",
                                    f"no design meets the backed-off limits (iteration {it}, "
                                    f"factors {factors}): {res.message}", probability, res,
                                    None, nominal_res, dict(factors), iterations,
                                    samples=samples, seed=seed)
        d = res.design
        robust_design = evaluate(problem, d.q0, d.stages.alpha, d.stages.drag_area,
                                 d.stages_per_parachute, method="robust optimum")
        nominal = _flight.nominal_from_design(robust_design, end_q=problem.final_q)
        check_dispersions(nominal, dispersions)
        ratios, used = _ratios(problem, nominal, dispersions, samples, seed)
        quantiles = {k: _upper_quantile(v, level) for k, v in ratios.items()}
        iterations.append({"factors": dict(factors), "quantiles": quantiles,
                           "q0": robust_design.q0, "value": res.value})
        if all(abs(q - 1.0) <= _RTOL or (q < 1.0 and factors[k] == 1.0)
               for k, q in quantiles.items()):
            converged = all(math.isfinite(q) for q in quantiles.values())
            break
        for k, q in quantiles.items():
            if not math.isfinite(q):
                return RobustResult(False, "not_robust",
                                    f"more than 1 - P of the flights never reach q_F: no "
                                    f"back-off of the {k} limit helps", probability, res,
                                    robust_design, nominal_res, dict(factors), iterations,
                                    samples=samples, seed=seed)
            # a limit with margin to spare is not backed off below the nominal
            factors[k] = max(1.0, factors[k] * q)
    check = _check(problem, robust_design, dispersions, samples, seed, probability)
    ok = converged and check["met"]
    status = "robust" if ok else ("not_converged" if not converged else "not_robust")
    message = (f"robust optimum: every limit holds with probability >= {probability:g} "
               f"(fresh-seed Monte Carlo of {check['samples']:,} flights)" if ok else
               f"{status.replace('_', ' ')}: " + (
                   f"the back-off did not settle in {max_iterations} iterations"
                   if not converged else "the fresh-seed Monte Carlo exceeds 1 - P"))
    return RobustResult(ok, status, message, probability, res, robust_design, nominal_res,
                        dict(factors), iterations, check, samples, seed)


def _check(problem, design, dispersions, samples, seed, probability):
    """The robust design flown with a fresh seed: exceedance of the limits, jointly."""
    from recopt.montecarlo.run import run_montecarlo

    r = run_montecarlo(design, dispersions, samples=samples, seed=seed + 1_000_003,
                       workers=0, end_q=problem.final_q)
    nominal = _flight.nominal_from_design(design, end_q=problem.final_q)
    ratios, used = _ratios(problem, nominal, dispersions, samples, seed + 1_000_003)
    bad = np.zeros(used, dtype=bool)
    for v in ratios.values():
        bad |= v > 1.0 + 1e-9
    k = int(bad.sum())
    ci = wilson_interval(k, used)
    return {"samples": used, "seed": seed + 1_000_003, "p_exceed": k / used,
            "p_exceed_ci": list(ci), "target": 1.0 - probability,
            "met": ci[0] <= 1.0 - probability,
            "stages": r.stages, "limits": r.limits}
