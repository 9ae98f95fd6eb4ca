"""``optimize_trajectory``: the closed-form start, the solve, the verdict, the multi-start."""

from __future__ import annotations

import math
import time as _time
import warnings
from dataclasses import replace

from recopt.core import dynamics
from recopt.problem import Problem, ProblemError
from recopt.trajopt import verification
from recopt.trajopt.constants import (
    BACKOFF_ROUNDS,
    FEASIBILITY_RTOL,
    FREE_VARIABLES,
    MIN_DURATION,
    OBJECTIVES,
    REFLIGHT_RTOL,
)
from recopt.trajopt.formulation import Structure, solver_for
from recopt.trajopt.result import TrajectoryResult

__all__ = ["optimize_trajectory"]


def _free_variables(objective, free) -> tuple:
    """The decision variables named by ``free`` (a sequence or "a,b"; None: drag areas and
    cutter delays), q0 always among them for objective q0."""
    if isinstance(free, str):
        free = tuple(x.strip() for x in free.split(",") if x.strip())
    free = tuple(free) if free is not None else ("drag_area", "cutter_time")
    for v in free:
        if v not in FREE_VARIABLES:
            raise ProblemError("--free", ",".join(free),
                               f"a comma-separated list of {', '.join(FREE_VARIABLES)}")
    if objective == "q0" and "q0" not in free:
        free = free + ("q0",)
    return free


def _check_args(problem, objective, free, dive_angle, atmosphere, fill_constant,
                fill_exponent):
    if objective not in OBJECTIVES:
        raise ProblemError("--objective", objective, f"one of {', '.join(OBJECTIVES)}")
    free = _free_variables(objective, free)
    try:
        theta = float(dive_angle)
    except (TypeError, ValueError):
        raise ProblemError("--dive-angle", dive_angle, "a number of degrees") from None
    if not (math.isfinite(theta) and 0.0 < theta <= 90.0):
        raise ProblemError("--dive-angle", dive_angle,
                           "the dive angle below the horizontal in (0, 90] deg (90 = vertical)")
    if atmosphere not in dynamics.ATMOSPHERES:
        raise ProblemError("--atmosphere", atmosphere, f"one of {', '.join(dynamics.ATMOSPHERES)}")
    if fill_constant is not None:
        try:
            n_fill = float(fill_constant)
        except (TypeError, ValueError):
            n_fill = math.nan
        if not (math.isfinite(n_fill) and n_fill >= 0.0):
            raise ProblemError("--fill-constant", fill_constant,
                               "the fill constant n of t_f = n D / V, >= 0 (0: a step)")
    try:
        j_fill = float(fill_exponent)
    except (TypeError, ValueError):
        j_fill = math.nan
    low, high = dynamics.FILL_EXPONENT_RANGE
    if not (math.isfinite(j_fill) and low <= j_fill <= high):
        raise ProblemError("--fill-exponent", fill_exponent,
                           f"the exponent j of (t/t_f)^j, in [{low:g}, {high:g}]")
    return free, theta


