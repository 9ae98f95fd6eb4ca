"""The report's closed form, written once: Sections II and III and the Appendix.

Every function is plain arithmetic on its arguments with ``log``/``sqrt`` from
:mod:`recopt.core.backend`, so it accepts floats, numpy arrays (many cases at once) and
CasADi symbols (the optimizer's constraints). Units are the report's: lbf, ft, s,
lbf/ft^2 (psf), ft^2, slug/ft^3, ft/s^2. This module imports no solver, no file
reader and no CLI.

Notation: ``q_start`` is the dynamic pressure at which a stage opens (q_0 for the
first stage, q_DR(n-1) after), ``drag_area`` the stage's reefed canopy drag area
(C_D S)_Rn, ``payload_drag_area`` the payload's (C_D S)_M/S, which the Appendix adds to
every stage (0 for the report's Sections II and III).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from recopt.core.backend import atan, exp, is_symbolic, log, log1p, sqrt, where

__all__ = [
    "ALPHA_MAX",
    "load_limited_drag_area",
    "opening_load",
    "terminal_q",
    "disreef_q",
    "alpha_from_q",
    "alpha_for_final_q",
    "load_ratio",
    "decay_factor",
    "stage_time",
    "stage_altitude",
    "velocity",
    "displacement",
    "stage_alpha_after",
    "stage_q_after",
    "stage_altitude_after",
    "decay_ratio",
    "equal_alpha_drag_area",
    "equal_alpha_terminal_q",
    "equal_alpha_disreef_q",
    "operating_stages",
    "operating_stages_from_drag_area",
    "drag_area_ratio",
    "max_stages_per_parachute",
    "min_parachute_stages",
    "min_parachute_stages_from_q",
    "min_parachute_stages_from_drag_area",
    "equal_alpha",
    "deployment_q_for_alphas",
    "equal_alpha_total_time",
    "equal_alpha_altitude_loss",
    "ideal_altitude_loss",
    "ideal_time",
    "StageSequence",
    "stage_sequence",
    "payload_operating_stages",
    "load_limited_stage_count",
    "stall_q",
]

#: largest alpha the optimizers and the global checks allow: alpha -> 1 takes infinite time
#: and altitude (Eq. 51, 55), so an objective that rewards a long stage needs a bound below 1
ALPHA_MAX = 1.0 - 1e-4


# ---------------------------------------------------------------------------
# One operating stage (Eqs. 1-5, 46-55 and the Appendix), any alpha, any drag area
# ---------------------------------------------------------------------------


def load_limited_drag_area(q_start, design_limit_load, shock_factor, payload_drag_area=0.0):
    """Largest drag area a stage opening at ``q_start`` may have, (C_D S)_Rn [ft^2].

    Notes
    -----
    Eq. (2), (7), (10) of the report; with payload drag the Appendix form
    (C_D S)_Rn = (DLL / q_DR(n-1) - (C_D S)_M/S) / X_S.
    """
    return (design_limit_load / q_start - payload_drag_area) / shock_factor


def opening_load(q_start, drag_area, shock_factor, payload_drag_area=0.0):
    """Peak opening load of a stage, q (X_S (C_D S)_R + (C_D S)_M/S) [lbf].

    Notes
    -----
    Eq. (1) of the report; the Appendix's first line with payload drag.
    """
    return q_start * (shock_factor * drag_area + payload_drag_area)


def terminal_q(weight, drag_area, payload_drag_area=0.0):
    """Terminal dynamic pressure q_Tn = W_T / ((C_D S)_Rn + (C_D S)_M/S) [psf].

    Notes
    -----
    Eq. (3); Appendix, q_Tn.
    """
    return weight / (drag_area + payload_drag_area)


def disreef_q(q_start, q_terminal, alpha):
    """Dynamic pressure at disreef, q_DRn = (1 - alpha) q_start + alpha q_Tn [psf].

    Notes
    -----
    Eq. (5) (the definition of alpha, Eq. 4, solved for q_DR).
    """
    return (1.0 - alpha) * q_start + alpha * q_terminal


def alpha_from_q(q_start, q_terminal, q_disreef):
    """Alpha of a stage from its three dynamic pressures.

    Notes
    -----
    Eq. (4) with the denominator of the List of Symbols, q_DR(n-1) - q_Tn (the
    printed Eq. 4 has q_T1; ERRATA.md).
    """
    return (q_start - q_disreef) / (q_start - q_terminal)


def alpha_for_final_q(q_start, q_terminal, q_final):
    """Alpha that makes a stage end exactly at ``q_final``.

    Notes
    -----
    The report's alpha_N of Sec. IV.A ("solving Equations (12) and (18) for the last
    alpha value"), which is Eq. (4) with q_DRN = q_F.
    """
    return alpha_from_q(q_start, q_terminal, q_final)


def load_ratio(q_start, weight, design_limit_load, shock_factor, payload_drag_area=0.0):
    """q_Tn / q_DR(n-1) of a load-limited stage.

    W_T X_S / (DLL + q_DR(n-1) (C_D S)_M/S (X_S - 1)); with no payload drag this is the
    report's W_T X_S / DLL.

    Notes
    -----
    The fraction inside every K_n of the Appendix and inside Eqs. (6)-(18).
    """
    return weight * shock_factor / (
        design_limit_load + q_start * payload_drag_area * (shock_factor - 1.0)
    )


def decay_factor(alpha, q_start, weight, design_limit_load, shock_factor, payload_drag_area=0.0):
    """K_n = q_DRn / q_DR(n-1) of a load-limited stage.

    Notes
    -----
    Appendix, K_n = 1 + alpha_n [W_T X_S / (DLL + q_0 K_1...K_(n-1) (C_D S)_M/S (X_S - 1))
    - 1], with q_0 K_1...K_(n-1) = ``q_start``. With no payload drag it is the bracket
    1 + alpha (W_T X_S / DLL - 1) of Eqs. (6)-(18).
    """
    beta = load_ratio(q_start, weight, design_limit_load, shock_factor, payload_drag_area)
    return 1.0 + alpha * (beta - 1.0)


def stage_time(q_start, q_terminal, alpha, density, gravity):
    """Duration of a stage, from opening at ``q_start`` to disreef [s].

    Notes
    -----
    Eq. (46), (50)-(51) and the Appendix's Delta t_n, written in dynamic pressures:
    Delta t = u_T / (2 g) ln[(u_s - u_T)/(u_s + u_T) (u_DR + u_T)/(u_DR - u_T)] with
    u = sqrt(2 q / rho). Since (q_s - q_T)/(q_DR - q_T) = 1/(1 - alpha) the logarithm is
    evaluated as ln(1/(1 - alpha)) + 2 ln[(sqrt q_DR + sqrt q_T)/(sqrt q_s + sqrt q_T)],
    which is the same number, smooth in alpha, and valid for accelerating stages too.
    """
    q_end = disreef_q(q_start, q_terminal, alpha)
    root_t = sqrt(q_terminal)
    ln_a = -log(1.0 - alpha) + 2.0 * log((sqrt(q_end) + root_t) / (sqrt(q_start) + root_t))
    return sqrt(2.0 * q_terminal / density) / (2.0 * gravity) * ln_a


def stage_altitude(q_terminal, alpha, density, gravity):
    """Altitude lost during a stage [ft].

    Notes
    -----
    Eq. (53)-(55) and the Appendix's Delta z_n: u_T^2/(2g) ln[(u_s^2 - u_T^2) /
    (u_DR^2 - u_T^2)] = q_Tn / (rho g) ln(1 / (1 - alpha_n)).
    """
    return q_terminal / density / gravity * -log(1.0 - alpha)


def velocity(time, initial_velocity, terminal_velocity, gravity):
    """Vertical velocity u(t) under a constant drag area, from u(0) [ft/s].

    Notes
    -----
    Eq. (43) with t_0 = 0, written as u_T (c e + 1)/(c e - 1), c = (u_0 + u_T)/(u_0 - u_T),
    e = exp(2 g t / u_T).
    """
    u0, ut = initial_velocity, terminal_velocity
    e = exp(2.0 * gravity * time / ut)
    c = (u0 + ut) / (u0 - ut)
    return ut * (c * e + 1.0) / (c * e - 1.0)


def displacement(time, initial_velocity, terminal_velocity, gravity):
    """Vertical displacement z(t) (positive down) under a constant drag area [ft].

    Notes
    -----
    Eq. (45): z = u_T^2/g ln[u_0/u_T (e - 1)/2 + (e + 1)/2] - u_T t, e = exp(2 g t/u_T).
    """
    u0, ut = initial_velocity, terminal_velocity
    e = exp(2.0 * gravity * time / ut)
    return ut**2 / gravity * log(u0 / ut * (e - 1.0) / 2.0 + (e + 1.0) / 2.0) - ut * time


def _decay_after(q_start, q_terminal, elapsed, density, gravity):
    """(k, E) of a stage ``elapsed`` seconds after it opened: Eq. (43) in bounded form.

    k = (sqrt q_s - sqrt q_T)/(sqrt q_s + sqrt q_T) lies in (-1, 1) (negative while the
    stage accelerates), E = exp(-2 g t / u_T) in (0, 1]; Eq. (43) is then
    u / u_T = (1 + k E)/(1 - k E), which neither overflows for long stages nor divides
    by zero when q_s = q_T.
    """
    root_s, root_t = sqrt(q_start), sqrt(q_terminal)
    k = (root_s - root_t) / (root_s + root_t)
    decay = exp(-2.0 * gravity * elapsed / sqrt(2.0 * q_terminal / density))
    return k, decay


def stage_q_after(q_start, q_terminal, elapsed, density, gravity):
    """Dynamic pressure ``elapsed`` seconds after a stage opened at ``q_start`` [psf].

    Parameters
    ----------
    q_start : float, array or CasADi symbol
        q at the stage's opening, q_DR(n-1). [psf]
    q_terminal : float, array or CasADi symbol
        The stage's terminal q_Tn (Eq. 3). [psf]
    elapsed : float, array or CasADi symbol
        Time since the stage opened, >= 0. [s]
    density : float
        Air density rho. [slug/ft^3]
    gravity : float
        g. [ft/s^2]

    Notes
    -----
    Eq. (43) with t_0 = 0 and q = rho u^2 / 2: the time equations (Eqs. 43-51) solved
    for q as a function of elapsed time, q = q_T [(1 + k E)/(1 - k E)]^2 with k and E
    of :func:`_decay_after`. A stage ended by a cutter after ``elapsed`` seconds ends
    at this q.
    """
    k, decay = _decay_after(q_start, q_terminal, elapsed, density, gravity)
    return q_terminal * ((1.0 + k * decay) / (1.0 - k * decay)) ** 2


def stage_alpha_after(q_start, q_terminal, elapsed, density, gravity):
    """Alpha of a stage that lasts ``elapsed`` seconds: Eq. (51) solved for alpha.

    Parameters are those of :func:`stage_q_after`.

    Notes
    -----
    With q_e from :func:`stage_q_after`, Eq. (4) gives
    1 - alpha = (q_e - q_T)/(q_s - q_T) = E [(1 - k)/(1 - k E)]^2, written so that it
    holds also at q_s = q_T (alpha = 1 - E there, the limit). It is the exact inverse of
    :func:`stage_time`: a stage of this alpha lasts ``elapsed`` seconds. The equivalent
    alpha of a stage flown for a cutter's delay.
    """
    k, decay = _decay_after(q_start, q_terminal, elapsed, density, gravity)
    return 1.0 - decay * ((1.0 - k) / (1.0 - k * decay)) ** 2


def stage_altitude_after(q_start, q_terminal, elapsed, density, gravity):
    """Altitude lost ``elapsed`` seconds after a stage opened at ``q_start`` [ft].

    Parameters are those of :func:`stage_q_after`.

    Notes
    -----
    Eq. (45) with E = exp(-2 g t / u_T) in place of its exp(+2 g t / u_T):
    z = u_T^2/g ln[(1 + E + (u_0/u_T)(1 - E))/2] + u_T t, which does not overflow for
    long stages. Equal to Eq. (55) for the alpha of :func:`stage_alpha_after`, but
    without going through alpha, whose 1 - alpha loses digits as a stage nears q_T.
    """
    u_t = sqrt(2.0 * q_terminal / density)
    decay = exp(-2.0 * gravity * elapsed / u_t)
    ratio = sqrt(q_start / q_terminal)
    return u_t**2 / gravity * log((1.0 + decay + ratio * (1.0 - decay)) / 2.0) + u_t * elapsed


# ---------------------------------------------------------------------------
# Equal alpha, negligible payload drag (Sections II.A - II.C, III.D)
# ---------------------------------------------------------------------------


def decay_ratio(alpha, weight, shock_factor, design_limit_load):
    """r = 1 + alpha (W_T X_S / DLL - 1), the q decay of one load-limited stage.

    Notes
    -----
    The bracket of Eqs. (13)-(33b).
    """
    return 1.0 + alpha * (weight * shock_factor / design_limit_load - 1.0)


def equal_alpha_drag_area(n, q0, alpha, weight, shock_factor, design_limit_load):
    """(C_D S)_Rn of stage ``n`` (1-based) [ft^2]. Eq. (13); Eq. (16) for n = N."""
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    return design_limit_load / (q0 * shock_factor * r ** (n - 1))


def equal_alpha_terminal_q(n, q0, alpha, weight, shock_factor, design_limit_load):
    """q_Tn of stage ``n`` [psf]. Eq. (14); Eq. (17) for n = N (q_o for the printed q_s)."""
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    return q0 * weight * shock_factor / design_limit_load * r ** (n - 1)


def equal_alpha_disreef_q(n, q0, alpha, weight, shock_factor, design_limit_load):
    """q_DRn of stage ``n`` [psf]. Eq. (15); Eq. (18) for n = N."""
    return q0 * decay_ratio(alpha, weight, shock_factor, design_limit_load) ** n


def operating_stages(q0, q_final, alpha, weight, shock_factor, design_limit_load):
    """Number of operating stages N (a real number) to go from q_0 to q_F. Eq. (20)."""
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    return log(q_final / q0) / log(r)


def operating_stages_from_drag_area(
    q0, final_drag_area, alpha, weight, shock_factor, design_limit_load
):
    """N from the last stage's drag area (C_D S)_RN. Eq. (21)."""
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    return log(design_limit_load / (q0 * final_drag_area * shock_factor)) / log(r) + 1.0


