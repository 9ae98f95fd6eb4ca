"""The vertical fill integrated as a linear ODE by Chebyshev collocation, many at once.

In vertical flight at constant density the speed equation of
:func:`recopt.core.dynamics.rates` is a Riccati equation, dV/dt = g - kappa(t) V^2 with
kappa = g rho (C_D S)(t) / (2 W_T). With w = 1/V = v/u it becomes the linear system
du/dt = g v, dv/dt = kappa(t) u (u(0) = 1, v(0) = 1/V0): without gravity u = 1 and
v is Pflanz's closed form, with gravity the coupling is weak (g t_f / V is a few per
cent). A linear system on Chebyshev-Lobatto points is one linear solve per inflation,
so every stage of a design is solved in one batched call, and the interpolant gives
the state anywhere in the inflation (the peak force, where q reaches a disreef q).
g and kappa are read from :func:`~recopt.core.dynamics.rates` itself (its dV/dt at
V = 0 and V = 1), so the physics is the simulator's, not restated.

Time is t = T sigma^p on sigma in [0, 1]: the drag area grows as tau^j, whose
derivatives are unbounded at tau = 0 for a non-integer j; with an integer p such that
p (j + 1) - 1 >= 4 every coefficient of the system is smooth enough in sigma for the
interpolant to converge to rounding error with :data:`NODES` points.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from recopt.core import dynamics

NODES = 24  #: Chebyshev-Lobatto points per inflation
FINE = 129  #: uniform samples of sigma searched for the peak and the crossings


@functools.lru_cache(maxsize=None)
def _basis():
    """(nodes, integration matrix, barycentric weights, fine grid, fine interpolation).

    ``C @ f`` is the integral from 0 to each node of the interpolant of ``f`` (values
    at the nodes); ``B @ f`` the interpolant at the uniform fine grid.
    """
    from numpy.polynomial import chebyshev as cheb

    m = NODES
    x = -np.cos(np.pi * np.arange(m) / (m - 1))
    vander_inv = np.linalg.inv(cheb.chebvander(x, m - 1))
    integral = np.column_stack([cheb.chebval(x, cheb.chebint(np.eye(m)[k], lbnd=-1.0))
                                for k in range(m)])
    nodes = 0.5 * (x + 1.0)
    c = 0.5 * integral @ vander_inv
    weights = (-1.0) ** np.arange(m)
    weights[0] *= 0.5
    weights[-1] *= 0.5
    fine = np.linspace(0.0, 1.0, FINE)
    b = _barycentric_matrix(fine, nodes, weights)
    return nodes, c, weights, fine, b


#: V = 0 and V = 1 [ft/s], broadcast against a drag area (dV/dt there gives g and g - kappa)
_REST_AND_ONE = np.array([0.0, 1.0])


@functools.lru_cache(maxsize=None)
def _identity():
    return np.eye(NODES)


def _barycentric_matrix(points, nodes, weights):
    diff = points[:, None] - nodes[None, :]
    exact = diff == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = weights[None, :] / diff
    terms = np.where(exact.any(axis=1, keepdims=True), exact.astype(float), terms)
    return terms / terms.sum(axis=1, keepdims=True)


def interpolate(values, sigma):
    """The interpolants of ``values`` (..., NODES) at one ``sigma`` each (...)."""
    nodes, _, weights, _, _ = _basis()
    sigma = np.asarray(sigma, dtype=float)
    diff = sigma[..., None] - nodes
    hit = diff == 0.0
    with np.errstate(divide="ignore", invalid="ignore"):
        terms = weights / diff
    terms = np.where(hit.any(axis=-1, keepdims=True), hit.astype(float), terms)
    return (terms * values).sum(axis=-1) / terms.sum(axis=-1)


def _powers(exponents):
    """:func:`power_for` of every exponent (array; the result is shared, read-only)."""
    return _powers_of(tuple(np.asarray(exponents, dtype=float).tolist()))


@functools.lru_cache(maxsize=256)
def _powers_of(exponents):
    # a design's stages share a handful of exponent tuples, met again at every iteration
    j = np.array(exponents)
    integer = j == np.round(j)
    power = np.ones_like(j) if integer.all() else \
        np.where(integer, 1.0, np.maximum(2.0, np.ceil(5.0 / (j + 1.0))))
    power.flags.writeable = False
    return power


def power_for(exponent):
    """The integer p of t = T sigma^p that makes a tau^j growth smooth in sigma."""
    j = float(exponent)
    if j == round(j):
        return 1
    return max(2, math.ceil(5.0 / (j + 1.0)))


class Pieces:
    """Inflation pieces solved together: drag area S_a + (S_b - S_a) tau^e over T.

    Parameters
    ----------
    duration : array (K,)
        T of each piece [s] (> 0).
    start_area, end_area : array (K,)
        Canopy drag area S_a at its start and S_b at its end [ft^2].
    exponent : array (K,)
        e of the growth in tau = t / T [-].
    speed, altitude : array (K,)
        V [ft/s] and h [ft] at the start.
    weight, gravity, density, payload_drag_area : float
        W_T [lbf], g [ft/s^2], rho [slug/ft^3], (C_D S)_M/S [ft^2].

    Attributes
    ----------
    u, v, h : arrays (K, NODES)
        The linear system's solution and the altitude [ft] at the nodes; V = u / v.
    """

    def __init__(self, duration, start_area, end_area, exponent, speed, altitude, *, weight,
                 gravity, density, payload_drag_area):
        nodes, c, _, _, _ = _basis()
        self.duration = np.asarray(duration, dtype=float)
        self.start_area = np.asarray(start_area, dtype=float)
        self.end_area = np.asarray(end_area, dtype=float)
        self.exponent = np.asarray(exponent, dtype=float)
        self.power = _powers(self.exponent)
        self.payload, self.density = float(payload_drag_area), float(density)
        self.weight, self.gravity = float(weight), float(gravity)
        self._shape = self.power * self.exponent
        self._linear = bool((self._shape == 1.0).all())
        p = self.power[:, None]
        g_term, kappa = self._coefficients(self._area(nodes[None, :]))
        # dt/d sigma at the nodes (T p sigma^(p-1); T where p = 1 everywhere)
        t_scale = self.duration[:, None]
        if (self.power != 1.0).any():
            t_scale = t_scale * (p * nodes ** (p - 1.0))
        gain_u, gain_v = t_scale * g_term, t_scale * kappa  # u = 1 + C (a v), v = w0 + C (b u)
        w0 = 1.0 / np.asarray(speed, dtype=float)
        rhs = 1.0 + w0[:, None] * (gain_u @ c.T)
        system = _identity() - (c * gain_u[:, None, :]) @ (c * gain_v[:, None, :])
        self.u = np.linalg.solve(system, rhs[..., None])[..., 0]
        self.v = w0[:, None] + (gain_v * self.u) @ c.T
        self._altitude, self._t_scale = np.asarray(altitude, dtype=float), t_scale
        self._h = self._speed = self._q_range = None

    @property
    def h(self):
        """Altitude [ft] at the nodes (K, NODES), integrated once when first asked for."""
        if self._h is None:
            _, c, _, _, _ = _basis()
            self._h = self._altitude[:, None] - (self._t_scale * self.u / self.v) @ c.T
        return self._h

    @property
    def end_height(self):
        """Altitude change [ft] over each piece (K,): the last node of :attr:`h`."""
        if self._h is not None:
            return self._h[:, -1] - self._altitude
        _, c, _, _, _ = _basis()
        return -(self._t_scale * self.u / self.v) @ c[-1]

    def _coefficients(self, area):
        """g and kappa of dV/dt = g - kappa V^2, from the simulator's equations."""
        speeds = _REST_AND_ONE.reshape((2,) + (1,) * np.ndim(area))
        rate = dynamics.rates(0.0, speeds, 0.5 * math.pi, area + self.payload,
                              self.density, self.weight, self.gravity, vertical=True)[2]
        return rate[0], rate[0] - rate[1]

    def _area(self, sigma):
        """Canopy drag area at ``sigma`` (K, n) [ft^2]."""
        grow = sigma if self._linear else sigma ** self._shape[:, None]
        a = self.start_area[:, None]
        return a + (self.end_area[:, None] - a) * grow

    def area_of(self, row, sigma):
        """Canopy drag area of piece ``row`` at ``sigma`` [ft^2]."""
        grow = sigma ** float(self.power[row] * self.exponent[row])
        a = float(self.start_area[row])
        return a + (float(self.end_area[row]) - a) * grow

    def state_of(self, row, sigma):
        """(speed [ft/s], altitude change [ft]) of piece ``row`` at ``sigma``."""
        u, v = interpolate(self.u[row], sigma), interpolate(self.v[row], sigma)
        return float(u / v), float(interpolate(self.h[row], sigma))

    def _fine_speed(self):
        """V [ft/s] of every piece on the fine grid (K, FINE), computed once."""
        if self._speed is None:
            _, _, _, _, b = _basis()
            self._speed = (self.u @ b.T) / (self.v @ b.T)
        return self._speed

    def peaks(self):
        """Largest q (S + P) of each piece: (load, canopy q S, time) arrays (K,).

        The fine grid's largest sample, refined on the interval beside it where the
        force's slope (from the ODE) changes sign, by the cubic through the force and its
        slope at both ends; the refined point is evaluated on the interpolant.
        """
        _, _, _, fine, _ = _basis()
        rows = np.arange(len(self.duration))
        speed = self._fine_speed()
        area = self._area(fine[None, :])
        q = 0.5 * self.density * speed**2
        force = q * (area + self.payload)
        i = np.argmax(force, axis=1)
        load, canopy, sigma = force[rows, i], q[rows, i] * area[rows, i], fine[i]
        inside = np.flatnonzero((i > 0) & (i < FINE - 1))
        if inside.size:
            k, ik = inside, i[inside]
            lo = np.where(self._slope(k, ik, speed, area) >= 0.0, ik, ik - 1)
            s_star = _cubic_max(fine[lo], fine[lo + 1], force[k, lo], force[k, lo + 1],
                                self._slope(k, lo, speed, area),
                                self._slope(k, lo + 1, speed, area))
            u, v = interpolate(self.u[k], s_star), interpolate(self.v[k], s_star)
            grow = s_star ** (self.power[k] * self.exponent[k])
            a_star = self.start_area[k] + (self.end_area[k] - self.start_area[k]) * grow
            q_star = 0.5 * self.density * (u / v) ** 2
            f_star = q_star * (a_star + self.payload)
            better = f_star > load[k]
            load[k] = np.where(better, f_star, load[k])
            canopy[k] = np.where(better, q_star * a_star, canopy[k])
            sigma[k] = np.where(better, s_star, sigma[k])
        return load, canopy, self.duration * sigma**self.power

    def _slope(self, k, index, speed, area):
        """d/d sigma of q (S + P) of pieces ``k`` at fine samples ``index``."""
        _, _, _, fine, _ = _basis()
        s = fine[index]
        p, e = self.power[k], self.exponent[k]
        a = area[k, index]
        g_term, kappa = self._coefficients(a)
        v = speed[k, index]
        dw = self.duration[k] * p * s ** (p - 1.0) * (kappa - g_term / (v * v))  # d(1/V)
        with np.errstate(divide="ignore", invalid="ignore"):
            da = (self.end_area[k] - self.start_area[k]) * p * e * s ** (p * e - 1.0)
        # q (S + P) = rho (S + P) / (2 w^2), w = 1 / V
        return 0.5 * self.density * (da * v * v - 2.0 * (a + self.payload) * v**3 * dw)

    def crossing(self, row, q_target, falls):
        """First sigma of piece ``row`` where q reaches ``q_target``, or None.

        ``falls``: reached when q <= q_target (else q >= q_target).
        """
        _, _, _, fine, _ = _basis()
        if self._q_range is None:  # every row's smallest and largest q on the fine grid
            q = 0.5 * self.density * self._fine_speed() ** 2
            self._q_range = (q.min(axis=1).tolist(), q.max(axis=1).tolist())
        if (self._q_range[0][row] > q_target) if falls else (self._q_range[1][row] < q_target):
            return None
        speed = self._fine_speed()[row]
        sign = 1.0 if falls else -1.0
        hit = np.flatnonzero(sign * (0.5 * self.density * speed**2 - q_target) <= 0.0)
        if hit.size == 0:  # no sample reaches it (a q that is not a number never does)
            return None
        i = int(hit[0])
        if i == 0:
            return 0.0
        v_target = math.sqrt(2.0 * q_target / self.density)
        lo, hi = float(fine[i - 1]), float(fine[i])
        for _ in range(60):  # bisection on the interpolant, to the last bit of sigma
            mid = 0.5 * (lo + hi)
            if mid <= lo or mid >= hi:
                break
            if sign * (self.state_of(row, mid)[0] - v_target) <= 0.0:
                hi = mid
            else:
                lo = mid
        return hi