def optimize_trajectory(problem: Problem, objective: str = "q0", free=None, stages=None, *,
                        dive_angle=90.0, atmosphere="constant", fill_constant=None,
                        fill_exponent=1.0, final_canopy=None, stages_per_parachute=None,
                        check=True, start=None) -> TrajectoryResult:
    """Optimal reefing hardware (drag areas, cutter delays, q0) on the simulated trajectory.

    Parameters
    ----------
    problem : Problem
    objective : {"q0", "altitude", "time", "cutter_time"}
        Maximize the deployment q0 [psf], or minimize the altitude loss to q_F [ft], the
        time to q_F [s] or the longest reefing cutter delay [s].
    free : sequence of str or str, optional
        Decision variables among ``"drag_area"`` (each stage's drag area; an existing
        final canopy stays fixed), ``"cutter_time"`` (each reefed stage's cutter delay)
        and ``"q0"`` (always for objective q0). Default drag_area and cutter_time.
        Hardware that is not free is the problem's ``[design] drag_areas`` /
        ``cutter_times`` when given, else the closed-form optimum's.
    stages : int, optional
        Operating stages N (default as :func:`recopt.optimizer.optimize`).
    dive_angle : float
        Initial flight-path angle below the horizontal, (0, 90]. [deg]
    atmosphere : {"constant", "standard"}
        Density model along the flight (``problem.density``, or the 1976 standard
        atmosphere).
    fill_constant, fill_exponent : float, optional
        Fill of every stage, the simulator's ``fill_constant``/``fill_exponent`` model:
        (C_D S)(t) = S_prev + (S_n - S_prev) (t / t_f)^j over t_f = n D / V, D of a canopy
        of the stage's own drag area. None (or 0): the problem's ``[inflation]`` when it
        has one (per-stage n, j, C_k, D0 of the parachute, the first stage of each
        parachute from zero), else step drag. With a fill, each stage's load is X_S times
        the peak of q(t) (C_D S)(t) during its fill plus q (C_D S)_M/S at the opening,
        and with ``shock_factor = "computed"`` the peak of q(t) ((C_D S)(t) + (C_D S)_M/S)
        of the ``[inflation]`` fill itself.
    final_canopy : bool, optional
        Keep the existing ``final_drag_area`` as the last stage (default: when given).
    stages_per_parachute : sequence of int, optional
        Assignment of operating stages to parachute stages (default the closed-form
        optimum's).
    check : bool
        Multi-start from other hardware (evidence, reported in ``check``).
    start : dict, optional
        Initial hardware {"q0", "drag_areas", "cutter_times"} instead of the
        closed-form optimum (used by the multi-start).

    Returns
    -------
    TrajectoryResult
    """
    free, theta = _check_args(problem, objective, free, dive_angle, atmosphere, fill_constant,
                              fill_exponent)
    cf_free = ("alpha", "drag_area") + (("q0",) if "q0" in free else ())
    cf, hardware = _closed_form_start(problem, objective, cf_free, stages, final_canopy,
                                      stages_per_parachute)
    d0 = cf.design
    n = d0.operating_stages
    spp = tuple(_counts(d0.parachute))
    p = problem
    canopy = (p.final_drag_area is not None) if final_canopy is None else bool(final_canopy)
    free_area = tuple(("drag_area" in free) and not (canopy and k == n - 1) for k in range(n))
    guess, fixed_areas, fixed_times = _hardware(p, d0, hardware, free, free_area, canopy,
                                                start)
    fill = _fill_model(p, d0, fill_constant, fill_exponent)
    zlimits = [] if p.altitude_limit is None else [p.altitude_limit]
    s = _structure(p, objective, theta, atmosphere, free, free_area, spp, fill, zlimits)
    settings = {"dive_angle": theta, "atmosphere": atmosphere,
                "fill": fill["settings"] if fill else None,
                "fill_parameters": fill, "load_model": _load_model(p, fill)}
    known = None
    if start is None and hardware["drag_areas"] is None and hardware["cutter_times"] is None:
        # the closed-form optimum's own durations and altitude loss start the shooting
        known = {"durations": [float(x) for x in d0.stages.dt],
                 "altitude_loss": float(d0.stages.z[-1])}
    result = _solve(p, s, guess, fixed_areas, fixed_times, zlimits, settings, known)
    result.initial = dict(result.initial, closed_form_status=cf.status)
    fixed = not any(free_area) and "cutter_time" not in free
    if result.status == "infeasible" and start is None and not fixed:
        from recopt.optimizer import optimize as closed_form_optimize

        diagnosed = closed_form_optimize(p, objective, free=cf_free, stages=n,
                                         final_canopy=final_canopy,
                                         stages_per_parachute=spp, check=False, diagnose=True)
        result.diagnosis = [f"closed form: {x}" for x in diagnosed.diagnosis]
    if check and start is None:
        _multistart(p, objective, free, stages, theta, atmosphere, final_canopy, spp, result,
                    fill_constant, fill_exponent)
    return result


def _structure(p, objective, theta, atmosphere, free, free_area, spp, fill, zlimits):
    """The NLP structure of the problem ``p`` with these choices (one solver each)."""
    n = len(free_area)
    return Structure(
        n=n, objective=objective, vertical=theta == 90.0, atmosphere=atmosphere,
        free_area=free_area, free_time="cutter_time" in free, free_q0="q0" in free,
        chutes=spp, cutter=p.max_cutter_time is not None and n > 1,
        tmax=p.max_time is not None, zmax=bool(zlimits),
        dar=p.min_drag_area_ratio is not None, fill=fill["structure"] if fill else ())


def _closed_form_start(problem, objective, cf_free, stages, final_canopy,
                       stages_per_parachute):
    """(the closed-form optimum that starts the shooting, the problem's given hardware).

    With ``shock_factor = "computed"`` the closed form is sized on the first guess of X_S.
    """
    from recopt.optimizer import optimize as closed_form_optimize

    p = problem
    if p.computed_shock_factor:
        p = p.with_values(shock_factor=p.inflation_guess(), computed_shock_factor=False,
                          inflation=None)
    cf = closed_form_optimize(p, objective, free=cf_free, stages=stages,
                              final_canopy=final_canopy,
                              stages_per_parachute=stages_per_parachute, check=False,
                              diagnose=False)
    return cf, _given_hardware(p, cf.design.operating_stages)