def drag_area_ratio(stages, alpha, weight, shock_factor, design_limit_load):
    """(C_D S)_R1 / (C_D S)_RN of ``stages`` equal-alpha stages in one parachute. Eq. (24)."""
    return decay_ratio(alpha, weight, shock_factor, design_limit_load) ** (stages - 1)


def max_stages_per_parachute(min_drag_area_ratio, alpha, weight, shock_factor, design_limit_load):
    """Largest N_m (a real number) one parachute stage may hold. Eq. (30).

    Notes
    -----
    The low-g table of Sec. IV.B prints this value without the "+ 1" (ERRATA.md).
    """
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    return abs(log(min_drag_area_ratio)) / abs(log(r)) + 1.0


def min_parachute_stages(stages, min_drag_area_ratio, alpha, weight, shock_factor,
                         design_limit_load):
    """Smallest M (a real number) for ``stages`` operating stages. Eq. (33)."""
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    return stages / (log(min_drag_area_ratio) / log(r) + 1.0)


def min_parachute_stages_from_q(q0, q_final, min_drag_area_ratio, alpha, weight, shock_factor,
                                design_limit_load):
    """Smallest M from q_0 and q_F. Eq. (33a); alpha = 0 gives the N -> infinity limit."""
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    return log(q_final / q0) / (log(min_drag_area_ratio) + log(r))


