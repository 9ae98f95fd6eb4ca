"""The integrated fill: drag area during an inflation and the peak force it gives.

Drag area during the inflation of a stage (the CPAS parameter set: steady drag area,
fill distance n, shape exponent j, over-inflation C_k, ramp-down t_k)::

    (C_D S)(t) = S_prev + (C_k S_n - S_prev) (t / t_f)^j       0 <= t <= t_f
               = C_k S_n + (1 - C_k) S_n (t - t_f) / t_k       t_f < t <= t_f + t_k
               = S_n                                           later

The fill is flown with the simulator's vertical equations of :mod:`recopt.core.dynamics`,
solved as the linear system of :mod:`recopt.inflation.collocation`, every stage of a
design in one batch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from recopt.core import dynamics
from recopt.core.backend import fmax, fmin, is_symbolic
from recopt.inflation.collocation import Pieces


def fill_branch(t, fill_time, previous, steady, exponent, overinflation=1.0):
    """Drag area on the filling branch, S_prev + (C_k S_n - S_prev) (t/t_f)^j [ft^2].

    ``t`` is clipped to [0, t_f], so the branch ends at C_k S_n (a step: t_f = 0).
    """
    if fill_time <= 0.0:
        return overinflation * steady + 0.0 * t
    return dynamics.filling_drag_area(t, fill_time, exponent, previous, overinflation * steady)


def _unit_interval(x):
    # clip to [0, 1]: numpy for sample arrays, CasADi for the simulator's traced drag area,
    # plain comparisons for the integrator's floats
    if isinstance(x, np.ndarray):
        return np.clip(x, 0.0, 1.0)
    if is_symbolic(x):
        return fmin(fmax(x, 0.0), 1.0)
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


@dataclass
class FillFlight:
    """One inflation flown: its peak force and where it ends.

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
        Canopy drag area at the end of the last piece. [ft^2]
    density : float
        rho. [slug/ft^3]
    start_area : float
        Canopy drag area as the inflation starts. [ft^2]
    pieces : list
        (solved batch, row, start time [s], start altitude [ft]) of each smooth piece.
    """

    load: float
    canopy: float
    time_of_peak: float
    end: np.ndarray
    duration: float
    end_drag_area: float
    density: float
    start_area: float = 0.0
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
        for batch, row, start, altitude in self.pieces:
            sigma = batch.crossing(row, q_target, falls)
            if sigma is None:
                continue
            speed, height = batch.state_of(row, sigma)
            t = start + float(batch.duration[row]) * sigma ** float(batch.power[row])
            state = np.array([0.0, altitude + height, speed, 0.5 * math.pi])
            return t, state, batch.area_of(row, sigma)
        return None


def _batch(duration, start_area, end_area, exponent, speed, *, weight, gravity, density,
           payload_drag_area):
    return Pieces(duration, start_area, end_area, exponent, speed, np.zeros(len(duration)),
                  weight=weight, gravity=gravity, density=density,
                  payload_drag_area=payload_drag_area)


def fly_fills(speed, altitude, previous, steady, fill_time, exponent, *, weight, gravity,
              density, payload_drag_area=0.0, overinflation=1.0, overinflation_time=0.0,
              include_gravity=True) -> list:
    """Fly several inflations at once: their peak drag forces and end states.

    Parameters
    ----------
    speed, altitude : float or array (K,)
        V [ft/s] and h [ft] at line stretch or disreef (vertical flight).
    previous, steady : float or array (K,)
        S_prev, S_n [ft^2].
    fill_time : float or array (K,)
        t_f [s] (0: a step).
    exponent : float or array (K,)
        j [-].
    weight, gravity, density : float
        W_T [lbf], g [ft/s^2], rho [slug/ft^3] (constant).
    payload_drag_area : float
        (C_D S)_M/S [ft^2].
    overinflation, overinflation_time : float or array (K,)
        C_k [-], t_k [s].
    include_gravity : bool
        False for Pflanz's assumptions: g (and W_T with it, so that the mass W_T / g
        stays) scaled by 1e-12 in the same equations.

    Returns
    -------
    list of FillFlight
    """
    count = max(len(v) if isinstance(v, (list, tuple, np.ndarray)) else 1
                for v in (speed, previous, steady, fill_time, exponent))

    def vec(v):
        v = np.asarray(v, dtype=float)
        return v if v.shape == (count,) else np.full(count, v)

    speed, previous, steady = vec(speed), vec(previous), vec(steady)
    fill_time, exponent = vec(fill_time), vec(exponent)
    c_k, t_k = vec(overinflation), vec(overinflation_time)
    altitude = vec(altitude)
    scale = 1.0 if include_gravity else _NO_GRAVITY
    flight = dict(weight=weight * scale, gravity=gravity * scale, density=density,
                  payload_drag_area=payload_drag_area)
    P = payload_drag_area
    peak_area = c_k * steady
    start_area = np.where(fill_time > 0.0, previous, peak_area)
    q0 = 0.5 * density * speed * speed
    load, canopy, when = q0 * (start_area + P), q0 * start_area, np.zeros(count)
    end_speed, end_height = speed.copy(), np.zeros(count)
    end_area, duration = start_area.copy(), np.zeros(count)
    pieces = [[] for _ in range(count)]

    def fly(rows, batch, start):
        # every row: a slice, which numpy indexes faster than the list of all rows
        at = slice(None) if len(rows) == count else rows
        piece_load, piece_canopy, piece_when = batch.peaks()
        better = piece_load > load[at]
        load[at] = np.where(better, piece_load, load[at])
        canopy[at] = np.where(better, piece_canopy, canopy[at])
        when[at] = np.where(better, piece_when + start, when[at])
        heights = (altitude[at] + end_height[at]).tolist()
        for i, (row, t0, h0) in enumerate(zip(rows.tolist(), start.tolist(), heights)):
            pieces[row].append((batch, i, t0, h0))
        end_speed[at] = batch.u[:, -1] / batch.v[:, -1]
        end_height[at] += batch.end_height
        end_area[at] = batch.end_area
        duration[at] += batch.duration

    filling = fill_time > 0.0
    if filling.all():
        fly(np.arange(count), _batch(fill_time, previous, peak_area, exponent, speed,
                                     **flight), np.zeros(count))
    elif filling.any():
        rows = np.flatnonzero(filling)
        fly(rows, _batch(fill_time[rows], previous[rows], peak_area[rows], exponent[rows],
                         speed[rows], **flight), np.zeros(rows.size))
    ramping = (c_k > 1.0) & (t_k > 0.0)
    if ramping.any():
        rows = np.flatnonzero(ramping)
        fly(rows, _batch(t_k[rows], peak_area[rows], steady[rows], np.ones(rows.size),
                         end_speed[rows], **flight), duration[rows])
    end_area = np.where(~filling & ~ramping, steady, end_area)
    end_height += altitude
    half_pi = 0.5 * math.pi
    return [FillFlight(l_k, c_k_, w_k, end=np.array([0.0, h_k, v_k, half_pi]), duration=d_k,
                       end_drag_area=a_k, density=density, start_area=s_k, pieces=p_k)
            for l_k, c_k_, w_k, h_k, v_k, d_k, a_k, s_k, p_k in zip(
                load.tolist(), canopy.tolist(), when.tolist(), end_height.tolist(),
                end_speed.tolist(), duration.tolist(), end_area.tolist(), start_area.tolist(),
                pieces)]


def fly_fill(speed, altitude, previous, steady, fill_time, exponent, *, weight, gravity,
             density, payload_drag_area=0.0, overinflation=1.0, overinflation_time=0.0,
             include_gravity=True) -> FillFlight:
    """Fly one inflation: its peak drag force and its end state.

    The parameters are those of :func:`fly_fills`, one value each.

    Returns
    -------
    FillFlight
    """
    return fly_fills(speed, altitude, previous, steady, fill_time, exponent, weight=weight,
                     gravity=gravity, density=density, payload_drag_area=payload_drag_area,
                     overinflation=overinflation, overinflation_time=overinflation_time,
                     include_gravity=include_gravity)[0]


def fill_opening(speed, altitude, previous, steady, fill_time, exponent, *, weight, gravity,
                 density, payload_drag_area=0.0, overinflation=1.0, overinflation_time=0.0,
                 include_gravity=True):
    """Fly one inflation and return its peak drag force.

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


def deployment_phase(speed, altitude, duration, *, weight, gravity, density, drag_area_):
    """Speed and altitude after ``duration`` s with a constant drag area (vertical)."""
    if duration <= 0.0:
        return speed, altitude
    batch = _batch([duration], [drag_area_], [drag_area_], [1.0], [speed], weight=weight,
                   gravity=gravity, density=density, payload_drag_area=0.0)
    return float(batch.u[0, -1] / batch.v[0, -1]), altitude + float(batch.h[0, -1])
