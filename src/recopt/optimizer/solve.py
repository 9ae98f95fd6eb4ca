"""``optimize``: one optimum of a problem, checked, with its diagnosis when it fails.

The report's Recommendation 4 (Sec. V) asks which per-stage alpha values minimize the
time or the altitude loss of a recovery system with a fixed number of operating stages.
This answers it with the nonlinear program of :mod:`recopt.optimizer.formulation`, solved
by FATROP (stage-wise, :mod:`recopt.optimizer.fatrop`) where it applies and IPOPT
(:mod:`recopt.optimizer.ipopt`; also the fallback of any FATROP failure) elsewhere, from
the report's equal-alpha design (:mod:`recopt.optimizer.baseline`). Every optimum is
re-evaluated by :func:`recopt.procedure.evaluate` before it can be reported as a success,
and checked (:mod:`recopt.optimizer.certify`).
"""

from __future__ import annotations

import functools
import math
import sys
import time as _time
from dataclasses import replace
from typing import NamedTuple

from recopt.core import staging
from recopt.optimizer import smallnlp
from recopt.optimizer.baseline import SETUPS, baseline_design, fresh, hardware_baseline
from recopt.optimizer.certify import (
    CheckContext,
    compiled_dp_check,
    compiled_dp_plan,
    global_check,
)
from recopt.optimizer.constants import (
    ACTIVE_TOL,
    ALPHA_MAX,
    CERTIFY_RTOL,
    CHECK_MODES,
    DEFAULT_TIME_LIMIT,
    FEASIBILITY_RTOL,
    OBJECTIVE_KINDS,
    OBJECTIVES,
    OWN_LIMITS,
    cost_unit,
)
from recopt.optimizer.diagnose import beyond_every_design, beyond_ideal
from recopt.optimizer.engine import (
    FATROP_SHARE,
    SolveOutcome,
    active_constraints,
    ending_at_final_q,
    evaluate_outcome,
    own_limit,
    solve_once,
)
from recopt.optimizer.fatrop import supports
from recopt.optimizer.formulation import (
    Structure,
    check_arguments,
    default_stages,
    nlp_data,
    parachute_assignment,
)
from recopt.optimizer.result import (
    OptimizationResult,
    baseline_refs,
    ideal_ratios,
    meets_constraints,
    misses,
    objective_name,
    objective_value,
    percent_gain,
    violated,
)
from recopt.problem import Problem, ProblemError, check_problem
from recopt.procedure import (
    Design,
    check_deceleration,
    check_stage_count,
    check_stages_per_parachute,
    evaluate,
    largest_stage_count,
    minimum_operating_stages,
)
from recopt.procedure.verdicts import Judged
from recopt.units import Message, Quantity

__all__ = ["optimize", "optimize_stages", "ideal_row", "check_time_limit"]

#: unit kind of each limit of the compiled program's rows (its costs' denominators)
_ROW_LIMIT_KINDS = {"qF": "pressure", "DAR": "dimensionless"}
#: ``result.solver`` and the outcome's status of a structure the closed form proves
#: infeasible (no NLP solved)
PROVEN_BY = "closed form"
PROVEN_STATUS = "Infeasible_By_Ideal_Limit"
#: the status of the relaxed altitude minimum that is a design (solve._relaxed_out_of_reach)
RELAXED_STATUS = "Relaxed_Minimum_Is_A_Design"


