"""Many vertical step-drag descents at once: :func:`simulate_batch`, numpy's fixed-step RK4
over arrays of cases, and :func:`batch_inputs`, its arrays from a list of designs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recopt.core import atmosphere as _atm
from recopt.core import dynamics
from recopt.core.dynamics import ATMOSPHERES
from recopt.problem import ProblemError

__all__ = ["BatchResult", "simulate_batch", "batch_inputs"]


@dataclass
class BatchResult:
    """Vectorised vertical step-drag simulations (report units; arrays over cases).

    Attributes
    ----------
    t_end, q_end, altitude_loss : numpy.ndarray, shape (cases, stages)
        End time from deployment [s], dynamic pressure at the end [psf] and cumulative
        altitude loss [ft] of every stage.
    final_time, final_altitude_loss, final_q : numpy.ndarray, shape (cases,)
    reached : numpy.ndarray of bool
        False where the last stage did not reach final_q within the horizon.
    method : str
        What was integrated and how.
    """

    t_end: np.ndarray
    q_end: np.ndarray
    altitude_loss: np.ndarray
    final_time: np.ndarray
    final_altitude_loss: np.ndarray
    final_q: np.ndarray
    reached: np.ndarray
    method: str
    #: q(t) [psf] and altitude loss(t) [ft] at ``record_times``, shape (cases, times);
    #: None unless asked for
    q_history: np.ndarray | None = None
    altitude_history: np.ndarray | None = None


_ALL = slice(None)  # every case of a batch


class _Recorder:
    """q and altitude loss of every case at fixed times, filled step by step.

    Between two integration steps the values are interpolated linearly (the steps are a
    small fraction of a stage); after a flight's end it holds its final values; where a
    flight was not integrated (never reaching final_q, stopped early) the values are NaN.
    """

    def __init__(self, times, cases):
        self.times = np.asarray(times, dtype=float)
        if self.times.ndim != 1 or np.any(np.diff(self.times) < 0.0):
            raise ProblemError("record_times", times, "a one-dimensional increasing array [s]")
        self.q = np.full((cases, self.times.size), np.nan)
        self.z = np.full_like(self.q, np.nan)

    def start(self, q, z):
        at_zero = self.times <= 0.0
        self.q[:, at_zero] = np.asarray(q)[:, None]
        self.z[:, at_zero] = np.asarray(z)[:, None]

    def step(self, idx, t0, t1, q0, q1, z0, z1):
        """Fill the times in (t0, t1] of the cases ``idx`` (index array or _ALL)."""
        rows = np.arange(self.q.shape[0])[idx]
        j = np.searchsorted(self.times, t0, side="right")
        last = np.searchsorted(self.times, t1, side="right")
        span = np.where(t1 > t0, t1 - t0, 1.0)
        while True:
            take = np.nonzero(j < last)[0]
            if take.size == 0:
                return
            jj = j[take]
            frac = (self.times[jj] - t0[take]) / span[take]
            self.q[rows[take], jj] = q0[take] + frac * (q1[take] - q0[take])
            self.z[rows[take], jj] = z0[take] + frac * (z1[take] - z0[take])
            j[take] += 1

    def finish(self, t_final, q_final, z_final, reached):
        after = (self.times[None, :] > t_final[:, None]) & reached[:, None]
        self.q = np.where(after, q_final[:, None], self.q)
        self.z = np.where(after, z_final[:, None], self.z)


def simulate_batch(q0, drag_areas, cutter_times, weight, gravity, final_q, *,
                   density=None, deployment_altitude=None, atmosphere="constant",
                   payload_drag_area=0.0, substeps=200, horizon=600.0, dive_angle=90.0,
                   density_scale=1.0, record_times=None) -> BatchResult:
    """Integrate many vertical, step-drag, cutter-timed descents at once (numpy).

    Parameters
    ----------
    q0 : array, shape (cases,)
        Deployment dynamic pressure. [psf]
    drag_areas : array, shape (cases, stages)
        Canopy drag area of each stage. [ft^2]
    cutter_times : array, shape (cases, stages - 1)
        Time from deployment at which each reefed stage's cutter fires. [s]
    weight, gravity : float or array (cases,)
        W_T [lbf], g [ft/s^2].
    final_q : float or array (cases,)
        Dynamic pressure that ends the last stage. [psf]
    density : float or array, optional
        Constant density [slug/ft^3] (``atmosphere="constant"``).
    deployment_altitude : float or array, optional
        ALT_0 [ft] (needed for ``atmosphere="standard"``).
    atmosphere : {"constant", "standard"}
    payload_drag_area : float or array
        [ft^2]
    substeps : int
        Fixed steps per reefed stage (each stage of each case is cut into this many
        equal steps, so every cutter time is a step end).
    horizon : float
        Longest last stage [s].
    dive_angle : float or array (cases,)
        Initial flight-path angle theta_0 below the horizontal, in (0, 90] [deg]; 90
        (vertical, the default) integrates the vertical equations only.
    density_scale : float or array (cases,)
        Factor on the model's density (a dispersed atmosphere) [-].
    record_times : array, optional
        Increasing times from deployment [s] at which q and the altitude loss of every
        case are recorded (``BatchResult.q_history``, ``altitude_history``): linear
        between integration steps, held at the final values after a case's end, NaN
        where a case was not integrated.

    Returns
    -------
    BatchResult

    Notes
    -----
    What this is: the classical explicit Runge-Kutta method of order 4 with a fixed
    step, on the vertical equations dh/dt = -V, dV/dt = g - g q (C_D S + (C_D S)_M/S)
    / W_T (:func:`recopt.core.dynamics.rates`; planar, with the flight-path angle as a third
    state, when a dive angle is below 90 deg), applied to all cases in one numpy array.
    It is not the stiff integrator of
    :func:`simulate`: at these steps (a stage of seconds over 200 steps, against the
    time constant V_T / (2 g) of one to several seconds) the ODE is not stiff and RK4
    is stable and accurate to about 1e-8 relative. The last stage runs with steps of
    its own time scale V_T / g / 50 until q falls below final_q; the crossing is
    then located by a few secant iterations on the length of the last step (each a
    full RK4 step from the bracketing state), so the end time is exact to the
    scheme's order. Constant or standard density; no filling time (use
    :func:`simulate` for that).
    """
    if atmosphere not in ATMOSPHERES:
        raise ProblemError("atmosphere", atmosphere, f"one of {', '.join(ATMOSPHERES)}")
    areas = np.atleast_2d(np.asarray(drag_areas, dtype=float))
    cases, count = areas.shape
    cut = np.asarray(cutter_times, dtype=float).reshape(cases, count - 1)
    q0 = np.broadcast_to(np.asarray(q0, dtype=float), (cases,))
    W = np.broadcast_to(np.asarray(weight, dtype=float), (cases,))
    g = np.broadcast_to(np.asarray(gravity, dtype=float), (cases,))
    qf = np.broadcast_to(np.asarray(final_q, dtype=float), (cases,))
    P = np.broadcast_to(np.asarray(payload_drag_area, dtype=float), (cases,))
    theta = np.broadcast_to(np.asarray(dive_angle, dtype=float), (cases,))
    scale = np.broadcast_to(np.asarray(density_scale, dtype=float), (cases,))
    if not np.all((theta > 0.0) & (theta <= 90.0)):
        raise ProblemError("dive_angle", dive_angle, "dive angles in (0, 90] deg")
    vertical = bool(np.all(theta == 90.0))
    if atmosphere == "constant":
        if density is None:
            raise ProblemError("density", None, "a constant density is needed [slug/ft^3]")
        rho_c = np.broadcast_to(np.asarray(density, dtype=float), (cases,))

        rho_c = rho_c * scale

        def rho_of(h, idx=_ALL):
            return rho_c[idx]
        alt0 = np.zeros(cases) if deployment_altitude is None else np.broadcast_to(
            np.asarray(deployment_altitude, dtype=float), (cases,))
    else:
        if deployment_altitude is None:
            raise ProblemError("deployment_altitude", None,
                               "ALT_0 [ft] is needed with the standard atmosphere")
        alt0 = np.broadcast_to(np.asarray(deployment_altitude, dtype=float), (cases,))

        def rho_of(h, idx=_ALL):
            return scale[idx] * np.asarray(_atm.density(h), dtype=float)

    # every per-case function takes the indices of the cases its arrays hold (all of them,
    # or the last stage's cases still flying)
    y = (alt0.astype(float).copy(), np.sqrt(2.0 * q0 / rho_of(alt0)), np.radians(theta))

    def q_of(state, idx=_ALL):
        return dynamics.dynamic_pressure(rho_of(state[0], idx), state[1])

    def f(state, cds, idx):
        hh, vv, gg = state
        rate = dynamics.rates(hh, vv, gg, cds, rho_of(hh, idx), W[idx], g[idx],
                              vertical=vertical)
        return rate[1], rate[2], rate[3]

    def rk4(state, cds, dt, idx=_ALL):
        k1 = f(state, cds, idx)
        k2 = f(tuple(x + 0.5 * dt * k for x, k in zip(state, k1)), cds, idx)
        k3 = f(tuple(x + 0.5 * dt * k for x, k in zip(state, k2)), cds, idx)
        k4 = f(tuple(x + dt * k for x, k in zip(state, k3)), cds, idx)
        return tuple(x + dt / 6.0 * (a + 2 * b + 2 * c + d)
                     for x, a, b, c, d in zip(state, k1, k2, k3, k4))

    t_end = np.zeros((cases, count))
    q_end = np.zeros((cases, count))
    z_end = np.zeros((cases, count))
    t = np.zeros(cases)
    rec = None if record_times is None else _Recorder(record_times, cases)
    if rec is not None:
        q_rec, z_rec = q_of(y), alt0 - y[0]
        rec.start(q_rec, z_rec)
    for n in range(count - 1):
        cds = areas[:, n] + P
        dt = (cut[:, n] - t) / substeps
        for i in range(substeps):
            y = rk4(y, cds, dt)
            if rec is not None:
                t_new = cut[:, n] if i == substeps - 1 else t + (i + 1) * dt
                q_new, z_new = q_of(y), alt0 - y[0]
                rec.step(_ALL, t + i * dt, t_new, q_rec, q_new, z_rec, z_new)
                q_rec, z_rec = q_new, z_new
        t = cut[:, n].copy()
        t_end[:, n], q_end[:, n], z_end[:, n] = t, q_of(y), alt0 - y[0]
    # last stage: march until q <= q_F, then secant on the last step's length
    cds = areas[:, -1] + P
    v_t = np.sqrt(2.0 * W / (rho_of(y[0]) * cds))
    dt = v_t / g / 50.0
    reached = q_of(y) <= qf
    step_t = np.zeros(cases)
    yb = tuple(x.copy() for x in y)  # state at the start of the bracketing step
    q_terminal = W / cds
    idx = np.nonzero(~reached)[0]  # the cases still flying, and their states
    ya = tuple(x[idx] for x in y)
    elapsed = np.zeros(idx.size)
    while idx.size:
        # q can no longer fall to q_F once q_T sin(gamma) >= q_F: at q = q_F the speed
        # would grow (g sin(gamma) >= the drag's g q_F / q_T) and the density does not fall
        # on the way down; such flights end here (not reached) instead of at the horizon
        never = (q_of(ya, idx) > qf[idx]) & (q_terminal[idx] * np.sin(ya[2]) >= qf[idx])
        yn = rk4(ya, cds[idx], dt[idx], idx)
        q_next = q_of(yn, idx)
        if rec is not None:
            t_now = t[idx] + elapsed
            rec.step(idx, t_now, t_now + dt[idx], q_of(ya, idx), q_next,
                     alt0[idx] - ya[0], alt0[idx] - yn[0])
        crossed = ~never & (q_next <= qf[idx])
        hit = idx[crossed]
        for full, part in zip(yb, ya):
            full[hit] = part[crossed]
        step_t[hit] = elapsed[crossed]
        reached[hit] = True
        elapsed = elapsed + dt[idx]
        flying = ~never & ~crossed & (elapsed <= horizon)
        idx, ya, elapsed = idx[flying], tuple(x[flying] for x in yn), elapsed[flying]
    # secant on tau in [0, dt] with g(tau) = q(rk4(yb, tau)) - q_F
    lo, hi = np.zeros(cases), np.where(reached, dt, 0.0)
    glo = q_of(yb) - qf
    ghi = q_of(rk4(yb, cds, hi)) - qf
    for _ in range(30):
        denom = np.where(ghi - glo == 0.0, 1.0, ghi - glo)
        tau = np.where(ghi - glo == 0.0, hi, hi - ghi * (hi - lo) / denom)
        tau = np.clip(tau, 0.0, np.maximum(hi, lo) * 1.0 + 0.0)
        gt = q_of(rk4(yb, cds, tau)) - qf
        lo, glo, hi, ghi = hi, ghi, tau, gt
        if np.all(np.abs(gt) <= 1e-12 * qf):
            break
    already = q_of(yb) <= qf
    tau = np.where(already & (step_t == 0.0) & (hi == 0.0), 0.0, hi)
    yf = rk4(yb, cds, tau)
    t_fin = t + step_t + tau
    t_end[:, -1] = t_fin
    q_end[:, -1] = q_of(yf)
    z_end[:, -1] = alt0 - yf[0]
    plane = "vertical" if vertical else "planar (dive angle)"
    if rec is not None:
        rec.finish(t_fin, q_end[:, -1], z_end[:, -1], reached)
    return BatchResult(t_end=t_end, q_end=q_end, altitude_loss=z_end, final_time=t_fin,
                       final_altitude_loss=alt0 - yf[0], final_q=q_end[:, -1],
                       reached=reached,
                       method=(f"{plane} point mass, step drag, cutter times; fixed-step "
                               f"explicit RK4 ({substeps} steps per reefed stage), secant on the "
                               f"last step for q_F; atmosphere {atmosphere}"),
                       q_history=None if rec is None else rec.q,
                       altitude_history=None if rec is None else rec.z)


def batch_inputs(designs):
    """Arrays for :func:`simulate_batch` from a list of designs with the same N.

    Returns
    -------
    dict
        Keyword arguments of :func:`simulate_batch` (constant density, the designs'
        q_DRN as final_q).
    """
    count = designs[0].operating_stages
    if any(d.operating_stages != count for d in designs):
        raise ProblemError("designs", [d.operating_stages for d in designs],
                           "every design of a batch must have the same number of stages")
    return {
        "q0": np.array([d.q0 for d in designs]),
        "drag_areas": np.array([d.stages.drag_area for d in designs], dtype=float),
        "cutter_times": np.array([d.stages.t[:-1] for d in designs], dtype=float),
        "weight": np.array([d.problem.weight for d in designs]),
        "gravity": np.array([d.problem.gravity for d in designs]),
        "final_q": np.array([d.stages.q_disreef[-1] for d in designs]),
        "density": np.array([d.problem.density for d in designs]),
        "deployment_altitude": np.array([d.problem.deployment_altitude for d in designs]),
        "payload_drag_area": np.array([d.problem.payload_drag_area for d in designs]),
    }
