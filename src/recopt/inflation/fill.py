"""The integrated fill: drag area during an inflation and the peak force it gives.

Drag area during the inflation of a stage (the CPAS parameter set: steady drag area,
fill distance n, shape exponent j, over-inflation C_k, ramp-down t_k)::

    (C_D S)(t) = S_prev + (C_k S_n - S_prev) (t / t_f)^j       0 <= t <= t_f
               = C_k S_n + (1 - C_k) S_n (t - t_f) / t_k       t_f < t <= t_f + t_k
               = S_n                                           later

The fill is integrated with the simulator's point-mass equations
(:func:`recopt.simulator.point_mass_equations`, over :mod:`recopt.core.dynamics`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from recopt.core import dynamics
from recopt.errors import SolverError

_SAMPLES = 129  # output points of the fill segment (the peak is refined between them)
_RAMP_SAMPLES = 65
_RTOL, _ATOL = 1e-10, np.array([1e-8, 1e-8, 1e-10, 1e-12])


def fill_branch(t, fill_time, previous, steady, exponent, overinflation=1.0):
    """Drag area on the filling branch, S_prev + (C_k S_n - S_prev) (t/t_f)^j [ft^2].

    ``t`` is clipped to [0, t_f], so the branch ends at C_k S_n (a step: t_f = 0).
    """
    if fill_time <= 0.0:
        return overinflation * steady + 0.0 * t
    return dynamics.filling_drag_area(t, fill_time, exponent, previous, overinflation * steady)


def _unit_interval(x):
    # clip to [0, 1]: numpy for sample arrays, plain comparisons for the integrator's floats
    if isinstance(x, np.ndarray):
        return np.clip(x, 0.0, 1.0)
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


def ramp_branch(t, fill_time, steady, overinflation, overinflation_time):
    """Drag area on the ramp-down branch, from C_k S_n at t_f to S_n at t_f + t_k [ft^2]."""
    s = _unit_interval((t - fill_time) / overinflation_time)
    return overinflation * steady + (1.0 - overinflation) * steady * s


def drag_area(t, fill_time, previous, steady, exponent, overinflation=1.0,
              overinflation_time=0.0):
    """Canopy drag area t after the start of an inflation [ft^2].

    Parameters
    ----------
    t : float
        Time since line stretch or disreef. [s]
    fill_time : float
        t_f [s]; 0 gives the step (C_k S_n at once, then the ramp-down).
    previous, steady : float
        S_prev and S_n. [ft^2]
    exponent : float
        j of (t/t_f)^j. [-]
    overinflation, overinflation_time : float
        C_k [-] and t_k [s]; with t_k = 0 the drag area is C_k S_n at t_f only.
    """
    if t <= fill_time:
        return fill_branch(t, fill_time, previous, steady, exponent, overinflation)
    if overinflation_time > 0.0:
        return ramp_branch(t, fill_time, steady, overinflation, overinflation_time)
    return steady


def inflation_pieces(start, fill_time, previous, steady, exponent, overinflation=1.0,
                     overinflation_time=0.0):
    """The smooth pieces of an inflation that starts at ``start`` [s].

    Returns
    -------
    list of (t_begin, t_end, area_fn)
        The filling branch on [start, start + t_f] and, with C_k > 1 and t_k > 0, the
        ramp-down on [start + t_f, start + t_f + t_k]; ``area_fn(t)`` takes the time
        from the same clock as ``start``. Integrating piece by piece keeps the drag
        area smooth inside every integration.
    """
    pieces = []
    if fill_time > 0.0:
        pieces.append((start, start + fill_time,
                       lambda t: fill_branch(t - start, fill_time, previous, steady, exponent,
                                             overinflation)))
    if overinflation > 1.0 and overinflation_time > 0.0:
        pieces.append((start + fill_time, start + fill_time + overinflation_time,
                       lambda t: ramp_branch(t - start, fill_time, steady, overinflation,
                                             overinflation_time)))
    return pieces


#: Pflanz's "no gravity": g scaled by this with W_T scaled alike, so the mass W_T / g
#: is unchanged and the gravity term g sin(gamma) is 1e-12 of its value
_NO_GRAVITY = 1e-12


def _dynamics(weight, gravity, density, payload):
    """The simulator's vertical point-mass equations for one constant density."""
    from recopt.simulator import point_mass_equations

    def build(area_fn, with_gravity=True):
        scale = 1.0 if with_gravity else _NO_GRAVITY
        return point_mass_equations(area_fn, payload, gravity * scale, weight * scale,
                                    lambda h: density, vertical=True)
    return build


