"""``shock_factor = "computed"``: a design sized on its own computed opening loads.

:func:`computed_design` iterates design -> loads -> effective X_S per stage -> design
to a fixed point (the drag area changes the fill, the fill changes the load);
:func:`computed_optimum` does the same around an optimizer's solve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from recopt.errors import ProblemError
from recopt.inflation.loads import effective_shock_factors, opening_loads, shock_factor_slopes
from recopt.inflation.model import InflationModel

MAX_ITERATIONS = 40  #: bound of the computed-load fixed point
TOLERANCE = 1e-10  #: relative change of every effective X_S that ends the fixed point


def fixed_point(problem, solve, stages=None, max_iterations=MAX_ITERATIONS,
                tolerance=TOLERANCE, final=None):
    """Size a design on its computed opening loads.

    Parameters
    ----------
    problem : Problem
        With ``computed_shock_factor``; its ``shock_factor`` is the first guess.
    solve : callable
        ``solve(problem_with_given_xs) -> Design`` (the design procedure, or an
        optimizer's design), called at every iteration.
    stages : int, optional
        Not used by the iteration itself; documented for callers that fix N.
    max_iterations : int
    tolerance : float
        Relative change of every effective X_S that ends the iteration.
    final : callable, optional
        Like ``solve``, for the design returned (default ``solve``): the iteration may
        use a lighter form of the same design (the procedure without its checks).

    Returns
    -------
    (Design, InflationLoads)
        The last design (its problem carries the effective X_S per stage) and its loads,
        with ``iterations``, ``converged`` and ``change`` set.

    Notes
    -----
    Each step designs with the current X_S per stage, computes the loads of that
    design and takes X_S,n = (F_n - q_n (C_D S)_M/S) / (q_n S_n). When the number
    of stages changes, the next step starts from the largest X_S for every stage.
    """
    model = problem.inflation or InflationModel()

    def evaluate(trial):
        d = solve(trial)
        xs, loads, q_open, flown = effective_shock_factors(d, model)
        return _Step(d, xs, loads, q_open, np.asarray(d.stages.q_start, dtype=float), flown)

    last, trial, it, converged, change = _iterate(problem, evaluate, max_iterations,
                                                  tolerance)
    d = (final or solve)(trial)
    loads = opening_loads(d, model, flown=None if last is None else last.flown)
    loads.iterations, loads.converged, loads.change = it, converged, change
    return d, loads


@dataclass
class _Step:
    """One evaluation of the computed-load map: a design and its effective X_S."""

    result: object  #: the design, or the optimizer's result
    shock_factors: np.ndarray  #: effective X_S per stage [-]
    loads: np.ndarray  #: computed opening loads [lbf]
    q_open: np.ndarray  #: q at line stretch or disreef [psf]
    q_start: np.ndarray  #: the closed form's q at each stage's start [psf]
    flown: object = None  #: the inflations flown, when the loads were only evaluated

    @classmethod
    def of(cls, result, loads):
        """From an InflationLoads."""
        return cls(result, np.array([s.shock_factor for s in loads.stages]),
                   np.array([s.load for s in loads.stages]),
                   np.array([s.q_open for s in loads.stages]),
                   np.array([s.q_start for s in loads.stages]))


def _iterate(problem, evaluate, max_iterations, tolerance, memory=3):
    """The computed-load fixed point X_S = G(X_S), with Anderson acceleration.

    ``evaluate(trial_problem)`` returns a :class:`_Step`, or None when it failed.
    Anderson's method (type II, the last ``memory`` differences) extrapolates from the
    previous residuals of the preconditioned map H(x) = x + (G(x) - x) / (1 - G'_nn),
    G'_nn the slope of each stage's effective X_S in its own X_S at the first design
    of a stage count (:func:`~recopt.inflation.loads.shock_factor_slopes`): Newton's
    step for the diagonal of the Jacobian, so that Anderson has only the coupling
    between stages left to learn. A non-finite, non-positive or overlong step falls
    back to the plain iteration of H. Once the residual grows, the iteration is the damped
    x + beta (H(x) - x) instead, beta halved at every growth down to 1/8, and the
    assignment of stages to parachutes is kept as it is then (unless the problem fixes
    it for this N): an optimizer's stage boundaries move with X_S, and a stage that changes
    parachute jumps between inflating from zero and from the previous drag area. A
    change of N restarts from the largest X_S.

    Returns
    -------
    (last evaluate() result, its trial problem, iterations, converged, last relative change)
    """
    xs = problem.inflation_guess()
    history = []  # (x, H(x)) of the current stage count
    out, change, damping, precondition = None, math.inf, 1.0, None
    for it in range(1, max_iterations + 1):
        trial = problem.with_values(shock_factor=xs, computed_shock_factor=False, inflation=None)
        out = evaluate(trial)
        if out is None:
            return None, trial, it, False, change
        new = out.shock_factors
        if not np.all(np.isfinite(new) & (new > 0.0)):
            model = problem.inflation or InflationModel()
            raise ProblemError(
                "[inflation] deployment_time", model.deployment_time,
                f"stage 1 opens at q = {out.q_open[0]:.4g} psf after the deployment time, and "
                f"its load {out.loads[0]:.6g} lbf is below the payload drag q0 (C_D S)_M/S of "
                f"Eq. (1) at the deployment q0 = {out.q_start[0]:.6g} psf: no shock factor "
                f"sizes it; shorten deployment_time, or give the conditions at line stretch "
                f"as [deployment]", problem.source)
        x = np.asarray(trial.shock_factors(len(new)), dtype=float) \
            if _length(xs) in (1, len(new)) else None
        if x is None:
            history, change, xs, precondition = [], math.inf, float(new.max()), None
            continue
        previous, change = change, float(np.max(np.abs(new - x) / x))
        if change <= tolerance:
            return out, trial, it, True, change
        if precondition is None:
            slope = shock_factor_slopes(_design_of(out.result), new,
                                        problem.inflation or InflationModel())
            precondition = np.where(np.isfinite(slope) & (slope < 0.9), 1.0 / (1.0 - slope),
                                    1.0)
        new = x + precondition * (new - x)
        if change > previous:  # the residual grew: restart Anderson, damp the plain step
            history, damping = [], max(0.5 * damping, 0.125)
            fixed = problem.design.stages_per_parachute
            if fixed is None or sum(fixed) != len(new):
                # a stage moving to the other parachute changes its inflation (from zero
                # drag area or not): the map jumps, so the assignment is kept from here on
                chutes = _design_of(out.result).stages_per_parachute
                problem = problem.with_design(stages_per_parachute=tuple(chutes))
        history = (history + [(x, new)])[-(memory + 1):]
        step = x + damping * (new - x)
        if len(history) > 1 and damping == 1.0:
            f = [g - xx for xx, g in history]
            d_f = np.column_stack([f[k + 1] - f[k] for k in range(len(f) - 1)])
            d_g = np.column_stack([history[k + 1][1] - history[k][1]
                                   for k in range(len(f) - 1)])
            gamma = np.linalg.lstsq(d_f, f[-1], rcond=None)[0]
            guess = new - d_g @ gamma
            if np.all(np.isfinite(guess)) and np.all(guess > 0.0) and \
                    np.max(np.abs(guess - new) / new) <= 10.0 * change:
                step = guess
        xs = tuple(float(v) for v in step) if len(step) > 1 else float(step[0])
    return out, trial, max_iterations, False, change


def _design_of(result):
    """The Design of a procedure's or an optimizer's result."""
    return getattr(result, "design", None) or result


def _length(xs):
    return len(xs) if isinstance(xs, tuple) else 1


def computed_design(problem, stages=None, solve=None):
    """The Section IV procedure with opening loads from the inflation.

    Parameters
    ----------
    problem : Problem
        ``[parachute] shock_factor = "computed"``.
    stages : int, optional
        N, as for :func:`recopt.procedure.design`.
    solve : callable, optional
        The procedure with given X_S; default :func:`recopt.procedure.design`.

    Returns
    -------
    Design
        With ``inflation`` (the loads and the fixed point's convergence), the computed
        X_S per stage in its problem, and a constraint that the iteration converged.
    """
    from recopt.procedure import design as procedure

    if solve is None:
        d, loads = fixed_point(problem, lambda p: procedure(p, stages=stages, checked=False),
                               final=lambda p: procedure(p, stages=stages))
    else:
        d, loads = fixed_point(problem, solve)
    return attach(d, loads, problem)


def attach(d, loads, problem):
    """Give design ``d`` its loads, the computed-load notes and the convergence check."""
    from recopt.procedure import Constraint

    d.problem = d.problem.with_values(computed_shock_factor=problem.computed_shock_factor,
                                      inflation=problem.inflation)
    d.inflation = loads
    retime(d, loads)
    if problem.computed_shock_factor:
        xs = ", ".join(f"{s.shock_factor:.4f}" for s in loads.stages)
        d.notes.append(
            f"opening loads computed from the inflation: effective X_S per stage {xs} after "
            f"{loads.iterations} fixed-point iteration(s) (largest last change "
            f"{loads.change:.1e}; {'converged' if loads.converged else 'NOT converged'})")
        if not loads.converged:
            d.constraints.append(Constraint(
                "computed_loads_converged",
                f"computed-load iteration converged (relative change of X_S after "
                f"{loads.iterations} iterations)",
                loads.change if math.isfinite(loads.change) else 1.0, TOLERANCE, "<=",
                "dimensionless"))
            d.diagnosis.append(
                f"the computed-load iteration did not settle in {loads.iterations} iterations "
                f"(last relative change of X_S {loads.change:.2e}): the design is sized on "
                f"loads that are not yet its own")
    if loads.snatch is not None and problem.max_snatch_load is not None:
        d.constraints.append(Constraint("max_snatch_load", "snatch load at line stretch",
                                        loads.snatch["load"], problem.max_snatch_load, "<=",
                                        "force"))
    return d


def retime(d, loads):
    """Stage durations, cutter times and altitudes of ``d`` from its inflation.

    The closed form opens every canopy at once, at deployment; with the inflation a
    stage fills first (less drag for t_f, so it needs longer to reach its disreef q),
    and its cutter clock starts at line stretch, ``deployment_time`` after deployment.
    Each stage's ``dt`` becomes the time from its line stretch or disreef until q
    reaches the closed form's disreef q (q_F for the last stage), the fill flown and the
    steady drag area after it in closed form, so that hardware firing at these cutter
    times opens every stage at the q its load was computed for. ``t`` counts from line
    stretch (the cutters' clock); ``z`` from deployment. The constraints on time and
    altitude are evaluated again on this timeline. A design given by its hardware
    (``[design] cutter_times``) keeps its cutter times: they are the hardware.
    """
    from recopt.procedure import design_constraints

    if not loads.stages or d.method == "hardware":
        return
    seq = d.stages
    seq.dt = [s.duration for s in loads.stages]
    seq.dz = [s.altitude_loss for s in loads.stages]
    seq.dz[0] += loads.deployment_altitude_loss
    seq.t = [float(v) for v in np.cumsum(seq.dt)]
    seq.z = [float(v) for v in np.cumsum(seq.dz)]
    before = {c.name: c.met for c in d.constraints}
    standard = design_constraints(d)
    names = {c.name for c in standard}
    d.constraints = standard + [c for c in d.constraints if c.name not in names]
    lengthened = [c for c in standard if not c.met and before.get(c.name, False)]
    for c in lengthened:
        d.diagnosis.append(f"{c.description}: the fills lengthen the stages past the limit "
                           f"(the closed form's step openings met it)")
    d.notes.append("stage durations and cutter times from the inflation: each stage flies "
                   "its fill, then its steady drag area to its disreef q; times from line "
                   "stretch (cutter clock), altitudes from deployment")


def _timeline_shift(d, loads) -> dict:
    """How much later [s] and lower [ft] the fills take design ``d`` than its closed form."""
    t = np.cumsum([s.duration for s in loads.stages])
    z = loads.deployment_altitude_loss + np.cumsum([s.altitude_loss for s in loads.stages])
    delays, start = [], 0.0
    for n in range(d.operating_stages):
        if n == d.operating_stages - 1 or d.parachute[n + 1] != d.parachute[n]:
            start = float(t[n])
        else:
            delays.append(float(t[n]) - start)
    return {"time": float(t[-1]) - d.total_time, "altitude": float(z[-1]) - d.altitude_loss,
            "cutter": (max(delays) if delays else 0.0) - d.cutter_time}


def _shifted_limits(problem, trial, shift):
    """``trial`` with the time and altitude limits moved by the fills' delay ``shift``.

    The optimizer judges its constraints on the closed form's timeline; flown with the
    fills the same design takes ``shift`` longer and lower, so its limits there are the
    problem's less that shift (a fixed point with the loads: the shift is the last
    design's).
    """
    if not shift:
        return trial
    p, changes = problem, {}
    for key, what, sign in (("max_time", "time", -1.0), ("max_cutter_time", "cutter", -1.0),
                            ("max_altitude_loss", "altitude", -1.0),
                            ("final_altitude", "altitude", 1.0)):
        limit = getattr(p, key)
        if limit is not None and math.isfinite(shift[what]):
            changes[key] = limit + sign * shift[what]
    return trial.with_values(**changes) if changes else trial


def computed_optimum(problem, run, max_iterations=MAX_ITERATIONS, tolerance=TOLERANCE):
    """An optimizer's result sized on its own computed opening loads.

    Parameters
    ----------
    problem : Problem
        With ``computed_shock_factor``.
    run : callable
        ``run(problem_with_given_xs, final) -> result`` with ``success`` and ``design``
        (``final`` True for the last solve, which runs the optimizer's own checks).
    max_iterations : int
    tolerance : float
        As for :func:`fixed_point`.

    Returns
    -------
    result
        The last solve, its design carrying the loads (``design.inflation``) and the
        iteration's convergence; a failed solve ends the iteration and is returned as
        it is, with a note.
    """
    model = problem.inflation or InflationModel()
    last = {}
    shift = {}  # the fills' delay of the last design: its limits' offsets for the next solve

    def evaluate(trial):
        trial = _shifted_limits(problem, trial, shift)
        res = run(trial, False)
        if not res.success or res.design is None:
            return None
        last["trial"] = trial
        loads = opening_loads(res.design, model)
        shift.update(_timeline_shift(res.design, loads))
        return _Step.of(res, loads)

    _, _, it, converged, change = _iterate(problem, evaluate, max_iterations, tolerance)
    trial = last.get("trial", problem.with_values(shock_factor=problem.inflation_guess(),
                                                  computed_shock_factor=False, inflation=None))
    res = run(trial, True)
    if res.design is not None:
        # judged on the problem's own limits, on the timeline of the fills (attach)
        res.design.problem = res.design.problem.with_values(
            **{k: getattr(problem, k) for k in ("max_time", "max_cutter_time",
                                               "max_altitude_loss", "final_altitude")})
    if res.design is None or not res.success:
        res.message = (f"{res.message} (computed opening loads: the optimizer failed at "
                       f"iteration {it} of the computed-load iteration)")
        return res
    loads = opening_loads(res.design, model)
    loads.iterations, loads.converged, loads.change = it, converged, change
    attach(res.design, loads, problem)
    if res.objective in ("altitude", "time", "cutter_time"):
        # the optimizer ranked designs on the closed form's timeline; the value shown is
        # the design's own, on the timeline of its fills
        res.value = {"altitude": res.design.altitude_loss, "time": res.design.total_time,
                     "cutter_time": res.design.cutter_time}[res.objective]
    if not res.design.feasible:
        res.success = False
        res.status = "infeasible"
        res.message = (f"{res.message}; with the fills flown the design no longer meets: "
                       + "; ".join(str(v) for v in res.design.violations))
    if not converged:
        res.success = False
        res.status = "not_converged"
        res.message = (f"{res.message}; the computed-load iteration did not settle in {it} "
                       f"iterations (last relative change of X_S {change:.2e})")
    return res