def _hardware(p, d0, hardware, free, free_area, canopy, start):
    """(the start's hardware, the fixed drag areas [ft^2], the fixed cutter times [s]).

    Hardware that is not free is the problem's given hardware, else the start's (the
    closed-form optimum ``d0``, or ``start``); an existing canopy is the last stage.
    """
    guess = start or {"q0": float(d0.q0), "drag_areas": [float(a) for a in d0.stages.drag_area],
                      "cutter_times": [float(t) for t in d0.stages.t[:-1]]}
    fixed_areas = hardware["drag_areas"] or guess["drag_areas"]
    fixed_times = hardware["cutter_times"] or guess["cutter_times"]
    if canopy:
        fixed_areas = list(fixed_areas[:-1]) + [float(p.final_drag_area)]
    if start is None:
        guess = dict(guess)
        guess["drag_areas"] = [a if free_area[k] else fixed_areas[k]
                               for k, a in enumerate(guess["drag_areas"])]
        if "cutter_time" not in free:
            guess["cutter_times"] = list(fixed_times)
    return guess, fixed_areas, fixed_times


def _fill_model(p, d0, fill_constant, fill_exponent):
    """The fill of each stage: --fill-constant, else ``[inflation]`` (None: step drag)."""
    from recopt.core.dynamics import DEFAULT_DRAG_COEFFICIENT

    chute = list(d0.parachute)
    n = len(chute)
    if fill_constant is not None and float(fill_constant) > 0.0:
        j = float(fill_exponent)
        return {"structure": tuple((j, k == 0, "own") for k in range(n)),
                "NF": [float(fill_constant)] * n, "CK": [1.0] * n, "D0": [0.0] * n,
                "CD": DEFAULT_DRAG_COEFFICIENT, "simulate": {"fill_constant": float(
                    fill_constant), "fill_exponent": j},
                "settings": {"model": "fill_constant", "fill_constant": float(fill_constant),
                             "fill_exponent": j}}
    if not (p.computed_shock_factor or p.inflation is not None):
        return None
    from recopt.inflation import InflationModel, stage_roles

    model = p.inflation or InflationModel()
    values = {k: model.stage_values(k, chute) for k in
              ("fill_constant", "fill_exponent", "overinflation", "overinflation_time")}
    source = "[inflation]"
    for k in range(n):
        if values["fill_constant"][k] <= 0.0:
            raise ProblemError(f"{source} fill_constant", values["fill_constant"][k],
                               "> 0 for the trajectory optimizer's fill of every stage (a "
                               "step has no fill to fly; give a shock factor instead)",
                               p.source)
        if values["overinflation"][k] > 1.0 and values["overinflation_time"][k] > 0.0:
            raise ProblemError(f"{source} overinflation_time", values["overinflation_time"][k],
                               "0 for the trajectory optimizer (its fill peaks at C_k S and "
                               "drops to S at t_f; the ramp-down is flown by recopt simulate "
                               "only)", p.source)
    if model.deployment_time > 0.0:
        raise ProblemError(f"{source} deployment_time", model.deployment_time,
                           "0 for the trajectory optimizer (stage 1 inflates at deployment); "
                           "fly a deployment time with recopt simulate", p.source)
    roles = stage_roles(chute)
    given = model.nominal_diameter is not None
    d0s = model.diameters(chute, [1.0] * n) if given else [0.0] * n
    return {"structure": tuple((float(values["fill_exponent"][k]), roles[k] == "reefed",
                                "given" if given else "chute") for k in range(n)),
            "NF": list(values["fill_constant"]), "CK": list(values["overinflation"]),
            "D0": list(d0s), "CD": float(model.drag_coefficient),
            "simulate": {"inflation": model},
            "settings": {"model": "inflation",
                         "fill_constant": list(values["fill_constant"]),
                         "fill_exponent": list(values["fill_exponent"]),
                         "overinflation": list(values["overinflation"]),
                         "nominal_diameter": list(d0s) if given else None,
                         "drag_coefficient": None if given else float(model.drag_coefficient)}}


