"""The least altitude loss of N load-limited stages, with a proven lower bound, in floats.

With load-limited stages, no payload drag and one air density, stage n's altitude loss
is a jointly convex function of its opening and disreef q (docs/theory.md, "The altitude
loss is convex in q"), so z_N is convex in (q_DR1, ..., q_DR(N-1)) for a given q_0 and
q_DRN. This module minimizes it over the *relaxed* set where only q_DRn > q_Tn (a stage
ends above its terminal q) and q_DRN = q_F are kept: no DAR, no bound on alpha, no limit.
Every design that meets the problem's constraints (alpha in [0, 1), q_DRN <= q_F) has
every q_DRn in (0, q_0] and lies in the convex domain of the relaxed z_N, hence:

* the convexity inequality at the relaxed solution q* gives a lower bound of every such
  design's z_N: z(q) >= z(q*) + grad z(q*) . (q - q*) >= z(q*) - max(q_0, q*) sum_(n<N)
  |dz/dq_n(q*)|, the term of q_DRN being >= 0 since dz/dq_DRN <= 0 there (checked, else
  no bound) and q_DRN <= q_F = q*_N;
* where the relaxed minimizer is itself a design that meets every constraint, it is the
  optimum of the true problem.

The stage cost is :func:`recopt.core.staging.stage_altitude` of the stage's terminal q and
alpha (the physics written once); its first derivatives are taken by the complex step
(exact to rounding), its second by a difference of those (Newton's steps only: the
bound uses first derivatives alone). No CasADi: a solve builds no Function, so even a
process's first one is cheap.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from recopt.core import staging

__all__ = ["RelaxedAltitude", "applies", "relaxed_altitude"]

#: most Newton iterations of one solve (each at most _MAX_HALVINGS backtracking steps)
MAX_ITER = 60
_MAX_HALVINGS = 60
#: stop when the gradient bound q_0 sum |dz/dq_n| is below this fraction of z_N
TOLERANCE = 1e-10
#: a step is taken where z_N grows by no more than rounding (near the minimum its decrease
#: is below the rounding of the sum)
_ROUNDING = 4.0 * np.finfo(float).eps
#: below this fraction of z_N, Newton's predicted decrease is lost in the rounding of z_N
#: (a sum of N stage losses of several operations each), and the gradient judges the step
_FLAT = 256.0 * np.finfo(float).eps
#: the complex step (relative to q) and the difference step of the second derivatives
_STEP = 1e-20
_DIFF = 1e-6


class RelaxedAltitude(NamedTuple):
    """The relaxed minimum of z_N for N stages from one q_0.

    Attributes
    ----------
    value : float
        The relaxed minimum z_N at ``q_disreef`` [ft].
    lower : float
        A proven lower bound of the altitude loss of every design of N load-limited
        stages from q_0 that meets alpha in [0, 1) and q_DRN <= q_F [ft].
    q_disreef : tuple of float
        The relaxed minimizer q_DR1 .. q_DRN (q_DRN = q_F) [psf].
    alphas : tuple of float
        Its alphas (Eq. 4); the minimizer is a design only where they lie in [0, 1).
    dz_dq0 : float
        d(value)/d(q_0) [ft/psf] (envelope theorem: the first stage's derivative).
    converged : bool
    iterations : int
        Newton iterations.
    """

    value: float
    lower: float
    q_disreef: tuple
    alphas: tuple
    dz_dq0: float
    converged: bool
    iterations: int


def applies(problem, structure) -> bool:
    """Whether the stages of ``structure`` are the load-limited ones this module covers:
    alpha the only free variable besides q_0 (no free drag areas), no payload drag, no
    existing canopy, every W_T X_S below DLL."""
    p, s = problem, structure
    return (not s.free_area and not s.canopy and p.payload_drag_area == 0.0
            and all(p.weight * x < p.design_limit_load for x in p.shock_factors(s.n)))


def _costs(q_start, q_end, beta, density, gravity):
    """Altitude loss of each stage (arrays, complex allowed) [ft]."""
    q_t = beta * q_start
    alpha = staging.alpha_from_q(q_start, q_t, q_end)
    return staging.stage_altitude(q_t, alpha, density, gravity)


def _partials(q_start, q_end, beta, density, gravity):
    """(dz_n/dq_start, dz_n/dq_end) of each stage, by the complex step."""
    h_a, h_b = _STEP * q_start, _STEP * q_end
    d_a = _costs(q_start + 1j * h_a, q_end, beta, density, gravity).imag / h_a
    d_b = _costs(q_start, q_end + 1j * h_b, beta, density, gravity).imag / h_b
    return d_a, d_b


def _gradient(q, beta, density, gravity):
    """(dz_N/dq_n for n = 0..N (q = q_0 .. q_DRN), dz_n/dq_end of each stage)."""
    d_a, d_b = _partials(q[:-1], q[1:], beta, density, gravity)
    grad = np.zeros_like(q)
    grad[:-1] += d_a
    grad[1:] += d_b
    return grad, d_b


def _hessian(q, d_b, beta, density, gravity):
    """The tridiagonal Hessian of z_N in q_DR1 .. q_DR(N-1) (for Newton's steps only).

    A stage's loss is positively homogeneous of degree 1 in (q_start, q_end) = (a, b)
    (docs/certificate.md), c = a psi(b / a), so its Hessian is c_bb [x^2, -x; -x, 1]
    with x = b / a: one second derivative per stage, c_bb, here by a difference of the
    complex-step dz_n/dq_end.
    """
    a, b = q[:-1], q[1:]
    h = _DIFF * b
    c_bb = (_partials(a, b + h, beta, density, gravity)[1] - d_b) / h
    x = b / a
    diag = c_bb[:-1] + c_bb[1:] * x[1:] ** 2
    off = -c_bb[1:-1] * x[1:-1]
    return np.diag(diag) + np.diag(off, 1) + np.diag(off, -1)


def _inside(q, beta) -> bool:
    return bool(np.all(q[1:] > beta * q[:-1]))


def _backtrack(q, value, step, beta, density, gravity):
    """(found, q, z_N) after Newton's ``step`` halved until z_N does not grow beyond
    rounding and the stages stay inside the relaxed set (at most :data:`_MAX_HALVINGS`)."""
    for _ in range(_MAX_HALVINGS):
        trial = q.copy()
        trial[1:-1] += step
        if _inside(trial, beta):
            v = float(np.sum(_costs(trial[:-1], trial[1:], beta, density, gravity)))
            if v <= value + _ROUNDING * abs(value):
                return True, trial, v
        step = 0.5 * step
    return False, q, value


def _flat_step(q, value, step, bound, beta, density, gravity):
    """(found, q, z_N) after Newton's whole ``step`` where its predicted decrease is below
    z_N's rounding: z_N cannot judge it there, the exact gradient can, so the step is
    taken where it stays inside the relaxed set and lowers the gradient bound ``bound``."""
    trial = q.copy()
    trial[1:-1] += step
    if not _inside(trial, beta):
        return False, q, value
    grad = _gradient(trial, beta, density, gravity)[0]
    if q[0] * float(np.sum(np.abs(grad[1:-1]))) >= bound:
        return False, q, value
    return True, trial, float(np.sum(_costs(trial[:-1], trial[1:], beta, density, gravity)))


def relaxed_altitude(problem, n, q0=None, start=None) -> RelaxedAltitude | None:
    """The relaxed minimum of z_N of ``n`` load-limited stages from ``q0`` (default the
    problem's) to q_F, with its lower bound; None where no stage sequence reaches q_F
    from the start (equal ratios, or ``start``: q_DR1 .. q_DR(N-1)) inside the relaxed
    set, or where the bound does not hold (dz/dq_DRN > 0).

    Newton's method with backtracking on a convex function (where a step's predicted
    decrease is below z_N's rounding, the gradient bound judges it), at most
    :data:`MAX_ITER` iterations; ``converged`` says whether the gradient bound reached
    :data:`TOLERANCE` (the lower bound holds either way).
    """
    p = problem
    q0 = float(p.deployment_q if q0 is None else q0)
    beta = np.array([p.weight * x / p.design_limit_load for x in p.shock_factors(n)])
    rho, g = p.density, p.gravity
    if start is None:
        ratio = (p.final_q / q0) ** (1.0 / n)
        start = q0 * ratio ** np.arange(1, n)
    q = np.concatenate(([q0], np.asarray(start, dtype=float), [p.final_q]))
    if not _inside(q, beta):
        return None
    value = float(np.sum(_costs(q[:-1], q[1:], beta, rho, g)))
    converged, iterations = False, 0
    for iterations in range(MAX_ITER):
        grad, d_b = _gradient(q, beta, rho, g)
        bound = q0 * float(np.sum(np.abs(grad[1:-1])))
        if bound <= TOLERANCE * abs(value):
            converged = True
            break
        if n == 1:
            break
        step = np.linalg.solve(_hessian(q, d_b, beta, rho, g), -grad[1:-1])
        if -float(grad[1:-1] @ step) <= _FLAT * abs(value):
            found, q, value = _flat_step(q, value, step, bound, beta, rho, g)
        else:
            found, q, value = _backtrack(q, value, step, beta, rho, g)
        if not found:
            break
    grad = _gradient(q, beta, rho, g)[0]
    if n == 1:
        converged = True
    if grad[-1] > 0.0:
        return None
    # a feasible design's q_DRn lies in (0, q_0]: |q_n - q*_n| <= max(q_0, q*_n)
    lower = value - max(q0, float(np.max(q))) * float(np.sum(np.abs(grad[1:-1])))
    alphas = staging.alpha_from_q(q[:-1], beta * q[:-1], q[1:])
    return RelaxedAltitude(value=value, lower=lower, q_disreef=tuple(float(x) for x in q[1:]),
                           alphas=tuple(float(a) for a in alphas), dz_dq0=float(grad[0]),
                           converged=converged, iterations=iterations)