def _cubic_max(s0, s1, f0, f1, d0, d1):
    """sigma of the largest value on [s0, s1] of the cubic with these ends and slopes.

    Arrays: one interval each. The cubic is f0 + h d0 x + b2 x^2 + b3 x^3 on x in [0, 1].
    """
    h = s1 - s0
    b2 = 3.0 * (f1 - f0) - h * (2.0 * d0 + d1)
    b3 = h * (d0 + d1) - 2.0 * (f1 - f0)
    qa, qb, qc = 3.0 * b3, 2.0 * b2, h * d0
    with np.errstate(divide="ignore", invalid="ignore"):
        root = np.sqrt(np.maximum(qb * qb - 4.0 * qa * qc, 0.0))
        # the stable quadratic formula; the linear root where qa vanishes
        t = -0.5 * (qb + np.copysign(root, qb))
        x1 = np.where(qa != 0.0, t / qa, np.where(qb != 0.0, -qc / qb, 0.0))
        x2 = np.where(t != 0.0, qc / t, 0.0)
    candidates = np.stack([np.zeros_like(h), np.ones_like(h), x1, x2])
    candidates = np.where(np.isfinite(candidates) & (candidates >= 0.0) & (candidates <= 1.0),
                          candidates, 0.0)
    value = f0 + h * d0 * candidates + b2 * candidates**2 + b3 * candidates**3
    best = candidates[np.argmax(value, axis=0), np.arange(np.size(h))]
    return s0 + h * best