def min_parachute_stages_from_drag_area(
    q0, final_drag_area, min_drag_area_ratio, alpha, weight, shock_factor, design_limit_load
):
    """Smallest M from the last stage's drag area. Eq. (33b)."""
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    return (log(design_limit_load / (q0 * final_drag_area * shock_factor)) + log(r)) / (
        log(min_drag_area_ratio) + log(r)
    )


def equal_alpha(q0, q_final, stages, weight, shock_factor, design_limit_load):
    """Alpha that takes ``stages`` equal stages from q_0 exactly to q_F. Eq. (19) solved."""
    return ((q_final / q0) ** (1.0 / stages) - 1.0) / (
        weight * shock_factor / design_limit_load - 1.0
    )


def deployment_q_for_alphas(q_final, alphas, weight, shock_factor, design_limit_load):
    """q_0 that the given alphas take exactly to q_F (Eq. 19 solved for q_0).

    ``alphas`` is a sequence, one per stage (the report's equal alpha, or its
    "alpha, alpha, alpha_N = .95" trial of Sec. IV.A).
    """
    product = 1.0
    for a in alphas:
        product = product * decay_ratio(a, weight, shock_factor, design_limit_load)
    return q_final / product


def _log_factor(alpha, weight, shock_factor, design_limit_load):
    """ln A of Eq. (57), the same for every equal-alpha load-limited stage."""
    inv = design_limit_load / (weight * shock_factor)
    end = (1.0 - alpha) * inv + alpha
    return log((sqrt(inv) - 1.0) / (sqrt(inv) + 1.0) * (sqrt(end) + 1.0) / (sqrt(end) - 1.0))