def optimize(problem: Problem, objective: str = "altitude", free=("alpha",), stages=None,
             weights=None, solver=None, *, final_canopy=None, stages_per_parachute=None,
             solver_options=None, check=True, diagnose=True,
             time_limit=DEFAULT_TIME_LIMIT) -> OptimizationResult:
    """Optimal per-stage alphas (and optionally drag areas and q0) of a problem.

    Parameters
    ----------
    problem : Problem
    objective : {"altitude", "time", "cutter_time", "q0", "weighted"}
        What to minimize: altitude loss z_N [ft], total time t_N [s], the longest
        reefing cutter delay [s] (t_DR(N-1) for one parachute stage), or the weighted
        sum w_t t_N / t_ref + w_z z_N / z_ref [-] (t_ref, z_ref: the equal-alpha
        baseline's t_N and z_N, so the baseline scores w_t + w_z); or what to maximize:
        the deployment q0 [psf] that still meets every constraint.
    free : sequence of str or str
        Decision variables beyond alpha (always free): ``"drag_area"`` (each stage's
        drag area, at most the load-limited one through the opening-load constraint;
        the existing final canopy stays fixed) and ``"q0"`` (free for objective "q0").
    stages : int, optional
        Operating stages N; default ``[design] operating_stages``, else the sum of
        ``[design] stages_per_parachute``, else (objective q0) ``max_operating_stages``,
        else the fewest that reach q_F (Eq. 20).
    weights : (float, float), optional
        (w_t, w_z) of the weighted objective; default (1, 1).
    solver : {"auto", "ipopt", "fatrop"}, optional
        NLP solver. "ipopt": IPOPT with MUMPS on the single-shooting NLP, every
        structure. "fatrop": FATROP on the same problem written stage-wise (multiple
        shooting, :func:`recopt.optimizer.fatrop.build`; faster) for every structure with
        alpha (and q0) free: load-limited stages, the existing canopy last, every
        objective; free drag areas, and any FATROP solve that does not converge, are
        solved by IPOPT
        (noted in ``design.notes``), so the choice never costs reliability. "auto" /
        None (default): FATROP where it applies, else IPOPT; ``result.solver`` names the
        solver whose answer is reported.
    final_canopy : bool, optional
        Fix the last stage's drag area to ``final_drag_area`` [ft^2] (its opening load is
        then a constraint); default: True when the problem has ``final_drag_area``.
    stages_per_parachute : sequence of int, optional
        Assignment of operating stages to parachute stages; default ``[design]
        stages_per_parachute`` when it adds up to N, else one parachute stage if
        ``max_parachute_stages = 1`` or no DAR is given, else the equal-alpha design's
        fewest-parachute assignment (Eqs. 25-33).
    solver_options : dict, optional
        Extra CasADi/IPOPT options (e.g. ``{"ipopt.max_iter": 1}``); part of the cache key.
    check : {True, "auto", "full", False, "none"}
        The global check that sets ``certified``. True / "auto" (default): the first
        method that applies and decides, cheapest first: the duality gap of the NLP's
        point in the convex coordinates (``certified_by = "kkt"``, no second solver),
        the convex program, dynamic programming, else multi-start (evidence). "full":
        every method that applies, independent ones included (``check["independent"]``;
        one that disagrees makes the result uncertified). False / "none": no check.
    diagnose : bool
        On failure, look for the nearest feasible relaxations (more solves).
    time_limit : float
        Wall-time limit of the call [s] (default :data:`DEFAULT_TIME_LIMIT`): IPOPT's
        ``max_wall_time`` (a solve stopped there is ``not_converged`` and says so), and
        once it has passed the global check and the diagnosis are skipped (noted). The
        global check's methods get what is left of it (the DP and the convex program
        their ``time_limit``, multi-start begins no start after it), and so do the
        diagnosis's solves; a method or diagnosis stopped by it says so.

    Returns
    -------
    OptimizationResult
        Never raises for an infeasible problem (that is an answer, see ``diagnosis``).

    Notes
    -----
    Constraints, each scaled to O(1): opening load <= DLL of every stage whose drag
    area is not load-limited (Eq. 1, Appendix), q_Tn < q_DR(n-1) there (so that
    q_Tn < q_DRn), q_DRN <= q_F, increasing drag area and DAR_min_a within each
    parachute stage (Eqs. 22-33), cutter delay <= max_cutter_time for the last reefed
    stage of each parachute stage (``Design.cutter_delays``), t_N <= max_time and
    z_N <= min(max_altitude_loss, ALT_0 - ALT_F). A limit on the objective itself is
    left out of the NLP (it cannot change a feasible minimum) and checked afterwards:
    a violation then means "the smallest value reachable is above the limit".
    The multiplier of a constraint gives its cost by the envelope theorem,
    d(objective*)/d(limit) = lam * d g/d(limit), in objective units per limit unit.

    Of the ``[design]`` table only ``operating_stages`` and ``stages_per_parachute``
    are used: alpha, last_alpha, deployment_q and drag_areas are the designer's hand
    choices for ``recopt design``, which the optimizer replaces. A design given by its
    hardware (``drag_areas = [...]`` with ``cutter_times``) of N stages is the baseline
    and the initial guess instead of the equal-alpha design.
    """
    check_problem(problem)
    if problem.computed_shock_factor:
        from recopt.inflation import computed_optimum

        def run(trial, final, weights=weights):
            return optimize(trial, objective, free, stages, weights, solver,
                            final_canopy=final_canopy, stages_per_parachute=stages_per_parachute,
                            solver_options=solver_options, check=check if final else False,
                            diagnose=diagnose if final else False, time_limit=time_limit)
        return computed_optimum(problem, run, weights=check_arguments(
            objective, free, weights)[1] if objective == "weighted" else None)
    free, weights, check = _arguments(objective, free, weights, check, solver, time_limit)
    started = _time.perf_counter()
    if not isinstance(solver_options, (dict, type(None))):
        raise ProblemError("solver_options", solver_options, "a dict of CasADi/IPOPT options, "
                           'e.g. {"ipopt.max_iter": 100}')
    options = dict(solver_options or {})
    options.setdefault("ipopt.max_wall_time", float(time_limit))
    setup = _setup(problem, objective, free, stages, solver, final_canopy,
                   stages_per_parachute, options)
    s = setup.structure
    solved = None
    if check != "full" and solver in (None, "auto") and not solver_options:
        # the setup's baseline, read only: a fast result copies it when its baseline is read
        fast, solved = _compiled_or_solved(problem, setup, setup.baseline, weights,
                                           tuple(free), check, started + time_limit)
        if fast is not None:
            return fast
    baseline = fresh(setup.baseline)
    outcome, s = solved or _solve(problem, s, baseline, weights, solver, started + time_limit)
    if _time.perf_counter() - started > time_limit and (check or diagnose):
        check, diagnose = None, False
        outcome.note = _joined(outcome.note, f"the time limit of {time_limit:g} s has passed: "
                               "global check and diagnosis skipped")
    run = _Run(problem, s, baseline, weights, tuple(free), check, diagnose,
               started + time_limit)
    result = _finish(run, outcome)
    if result.certified is False and s.solver == PROVEN_BY:  # the solvers answer instead
        outcome, s = _solve(problem, replace(s, solver="fatrop"), baseline, weights, solver,
                            started + time_limit, relax=False)
        run = run._replace(structure=s)
        result = _finish(run, outcome)
    if result.certified is False and s.solver in ("fatrop", "interior"):
        result = _fatrop_rejected(run, outcome)
    elif _fatrop_uncertified(result):
        result = _polished(run, outcome, result)
    return result


def _arguments(objective, free, weights, check, solver, time_limit):
    """(free variables, weights, check mode) of a call's arguments, checked
    (:func:`recopt.optimizer.formulation.check_arguments`, :func:`_check_mode`): the same
    hashable arguments again read the answer (a bad one raises every time)."""
    try:
        return _known_arguments(objective, free, weights, check, solver, time_limit)
    except TypeError:  # an unhashable argument (a list of weights ...): checked anew
        return (*check_arguments(objective, free, weights),
                _check_mode(check, solver, time_limit))


@functools.lru_cache(maxsize=256)
def _known_arguments(objective, free, weights, check, solver, time_limit):
    return (*check_arguments(objective, free, weights), _check_mode(check, solver, time_limit))


def _check_mode(check, solver, time_limit):
    """The call's check mode ("auto", "full" or None) after its arguments are checked."""
    if check not in CHECK_MODES:
        raise ProblemError("--check", check, "auto, full or none")
    if solver not in (None, "auto", "ipopt", "fatrop"):
        raise ProblemError("solver", solver, "auto, ipopt or fatrop")
    check_time_limit(time_limit)
    return _CHECK_NAMES.get(check, check)


def check_time_limit(time_limit) -> None:
    """ProblemError unless ``time_limit`` is a finite number of seconds above 0."""
    if not (isinstance(time_limit, (int, float)) and not isinstance(time_limit, bool)
            and time_limit > 0 and math.isfinite(time_limit)):
        raise ProblemError("--time-limit", time_limit, "a number of seconds > 0")


#: the check modes that are another's name
_CHECK_NAMES = {True: "auto", False: None, "none": None}


def _joined(*notes):
    """The notes that are given, joined by "; " (None when there is none)."""
    return "; ".join(x for x in notes if x) or None


