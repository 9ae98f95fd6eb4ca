"""The simulator's stiff integrator: CasADi's cvodes over one smooth piece of a flight.

A piece is an interval on which the drag area is a smooth function of time: a steady stage,
or one branch of a filling. Its equations are :func:`recopt.core.dynamics.rates` written
in CasADi symbols, so cvodes gets the exact Jacobian (the density's slope included), and
the problem's data (W_T, g, (C_D S)_M/S, the constant density) and the piece's interval are
parameters: one integrator serves every piece of the same structure and is built once per
process. A drag area given as ``functools.partial(law, *numbers)`` is such a structure
(the numbers become parameters); any other callable is traced into an integrator of its
own.

Time runs in units of the piece, t = t_a + (t_b - t_a) tau with tau in [0, 1], so one
output grid serves every interval; each state is scaled by its absolute tolerance, so
cvodes' scalar tolerance is the vector (x, h, V, gamma) tolerance of the simulator.

The method is Adams-Moulton with Newton iterations on the exact Jacobian, LSODA's choice
for these equations. Its orders 1 and 2 are A-stable, so where the descent is stiff (a
long stage near its terminal speed) cvodes lowers the order instead of the step: an hour
at terminal speed takes about as many steps as BDF's; on the smooth reefed stages it takes
half BDF's steps at the same tolerance, and the global error of a six-stage flight stays
near 3e-10 relative (BDF's: 2e-9).
"""

from __future__ import annotations

import functools
import math
import numbers
import sys
import threading

import numpy as np

from recopt.core import dynamics
from recopt.errors import SolverError
from recopt.util import buildcache

__all__ = ["Flow", "flow", "steady_area", "filling_area", "RTOL", "ATOL", "SAMPLES"]

RTOL = 1e-10  #: relative tolerance of every integration
ATOL = np.array([1e-8, 1e-8, 1e-10, 1e-12])  #: absolute tolerances of x, h [ft], V [ft/s], gamma
SAMPLES = 41  #: output points per piece for the time histories
_MAX_STEPS = 20000  # cvodes steps per integration at the most
_MAX_ROOT_STEPS = 100  # Newton or bisection trials of a root at the most

_CACHE = {}  # (law, parameter count, vertical, atmosphere) -> Flow


def steady_area(area, t):
    """Drag area of a steady stage, ``area`` at every time t [ft^2]."""
    return area + 0.0 * t


def filling_area(start, duration, exponent, previous, area, t):
    """Drag area of a filling stage opened at ``start`` [s], t_f = ``duration`` [s] [ft^2].

    :func:`recopt.core.dynamics.filling_drag_area` on the simulator's clock.
    """
    return dynamics.filling_drag_area(t - start, duration, exponent, previous, area)


def flow(area_fn, payload, gravity, weight, atmosphere, density, vertical):
    """The integrator of one piece, with its data bound.

    Parameters
    ----------
    area_fn : callable
        Canopy drag area at time t [ft^2]; a ``functools.partial`` of a law of plain
        arithmetic (:func:`steady_area`, :func:`filling_area`) shares its integrator with
        every piece of that law.
    payload : float
        (C_D S)_M/S. [ft^2]
    gravity, weight : float
        g [ft/s^2] and W_T [lbf].
    atmosphere : {"constant", "standard"}
        Density model.
    density : float
        rho of the constant model. [slug/ft^3]
    vertical : bool
        Keep gamma = 90 deg exactly.

    Returns
    -------
    BoundFlow
    """
    law, args = _law(area_fn)
    key = (law, len(args), vertical, atmosphere)
    shared = _CACHE.get(key) if law is not area_fn else None
    if shared is None:
        shared = Flow(law, len(args), vertical, atmosphere)
        if law is not area_fn:
            _CACHE[key] = shared
    return BoundFlow(shared, [payload, gravity, weight, density, *args])


def _law(area_fn):
    """(law, numeric arguments) of a drag-area function."""
    if (isinstance(area_fn, functools.partial) and not area_fn.keywords
            and all(isinstance(a, numbers.Real) for a in area_fn.args)):
        return area_fn.func, tuple(float(a) for a in area_fn.args)
    return area_fn, ()