def _load_model(p, fill):
    if p.computed_shock_factor:
        return ("computed from the inflation flown on the trajectory: the peak of "
                "q(t) ((C_D S)(t) + (C_D S)_M/S) during each fill (shock_factor = \"computed\")")
    xs = p.shock_factor
    shown = ", ".join(f"{x:g}" for x in xs) if isinstance(xs, tuple) else f"{xs:g}"
    if fill:
        return (f"X_S = {shown} times the peak of q(t) (C_D S)(t) during each fill, plus "
                f"q (C_D S)_M/S at the opening")
    return f"X_S = {shown}: X_S q (C_D S) + q (C_D S)_M/S at the opening instant (step drag)"


def _counts(parachute):
    out = []
    for m in parachute:
        if out and m == len(out):
            out[-1] += 1
        else:
            out.append(1)
    return out


def _given_hardware(p, n):
    areas = getattr(p.design, "drag_areas", None)
    times = getattr(p.design, "cutter_times", None)
    areas = list(areas) if isinstance(areas, (list, tuple)) and len(areas) == n else None
    times = list(times) if times is not None and len(times) == n - 1 else None
    return {"drag_areas": areas, "cutter_times": times}


def _fly_guess(p, s, guess, settings):
    """Durations of the guess flown by the simulator (the last stage until q_F)."""
    d = verification.hardware_design(p, guess["q0"], guess["drag_areas"],
                                     guess["cutter_times"], s.chutes)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            sim = verification.fly(d, p, settings)
        except (ProblemError, RuntimeError):  # a guess that cannot be flown keeps its times
            sim = None
    times = list(guess["cutter_times"])
    if sim is not None and sim.success:
        return sim, times + [sim.final_time]
    return sim, times + [times[-1] * 1.5 if times else 10.0]


def _references(p, s, guess, durations, altitude_loss, settings):
    """The NLP's parameters by name: problem data and the scales of the variables."""
    q0 = float(guess["q0"]) if s.free_q0 else float(p.deployment_q)
    rho0 = float(dynamics.density(p.deployment_altitude, s.atmosphere, p.density))
    v0 = math.sqrt(2.0 * q0 / rho0)
    z_ref = max(float(altitude_loss) if altitude_loss else 1000.0, 100.0)
    t_ref = max(sum(durations) / s.n, 0.1)
    a_ref = max(max(guess["drag_areas"]), 1.0)
    return {"W": p.weight, "g": p.gravity, "P": p.payload_drag_area,
            "DLL": p.design_limit_load, "rho": p.density, "alt0": p.deployment_altitude,
            "theta": math.radians(settings["dive_angle"]), "qF": p.final_q,
            "Tc": p.max_cutter_time or 1.0, "Tmax": p.max_time or 1.0,
            "DAR": p.min_drag_area_ratio or 0.0, "q0": float(p.deployment_q),
            "z_ref": z_ref, "v_ref": v0, "t_ref": t_ref, "a_ref": a_ref, "q_ref": q0}


def _parameters(layout, s, values, zlimits, xs, fixed_areas, fixed_dur, fill=None,
                computed=False):
    import numpy as np

    idx = layout.idx
    pv = np.zeros(layout.n_p)
    pv[idx["DLLS"]] = values["DLL"]
    pv[idx["CK"]] = 1.0
    pv[idx["CD"]] = 1.0
    if fill:
        pv[idx["NF"]] = fill["NF"]
        pv[idx["CK"]] = fill["CK"]
        pv[idx["D0"]] = fill["D0"]
        pv[idx["CD"]] = fill["CD"]
    pv[idx["LC"]] = 1.0 if computed else 0.0
    for k, v in values.items():
        pv[idx[k]] = float(v)
    pv[idx["Zmax"]] = min(zlimits) if zlimits else 1.0
    pv[idx["XS"]] = xs
    pv[idx["A"]] = fixed_areas
    pv[idx["T"][:s.n - 1]] = fixed_dur[:s.n - 1] if s.n > 1 else []
    return pv


