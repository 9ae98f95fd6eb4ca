"""One trial of the computed-load fixed point in one compiled call.

A warm trial of :func:`recopt.inflation.computed.computed_design` maps the X_S of every
stage to the effective X_S of the design they size: Eq. (19)'s equal alpha of load-limited
stages from the deployment q (Newton's method from the last trial's alpha), the stage
columns of that design (Eqs. 2-5), every stage's fill (:mod:`recopt.inflation.marching`)
and the X_S that gives each fill's peak load in Eq. (1). All of it is one CasADi Function
of the X_S per stage (an MX Function calling the SX Functions of Newton's step and of each
stage's inflation), built once per structure (stage count, parachute of each stage, fill
exponents and ramp-downs, whether D0 is given); the physics is the closed form's
(:mod:`recopt.core.staging`, :func:`recopt.procedure.final_q_load_limited`) and the
simulator's (:mod:`recopt.core.dynamics`), traced symbolically.
"""

from __future__ import annotations

import functools
import math
import threading
from types import SimpleNamespace

import numpy as np

from recopt.core import dynamics, staging
from recopt.inflation import marching
from recopt.inflation.loads import SLOPE_STEP

NEWTON_STEPS = 6  #: Newton steps on Eq. (19) from the last trial's alpha


def load_limited_columns(q0, alpha, shock_factors, weight, design_limit_load, payload):
    """The columns of load-limited stages of equal ``alpha`` from ``q0`` (Eqs. 2-5).

    Returns
    -------
    (drag areas [ft^2], q at each start [psf], q_T [psf], q at each disreef [psf]) : lists
    """
    areas, starts, terminal, ends = [], [], [], []
    q = q0
    for xs in shock_factors:
        area = staging.load_limited_drag_area(q, design_limit_load, xs, payload)
        q_t = staging.terminal_q(weight, area, payload)
        q_end = staging.disreef_q(q, q_t, alpha)
        areas.append(area)
        starts.append(q)
        terminal.append(q_t)
        ends.append(q_end)
        q = q_end
    return areas, starts, terminal, ends


def _roles(chute):
    return ["reefed" if n == 0 or chute[n] != chute[n - 1] else "disreef"
            for n in range(len(chute))]


def _unpack(constants, count):
    """The trial's constants (one vector, so that a call copies one buffer for them): n, C_k,
    t_k and D0 per stage, then q0, V at line stretch, W_T, g, rho, (C_D S)_M/S, DLL, ln q_F
    and C_D0."""
    per_stage = [constants[k * count:(k + 1) * count] for k in range(4)]
    return per_stage, [constants[4 * count + k] for k in range(9)]


def _newton_function(count):
    """Newton's step on Eq. (19), ln q_DRN(alpha) = ln q_F for ``count`` load-limited stages of
    equal alpha: an SX Function of (alpha, X_S, constants), called at every step of the trial
    (its code written once, not once per step)."""
    import casadi as ca

    from recopt.procedure.roots import final_q_load_limited

    a, xs_v = ca.SX.sym("alpha"), ca.SX.sym("shock_factor", count)
    constants = ca.SX.sym("constants", 4 * count + 9)
    q0, _, weight, _, _, payload, dll, log_qf, _ = _unpack(constants, count)[1]
    closed = SimpleNamespace(weight=weight, design_limit_load=dll, payload_drag_area=payload)
    residual = ca.log(final_q_load_limited(closed, q0, [a] * count,
                                           [xs_v[n] for n in range(count)])) - log_qf
    return ca.Function("newton", [a, xs_v, constants], [residual / ca.jacobian(residual, a)])