def _fatrop_rejected(run, outcome, why="the global check found {solver}'s point not "
                     "optimal"):
    """The result of IPOPT's re-solve of a FATROP (or in-process interior point) point the
    global check found not optimal (or, ``why``, could not certify).

    Those solvers stop at their own tolerance and have no line search: such a point is
    re-solved by IPOPT before any verdict, as a FATROP failure is.
    """
    s_ip = _resolve_structure(run.structure)
    retry = solve_once(run.problem, s_ip, run.baseline, run.weights, deadline=run.deadline)
    retry.solve_time += outcome.solve_time
    retry.note = _joined(outcome.note, why.format(solver=run.structure.solver.upper())
                         + ": re-solved by IPOPT")
    return _finish(run._replace(structure=s_ip), retry)


def _fatrop_uncertified(result) -> bool:
    """Whether an optimum is FATROP's and the global check, having run, could not certify it.

    FATROP backs every inequality off by :data:`recopt.optimizer.fatrop.BACKOFF`; the
    shortfall at q_F is recovered by re-solving alpha_N (``fatrop.snap_final_q``), which
    is first-order optimal only while the other stages may follow. Where the optimum is
    very sensitive to q_F (a problem that reaches q_F only with every alpha near 1, a stage
    at or next to ALPHA_MAX) the back-off costs about lambda_F q_F BACKOFF, which can exceed
    CERTIFY_RTOL of the objective, and a multi-start of FATROP runs shares it. IPOPT has no
    back-off, and its re-solve costs little beside the checks that ran.
    """
    return (result.success and result.solver == "fatrop" and result.certified is None
            and bool(result.check))


def _polished(run, outcome, result):
    """The better of a FATROP optimum and IPOPT's re-solve (:func:`_fatrop_uncertified`);
    FATROP's stays when IPOPT finds no feasible point better than it."""
    retry = _fatrop_rejected(run, outcome, "{solver}'s optimum is not certified (its "
                             "inequality back-off may cost more than the check's tolerance)")
    sign = -1.0 if run.objective == "q0" else 1.0
    better = retry.success and sign * retry.value < sign * result.value
    return retry if better else result


#: relative margin by which a converged solve's design must miss the objective's own
#: limit for the compiled program to be left unbuilt (its optimum misses it too)
_OWN_LIMIT_MARGIN = 1e-6


def _solver_first(route) -> bool:
    """Whether the NLP solver runs before the compiled interior point is built.

    Building the compiled program costs as much as many solves; where the equal-alpha
    design already misses a limit on the objective itself, the optimum may miss it too,
    and then the general path (the solver's point, its check and the diagnosis) answers
    whatever the compiled program finds. A program already built is tried first.
    """
    if route is None or not route.baseline_misses_own:
        return False
    # no program is built before the compiled module is imported, and a call that
    # answers by the solver does not import it
    compiled = sys.modules.get("recopt.optimizer.compiled")
    return compiled is None or not compiled.is_built(route.form)


def _compiled_or_solved(p, setup, baseline, weights, free, check, deadline):
    """(the compiled interior point's result or None, the solve run before it or None).

    A structure of the small route (payload drag, an existing canopy, a cutter limit or the
    weighted objective) has no linear form: its route is not looked for (nor the compiled
    program's modules imported)."""
    s = setup.structure
    route = None if setup.small_applies(p) else setup.route(p)
    if route is None:
        return _small_result(p, setup, baseline, weights, free, check, deadline), None
    solved = _solve(p, s, baseline, weights, None, deadline) if _solver_first(route) else None
    if solved is not None and _misses_own_limit(p, *solved):
        return None, solved
    return _compiled_result(p, s, route, baseline, weights, free, check), solved


def _misses_own_limit(p, outcome, s) -> bool:
    """A converged solve whose design misses only the objective's own limits, each by
    more than :data:`_OWN_LIMIT_MARGIN`: the convex program's optimum misses them too."""
    if not outcome.converged or outcome.x is None:
        return False
    d = outcome.design or evaluate_outcome(p, s, outcome, s.chutes, [])
    viol = violated(d, _OWN_LIMIT_MARGIN)
    own = OWN_LIMITS.get(s.objective, ())
    return bool(viol) and all(c.name in own for c in viol)


def _stage_count(p, objective, stages):
    n = check_stage_count(stages, "--stages", p.source) if stages is not None \
        else default_stages(p, objective)
    if objective == "cutter_time" and n < 2:
        raise ProblemError("--stages", n, "at least 2 for objective cutter_time (N = 1 has "
                           "no reefed stage)")
    return n


_UNSET = object()  #: a route not made yet


class _Setup:
    """What an optimize call's arguments decide before the solve: the structure, the
    baseline (shared: each call takes a :func:`fresh` copy) and, made on first use, the
    compiled interior point's :class:`_Route` (None where it does not apply)."""

    __slots__ = ("structure", "baseline", "_route", "_small", "_plans", "_applies")

    def __init__(self, structure, baseline):
        self.structure, self.baseline, self._route = structure, baseline, _UNSET
        self._small, self._plans, self._applies = _UNSET, {}, _UNSET

    def small_applies(self, p):
        """:func:`recopt.optimizer.smallnlp.applies` of problem ``p`` (this setup's)."""
        if self._applies is _UNSET:
            self._applies = smallnlp.applies(p, self.structure)
        return self._applies

    def route(self, p):
        """The :class:`_Route` of problem ``p`` (this setup's)."""
        if self._route is _UNSET:
            self._route = _route(p, self.structure, self.baseline)
        return self._route

    def small(self, p):
        """The small route's structure of problem ``p`` (this setup's), or None
        (:func:`_small_structure`)."""
        if self._small is _UNSET:
            self._small = _small_structure(p, self.structure, self.baseline)
        return self._small

    def dp_plan(self, ctx):
        """:func:`recopt.optimizer.certify.compiled_dp_plan` of ``ctx`` (this setup's
        problem and small structure, ``ctx.weights``), kept once there is one: a plan
        depends only on those, and ``compiled_pass`` asks again whether its chain serves.
        None (no plan, or its chain not in yet) is asked again at the next call."""
        hit = self._plans.get(ctx.weights)
        if hit is None:
            hit = compiled_dp_plan(ctx)
            if hit is not None:
                self._plans[ctx.weights] = hit
        return hit