def equal_alpha_total_time(stages, q0, alpha, weight, shock_factor, design_limit_load, density,
                           gravity):
    """Total time t_N of ``stages`` equal-alpha stages [s]. Eq. (59)."""
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    beta = weight * shock_factor / design_limit_load
    total = sum(r ** ((n - 1) / 2.0) for n in range(1, stages + 1))
    u0 = sqrt(2.0 * q0 / density)
    return total * u0 / (2.0 * gravity) * sqrt(beta) * _log_factor(
        alpha, weight, shock_factor, design_limit_load
    )


def equal_alpha_altitude_loss(stages, q0, alpha, weight, shock_factor, design_limit_load, density,
                              gravity):
    """Total altitude loss z_N of ``stages`` equal-alpha stages [ft]. Eq. (61)."""
    r = decay_ratio(alpha, weight, shock_factor, design_limit_load)
    beta = weight * shock_factor / design_limit_load
    total = sum(r ** (n - 1) for n in range(1, stages + 1))
    return total * q0 / density / gravity * beta * -log(1.0 - alpha)


# ---------------------------------------------------------------------------
# The ideal limit N -> infinity (Sec. IV.B)
# ---------------------------------------------------------------------------


def _ideal_force_terms(weight, design_limit_load, shock_factor, payload_drag_area):
    # Net decelerating force at the load limit: D - W = a + b q with
    # a = DLL/X_S - W_T and b = (C_D S)_M/S (X_S - 1)/X_S (b = 0 without payload drag).
    a = design_limit_load / shock_factor - weight
    b = payload_drag_area * (shock_factor - 1.0) / shock_factor
    return a, b