def _initial(layout, s, step, pv, values, guess, durations, fixed_areas, fixed_dur, settings,
             q0_scale=1.0):
    """The guess hardware flown through the shooting intervals (w0 of the NLP).

    ``q0_scale`` is the guess's q0 over the NLP's reference q0 (1: the guess's own).
    """
    import numpy as np

    from recopt.trajopt.formulation import fill_time_of

    idx = layout.idx

    def par(name):
        return pv[idx[name]]

    x = np.array([0.0, math.sqrt(q0_scale)]
                 + ([] if s.vertical else [math.radians(settings["dive_angle"])]))
    a_ref, t_ref = values["a_ref"], values["t_ref"]
    areas = [guess["drag_areas"][k] if s.free_area[k] else fixed_areas[k] for k in range(s.n)]
    durs = [durations[k] if (k == s.n - 1 or s.free_time) else fixed_dur[k]
            for k in range(s.n)]
    fills = [0.0] * s.n
    if s.fill:  # every stage's fill from its guess opening speed, flown stage by stage
        y = x.copy()
        for k in range(s.n):
            speed = y[1] * values["v_ref"]
            fills[k] = float(fill_time_of(s, k, speed, areas, par))
            durs[k] = max(durs[k], 1.05 * fills[k] + MIN_DURATION)
            y = _fly_stage(layout, s, step, pv, y, k, areas, fills[k], durs[k])[-1]
    w = {"q0": [q0_scale], "cutter_epigraph": [max(guess["cutter_times"]) / t_ref
                                          if guess["cutter_times"] else 1.0]}
    for k in range(s.n):
        w[f"A{k}"] = [areas[k] / a_ref]
        w[f"T{k}"] = [durs[k] / t_ref]
        states = _fly_stage(layout, s, step, pv, x, k, areas, fills[k], durs[k])
        x = states[-1]
        labels = ([f"F{k}_{i}" for i in range(s.fill_intervals)] if s.fill else []) + \
            [f"X{k}_{i}" for i in range(s.phase_intervals(k))]
        for label, state in zip(labels, states):
            w[label] = list(state)
    w0 = []
    for name, size in layout.names:
        w0.extend(w.get(name, [0.0] * size))  # the elastic problem's slacks start at 0
    return w0


def _fly_stage(layout, s, step, pv, x, k, areas, t_f, duration):
    """The node states of stage ``k`` flown from ``x`` with the NLP's own intervals."""
    import numpy as np

    from recopt.trajopt.formulation import previous_area

    out = []
    steady = duration
    if s.fill:
        idx = layout.idx
        fs = layout.fill_steps[s.fill[k][0]]
        F = s.fill_intervals
        q_open = 0.0
        for i in range(F):
            x, _ = fs(x, i / F, (i + 1) / F, previous_area(s, k, areas),
                      pv[idx["CK"][k]] * areas[k], t_f, pv[idx["XS"][k]], q_open, pv)
            x = np.array(x).ravel()
            out.append(x)
        steady = duration - t_f
    K = s.phase_intervals(k)
    for _ in range(K):
        x = np.array(step(x, areas[k], steady / K, pv)).ravel()
        out.append(x)
    return out


def _step_start(p, s, pv, values, guess, durations, fixed_areas, fixed_dur, settings, layout,
                step):
    """w0 of a fill from the step model's optimum (its hardware and durations), or None.

    The step model is the fill's n -> 0 limit and its solve is a few times cheaper: its
    optimum starts the fill much closer than the closed form's.
    """
    ss = replace(s, fill=())
    (solver0, report0, _, step0, layout0), _ = solver_for(ss)
    w00 = _initial(layout0, ss, step0, pv, values, guess, durations, fixed_areas, fixed_dur,
                   settings)
    w_step, stats, _ = _run(solver0, layout0, w00, pv)
    if not stats.get("success"):
        return None
    named = _by_name(layout0, w_step)
    areas = [named[f"A{k}"][0] * values["a_ref"] if f"A{k}" in named else guess["drag_areas"][k]
             for k in range(s.n)]
    durs = [named[f"T{k}"][0] * values["t_ref"] if f"T{k}" in named else durations[k]
            for k in range(s.n)]
    start = dict(guess, drag_areas=areas)
    return _initial(layout, s, step, pv, values, start, durs, fixed_areas, fixed_dur, settings,
                    named["q0"][0] if "q0" in named else 1.0)


def _by_name(layout, w):
    out, i = {}, 0
    for name, size in layout.names:
        out[name] = list(w[i:i + size])
        i += size
    return out


def _run(solver, layout, w0, pv):
    import numpy as np

    t0 = _time.perf_counter()
    sol = solver(x0=w0, p=pv, lbx=layout.lbw, ubx=layout.ubw, lbg=layout.lbg,
                 ubg=layout.ubg)
    elapsed = _time.perf_counter() - t0
    stats = solver.stats()
    return np.array(sol["x"]).ravel(), stats, elapsed