class _Route(NamedTuple):
    """The compiled interior point's inputs of one problem and structure: its form, the
    objective's scales (the baseline's t_N, z_N), its data row (read-only) and whether
    the baseline misses a limit on the objective itself."""

    form: object
    t_ref: float
    z_ref: float
    f_ref: float
    data: object
    baseline_misses_own: bool


def _route(p, s, baseline):
    """The :class:`_Route` of problem ``p`` and structure ``s``, or None when the compiled
    interior point does not apply (:func:`recopt.optimizer.linear.linear_form`)."""
    from recopt.optimizer import kkt, linear

    form = linear.linear_form(p, s)
    if form is None:
        return None
    t_ref, z_ref = baseline_refs(baseline)
    f_ref = z_ref if s.objective == "altitude" else t_ref
    data = kkt.problem_data(p, form, p.deployment_q, f_ref, ALPHA_MAX)
    data.flags.writeable = False
    return _Route(form, t_ref, z_ref, f_ref, data, _misses_own(baseline, s.objective))


def _misses_own(d, objective) -> bool:
    """Whether design ``d`` misses a limit on the objective itself (:data:`OWN_LIMITS`)."""
    return misses(d, OWN_LIMITS.get(objective, ()))


def _setup(p, objective, free, stages, solver, final_canopy, stages_per_parachute,
           solver_options) -> _Setup:
    """The :class:`_Setup` of a call: N, canopy, parachute assignment, solver, baseline.

    The same problem optimized again reads it from :data:`SETUPS` instead of deciding N,
    the canopy and the parachute assignment again.
    """
    try:
        key = (p, objective, free, stages, solver, final_canopy,
               None if stages_per_parachute is None else tuple(stages_per_parachute),
               tuple(sorted(solver_options.items())))
        hit = SETUPS.get(key)
    except TypeError:  # an unhashable argument: no cache
        return _Setup(*_new_setup(p, objective, free, stages, solver, final_canopy,
                                  stages_per_parachute, solver_options))
    if hit is None:
        if len(SETUPS) >= 512:
            SETUPS.clear()
        hit = SETUPS[key] = _Setup(*_new_setup(p, objective, free, stages, solver,
                                               final_canopy, stages_per_parachute,
                                               solver_options))
    return hit


def _new_setup(p, objective, free, stages, solver, final_canopy, stages_per_parachute,
               solver_options):
    check_deceleration(p)  # else every stage's load-limit constraint is beyond reach
    n = _stage_count(p, objective, stages)
    if final_canopy not in (None, True, False):  # bool("no") is True
        raise ProblemError("final_canopy", final_canopy, "None (the problem's), True or False")
    canopy = (p.final_drag_area is not None) if final_canopy is None else bool(final_canopy)
    if canopy and p.final_drag_area is None:
        raise ProblemError("[parachute] final_drag_area", "(missing)",
                           "a drag area [ft^2] is needed for --final-canopy yes "
                           "(final_canopy=True)", p.source)
    free_q0 = "q0" in free
    # baseline assignment first (it may fix the parachute assignment)
    spp0 = stages_per_parachute
    if spp0 is None:
        spp_file = p.design.stages_per_parachute
        spp0 = spp_file if spp_file is not None and sum(spp_file) == n else None
    check_stages_per_parachute(spp0, n, "stages_per_parachute", p.source)
    baseline = baseline_design(p, n, objective, canopy, spp0, free_q0)
    spp = (tuple(spp0) if spp0 is not None
           else parachute_assignment(p, n, baseline.stages_per_parachute))
    if spp0 is None and tuple(baseline.stages_per_parachute) != spp:
        baseline = baseline_design(p, n, objective, canopy, spp, free_q0)
    baseline = hardware_baseline(p, n, spp) or baseline
    s = Structure(
        n=n, objective=objective, free_area="drag_area" in free, free_q0=free_q0,
        canopy=canopy, chutes=spp,
        cutter=p.max_cutter_time is not None and n > 1,
        tmax=p.max_time is not None,
        zmax=p.max_altitude_loss is not None or p.final_altitude is not None,
        dar=p.min_drag_area_ratio is not None,
        solver="ipopt" if solver == "ipopt" else "fatrop",
        options=tuple(sorted((solver_options or {}).items())),
    )
    return s, baseline


def _solve(p, s, baseline, weights, solver, deadline, relax=True):
    """(SolveOutcome, the structure solved): the in-process interior point of a small
    structure (:mod:`recopt.optimizer.smallnlp`), else FATROP where it applies, else / then
    IPOPT (a re-solve by IPOPT gets what is left until ``deadline``, time.perf_counter())."""
    auto = solver in (None, "auto")
    # where the closed form proves that no design meets every limit, no NLP is solved: the
    # proof is the answer (asked for, a solver still runs)
    if auto and s.solver == "fatrop" and supports(s) and beyond_every_design(p, s):
        return _proven_infeasible(p, s, baseline, weights), replace(s, solver=PROVEN_BY)
    short = _relaxed_out_of_reach(p, s, baseline, weights) if auto and relax else None
    if short is not None:
        return short
    if auto and s.solver == "fatrop" and smallnlp.applies(p, s):
        small = _small_solve(p, s, baseline, weights)
        if small is not None:
            return small
    note = None
    if s.solver == "fatrop" and not supports(s):
        s = replace(s, solver="ipopt")
        if solver == "fatrop":
            note = "FATROP does not cover free drag areas: IPOPT used"
    outcome = solve_once(p, s, baseline, weights)
    if s.solver == "fatrop" and not outcome.converged:
        # reliability first: a FATROP failure is re-solved by IPOPT before any verdict
        s_ip = _resolve_structure(s)
        retry = solve_once(p, s_ip, baseline, weights, deadline=deadline)
        note = _fallback_note(outcome)
        retry.solve_time += outcome.solve_time
        s, outcome = s_ip, retry
    outcome.note = note
    return outcome, s