def ideal_altitude_loss(q0, q_final, weight, design_limit_load, shock_factor, density, gravity,
                        payload_drag_area=0.0):
    """Smallest possible altitude loss from q_0 to q_F (N -> infinity) [ft].

    Notes
    -----
    Sec. IV.B: z_min = (q_0 - q_F) / (rho g [DLL/(W_T X_S) - 1]), the work done by the
    largest decelerating force DF = DLL/X_S - W_T. With payload drag the force at the
    load limit grows with q (a + b q, see the code); integrating dq/dz = -(rho g/W_T)
    (a + b q) gives W_T/(rho g b) ln[(a + b q_0)/(a + b q_F)], which tends to the
    report's formula as b -> 0. No finite-N design can do better: at every q its drag
    is at most the load-limited drag.
    """
    a, b = _ideal_force_terms(weight, design_limit_load, shock_factor, payload_drag_area)
    if _negligible(b, a, q0):
        if isinstance(a, float) and a <= 0.0:
            return math.inf  # the largest force only holds the weight, or less
        return _within_reach(weight * (q0 - q_final) / density / gravity / a, a)
    force = a + b * q_final
    if isinstance(force, float) and not force > 0.0:
        return math.inf  # at q_F the largest force does not hold the weight: no log of it
    # ln[(a + b q0)/(a + b qF)] as log1p, exact also for tiny payload drag
    return _within_reach(
        weight / density / gravity / b * log1p(b * (q0 - q_final) / force), force)


