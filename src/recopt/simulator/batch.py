"""Many vertical step-drag descents at once: :func:`simulate_batch`, numpy's fixed-step RK4
over arrays of cases, and :func:`batch_inputs`, its arrays from a list of designs."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recopt.core import atmosphere as _atm
from recopt.core import dynamics
from recopt.core.dynamics import ATMOSPHERES
from recopt.problem import ProblemError
from recopt.simulator.inputs import DIVE_ANGLE_RANGE, DIVE_ANGLES, check_standard_altitude
from recopt.util.finite import is_finite, is_whole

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
        if self.times.ndim != 1 or not np.all(np.isfinite(self.times)) \
                or np.any(np.diff(self.times) < 0.0):
            raise ProblemError("record_times", times, "a one-dimensional increasing array of "
                               "finite times [s]")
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
        Initial flight-path angle theta_0 below the horizontal, in [0, 90] [deg]; 90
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
    scheme's order. That step is fixed by the terminal speed V_T, so a last stage that
    opens far above its terminal q, whose deceleration is faster than V_T / g, is
    accurate to about 1e-6 relative only. Constant or standard density; no filling time (use
    :func:`simulate` for that).
    """
    _check_steps(substeps, horizon)
    c = _cases(q0, drag_areas, cutter_times, weight, gravity, final_q, density,
               deployment_altitude, atmosphere, payload_drag_area, dive_angle, density_scale)
    rec = None if record_times is None else _Recorder(record_times, c.count)
    y, t, ends = _fly_reefed(c, substeps, rec)
    # last stage: march until q <= q_F, then secant on the last step's length
    last = _march_last(c, y, t, horizon, rec)
    tau = _secant_last_step(c, last)
    yf = c.rk4(last.start, last.cds, tau)
    t_fin = t + last.step_t + tau
    t_end, q_end, z_end = ends
    t_end[:, -1] = t_fin
    q_end[:, -1] = c.q(yf)
    z_end[:, -1] = c.alt0 - yf[0]
    plane = "vertical" if c.vertical else "planar (dive angle)"
    if rec is not None:
        rec.finish(t_fin, q_end[:, -1], z_end[:, -1], last.reached)
    return BatchResult(t_end=t_end, q_end=q_end, altitude_loss=z_end, final_time=t_fin,
                       final_altitude_loss=c.alt0 - yf[0], final_q=q_end[:, -1],
                       reached=last.reached,
                       method=(f"{plane} point mass, step drag, cutter times; fixed-step "
                               f"explicit RK4 ({substeps} steps per reefed stage), secant on the "
                               f"last step for q_F; atmosphere {atmosphere}"),
                       q_history=None if rec is None else rec.q,
                       altitude_history=None if rec is None else rec.z)