def _relaxed_out_of_reach(p, s, baseline, weights):
    """(SolveOutcome, structure) of the relaxed altitude minimum
    (:mod:`recopt.optimizer.relaxed`) where it is a design that meets every constraint but
    the altitude limits, which it misses: the NLP leaves those out (they are the
    objective's own), so that design is its optimum and the problem is infeasible. None
    elsewhere (the solvers answer)."""
    from recopt.optimizer import relaxed

    if s.objective != "altitude" or s.free_q0 or s.solver != "fatrop" or \
            p.altitude_limit is None or not relaxed.applies(p, s):
        return None
    # where the baseline meets the altitude limits, the relaxed minimum (no worse than any
    # N-stage design reaching q_F) does too: nothing to prove, the solvers answer
    if not _misses_own(baseline, "altitude"):
        return None
    t0 = _time.perf_counter()
    r = relaxed.relaxed_altitude(p, s.n)
    if r is None or not r.converged or not all(0.0 <= a <= ALPHA_MAX for a in r.alphas):
        return None
    # on floats: building the stage table's Function costs more than this one call saves
    d = evaluate(p, p.deployment_q, list(r.alphas), None, list(s.chutes), [],
                 method="optimal (altitude, closed form)")
    viol = violated(d)
    if not viol or not all(c.name in OWN_LIMITS["altitude"] for c in viol):
        return None
    outcome = SolveOutcome(return_status=RELAXED_STATUS, converged=True,
                           solve_time=_time.perf_counter() - t0, build_time=0.0,
                           iterations=r.iterations, constraints=[], layout=None,
                           values=nlp_data(p, s, baseline, weights).values,
                           x=list(r.alphas), design=d)
    return outcome, replace(s, solver=PROVEN_BY)


def _proven_infeasible(p, s, baseline, weights) -> SolveOutcome:
    """The outcome of a structure the closed form proves infeasible
    (:func:`recopt.optimizer.diagnose.beyond_every_design`): no point, the proof as its
    status, the baseline's data for its references."""
    return SolveOutcome(return_status=PROVEN_STATUS, converged=False, solve_time=0.0,
                        build_time=0.0, iterations=0, constraints=[], layout=None,
                        values=nlp_data(p, s, baseline, weights).values)


def _small_solve(p, s, baseline, weights):
    """(SolveOutcome, structure) of :mod:`recopt.optimizer.smallnlp` when it converged to
    a design that meets every constraint (re-evaluated), else None."""
    outcome = smallnlp.solve_once(p, s, baseline, weights)
    if not outcome.converged:
        return None
    s_in = _with_solver(s, "interior")
    outcome.design = evaluate_outcome(p, s_in, outcome, s.chutes, [])
    if not meets_constraints(outcome.design):
        return None
    return outcome, s_in


def _small_structure(p, s, baseline):
    """The structure (solver "interior") of the small route of ``p`` and ``s``, or None:
    the in-process interior point applies (:func:`recopt.optimizer.smallnlp.applies`),
    the closed form proves nothing infeasible and the relaxed altitude minimum cannot be
    the answer (:func:`_solve` would solve; the baseline is the structure's). Made once
    per setup (:meth:`_Setup.small`); None for an unhashable problem (the caches the
    route reads are keyed by the problem)."""
    try:
        hash(p)
    except TypeError:
        return None
    ok = s.solver == "fatrop" and smallnlp.applies(p, s) and not (
        supports(s) and beyond_every_design(p, s)) and not (
        s.objective == "altitude" and p.altitude_limit is not None
        and _misses_own(baseline, "altitude"))
    return _with_solver(s, "interior") if ok else None


@functools.lru_cache(maxsize=512)
def _with_solver(s, solver):
    """Structure ``s`` answered by ``solver`` (made once per structure: a dataclass's
    replace costs more than a small structure's whole check)."""
    return replace(s, solver=solver)


def _small_result(p, setup, baseline, weights, free, check, deadline):
    """The call's result by the small payload / canopy structures' route: the in-process
    interior point (:mod:`recopt.optimizer.smallnlp`), its design re-evaluated by the
    closed form's stage table with every constraint judged, and (``check``) the DP's
    compiled chain (:func:`recopt.optimizer.certify.compiled_dp_check`), the fields that
    a caller rarely reads made on first read (:meth:`OptimizationResult.deferred`).

    Only an answer the general path (:func:`_solve`, :func:`_finish`) gives as well is
    returned: a converged solve whose design meets every constraint and, checked, that
    the DP certifies; else None, and the general path answers (so also before the DP's
    compiled code is in, and where the altitude limits may make the relaxed minimum the
    answer, :func:`_relaxed_out_of_reach`). ``baseline``: the setup's, read only (the
    result's is a copy, made when read).
    """
    s, s_in = setup.structure, setup.small(p)
    if s_in is None:
        return None
    ctx = CheckContext(p, s_in, weights, baseline, None, False, deadline) if check else None
    plan = setup.dp_plan(ctx) if check else None
    if check and plan is None:
        return None
    outcome = smallnlp.solve_once(p, s, baseline, weights)
    if not outcome.converged:
        return None
    d = evaluate_outcome(p, s_in, outcome, s.chutes, [], checked=False)
    judged = Judged(d)  # every constraint judged now; its Constraint objects made if read
    if not judged.meets(FEASIBILITY_RTOL):
        return None
    d.defer_constraints(judged)
    t_ref, z_ref = outcome.values["t_ref"], outcome.values["z_ref"]
    value = objective_value(s.objective, d, weights, t_ref, z_ref)
    check_of = compiled_dp_check(plan, value, s.objective, d) if check else None
    if (check and check_of is None) or _time.perf_counter() > deadline:
        return None
    if check:
        ctx.design = d
    d.notes = [_solve_note(s_in, baseline, outcome)]
    _note_alpha_at_bound(d)

    def rest():  # the fields made on first read (OptimizationResult.deferred)
        return {**_measures(s.objective, weights, baseline, outcome, d, value),
                "message": _success_message_of(s.objective, value),
                "check": check_of() if check else {}, "baseline": fresh(baseline)}

    return OptimizationResult.deferred(
        rest, success=True, status="optimal", objective=s.objective, value=value, design=d,
        certified=True if check else None,
        certified_by=check_of.name if check else None, diagnosis=[], iterations=outcome.iterations,
        solve_time=outcome.solve_time, build_time=outcome.build_time, solver="interior",
        free=free, limit_only=False, _context=ctx)


def _fallback_note(outcome) -> str:
    """Why IPOPT answers a FATROP structure (``outcome``: FATROP's)."""
    if outcome.return_status.startswith("skipped"):
        return f"FATROP {outcome.return_status}: solved by IPOPT"
    return f"FATROP returned {outcome.return_status}: re-solved by IPOPT"