def _trial_function(chute, exponents, ramps, given_diameter, slopes):
    """The Function of one trial for this structure (see the module's docstring); with
    ``slopes`` also the slope of each stage's effective X_S in its own X_S
    (:func:`recopt.inflation.loads.shock_factor_slopes`: each fill flown again with its
    drag area scaled, q, S_prev and D0 held).

    An MX Function over SX ones: Newton's step and each stage's inflation
    (:func:`recopt.inflation.marching.piece_function`) are called, not inlined, so that the
    compiled code of each is written once and the trial's code stays small: inlined, the
    straight-line code of every step and stage (tens of thousands of operations) is read
    from memory at every call, which costs more than the calls' few extra instructions."""
    import casadi as ca

    count = len(chute)
    # three inputs (the X_S, the last alpha, the problem's constants), so that a call copies
    # three buffers
    xs_v, alpha = ca.MX.sym("shock_factor", count), ca.MX.sym("alpha")
    constants = ca.MX.sym("constants", 4 * count + 9)
    (n_fill, c_k, t_k, d0_given), (q0, speed0, weight, gravity, rho, payload, dll, _, c_d0) = \
        _unpack(constants, count)
    start_alpha = alpha
    xs = [xs_v[n] for n in range(count)]
    newton = _newton_function(count)
    step = 0.0
    for _ in range(NEWTON_STEPS):
        step = newton(alpha, xs_v, constants)
        alpha = alpha - step
    areas, starts, _, ends = load_limited_columns(q0, alpha, xs, weight, dll, payload)
    speeds = [speed0] + [ca.sqrt(2.0 * q / rho) for q in starts[1:]]
    if given_diameter:
        d0 = [d0_given[n] for n in range(count)]
    else:
        full = {}
        for m, area in zip(chute, areas):
            full[m] = area if m not in full else ca.fmax(full[m], area)
        d0 = [dynamics.fill_diameter(full[m], c_d0) for m in chute]
    roles = _roles(chute)
    outs = {key: [] for key in ("xs", "load", "q_open", "cut", "slope")}
    scale = 1.0 + SLOPE_STEP
    flight, limit = (weight, gravity, rho, payload), marching.STEPS * marching.STEP_RATE
    unit = marching.unit_coefficients(rho, weight, gravity)
    for n in range(count):
        previous = 0.0 if roles[n] == "reefed" else areas[n - 1]
        t_f = dynamics.fill_time(n_fill[n], d0[n], speeds[n])
        peak = c_k[n] * areas[n]
        level = min(marching.shape_level(exponents[n]), marching.MAX_LEVEL)
        inflation = marching.piece_function(exponents[n], ramps[n], (level, 0))
        # a fill or ramp-down too long for its steps: flown by opening_loads, which takes more
        outs["cut"].append(marching.rate(t_f, ca.fmax(previous, peak) * scale, exponents[n],
                                         flight, unit) > limit * 2 ** level)
        if ramps[n]:
            outs["cut"].append(marching.rate(t_k[n], peak * scale, 1.0, flight, unit) > limit)
        load, _, _, _, _, *samples = inflation(
            t_f, ca.if_else(t_f > 0.0, previous, peak), peak, t_k[n] if ramps[n] else 0.0,
            areas[n], speeds[n], weight, gravity, rho, payload)
        flown = ca.vertcat(*samples[0::2])  # the speed samples of every piece
        outs["xs"].append((load - starts[n] * payload) / (starts[n] * areas[n]))
        outs["load"].append(load)
        outs["q_open"].append(dynamics.dynamic_pressure(rho, speeds[n]))
        if n + 1 < count and roles[n + 1] == "disreef":
            # whether the fill reaches its disreef q (its speed samples against that q's)
            v_end = ca.if_else(ends[n] > 0.0, ca.sqrt(2.0 * ends[n] / rho), 0.0)
            outs["cut"].append(ca.if_else(ends[n] <= starts[n], ca.mmin(flown) <= v_end,
                                          ca.mmax(flown) >= v_end))
        if slopes:
            grown = inflation(t_f, ca.if_else(t_f > 0.0, previous, peak * scale), peak * scale,
                              t_k[n] if ramps[n] else 0.0, areas[n] * scale, speeds[n],
                              weight, gravity, rho, payload)[0]
            again = (grown - starts[n] * payload) / (starts[n] * areas[n] * scale)
            outs["slope"].append(-(again - outs["xs"][-1]) / (SLOPE_STEP * xs[n]))
    cut = 0.0
    for flag in outs["cut"]:
        cut = ca.fmax(cut, flag)
    columns = [*outs["xs"], *outs["load"], *outs["q_open"], *starts, alpha, step, cut,
               *outs["slope"]]
    return ca.Function("trial", [xs_v, start_alpha, constants], [ca.vertcat(*columns)])