@dataclass(frozen=True)
class _Cases:
    """The cases of a batch as arrays over the cases, with their equations of motion.

    Every per-case method takes the indices of the cases its arrays hold (all of them, or
    the last stage's cases still flying).
    """

    areas: np.ndarray  #: canopy drag area of each stage, (cases, stages) [ft^2]
    cut: np.ndarray  #: cutter times, (cases, stages - 1) [s]
    q0: np.ndarray  #: [psf]
    weight: np.ndarray  #: W_T [lbf]
    gravity: np.ndarray  #: g [ft/s^2]
    final_q: np.ndarray  #: [psf]
    payload: np.ndarray  #: (C_D S)_M/S [ft^2]
    theta: np.ndarray  #: dive angle [deg]
    alt0: np.ndarray  #: ALT_0 [ft]
    scale: np.ndarray  #: factor on the model's density [-]
    rho_c: np.ndarray | None  #: the constant density (scaled) [slug/ft^3]; None: standard
    vertical: bool  #: every case vertical: the vertical equations only

    @property
    def count(self) -> int:
        return self.areas.shape[0]

    def rho(self, h, idx=_ALL):
        """Density [slug/ft^3] of cases ``idx`` at altitudes h [ft]."""
        if self.rho_c is not None:
            return self.rho_c[idx]
        return self.scale[idx] * np.asarray(_atm.density(h), dtype=float)

    def q(self, state, idx=_ALL):
        """Dynamic pressure [psf] of a state (h, V, gamma)."""
        return dynamics.dynamic_pressure(self.rho(state[0], idx), state[1])

    def rates(self, state, cds, idx):
        """d(h, V, gamma)/dt under the drag areas ``cds`` (canopy + payload)."""
        hh, vv, gg = state
        rate = dynamics.rates(hh, vv, gg, cds, self.rho(hh, idx), self.weight[idx],
                              self.gravity[idx], vertical=self.vertical)
        return rate[1], rate[2], rate[3]

    def rk4(self, state, cds, dt, idx=_ALL):
        """One classical Runge-Kutta step of length dt [s] (an array over the cases)."""
        k1 = self.rates(state, cds, idx)
        k2 = self.rates(tuple(x + 0.5 * dt * k for x, k in zip(state, k1)), cds, idx)
        k3 = self.rates(tuple(x + 0.5 * dt * k for x, k in zip(state, k2)), cds, idx)
        k4 = self.rates(tuple(x + dt * k for x, k in zip(state, k3)), cds, idx)
        return tuple(x + dt / 6.0 * (a + 2 * b + 2 * c + d)
                     for x, a, b, c, d in zip(state, k1, k2, k3, k4))


#: most RK4 steps of a reefed stage (each step holds the arrays of every case)
MAX_SUBSTEPS = 100_000


def _check_steps(substeps, horizon) -> None:
    """ProblemError unless ``substeps`` is a whole number from 1 to :data:`MAX_SUBSTEPS`
    and ``horizon`` a finite time > 0 s: the two bounds of the integration's work."""
    if not is_whole(substeps) or not 1 <= substeps <= MAX_SUBSTEPS:
        raise ProblemError("substeps", substeps, f"a whole number from 1 to {MAX_SUBSTEPS:,}")
    if not (is_finite(horizon) and float(horizon) > 0.0):
        raise ProblemError("horizon", horizon, "a finite time > 0 s")


def _array(name, value, allowed, shape=None):
    """``value`` as a float array (broadcast to ``shape`` when given), or ProblemError
    naming it: not numbers, a shape that does not fit the cases, or an entry outside
    ``allowed`` (a predicate on the finite array, with its sentence)."""
    test, sentence = allowed
    try:
        out = np.asarray(value, dtype=float)
        if shape is not None:
            out = np.broadcast_to(out, shape)
    except (TypeError, ValueError):
        raise ProblemError(name, value, f"{sentence}: a number or an array of shape "
                           f"{shape or '(cases,)'}") from None
    with np.errstate(invalid="ignore"):
        bad = ~np.isfinite(out) | ~test(out)
    if np.any(bad):
        raise ProblemError(name, float(out[bad].flat[0]), sentence)
    return out


_POSITIVE = (lambda x: x > 0.0, "finite and > 0")
_NOT_NEGATIVE = (lambda x: x >= 0.0, "finite and >= 0")
_ANY = (lambda x: x == x, "finite")
_DIVE_ANGLE = (lambda x: (x >= DIVE_ANGLE_RANGE[0]) & (x <= DIVE_ANGLE_RANGE[1]),
               f"dive angles {DIVE_ANGLES}")