def _resolve_structure(s):
    """The IPOPT structure that re-solves a FATROP structure's problem.

    Its own limit (``max_wall_time``) is what FATROP leaves of the structure's, so that
    the re-solve runs in this process, stopping itself before the deadline, whenever
    FATROP ended within its share (:func:`recopt.optimizer.engine.solve_once`); after a
    FATROP time-out what is left is less, and the re-solve runs in the worker until then.
    """
    options = dict(s.options)
    options["ipopt.max_wall_time"] = own_limit(s) * (1.0 - FATROP_SHARE)
    return replace(s, solver="ipopt", options=tuple(sorted(options.items())))


class _Run(NamedTuple):
    """The fixed inputs of one optimize call, for the steps after the solve."""

    problem: Problem
    structure: Structure
    baseline: Design
    weights: tuple
    free: tuple
    check: str | None
    diagnose: bool
    deadline: float = math.inf  #: time.perf_counter() at which the call's time limit passes

    @property
    def objective(self):
        return self.structure.objective

    def value_of(self, d: Design, outcome: SolveOutcome) -> float:
        return objective_value(self.objective, d, self.weights, outcome.values["t_ref"],
                               outcome.values["z_ref"])


def _solve_note(s, baseline, outcome) -> str:
    """The design's note of a solve by ``s.solver``."""
    start = "the hardware design" if baseline.method == "hardware" else "the equal-alpha design"
    return (f"{s.solver.upper()} from {start}: {outcome.return_status}, "
            f"{outcome.iterations} iterations, {outcome.solve_time * 1e3:.2f} ms")


def _design_of(run: _Run, outcome: SolveOutcome):
    """(design, value, notes) of a solve: re-evaluated, or the baseline when it failed."""
    s, baseline = run.structure, run.baseline
    notes = [_solve_note(s, baseline, outcome)]
    if outcome.return_status == RELAXED_STATUS:
        notes = ["the closed form's relaxed altitude minimum (recopt.optimizer.relaxed, Newton "
                 f"from equal ratios): {outcome.iterations} iterations, "
                 f"{outcome.solve_time * 1e3:.2f} ms; a design that meets every constraint "
                 "but the altitude limits"]
    if outcome.note:
        notes.append(outcome.note)
    if outcome.x is None:
        return baseline, math.nan, notes
    if outcome.design is not None:  # made (without notes) by the solve path
        d = outcome.design
        d.notes = list(notes)
    else:
        d = evaluate_outcome(run.problem, s, outcome, s.chutes, notes)
    return d, run.value_of(d, outcome), notes


def _certify(run: _Run, outcome, d, value, notes, limit_only):
    """(certified, check, context, outcome, design, value) after the global check.

    With ``limit_only`` the check runs on the problem without the objective's own limits:
    it certifies "the smallest value reachable". A better local optimum found by the
    check replaces the solve's.
    """
    own = OWN_LIMITS.get(run.objective, ())
    p_check = run.problem.with_values(**{k: None for k in own}) if limit_only else run.problem
    ctx = CheckContext(p_check, run.structure, run.weights, run.baseline, d,
                       run.check == "full", run.deadline)
    certified, chk, better = global_check(ctx, value)
    if better is not None:
        outcome = better[1]
        d = evaluate_outcome(run.problem, run.structure, outcome, run.structure.chutes, notes)
        value = run.value_of(d, outcome)
        d.notes.append(f"the global check ({chk.get('name')}) found a better local optimum "
                       "than the start from the equal-alpha design; it is the one reported")
    return certified, chk, ctx, outcome, d, value


def _failure_status(outcome, converged, feasible):
    ret = outcome.return_status
    if ret in ("Infeasible_Problem_Detected", "Local_Infeasibility", PROVEN_STATUS) or \
            (converged and not feasible):
        return "infeasible"
    if ret.startswith("error"):
        return "solver_error"
    return "not_converged"


def _failure_message(run, status, outcome, viol, value, limit_only, note=""):
    if outcome.return_status == PROVEN_STATUS:
        return Message.join("", ["infeasible: ", beyond_ideal(run.problem)])
    # the solver of the outcome: FATROP's own answer, or IPOPT's after a fallback
    ret = f"{run.structure.solver.upper()} returned {outcome.return_status}"
    if outcome.return_status == RELAXED_STATUS:
        ret = ("the closed form's relaxed minimum (recopt.optimizer.relaxed) is a design that "
               "meets every other constraint")
    if limit_only:
        return Message("infeasible: the best {objective} reachable with N = {n} is "
                       "{value:.6g~}, which misses its own limit ({limits}); {ret}",
                       objective=objective_name(run.objective), n=run.structure.n,
                       value=Quantity(value, OBJECTIVE_KINDS[run.objective]),
                       limits=", ".join(c.description for c in viol), ret=ret)
    return (f"{status.replace('_', ' ')}: {ret}"
            + (f"; {len(viol)} constraint(s) violated at the returned point" if viol else "")
            + note)


def _feasible_baseline_note(run):
    """Why a solve that ended without a feasible point is not "infeasible": the baseline
    meets every constraint (and where it lies beyond the NLP's bound on alpha)."""
    beyond = [k + 1 for k, a in enumerate(run.baseline.stages.alpha) if a > ALPHA_MAX]
    where = (f"; its alpha exceeds the optimizer's bound {ALPHA_MAX} in stage(s) {beyond}, "
             "outside the NLP's domain" if beyond else "")
    return f"; the {run.baseline.method} design meets every constraint{where}"


#: an alpha at least this is at the NLP's bound
_AT_BOUND = ALPHA_MAX * (1 - 1e-6)


def _note_alpha_at_bound(d):
    """Note in ``d.notes`` the stages whose alpha is at the NLP's bound, if any."""
    for a in d.stages.alpha:  # a loop, not max(): the call costs more on a few stages
        if a >= _AT_BOUND:
            break
    else:
        return
    at_bound = [k + 1 for k, a in enumerate(d.stages.alpha) if a >= _AT_BOUND]
    d.notes.append(f"alpha at its bound {ALPHA_MAX} in stage(s) {at_bound}: the "
                   "optimum is limited by alpha < 1 (the stage takes as long as the "
                   "bound allows), not by a constraint of the problem")


def _success_message_of(objective, value):
    return Message("optimal {objective}: {value:.6g~}", objective=OBJECTIVES[objective],
                   value=Quantity(value, OBJECTIVE_KINDS[objective]))