def _phase1(p, s, w_named, pv):
    """The minimum-violation (elastic) problem from the named point ``w_named``.

    Returns (w, stats, elapsed, layout, report, violations) with ``violations`` the
    relative violation of each limit at its optimum (name -> value, the positive ones).
    """
    import numpy as np

    es = replace(s, elastic=True)
    (solver, report, _, _, layout), _ = solver_for(es)
    w0 = []
    for name, size in layout.names:
        w0.extend(w_named.get(name, [0.0] * size))
    w, stats, elapsed = _run(solver, layout, w0, pv)
    slack = np.array(report(w, pv)[5]).ravel()
    violations = {}
    for name, v in zip(layout.slacks, slack):
        if v > 0.0:
            violations[name] = max(violations.get(name, 0.0), float(v))
    return w, stats, elapsed, layout, report, violations


def _solve(p, s, guess, fixed_areas, fixed_times, zlimits, settings, known=None):
    (solver, report, shoot, step, layout), build_time = solver_for(s)
    durations, altitude_loss, initial_flight = _initial_flight(p, s, guess, settings, known)
    values = _references(p, s, guess, durations, altitude_loss, settings)
    fixed_dur = [fixed_times[0]] + [b - a for a, b in zip(fixed_times[:-1], fixed_times[1:])]
    xs = [1.0] * s.n if p.computed_shock_factor else p.shock_factors(s.n)
    pv = _parameters(layout, s, values, zlimits, xs, fixed_areas, fixed_dur,
                     settings.get("fill_parameters"), p.computed_shock_factor)
    w0 = _initial(layout, s, step, pv, values, guess, durations, fixed_areas, fixed_dur,
                  settings)
    fixed_hardware = not any(s.free_area) and not s.free_time
    if s.fill and not fixed_hardware:
        w0 = _step_start(p, s, pv, values, guess, durations, fixed_areas, fixed_dur, settings,
                         layout, step) or w0
    phase1 = None
    if fixed_hardware:
        # hardware held fixed leaves q0 (and the last stage) free: first ask whether any
        # q0 meets the limits, so that hardware which cannot is an answer, not a long
        # search that ends at the iteration limit
        phase1 = _phase1(p, s, _by_name(layout, w0), pv)
        w1, stats1, _, layout1, _, violations = phase1
        if bool(stats1.get("success")) and max(violations.values(), default=0.0) \
                <= FEASIBILITY_RTOL:
            named = _by_name(layout1, w1)
            w0 = [v for name, size in layout.names for v in named[name]]
            phase1 = None
    if phase1 is None:
        def result_of(wopt, stats, solve_time, converged, return_status):
            return _result(p, s, report, wopt, pv, values, stats, solve_time, build_time,
                           settings, guess, initial_flight, converged, return_status)

        wopt, stats, solve_time = _solve_backed_off(p, s, solver, layout, w0, pv, zlimits,
                                                    result_of)
        return_status = stats.get("return_status", "")
        converged = bool(stats.get("success"))
        if not converged and "Infeasible" not in return_status:
            phase1 = _phase1(p, s, _by_name(layout, wopt), pv)
            if max(phase1[5].values(), default=0.0) <= FEASIBILITY_RTOL:
                phase1 = None  # the limits can be met: the solve itself did not finish
    if phase1 is not None:
        wopt, stats, solve_time, lay, report, violations = phase1
        return_status = stats.get("return_status", "")
        converged = False
    result = _result(p, s, report, wopt, pv, values, stats, solve_time, build_time, settings,
                     guess, initial_flight, converged, return_status)
    verification.verify(p, s, result, zlimits)
    if phase1 is not None:
        _minimum_violation_verdict(result, violations, bool(stats.get("success")),
                                   fixed_hardware)
    else:
        _verdict(result, converged, return_status)
    return result


def _initial_flight(p, s, guess, settings, known):
    """(stage durations [s], altitude loss [ft] or None, the initial flight's altitude loss
    and total time) of the start: the closed-form optimum ``known``, or the guess flown."""
    if known is not None:  # the closed-form optimum: its own stage durations and loss
        durations, altitude_loss = known["durations"], known["altitude_loss"]
        initial_flight = {"altitude_loss": altitude_loss, "total_time": sum(durations)}
    else:
        sim0, t_guess = _fly_guess(p, s, guess, settings)
        durations = [t_guess[0]] + [b - a for a, b in zip(t_guess[:-1], t_guess[1:])]
        altitude_loss = sim0.altitude_loss if sim0 is not None and sim0.success else None
        initial_flight = {"altitude_loss": sim0.altitude_loss if sim0 is not None else None,
                          "total_time": sim0.final_time if sim0 is not None else None}
    return [max(d, 10 * MIN_DURATION) for d in durations], altitude_loss, initial_flight


