"""The smooth pieces of a flight: one integration each, and the events that end them.

A :class:`Piece` is the sampled solution over an interval on which the drag area is a
smooth function of time (:mod:`recopt.simulator.flow` integrates it). :func:`march`
integrates until q crosses a target, :func:`stop_at_ground` cuts a piece where the
altitude reaches the ground; both locate the event to :data:`EVENT_TOL`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recopt.core import dynamics
from recopt.simulator.flow import SAMPLES, root

__all__ = ["Piece", "EVENT_TOL", "integrate", "march", "stop_at_ground"]


@dataclass
class Piece:
    """Samples of one smooth segment of a stage, and how to restart from them."""

    ts: np.ndarray
    ys: np.ndarray  # (samples, 4): x, h, V, gamma
    area_fn: object
    flow: object  # recopt.simulator.flow.BoundFlow of the segment
    #: (density, q, drag area, Mach) at the samples, computed once
    #: (:func:`recopt.simulator.samples.samples`)
    samples: tuple | None = None


EVENT_TOL = 1e-12  # s, how closely the time of an event (q, ground) is found


def integrate(fl, y, ta, tb, area_fn):
    ts = np.linspace(ta, tb, SAMPLES)
    return Piece(ts, fl.samples(y, ta, tb), area_fn, fl)


def march(fl, y, ta, tb, area_fn, rho_arr, q_target, direction, chunk):
    """Integrate from ta until q crosses q_target in ``direction`` (or tb).

    The crossing is bracketed on the samples and located by Newton's method on q's
    rate (:func:`recopt.simulator.flow.root`), each trial integrated from the
    bracketing sample, to |dt| <= 1e-12 s.
    """
    def ev(states):
        states = np.atleast_2d(states)
        return dynamics.dynamic_pressure(rho_arr(states[:, 1]), states[:, 2]) - q_target

    all_t, all_y = [np.array([ta])], [np.asarray(y, dtype=float)[None, :]]
    t0, y0 = ta, np.asarray(y, dtype=float)
    while t0 < tb:
        t1 = min(tb, t0 + chunk)
        ts = np.linspace(t0, t1, SAMPLES)
        ys = fl.samples(y0, t0, t1)
        e = -direction * ev(ys)  # > 0 before the crossing
        idx = np.nonzero(e[1:] <= 0.0)[0]
        if idx.size:
            i = int(idx[0])
            y_i = ys[i]

            def f(tt, _t=ts[i], _y=y_i):
                q, rate = fl.pressure(tt, fl.end(_y, _t, tt))
                return -direction * (q - q_target), -direction * rate
            if e[i + 1] == 0.0 or f(ts[i + 1])[0] >= 0.0:
                # on the sample itself (re-integration differs at the 1e-12 level)
                t_hit = ts[i + 1]
            else:
                t_hit = root(f, ts[i], ts[i + 1], EVENT_TOL)
            y_hit = ys[i + 1] if t_hit == ts[i + 1] else fl.end(y_i, ts[i], t_hit)
            all_t += [ts[1:i + 1], np.array([t_hit])]
            all_y += [ys[1:i + 1], y_hit[None, :]]
            return Piece(np.concatenate(all_t), np.vstack(all_y), area_fn, fl), True
        all_t.append(ts[1:])
        all_y.append(ys[1:])
        t0, y0 = t1, ys[-1]
        chunk *= 2.0
    return Piece(np.concatenate(all_t), np.vstack(all_y), area_fn, fl), False


def stop_at_ground(piece, ground):
    """``piece`` cut where the altitude first reaches ``ground`` [ft], and whether it did.

    The crossing is bracketed on the samples and located by Newton's method on dh/dt,
    each trial integrated from the sample before it, to 1e-12 s (as the q events of
    :func:`march`).
    """
    below = np.nonzero(piece.ys[:, 1] <= ground)[0]
    if not below.size:
        return piece, False
    k = int(below[0])
    fl = piece.flow
    if k == 0:
        return Piece(piece.ts[:1], piece.ys[:1], piece.area_fn, fl), True
    t0, y0 = piece.ts[k - 1], piece.ys[k - 1]

    def height(tt):
        yy = fl.end(y0, t0, tt)
        return yy[1] - ground, fl.rates(tt, yy)[1]
    t_hit = piece.ts[k] if height(piece.ts[k])[0] >= 0.0 else root(
        height, t0, piece.ts[k], EVENT_TOL)
    y_hit = fl.end(y0, t0, t_hit)
    y_hit[1] = ground  # it is there to the event's 1e-12 s (a 1e-9 ft rounding otherwise)
    return Piece(np.append(piece.ts[:k], t_hit), np.vstack([piece.ys[:k], y_hit]),
                  piece.area_fn, fl), True