def _finish(run: _Run, outcome: SolveOutcome) -> OptimizationResult:
    """The result of a solve: re-evaluation, check, status, multipliers, diagnosis."""
    from recopt.optimizer.diagnose import diagnosis

    d, value, notes = _design_of(run, outcome)
    solved = outcome.x is not None
    converged = outcome.converged
    feasible = solved and meets_constraints(d)
    viol = violated(d) if solved and not feasible else []
    own = OWN_LIMITS.get(run.objective, ())
    limit_only = bool(converged and viol and all(c.name in own for c in viol))
    certified, chk, ctx = None, {}, None
    if converged and (feasible or limit_only) and run.check:
        certified, chk, ctx, outcome, d, value = _certify(run, outcome, d, value, notes,
                                                          limit_only)
    if converged and feasible and run.objective == "q0":
        d = _least_loss_at_q0(run, d)
    fields = dict(objective=run.objective, value=value, design=d, baseline=run.baseline,
                  certified=certified, certified_by=chk.get("certified_by"), check=chk,
                  iterations=outcome.iterations, solve_time=outcome.solve_time,
                  build_time=outcome.build_time, solver=run.structure.solver, free=run.free,
                  limit_only=limit_only, _context=ctx)
    if converged and feasible:
        _note_alpha_at_bound(d)
        # the sentences, tables and multipliers are made on first read
        return OptimizationResult.deferred(
            lambda: {**_measures(run.objective, run.weights, run.baseline, outcome, d, value),
                     "message": _success_message_of(run.objective, value)},
            success=True, status="optimal", diagnosis=[], **fields)
    success = False
    status, note = _failure_status(outcome, converged, feasible), ""
    if status == "infeasible" and not limit_only and meets_constraints(run.baseline):
        # the baseline meets every constraint: the problem is feasible, whatever the solve
        status, note = "not_converged", _feasible_baseline_note(run)
    viol = violated(d) if solved else []
    message = _failure_message(run, status, outcome, viol, value, limit_only, note)
    found = diagnosis(run.problem, run.structure, viol, run.free, run.weights,
                      run.diagnose, converged, run.deadline, solve=optimize)
    measures = _measures(run.objective, run.weights, run.baseline, outcome, d, value)
    measures["active"] = []  # multipliers of a failed solve mean nothing (kept in multipliers)
    return OptimizationResult(success=success, status=status, message=message,
                              diagnosis=found, **measures, **fields)


def _least_loss_at_q0(run: _Run, d: Design) -> Design:
    """Of the designs that deploy at the largest q0, ``d``'s, one that loses less altitude
    where there is one.

    Where the largest q0 is set by constraints that leave the alphas free (an existing
    canopy that opens at the DLL, a stage whose alpha only moves where the flight ends),
    the q0 solve stops at any point of that set, and such a design can lose much more
    altitude than the equal-alpha design at the same q0. A second solve at q0 fixed there,
    objective altitude, finds the one of least altitude loss. Its design, re-evaluated on
    the problem and ending at q_F exactly, replaces ``d`` where it meets every constraint
    and keeps ``d``'s margin between the last stage's terminal q and q_F: a dispersed
    flight needs that margin to reach q_F at all, and the least altitude loss often
    spends it. It is not run where ``d`` loses all the altitude allowed: there the
    altitude limit is what bounds q0, and it leaves the alphas little or no room.
    """
    s, p = run.structure, run.problem
    left = run.deadline - _time.perf_counter()
    allowed = p.altitude_limit
    if not left > 0.0 or (allowed is not None
                          and d.altitude_loss >= allowed * (1.0 - FEASIBILITY_RTOL)):
        return d
    tie = optimize(p.with_values(deployment_q=d.q0), "altitude",
                   free=[f for f in run.free if f != "q0"], stages=s.n, final_canopy=s.canopy,
                   stages_per_parachute=list(s.chutes), check=False, diagnose=False,
                   time_limit=left)
    if not (tie.success and tie.design.altitude_loss < d.altitude_loss
            and tie.design.stages.q_terminal[-1] <= d.stages.q_terminal[-1]):
        return d
    areas = [None if s.load_limited(k) else float(a)
             for k, a in enumerate(tie.design.stages.drag_area)]
    areas = None if areas.count(None) == len(areas) else areas
    saved = 1.0 - tie.design.altitude_loss / d.altitude_loss
    notes = list(d.notes) + [
        f"of the designs at this q0, one that loses {saved:.1%} less altitude than the q0 "
        "solve's (a second solve, objective altitude at q0 fixed; its last canopy's terminal "
        "q is no nearer q_F)"]
    least = evaluate(p, d.q0, list(tie.design.stages.alpha), areas, list(s.chutes), notes,
                     method=d.method, checked=False)
    least.defer_constraints(Judged(least))
    if least.final_q > p.final_q:  # the solver's tolerance: alpha_N re-solved onto q_F
        least = ending_at_final_q(p, replace(s, free_q0=False), least, areas, s.chutes,
                                   notes, d.method)
    return least if least is not None and least.feasible else d


def _measures(objective, weights, baseline, outcome, d, value) -> dict:
    """The fields of a result that measure its design ``d`` (of value ``value``, solved
    to ``outcome``): x, the baseline's value, the gain, the active constraints and
    multipliers, the ideal ratios."""
    active, mult = active_constraints(outcome, objective, value) \
        if outcome.x is not None else ([], {})
    values = outcome.values
    return {"x": {"alpha": [float(a) for a in d.stages.alpha],
                  "drag_area": [float(a) for a in d.stages.drag_area], "q0": d.q0},
            "baseline_value": objective_value(objective, baseline, weights, values["t_ref"],
                                              values["z_ref"]),
            "gain": percent_gain(d, baseline), "active": active, "multipliers": mult,
            "ideal_ratio": ideal_ratios(d)}