@dataclass
class FillFlight:
    """One inflation integrated: its peak force and where it ends.

    Attributes
    ----------
    load, canopy, time_of_peak : float
        Peak of q (S(t) + P) [lbf], peak of q S(t) [lbf], its time from the start of
        the inflation [s].
    end : numpy.ndarray
        State (x [ft], h [ft], V [ft/s], gamma [rad]) at the end of the inflation
        (t_f, or t_f + t_k with a ramp-down).
    duration : float
        t_f (+ t_k). [s]
    end_drag_area : float
        Canopy drag area at the end (S_n). [ft^2]
    """

    load: float
    canopy: float
    time_of_peak: float
    end: np.ndarray
    duration: float
    end_drag_area: float
    density: float
    pieces: list = field(default_factory=list, repr=False)

    def crossing(self, q_target, falls):
        """Where q first reaches ``q_target`` during the inflation, or None.

        Parameters
        ----------
        q_target : float
            Dynamic pressure [psf].
        falls : bool
            True: reached when q <= q_target (a decelerating stage); False: q >= q_target.

        Returns
        -------
        (time [s], state, drag area [ft^2]) or None
        """
        from scipy.optimize import brentq

        sign = 1.0 if falls else -1.0
        for piece, sigma, ys, area_fn in self.pieces:
            gap = sign * (0.5 * self.density * ys[:, 2] ** 2 - q_target)
            hit = np.flatnonzero(gap <= 0.0)
            if not hit.size:
                continue
            i = int(hit[0])
            if i == 0:
                t = float(piece.time(sigma[0]))
                return t, ys[0], float(area_fn(t))

            def state(s, _i=i):
                return ys[_i - 1] if s == sigma[_i - 1] else \
                    piece.integrate(ys[_i - 1], [sigma[_i - 1], s])[-1]

            s_hit = brentq(lambda s: sign * (0.5 * self.density * state(s)[2] ** 2 - q_target),
                           sigma[i - 1], sigma[i], xtol=1e-14, rtol=1e-14, maxiter=100)
            t = float(piece.time(s_hit))
            return t, state(s_hit), float(area_fn(t))
        return None


def fly_fill(speed, altitude, previous, steady, fill_time, exponent, *, weight, gravity,
             density, payload_drag_area=0.0, overinflation=1.0, overinflation_time=0.0,
             include_gravity=True) -> FillFlight:
    """Integrate one inflation: its peak drag force and its end state.

    Parameters
    ----------
    speed, altitude : float
        V [ft/s] and h [ft] at line stretch or disreef (vertical flight).
    previous, steady : float
        S_prev, S_n [ft^2].
    fill_time : float
        t_f [s] (0: a step).
    exponent : float
        j [-].
    weight, gravity, density : float
        W_T [lbf], g [ft/s^2], rho [slug/ft^3] (constant).
    payload_drag_area : float
        (C_D S)_M/S [ft^2].
    overinflation, overinflation_time : float
        C_k [-], t_k [s].
    include_gravity : bool
        False for Pflanz's assumptions: g (and W_T with it, so that the mass W_T / g
        stays) scaled by 1e-12 in the same equations.

    Returns
    -------
    FillFlight
    """
    q0 = 0.5 * density * speed * speed
    P = payload_drag_area
    a0 = drag_area(0.0, fill_time, previous, steady, exponent, overinflation,
                   overinflation_time)
    best = (q0 * (a0 + P), q0 * a0, 0.0)
    build = _dynamics(weight, gravity, density, P)
    y = np.array([0.0, altitude, speed, 0.5 * math.pi])
    samples, end_time, end_area = [], 0.0, a0
    for ta, tb, area_fn in inflation_pieces(0.0, fill_time, previous, steady, exponent,
                                            overinflation, overinflation_time):
        rhs, jac = build(area_fn, include_gravity)
        filling = ta == 0.0
        # the fill in sigma = (t/t_f)^min(j, 1), where the drag area is smooth
        power = 1.0 / exponent if filling and exponent < 1.0 else 1.0
        piece = _Mapped(rhs, jac, ta, tb - ta, power)
        sigma = np.linspace(0.0, 1.0, _SAMPLES if filling else _RAMP_SAMPLES)
        ys = piece.integrate(y, sigma)
        ts = piece.time(sigma)
        areas = area_fn(ts)
        q = 0.5 * density * ys[:, 2] ** 2
        force = q * (areas + P)
        i = int(np.argmax(force))
        cand = (float(force[i]), float(q[i] * areas[i]), float(ts[i]))
        if 0 < i < len(sigma) - 1:
            cand = _refine(piece, sigma, ys, force, i, area_fn, density, P, cand)
        if cand[0] > best[0]:
            best = cand
        y = ys[-1]
        samples.append((piece, sigma, ys, area_fn))
        end_time, end_area = float(tb), float(areas[-1])
    if not samples:  # a step: S_n at once
        end_area = steady
    return FillFlight(*best, end=y, duration=end_time, end_drag_area=end_area,
                      density=density, pieces=samples)