@functools.lru_cache(maxsize=32)
def _trial_call(chute, exponents, ramps, given_diameter, slopes):
    """The Function of :func:`_trial_function` with its buffers, kept per structure (so
    that its compiled code, :mod:`recopt.util.native`, serves every problem of it)."""
    from recopt.optimizer.graph import BufferedCall

    return BufferedCall(_trial_function(chute, exponents, ramps, given_diameter, slopes))


class Trials:
    """Warm trials of one problem's computed-load fixed point, one compiled call each.

    Parameters
    ----------
    problem : Problem
        The trial problem's constants (weight, DLL, q0, q_F, density, ...).
    model : InflationModel
    stages_per_parachute : sequence of int
        The assignment of the stages, fixed for every trial.
    """

    def __init__(self, problem, model, stages_per_parachute):
        from recopt.inflation.fill import deployment_phase

        p = problem
        self.chute = tuple(m for m, k in enumerate(stages_per_parachute, start=1)
                           for _ in range(k))
        exponents = tuple(float(j) for j in model.stage_values("fill_exponent", self.chute))
        c_k = [float(c) for c in model.stage_values("overinflation", self.chute)]
        t_k = [float(t) for t in model.stage_values("overinflation_time", self.chute)]
        ramps = tuple(c > 1.0 and t > 0.0 for c, t in zip(c_k, t_k))
        given = model.nominal_diameter is not None
        d0 = model.diameters(list(self.chute), [1.0] * len(self.chute)) if given else \
            [0.0] * len(self.chute)
        density = float(p.density)
        weight, gravity, payload = float(p.weight), float(p.gravity), float(p.payload_drag_area)
        q0 = float(p.deployment_q)
        speed, _ = deployment_phase(math.sqrt(2.0 * q0 / density),
                                    float(p.deployment_altitude), model.deployment_time,
                                    weight=weight, gravity=gravity, density=density,
                                    drag_area_=payload, source=model.source)
        self._structure = (self.chute, exponents, ramps, given)
        self._calls = {}  #: slopes or not -> the structure's BufferedCall
        self.constants = np.array(
            [float(n) for n in model.stage_values("fill_constant", self.chute)] + c_k + t_k
            + list(d0) + [q0, speed, weight, gravity, density, payload,
                          float(p.design_limit_load), math.log(float(p.final_q)),
                          float(model.drag_coefficient)])

    def __call__(self, shock_factors, alpha, slopes=False):
        """The trial of these X_S from the last ``alpha``, or None where the compiled trial
        does not apply: Newton's method has not settled to the last bits of a root in
        (0, 1), a stage reaches its disreef q during its fill (the next one then grows
        from the drag area reached; :func:`recopt.inflation.loads.opening_loads` flies it),
        or a fill or ramp-down needs more steps than its compiled ones
        (:func:`recopt.inflation.marching.levels_for`).

        Returns
        -------
        dict or None
            ``shock_factors``, ``loads``, ``q_open``, ``q_start`` (lists of floats),
            ``alpha``, and with ``slopes`` the ``slopes`` of
            :func:`recopt.inflation.loads.shock_factor_slopes`.
        """
        call = self._calls.get(bool(slopes))
        if call is None:
            with _LOCK:
                call = self._calls[bool(slopes)] = _trial_call(*self._structure, bool(slopes))
        flat = call(shock_factors, (alpha,), self.constants)[0].tolist()
        count = len(self.chute)
        root, step, cut = flat[4 * count:4 * count + 3]
        if not (0.0 < root < 1.0 and abs(step) <= 1e-15 * root) or cut:
            return None
        return {"shock_factors": flat[:count], "loads": flat[count:2 * count],
                "q_open": flat[2 * count:3 * count], "q_start": flat[3 * count:4 * count],
                "alpha": root, "slopes": flat[4 * count + 3:] if slopes else None}


@functools.lru_cache(maxsize=32)
def trials_of(problem, model, stages_per_parachute):
    """The :class:`Trials` of ``problem`` (frozen, so its constants are read once for
    every fixed point run on it) under ``model`` with this assignment of stages."""
    return Trials(problem, model, stages_per_parachute)


_LOCK = threading.Lock()