def ideal_time(q0, q_final, weight, design_limit_load, shock_factor, density, gravity,
               payload_drag_area=0.0):
    """Smallest possible time from q_0 to q_F (N -> infinity) [s].

    Notes
    -----
    Sec. IV.B: t_min = sqrt(2/rho) (sqrt q_0 - sqrt q_F) / (g [DLL/(W_T X_S) - 1]), the
    momentum removed by DF. With payload drag, du/dt = -(g/W_T)(a + c u^2), c = b rho/2,
    integrates to W_T/(g sqrt(a c)) [atan(u_0 sqrt(c/a)) - atan(u_F sqrt(c/a))].
    """
    a, b = _ideal_force_terms(weight, design_limit_load, shock_factor, payload_drag_area)
    u0 = sqrt(2.0 * q0 / density)
    uf = sqrt(2.0 * q_final / density)
    if _negligible(b, a, q0):
        if isinstance(a, float) and a <= 0.0:
            return math.inf  # the largest force only holds the weight, or less
        return _within_reach(weight * (u0 - uf) / (gravity * a), a)
    c = b * density / 2.0
    if not _is_positive(a):
        # DLL/X_S <= W_T: the payload's drag alone decelerates, down to u*^2 = -a/c:
        # t = W_T/(g c) * 1/(2 u*) ln[(u0 - u*)(uF + u*) / ((u0 + u*)(uF - u*))] (a < 0),
        # W_T/(g c) (1/uF - 1/u0) for a = 0. Needs uF > u* (q_F above the payload's
        # terminal q), else no design reaches q_F.
        if not _is_positive(a + b * q_final):
            return math.inf
        if _is_zero(a):
            return weight / (gravity * c) * (1.0 / uf - 1.0 / u0)
        us = sqrt(-a / c)
        return weight / (gravity * c) / (2.0 * us) * log(
            (u0 - us) * (uf + us) / ((u0 + us) * (uf - us)))
    if isinstance(c, float) and c < 0.0:
        # X_S < 1 (an effective X_S of computed loads): the force at the load limit falls
        # as q grows, a + c u^2 with c < 0, and decelerates only while a + b q0 > 0. Then
        # t = W_T/(g sqrt(-a c)) [atanh(u0 sqrt(-c/a)) - atanh(uF sqrt(-c/a))]
        if not a + b * q0 > 0.0:
            return math.inf  # at q0 the largest force does not hold the weight
        k = sqrt(-c / a)
        # atanh(x) - atanh(y) = atanh((x - y)/(1 - x y)), and atanh(r) = log1p(2r/(1-r))/2
        r = k * (u0 - uf) / (1.0 - k * k * u0 * uf)
        return weight / (gravity * sqrt(-a * c)) * 0.5 * log1p(2.0 * r / (1.0 - r))
    k = sqrt(c / a)
    # atan(x) - atan(y) = atan((x - y)/(1 + x y)) for x y > -1: no cancellation for small k
    return weight / (gravity * sqrt(a * c)) * atan(k * (u0 - uf) / (1.0 + k * k * u0 * uf))


def _within_reach(value, force):
    """``value`` where the net force at the load limit at q_F, ``force`` = a + b q_F, still
    decelerates (> 0); infinite where it does not: no design reaches q_F there (numbers and
    arrays of cases; a symbol is taken to be within reach)."""
    if is_symbolic(value, force):
        return value
    if getattr(force, "ndim", 0):
        return where(force > 0.0, value, math.inf)
    return value if force > 0.0 else math.inf


def _negligible(b, a, q0) -> bool:
    """True if the payload term b q0 is below 1e-14 of a (numbers only): the b = 0 form is
    then exact to rounding, and the b > 0 forms would lose all digits."""
    try:
        return abs(float(b)) * abs(float(q0)) <= 1e-14 * abs(float(a)) or float(b) == 0.0
    except (TypeError, ValueError):
        # arrays of many cases: the b = 0 form when no case has payload drag
        return not is_symbolic(b) and hasattr(b, "any") and not b.any()


def _is_positive(value) -> bool:
    """True unless ``value`` is a number <= 0 (symbols are taken to be positive)."""
    try:
        return float(value) > 0.0
    except (TypeError, ValueError):
        return True


def _is_zero(value) -> bool:
    try:
        return float(value) == 0.0
    except (TypeError, ValueError):
        return False


# ---------------------------------------------------------------------------
# Any sequence of stages: per-stage alpha, X_S, drag area, payload drag
# ---------------------------------------------------------------------------