def _compiled_result(p, s, route, baseline, weights, free, check):
    """The call's result by the compiled interior point (:mod:`recopt.optimizer.compiled`),
    or None: then the general path answers.

    Only an answer that the general path would also give is returned: a converged
    solve whose re-evaluated design meets every constraint and, when checked, whose
    value the duality gap with the interior point's multipliers certifies
    (:func:`recopt.optimizer.kkt.verdict`). Everything else (no strictly feasible start,
    no convergence, a violated limit, a gap not certified) goes to the general path.
    ``route``: the call's :class:`_Route` (None: no answer); ``baseline``: the setup's,
    read only (the result's is a copy, made when read).
    """
    if route is None:
        return None
    from recopt.optimizer import compiled, kkt

    form, t_ref, z_ref, f_ref, data = (route.form, route.t_ref, route.z_ref, route.f_ref,
                                       route.data)
    t0 = _time.perf_counter()
    sol = compiled.solve(form, data)
    if not sol.converged:
        return None
    solve_time = _time.perf_counter() - t0 - sol.build_time
    start = "the hardware design's structure" if baseline.method == "hardware" else \
        "the equal-alpha design"
    notes = [f"compiled interior point (recopt.optimizer.compiled) from {start}'s equal "
             f"alpha: converged, {sol.iterations} iterations, {solve_time * 1e3:.2f} ms"]
    # the stage table at the answer's alphas, and the bound at its design point
    recheck = compiled.Recheck(form, data, sol.lam)
    d = evaluate(p, p.deployment_q, sol.alphas, None, list(s.chutes), notes,
                 method=f"optimal ({s.objective}, compiled interior point)", table=recheck,
                 checked=False)
    judged = Judged(d)  # every constraint judged now; its Constraint objects made if read
    if not judged.meets(FEASIBILITY_RTOL):
        return None
    d.defer_constraints(judged)
    value = objective_value(s.objective, d, weights, t_ref, z_ref)
    stationarity, g = recheck.stationarity, recheck.g
    bound = recheck.lower * f_ref
    certified = kkt.judgement(s.objective, value, value, bound, CERTIFY_RTOL, f_ref)[0] \
        if check else None
    if check and certified is not True:
        return None
    _note_alpha_at_bound(d)

    def rest():  # the fields made on first read (OptimizationResult.deferred)
        active, mult = _compiled_active(p, s.objective, form, sol, g, f_ref)
        chk = _compiled_check(s.objective, form, value, bound, f_ref, stationarity,
                              mult) if check else {}
        return {"message": _success_message_of(s.objective, value),
                "x": {"alpha": list(d.stages.alpha), "drag_area": list(d.stages.drag_area),
                      "q0": d.q0},
                "baseline_value": objective_value(s.objective, baseline, weights, t_ref,
                                                  z_ref),
                "gain": percent_gain(d, baseline), "active": active, "multipliers": mult,
                "ideal_ratio": ideal_ratios(d), "check": chk, "baseline": fresh(baseline)}

    return OptimizationResult.deferred(
        rest, success=True, status="optimal", objective=s.objective, value=value, design=d,
        certified=certified, certified_by="kkt" if check else None,
        diagnosis=[], iterations=sol.iterations, solve_time=solve_time,
        build_time=sol.build_time, solver="interior", free=free, limit_only=False,
        _context=CheckContext(p, s, weights, baseline, d, False))


def _compiled_check(objective, form, value, bound, f_ref, stationarity, mult):
    """The check of a compiled answer whose duality gap certifies it."""
    from recopt.optimizer import kkt

    cert = kkt.verdict(objective, value, value, bound, CERTIFY_RTOL, f_ref, form.space,
                       stationarity, {})
    return {"name": "kkt", "method": "duality gap of the compiled interior point's "
            "multipliers at the re-evaluated design, in the convex coordinates "
            f"(recopt.optimizer.compiled, convex in {'q' if form.space == 'q' else 'sqrt q'})",
            "value": float(value), "bound": float(cert.bound), "gap": float(cert.gap),
            "rtol": CERTIFY_RTOL, "agreement": max(float(cert.gap), 0.0),
            "stationarity": stationarity, "message": cert.message, "certified_by": "kkt",
            "elapsed": 0.0, "multipliers": {k: v for k, v in mult.items() if v > 0.0}}


def _compiled_active(p, objective, form, sol, g, f_ref):
    """(active constraints with their costs and units, {row: multiplier}) of a compiled
    answer."""
    from recopt.optimizer import compiled

    rows, mult = compiled.active_rows(p, form, sol, g, f_ref, ACTIVE_TOL)
    kind = OBJECTIVE_KINDS[objective]
    active = []
    for a in rows:
        entry = {k: v for k, v in a.items() if k != "limit"}
        limit = _ROW_LIMIT_KINDS[a["limit"]] if a["limit"] else None
        entry["cost_kind"] = (kind, limit) if limit else None
        entry["cost_unit"] = cost_unit(kind, limit) if limit else None
        active.append(entry)
    return active, mult


def ideal_row(problem: Problem, q0: float | None = None) -> dict:
    """The ideal N -> infinity limits (Sec. IV.B) at q0 [psf] (default the problem's).

    Returns
    -------
    dict
        ``total_time`` [s] and ``altitude_loss`` [ft] from
        :func:`recopt.core.staging.ideal_time` and :func:`recopt.core.staging.ideal_altitude_loss`.
    """
    p = problem
    q0 = p.deployment_q if q0 is None else q0
    xs = p.max_shock_factor
    args = (q0, p.final_q, p.weight, p.design_limit_load, xs, p.density, p.gravity,
            p.payload_drag_area)
    return {"total_time": float(staging.ideal_time(*args)),
            "altitude_loss": float(staging.ideal_altitude_loss(*args))}


def optimize_stages(problem: Problem, objective: str = "altitude", free=("alpha",),
                    max_stages: int | None = None, progress=False, **kwargs) -> list:
    """Optimal designs for every N from the fewest possible up to ``max_stages``.

    Parameters
    ----------
    problem : Problem
    objective, free
        As in :func:`optimize`.
    max_stages : int, optional
        Largest N; default ``max_operating_stages``, else 10.
    progress : bool or None
        A progress bar over N on stderr (None: when stderr is a terminal).
    **kwargs
        Passed to :func:`optimize` (weights, solver, final_canopy, check, ...).

    Returns
    -------
    list of OptimizationResult
        One per N (``stages_per_parachute`` of the file is used where it adds up to N);
        the ideal N -> infinity row is :func:`ideal_row`.
    """
    _, n_min, _ = minimum_operating_stages(check_problem(problem))
    if objective == "q0":
        n_min = 1  # q0 is the unknown: the fewest stages at the given q0 do not apply
    n_min = max(n_min, 2 if objective == "cutter_time" else 1)
    top = largest_stage_count(problem, max_stages)
    kwargs.setdefault("diagnose", False)
    from recopt.util.progress import progress as bar

    counts = range(n_min, max(top, n_min) + 1)
    return [optimize(problem, objective, free, stages=n, **kwargs)
            for n in bar(counts, total=len(counts), desc="optimize N", unit="N",
                         enabled=progress)]