def _cases(q0, drag_areas, cutter_times, weight, gravity, final_q, density,
           deployment_altitude, atmosphere, payload_drag_area, dive_angle,
           density_scale) -> _Cases:
    """The arguments of :func:`simulate_batch` checked and broadcast over the cases: each
    a finite number (a NaN flew as a case that never ends, a weight or a density of 0
    divided by zero) in its range, of a shape that fits the cases."""
    if atmosphere not in ATMOSPHERES:
        raise ProblemError("atmosphere", atmosphere, f"one of {', '.join(ATMOSPHERES)}")
    areas = np.atleast_2d(_array("drag_areas", drag_areas, _NOT_NEGATIVE))
    if areas.ndim != 2 or 0 in areas.shape:
        raise ProblemError("drag_areas", np.shape(drag_areas), "an array of shape (cases, "
                           "stages), at least one of each")
    cases, count = areas.shape

    def column(name, value, allowed=_POSITIVE):
        return _array(name, value, allowed, (cases,))
    theta = column("dive_angle", dive_angle, _DIVE_ANGLE) + 0.0  # + 0.0: -0.0 is level
    scale = column("density_scale", density_scale)
    rho_c = None
    if atmosphere == "constant":
        if density is None:
            raise ProblemError("density", None, "a constant density is needed [slug/ft^3]")
        rho_c = column("density", density) * scale
        alt0 = np.zeros(cases) if deployment_altitude is None else column(
            "deployment_altitude", deployment_altitude, _ANY)
    elif deployment_altitude is None:
        raise ProblemError("deployment_altitude", None,
                           "ALT_0 [ft] is needed with the standard atmosphere")
    else:
        alt0 = column("deployment_altitude", deployment_altitude, _ANY)
        check_standard_altitude(alt0)
    payload = column("payload_drag_area", payload_drag_area, _NOT_NEGATIVE)
    if np.any(areas[:, -1] + payload <= 0.0):
        raise ProblemError("drag_areas", float(areas[:, -1].min()), "the last stage's drag "
                           "area (with the payload's) > 0: its terminal q ends the flight")
    cut = _array("cutter_times", cutter_times, _NOT_NEGATIVE)
    if cut.size != cases * (count - 1):
        raise ProblemError("cutter_times", np.shape(cutter_times), f"an array of shape "
                           f"({cases}, {count - 1}): one time per reefed stage of each case")
    cut = cut.reshape(cases, count - 1)
    if np.any(np.diff(cut, axis=1) < 0.0):
        raise ProblemError("cutter_times", cut[np.any(np.diff(cut, axis=1) < 0.0, axis=1)][0]
                           .tolist(), "times from deployment that do not decrease from stage "
                           "to stage (a cutter fires after the one before it)")
    return _Cases(areas=areas, cut=cut,
                  q0=column("q0", q0), weight=column("weight", weight),
                  gravity=column("gravity", gravity), final_q=column("final_q", final_q),
                  payload=payload,
                  theta=theta, alt0=alt0, scale=scale, rho_c=rho_c,
                  vertical=bool(np.all(theta == 90.0)))


def _fly_reefed(c: _Cases, substeps, rec):
    """Fly every reefed stage to its cutter time, ``substeps`` RK4 steps each.

    Returns (state at the last stage's opening, its time [s], (t_end, q_end, z_end): each
    stage's end, (cases, stages), the last stage's column still to fill).
    """
    shape = c.areas.shape
    t_end, q_end, z_end = np.zeros(shape), np.zeros(shape), np.zeros(shape)
    y = (c.alt0.astype(float).copy(), np.sqrt(2.0 * c.q0 / c.rho(c.alt0)), np.radians(c.theta))
    t = np.zeros(c.count)
    if rec is not None:
        q_rec, z_rec = c.q(y), c.alt0 - y[0]
        rec.start(q_rec, z_rec)
    for n in range(shape[1] - 1):
        cds = c.areas[:, n] + c.payload
        dt = (c.cut[:, n] - t) / substeps
        for i in range(substeps):
            y = c.rk4(y, cds, dt)
            if rec is not None:
                t_new = c.cut[:, n] if i == substeps - 1 else t + (i + 1) * dt
                q_new, z_new = c.q(y), c.alt0 - y[0]
                rec.step(_ALL, t + i * dt, t_new, q_rec, q_new, z_rec, z_new)
                q_rec, z_rec = q_new, z_new
        t = c.cut[:, n].copy()
        t_end[:, n], q_end[:, n], z_end[:, n] = t, c.q(y), c.alt0 - y[0]
    return y, t, (t_end, q_end, z_end)


@dataclass
class _LastStage:
    """The last stage marched to q_F: the step that brackets each case's crossing."""

    cds: np.ndarray  #: its drag area, canopy + payload [ft^2]
    dt: np.ndarray  #: the march's step [s]
    start: tuple  #: state at the start of the bracketing step
    step_t: np.ndarray  #: time from the stage's opening to that step's start [s]
    reached: np.ndarray  #: q_F crossed within the horizon