@dataclass
class StageSequence:
    """Closed-form evaluation of a sequence of operating stages.

    Every list has one entry per stage, in the report's units. Entries are floats,
    numpy arrays or CasADi expressions, as the inputs were.
    """

    alpha: list = field(default_factory=list)  #: alpha_n [-]
    drag_area: list = field(default_factory=list)  #: (C_D S)_Rn [ft^2]
    q_start: list = field(default_factory=list)  #: q at opening, q_DR(n-1) [psf]
    q_terminal: list = field(default_factory=list)  #: q_Tn [psf]
    q_disreef: list = field(default_factory=list)  #: q_DRn [psf]
    load: list = field(default_factory=list)  #: peak opening load [lbf]
    load_limited_drag_area: list = field(default_factory=list)  #: Eq. (2)/(10) [ft^2]
    dt: list = field(default_factory=list)  #: Delta t_n [s]
    t: list = field(default_factory=list)  #: t_DRn from deployment [s]
    dz: list = field(default_factory=list)  #: Delta z_n [ft]
    z: list = field(default_factory=list)  #: z_DRn from deployment [ft]

    @property
    def stages(self) -> int:
        """Number of operating stages N."""
        return len(self.alpha)


def _per_stage(value, count, name):
    if isinstance(value, (list, tuple)):
        if len(value) != count:
            raise ValueError(f"{name}: {len(value)} values given for {count} stages")
        return list(value)
    return [value] * count


def stage_sequence(q0, alphas, weight, design_limit_load, shock_factor, density, gravity,
                   payload_drag_area=0.0, drag_areas=None):
    """Evaluate a sequence of operating stages in closed form.

    Parameters
    ----------
    q0 : float, array or CasADi symbol
        Deployment dynamic pressure q_0. [psf]
    alphas : sequence
        alpha_n of every stage, 0 <= alpha < 1. [-]
    weight : float
        Total system weight W_T. [lbf]
    design_limit_load : float
        Design limit load DLL. [lbf]
    shock_factor : float or sequence
        Opening shock factor X_S, one value or one per stage. [-]
    density : float
        Air density rho. [slug/ft^3]
    gravity : float
        Gravitational acceleration g. [ft/s^2]
    payload_drag_area : float, optional
        Payload drag area (C_D S)_M/S. [ft^2]
    drag_areas : sequence, optional
        Drag area of each stage; an entry None (or the whole argument None) takes the
        load-limited maximum at the stage's opening q, Eq. (2)/(7)/(10) / Appendix.

    Returns
    -------
    StageSequence

    Notes
    -----
    Stage n opens at q_DR(n-1) (q_0 for n = 1) with drag area (C_D S)_Rn, terminal q
    from Eq. (3), disreef q from Eq. (5), opening load from Eq. (1), duration from
    Eq. (51) and altitude from Eq. (55) (Appendix forms with payload drag). With load-
    limited drag areas q_DRn = q_0 K_1 ... K_n of the Appendix; with equal alpha and no
    payload drag the results are Eqs. (13)-(18), (52), (56), (59) and (61).
    """
    count = len(alphas)
    shocks = _per_stage(shock_factor, count, "shock_factor")
    areas = _per_stage(drag_areas, count, "drag_areas")
    seq = StageSequence()
    q_start, t, z = q0, 0.0, 0.0
    for n in range(count):
        alpha, xs = alphas[n], shocks[n]
        limit = load_limited_drag_area(q_start, design_limit_load, xs, payload_drag_area)
        area = limit if areas[n] is None else areas[n]
        qt = terminal_q(weight, area, payload_drag_area)
        qdr = disreef_q(q_start, qt, alpha)
        dt = stage_time(q_start, qt, alpha, density, gravity)
        dz = stage_altitude(qt, alpha, density, gravity)
        t, z = t + dt, z + dz
        seq.alpha.append(alpha)
        seq.drag_area.append(area)
        seq.load_limited_drag_area.append(limit)
        seq.q_start.append(q_start)
        seq.q_terminal.append(qt)
        seq.q_disreef.append(qdr)
        seq.load.append(opening_load(q_start, area, xs, payload_drag_area))
        seq.dt.append(dt)
        seq.t.append(t)
        seq.dz.append(dz)
        seq.z.append(z)
        q_start = qdr
    return seq