def _solve_backed_off(p, s, solver, layout, w0, pv, zlimits, result_of):
    """Solve; with the fill model, repeat with each stage's DLL lowered by the excess of
    the re-flight's peak load over it. Returns (point, stats, solve time [s]).

    The fill's load is held at the RK4 nodes; its peak between them, measured on the
    re-flight, may lie above DLL: each such stage's limit is lowered by that excess and
    the solve repeated from its optimum (at most BACKOFF_ROUNDS times).
    """
    wopt, stats, solve_time = _run(solver, layout, w0, pv)
    for _ in range(BACKOFF_ROUNDS if s.fill else 0):
        if not stats.get("success"):
            break
        trial = result_of(wopt, stats, solve_time, True, stats.get("return_status", ""))
        verification.verify(p, s, trial, zlimits)
        excess = trial.verification.get("load_excess") or []
        if not excess or max(excess) <= 0.5 * FEASIBILITY_RTOL:
            break
        idx = layout.idx["DLLS"]
        for k, e in enumerate(excess):
            if e > 0.0:
                pv[idx[k]] = pv[idx[k]] / (1.0 + e) * (1.0 - 0.1 * FEASIBILITY_RTOL)
        wopt, stats, more = _run(solver, layout, list(wopt), pv)
        solve_time += more
    return wopt, stats, solve_time


def _verdict(result, converged, return_status):
    """Success, status and message of a solve checked by its re-flight."""
    if converged and result.feasible and result.verification["agreement"] <= REFLIGHT_RTOL:
        result.success = True
        result.message = (f"IPOPT: {return_status}; re-flown by the simulator: every "
                          f"constraint met, trajectory agrees to "
                          f"{result.verification['agreement']:.1e}")
    elif converged and not result.feasible:
        result.status = "infeasible"
        worst = max(result.constraints, key=lambda c: -c["margin"])
        result.message = (f"IPOPT: {return_status}, but the re-flight violates {worst['name']} "
                          f"({worst['value']:.6g} against {worst['limit']:.6g})")
        if result.simulation is None:
            result.message = (f"IPOPT: {return_status}, but the re-flight was refused: "
                              f"{result.verification['refused']}")
        elif not result.simulation.success:
            result.message += f"; re-flight: {result.simulation.message}"
    elif converged:
        result.status = "not_converged"
        result.message = (f"IPOPT: {return_status}, but the re-flight differs from the "
                          f"optimizer's trajectory by {result.verification['agreement']:.1e} "
                          f"(> {REFLIGHT_RTOL:g})")
    elif "Infeasible" in return_status:
        result.status = "infeasible"
        result.message = (f"IPOPT: {return_status}: no hardware meets every constraint on "
                          f"this trajectory")


def _result(p, s, report, wopt, pv, values, stats, solve_time, build_time, settings, guess,
            initial_flight, converged, return_status):
    """The TrajectoryResult of the NLP point ``wopt`` (the optimizer's own trajectory)."""
    import numpy as np

    out = report(wopt, pv)
    q0_opt, areas, durs, starts, ends = (np.array(v) for v in out[:5])
    loads = np.array(out[6]).ravel()
    fills = np.array(out[7]).ravel()
    q0_opt = float(q0_opt.ravel()[0])
    areas = areas.ravel().tolist()
    durs = durs.ravel().tolist()
    z_ref, v0 = values["z_ref"], values["v_ref"]
    stage_rows, t_acc = [], 0.0
    parachute = [m + 1 for m, k in enumerate(s.chutes) for _ in range(k)]

    def q_at(col):
        h = p.deployment_altitude - col[0] * z_ref
        rho = float(dynamics.density(h, s.atmosphere, p.density))
        return float(dynamics.dynamic_pressure(rho, col[1] * v0))

    for k in range(s.n):
        qs, qe = q_at(starts[:, k]), q_at(ends[:, k])
        a = areas[k]
        q_t = p.weight / (a + p.payload_drag_area)
        t_acc += durs[k]
        stage_rows.append({
            "drag_area": a, "alpha": (qs - qe) / (qs - q_t) if qs != q_t else None,
            "q_start": qs, "q_end": qe, "load": float(loads[k]),
            "dt": durs[k], "t": t_acc, "dz": float(ends[0, k] - starts[0, k]) * z_ref,
            "z": float(ends[0, k]) * z_ref,
            **({"fill_time": float(fills[k]), "load_model": settings["load_model"]}
               if s.fill else {})})
    return TrajectoryResult(
        success=False, status="optimal" if converged else "not_converged",
        message=f"IPOPT: {return_status}", objective=s.objective, value=math.nan,
        q0=q0_opt, drag_areas=areas, cutter_times=[r["t"] for r in stage_rows[:-1]],
        stages=stage_rows, parachute=parachute, settings=settings, problem=p,
        iterations=int(stats.get("iter_count", 0)), solve_time=solve_time,
        build_time=build_time,
        initial={"q0": float(guess["q0"]), "drag_areas": list(guess["drag_areas"]),
                 "cutter_times": list(guess["cutter_times"]), **initial_flight})