def fill_opening(speed, altitude, previous, steady, fill_time, exponent, *, weight, gravity,
                 density, payload_drag_area=0.0, overinflation=1.0, overinflation_time=0.0,
                 include_gravity=True):
    """Integrate one inflation and return its peak drag force.

    The parameters are those of :func:`fly_fill`.

    Returns
    -------
    (load, canopy_peak, time_of_peak) : tuple of float
        Peak of q (S(t) + P) [lbf], peak of q S(t) [lbf], its time [s].
    """
    f = fly_fill(speed, altitude, previous, steady, fill_time, exponent, weight=weight,
                 gravity=gravity, density=density, payload_drag_area=payload_drag_area,
                 overinflation=overinflation, overinflation_time=overinflation_time,
                 include_gravity=include_gravity)
    return f.load, f.canopy, f.time_of_peak


def _integrate(rhs, jac, y, ts):
    from scipy.integrate import odeint

    ys, info = odeint(rhs, y, ts, Dfun=jac, tfirst=True, rtol=_RTOL, atol=_ATOL,
                      full_output=True, mxstep=20000)
    if info["message"] != "Integration successful.":
        raise SolverError(f"LSODA failed during the inflation: {info['message']}")
    return ys


def _refine(piece, sigma, ys, force, i, area_fn, density, payload, cand):
    """Peak between the samples around sample i (Brent's bounded search, integrated to)."""
    from scipy.optimize import minimize_scalar

    def state(s):
        k = i - 1 if s < sigma[i] else i
        return ys[k] if s == sigma[k] else piece.integrate(ys[k], [sigma[k], s])[-1]

    def neg(s):
        return -0.5 * density * state(s)[2] ** 2 * (area_fn(float(piece.time(s))) + payload)

    r = minimize_scalar(neg, bounds=(sigma[i - 1], sigma[i + 1]), method="bounded",
                        options={"xatol": 1e-10, "maxiter": 60})
    if -r.fun <= cand[0]:
        return cand
    t_star = float(piece.time(r.x))
    q = 0.5 * density * state(float(r.x))[2] ** 2
    area = area_fn(t_star)
    return q * (area + payload), q * area, t_star


class _Mapped:
    """The equations in sigma in [0, 1], t = start + duration sigma^power."""

    def __init__(self, rhs, jac, start, duration, power):
        self.rhs, self.jac = rhs, jac
        self.start, self.duration, self.power = start, duration, power

    def time(self, sigma):
        return self.start + self.duration * np.asarray(sigma, dtype=float) ** self.power

    def _scale(self, sigma):
        p = self.power
        return self.duration if p == 1.0 else self.duration * p * sigma ** (p - 1.0)

    def integrate(self, y, sigma):
        start, duration, p = self.start, self.duration, self.power
        rhs, jac, scale = self.rhs, self.jac, self._scale

        def rhs_s(s, state):
            c = scale(s)
            return [c * v for v in rhs(start + duration * s**p, state)]

        def jac_s(s, state):
            c = scale(s)
            return [[c * v for v in row] for row in jac(start + duration * s**p, state)]

        return _integrate(rhs_s, jac_s, y, sigma)


def _deployment_phase(speed, altitude, duration, *, weight, gravity, density, drag_area_):
    """Speed and altitude after ``duration`` s with a constant drag area (vertical)."""
    if duration <= 0.0:
        return speed, altitude
    build = _dynamics(weight, gravity, density, drag_area_)
    rhs, jac = build(lambda t: 0.0)
    y = _integrate(rhs, jac, np.array([0.0, altitude, speed, 0.5 * math.pi]),
                   [0.0, duration])[-1]
    return float(y[2]), float(y[1])