def load_limited_stage_count(q0, q_final, weight, design_limit_load, shock_factor,
                             payload_drag_area=0.0):
    """Real number of load-limited stages with alpha -> 1 that take q_0 to q_F.

    Returns inf when no number of stages reaches q_F (q_F at or below :func:`stall_q`).

    Notes
    -----
    With alpha = 1 the Appendix's recursion q_DRn = q_DR(n-1) K_n is a Moebius map,
    1/q_DRn = r / q_DR(n-1) + s with r = DLL / (W_T X_S) and s = (C_D S)_M/S (X_S - 1) /
    (W_T X_S), so y_n = 1/q_DRn approaches y* = s / (1 - r) geometrically:
    y_n - y* = r^n (y_0 - y*), and N = ln[(y_F - y*) / (y_0 - y*)] / ln r (N = (y_F - y_0)/s
    for r = 1). Without payload drag (s = 0) this is Eq. (20) with alpha = 1. The
    Appendix says N cannot be solved for in general; for alpha = 1 it can.
    """
    r = design_limit_load / (weight * shock_factor)
    s = payload_drag_area * (shock_factor - 1.0) / (weight * shock_factor)
    y0, yf = 1.0 / q0, 1.0 / q_final
    if s == 0.0:
        if r <= 1.0:
            return math.inf
        return math.log(yf / y0) / math.log(r)
    if r == 1.0:
        return (yf - y0) / s
    y_star = s / (1.0 - r)
    if r < 1.0 and yf >= y_star:  # q_F at or below the stall q: never reached
        return math.inf
    ratio = (yf - y_star) / (y0 - y_star)
    if ratio <= 0.0:  # r > 1 and X_S < 1: 1/q runs away from y* below it, never to y_F
        return math.inf
    return math.log(ratio) / math.log(r)


def stall_q(weight, design_limit_load, shock_factor, payload_drag_area=0.0):
    """Dynamic pressure that load-limited stages approach but never pass (alpha -> 1) [psf].

    (W_T X_S - DLL) / ((C_D S)_M/S (X_S - 1)) when W_T X_S > DLL with payload drag (there
    the payload's drag grows the opening load faster than the stage decelerates); 0 when
    every q can be reached, inf when none below q_0 can (W_T X_S >= DLL, no payload drag).

    Notes
    -----
    The fixed point of the alpha = 1 recursion of :func:`load_limited_stage_count`.
    """
    excess = weight * shock_factor - design_limit_load
    c = payload_drag_area * (shock_factor - 1.0)
    if excess < 0.0:
        return 0.0
    # at W_T X_S = DLL the stages approach q = 0 as 1/q_n = 1/q_0 + n s, s = c / (W_T X_S);
    # an s that underflows (a payload drag of a few 1e-324 ft^2) makes no progress, which is
    # how load_limited_stage_count counts it
    if c / (weight * shock_factor) == 0.0:
        return math.inf
    return 0.0 if excess == 0.0 else excess / c


def payload_operating_stages(q0, q_final, alpha, weight, design_limit_load, shock_factor,
                             payload_drag_area=0.0, max_stages=200):
    """Smallest whole N whose load-limited stages reach q_F, by iteration (Appendix).

    The Appendix notes that N cannot be solved for when the payload drag is not
    negligible; the report iterates q_DRn = q_0 K_1 ... K_n "until q_DRN <= q_F"
    (Sec. IV.C). With alpha = 1 this is the fewest stages that can possibly work.

    Returns
    -------
    (int, list of float)
        N and the products K_1 ... K_n for n = 1..N.

    Raises
    ------
    ValueError
        If ``max_stages`` stages do not reach q_F (for alpha = 1,
        :func:`load_limited_stage_count` gives the real N in closed form).
    """
    q, products = float(q0), []
    for _ in range(max_stages):
        q = q * decay_factor(alpha, q, weight, design_limit_load, shock_factor, payload_drag_area)
        products.append(q / q0)
        if q <= q_final * (1.0 + 1e-12):
            return len(products), products
    raise ValueError(
        f"{max_stages} load-limited stages with alpha = {alpha} do not reach q_F = {q_final} "
        f"psf from q_0 = {q0} psf (they end at {q:.4g} psf)"
    )