#: names of the elastic problem's limits -> how the verdict names them
_LIMIT_NAMES = {"load": "opening load of stage {i} (DLL)", "cutter": "cutter delay {i} "
                "(max_cutter_time)", "time": "total time (max_time)",
                "altitude": "altitude loss (max_altitude_loss / ALT_F)",
                "grow": "growing drag area, stages {i}-{j}", "dar": "DAR of the parachute "
                "from stage {i} (min_drag_area_ratio)"}


def _limit_text(name):
    import re

    m = re.fullmatch(r"([a-z_]+?)(\d*)", name)
    kind, i = m.group(1), m.group(2)
    i = int(i) if i else 0
    return _LIMIT_NAMES.get(kind, name).format(i=i, j=i + 1)


def _minimum_violation_verdict(result, violations, solved, fixed_hardware):
    """Status, message and diagnosis of an answer from the minimum-violation problem."""
    worst = max(violations.values(), default=0.0)
    reflown = result.verification.get("max_violation", math.inf)
    if solved and worst > FEASIBILITY_RTOL and reflown > FEASIBILITY_RTOL:
        result.status = "infeasible"
        what = ("no q0 makes this hardware (drag areas and cutter times held fixed)"
                if fixed_hardware else "no q0 and hardware within the free variables")
        result.message = (
            f"infeasible: {what} meet every limit on this trajectory (the smallest "
            "violation found, a local minimum of their sum, is "
            f"{100 * worst:.3g} %; its point re-flown by the simulator violates the "
            f"limits by {100 * min(reflown, 1e9):.3g} %)")
    else:
        result.status = "not_converged"
        result.message = (f"IPOPT stopped ({result.message}) and the minimum-violation "
                          f"solve did not settle whether the limits can be met")
    shown = []
    for name, v in sorted(violations.items(), key=lambda kv: -kv[1]):
        if v > FEASIBILITY_RTOL:
            shown.append(f"{_limit_text(name)}: exceeded by {100 * v:.4g} % at the smallest "
                         f"violation; that limit would have to move by at least this much, or "
                         f"the hardware change")
    for c in result.constraints:
        if c["margin"] < -FEASIBILITY_RTOL and math.isfinite(c["value"]):
            shown.append(f"re-flight at that point: {c['name']} {c['value']:.6g} against "
                         f"{c['limit']:.6g}")
    result.diagnosis = shown + list(result.diagnosis)


def _better(objective, a, b, rtol=1e-6):
    if objective == "q0":
        return a > b * (1 + rtol)
    return a < b * (1 - rtol)


def _multistart(p, objective, free, stages, theta, atmosphere, final_canopy, spp, result,
                fill_constant=None, fill_exponent=1.0):
    """Re-solve from other hardware (same model and fill); a better feasible point found
    makes certified False."""
    t0 = _time.perf_counter()
    values = []
    best = None
    factors = ((0.8, 0.8), (1.2, 0.9), (0.9, 1.2))
    for fa, ft in factors:
        start = {"q0": result.q0 * (0.9 if "q0" in free else 1.0),
                 "drag_areas": [a * fa for a in result.drag_areas],
                 "cutter_times": [t * ft for t in result.cutter_times]}
        r = optimize_trajectory(p, objective, free, stages, dive_angle=theta,
                                atmosphere=atmosphere, fill_constant=fill_constant,
                                fill_exponent=fill_exponent, final_canopy=final_canopy,
                                stages_per_parachute=spp, check=False, start=start)
        if r.success:
            values.append(r.value)
            if best is None or _better(objective, r.value, best.value):
                best = r
    better = best is not None and result.success and _better(objective, best.value, result.value)
    agree = [abs(v - result.value) / max(abs(result.value), 1e-12) for v in values]
    result.certified = False if better else None
    result.check = {
        "name": "multistart", "starts": len(factors), "converged": len(values),
        "value": best.value if best is not None else None,
        "agreement": max(agree) if agree else None,
        "message": ("a start from other hardware found a better feasible point"
                    if better else
                    ("multi-start agreement" if values and max(agree) <= 1e-6
                     else "other local optima (none better)" if values
                     else "no start converged")),
        "elapsed": _time.perf_counter() - t0,
    }