def _disk_key(law, count, vertical, atmosphere):
    """The build cache's key of a structure, or None if the law has none.

    A module-level function of recopt is named by its module and name, and what it
    computes by the package's sources (the cache's fingerprint); a closure, a lambda or
    another package's function is not (two closures of one name may differ)."""
    module = getattr(law, "__module__", None) or ""
    name = getattr(law, "__qualname__", "")
    if not module.startswith("recopt.") or getattr(sys.modules.get(module), name, None) \
            is not law:
        return None
    return (module, name, count, vertical, atmosphere)


class Flow:
    """cvodes integrators and rate functions of one piece structure (data as parameters).

    Parameters are (t_a, t_b - t_a, payload, g, W_T, rho, *law parameters). Where the law
    is a module-level function of recopt, the Functions and each integrator are kept in
    the build cache (:mod:`recopt.util.buildcache`, on while a CLI command runs; see
    :func:`_disk_key`); any other law is traced in every process.
    """

    def __init__(self, law, count, vertical, atmosphere):
        import casadi as ca

        self._ca = ca
        self._law, self._count, self._vertical, self._atmosphere = (law, count, vertical,
                                                                    atmosphere)
        self._key = _disk_key(law, count, vertical, atmosphere)
        self._traced = None
        self._integrators = {}
        self._callers = threading.local()
        self.rates, self.pressure, self.force = self._built(
            "simulator_flow", self._key, lambda: self._functions(self._trace()))

    @staticmethod
    def _built(kind, key, build):
        """``build()``, through the build cache where the structure has a key."""
        return build() if key is None else buildcache.built(kind, key, build)

    def _trace(self):
        """(scaled DAE of cvodes, rates, density, drag area, time and state symbols),
        traced once per process on first use."""
        if self._traced is None:
            ca = self._ca
            law, count = self._law, self._count
            z = ca.SX.sym("z", 4)  # the state in units of its tolerance
            tau = ca.SX.sym("tau")
            p = ca.SX.sym("p", 6 + count)
            t0, span, payload, gravity, weight, rho_c = (p[i] for i in range(6))
            t = t0 + span * tau
            y = z * ca.DM(ATOL)
            rho = dynamics.density(y[1], self._atmosphere, rho_c)
            area = law(*(p[6 + i] for i in range(count)), t) if count else law(t)
            rates = ca.vertcat(*dynamics.rates(y[1], y[2], y[3], area + payload, rho, weight,
                                               gravity, vertical=self._vertical))
            dae = {"x": z, "t": tau, "p": p, "ode": span * rates / ca.DM(ATOL)}
            # rates and the event functions' arguments, in the state's units
            ts, ys = ca.SX.sym("t"), ca.SX.sym("y", 4)
            subs = [ca.substitute(e, ca.vertcat(z, tau, t0),
                                  ca.vertcat(ys / ca.DM(ATOL), 0.0, ts))
                    for e in (rates, rho, area)]
            self._traced = (dae, *subs, ts, ys, p)
        return self._traced

    def _functions(self, traced):
        """(rates, pressure, force): the rates and the event functions with their time
        derivatives."""
        ca = self._ca
        _, f, rho_s, area_s, ts, ys, p = traced
        q = 0.5 * rho_s * ys[2] ** 2
        extra = ca.SX.sym("extra")

        def rate_of(e):  # total time derivative along the flow
            return ca.jacobian(e, ts) + ca.mtimes(ca.jacobian(e, ys), f)

        force = q * (area_s + extra)
        dforce = rate_of(force)
        args = [ts, ys, p]
        return (ca.Function("rates", args, [f]),
                ca.Function("pressure", args, [q, rate_of(q)]),
                ca.Function("force", [*args, extra], [force, dforce, rate_of(dforce)]))

    def integrator(self, samples):
        """The cvodes integrator with ``samples`` outputs on tau in (0, 1] (built once)."""
        if samples not in self._integrators:
            key = None if self._key is None else (*self._key, samples)
            self._integrators[samples] = self._built(
                "simulator_integrator", key, lambda: self._integrator(samples))
        return self._integrators[samples]

    def _integrator(self, samples):
        grid = np.linspace(0.0, 1.0, samples)[1:] if samples > 1 else [1.0]
        return self._ca.integrator(
            "piece", "cvodes", self._trace()[0], 0.0, grid,
            {"abstol": 1.0, "reltol": RTOL, "max_num_steps": _MAX_STEPS,
             "linear_multistep_method": "adams"})

    def caller(self, samples):
        """This thread's :class:`_Caller` of :meth:`integrator` (``samples`` outputs)."""
        callers = self._callers.__dict__
        if samples not in callers:
            callers[samples] = _Caller(self.integrator(samples))
        return callers[samples]