def _march_last(c: _Cases, y, t, horizon, rec) -> _LastStage:
    """March the last stage in steps of its time scale V_T / g / 50 until q <= q_F.

    A stage that opens far above its terminal q first decelerates on the shorter time
    scale (V_T / g) sqrt(q_T / q): above 100 q_T the step is a fifth of that at the
    opening q, so that RK4 stays stable (its step limit is some 1.4 of it).
    """
    cds = c.areas[:, -1] + c.payload
    v_t = np.sqrt(2.0 * c.weight / (c.rho(y[0]) * cds))
    q_terminal = c.weight / cds
    q_open = c.q(y)
    dt = v_t / c.gravity * np.fmin(1.0 / 50.0,
                                   np.sqrt(q_terminal / np.fmax(q_open, q_terminal)) / 5.0)
    reached = q_open <= c.final_q
    step_t = np.zeros(c.count)
    yb = tuple(x.copy() for x in y)  # state at the start of the bracketing step
    idx = np.nonzero(~reached)[0]  # the cases still flying, and their states
    ya = tuple(x[idx] for x in y)
    elapsed = np.zeros(idx.size)
    while idx.size:
        # q can no longer fall to q_F once q_T sin(gamma) >= q_F: at q = q_F the speed
        # would grow (g sin(gamma) >= the drag's g q_F / q_T) and the density does not fall
        # on the way down; such flights end here (not reached) instead of at the horizon
        qf = c.final_q[idx]
        never = (c.q(ya, idx) > qf) & (q_terminal[idx] * np.sin(ya[2]) >= qf)
        yn = c.rk4(ya, cds[idx], dt[idx], idx)
        q_next = c.q(yn, idx)
        if rec is not None:
            t_now = t[idx] + elapsed
            rec.step(idx, t_now, t_now + dt[idx], c.q(ya, idx), q_next,
                     c.alt0[idx] - ya[0], c.alt0[idx] - yn[0])
        crossed = ~never & (q_next <= qf)
        hit = idx[crossed]
        for full, part in zip(yb, ya):
            full[hit] = part[crossed]
        step_t[hit] = elapsed[crossed]
        reached[hit] = True
        elapsed = elapsed + dt[idx]
        # a state that is not finite (a step far longer than the flight's own time scale
        # at a high q) never reaches q_F: it ends here, not reached, instead of at the horizon
        flying = ~never & ~crossed & (elapsed <= horizon) & np.isfinite(q_next)
        idx, ya, elapsed = idx[flying], tuple(x[flying] for x in yn), elapsed[flying]
    return _LastStage(cds=cds, dt=dt, start=yb, step_t=step_t, reached=reached)


def _secant_last_step(c: _Cases, last: _LastStage):
    """The length tau [s] of the last step that ends at q_F: secant on tau in [0, dt] with
    g(tau) = q(rk4(start, tau)) - q_F (0 where the stage opened at or below q_F)."""
    yb, cds, qf = last.start, last.cds, c.final_q
    lo, hi = np.zeros(c.count), np.where(last.reached, last.dt, 0.0)
    glo = c.q(yb) - qf
    ghi = c.q(c.rk4(yb, cds, hi)) - qf
    for _ in range(30):
        denom = np.where(ghi - glo == 0.0, 1.0, ghi - glo)
        tau = np.where(ghi - glo == 0.0, hi, hi - ghi * (hi - lo) / denom)
        tau = np.clip(tau, 0.0, np.maximum(hi, lo) * 1.0 + 0.0)
        gt = c.q(c.rk4(yb, cds, tau)) - qf
        lo, glo, hi, ghi = hi, ghi, tau, gt
        if np.all(np.abs(gt) <= 1e-12 * qf):
            break
    already = c.q(yb) <= qf
    return np.where(already & (last.step_t == 0.0) & (hi == 0.0), 0.0, hi)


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