class _Caller:
    """A cvodes integrator called through CasADi's buffer interface, on buffers allocated
    once: the scaled initial state and the parameters are copied in, the scaled states on
    the output grid are read out (one row per output time), with no CasADi matrix made
    per call. One per thread (the buffers are its memory)."""

    def __init__(self, integrator):
        self.buffer, self.trigger = integrator.buffer()
        self.z0 = np.zeros(integrator.nnz_in("x0"))
        self.p = np.zeros(integrator.nnz_in("p"))
        self.zf = np.zeros(integrator.nnz_out("xf"))
        self.buffer.set_arg(integrator.index_in("x0"), memoryview(self.z0))
        self.buffer.set_arg(integrator.index_in("p"), memoryview(self.p))
        self.buffer.set_res(integrator.index_out("xf"), memoryview(self.zf))

    def __call__(self, z0, p):
        self.z0[:] = z0
        self.p[:] = p
        self.trigger()
        return self.zf.reshape(-1, self.z0.size)


class BoundFlow:
    """A :class:`Flow` with one piece's data: integrate, and evaluate rates and events."""

    def __init__(self, shared, data):
        self._flow = shared
        self._data = list(data)

    def _p(self, ta, tb):
        return [ta, tb - ta, *self._data]

    def samples(self, y, ta, tb, count=SAMPLES):
        """States at ``np.linspace(ta, tb, count)``, (count, 4), from y at ta."""
        y = np.asarray(y, dtype=float)
        if tb == ta:
            return np.tile(y, (count, 1))
        try:
            ys = self._flow.caller(count)(y / ATOL, self._p(ta, tb)) * ATOL
        except RuntimeError as exc:
            raise SolverError(f"cvodes failed between t = {ta:.6g} s and {tb:.6g} s: "
                              f"{str(exc).splitlines()[0]}") from None
        if not np.all(np.isfinite(ys)):
            raise SolverError(f"cvodes failed between t = {ta:.6g} s and {tb:.6g} s: "
                              "a non-finite state")
        return np.vstack([y, ys])

    def end(self, y, ta, tb):
        """The state at tb from y at ta."""
        if tb == ta:
            return np.array(y, dtype=float)
        return self.samples(y, ta, tb, 2)[-1]

    def rates(self, t, y):
        """dy/dt at (t, y)."""
        return np.asarray(self._flow.rates(t, y, self._p(t, t))).ravel()

    def pressure(self, t, y):
        """(q [psf], dq/dt [psf/s]) at (t, y)."""
        q, dq = self._flow.pressure(t, y, self._p(t, t))
        return float(q), float(dq)

    def force(self, t, y, extra):
        """(F, dF/dt, d2F/dt2) of F = q ((C_D S)(t) + extra) at (t, y)."""
        f, df, ddf = self._flow.force(t, y, self._p(t, t), extra)
        return float(f), float(df), float(ddf)


def root(fun, a, b, xtol):
    """Where ``fun`` falls through 0 in [a, b]: Newton's method kept within the bracket.

    Parameters
    ----------
    fun : callable
        t -> (value, d value / dt); value > 0 at ``a`` and <= 0 at ``b``.
    a, b : float
        The bracket. [s]
    xtol : float
        Stop when a Newton step is this small, or the bracket this narrow. [s]

    Returns
    -------
    float
        The root (the bracket's right end if the search runs out of trials).

    Notes
    -----
    The search starts at ``a``; a Newton step that leaves the bracket is replaced by the
    bracket's midpoint, and the bracket shrinks with every trial.
    """
    x = a
    for _ in range(_MAX_ROOT_STEPS):
        value, rate = fun(x)
        if value == 0.0:
            return x
        if value > 0.0:
            a = x
        else:
            b = x
        step = value / rate if rate != 0.0 and math.isfinite(rate) else math.inf
        trial = x - step
        if abs(step) <= xtol and a <= trial <= b:
            return trial
        if b - a <= xtol:
            return b
        x = trial if a < trial < b else 0.5 * (a + b)
    return b
