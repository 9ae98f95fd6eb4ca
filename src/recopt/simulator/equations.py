"""The planar point-mass equations as a right-hand side and Jacobian for SciPy's
integrators (:func:`point_mass_equations`): the simulator's own equations
(:func:`recopt.core.dynamics.rates`), for a check by an independent integrator."""

from __future__ import annotations

from recopt.core import dynamics

__all__ = ["point_mass_equations"]

_DH = 1.0  # finite-difference step of d rho / dh [ft]


def _drho_dh(rho_of, h):
    """d rho / dh [slug/ft^4] by a central difference over +-_DH (0 for constant density)."""
    return (rho_of(h + _DH) - rho_of(h - _DH)) / (2.0 * _DH)


def _equations(area_fn, payload, g, weight, rho_of, vertical=False):
    """Right-hand side and Jacobian of :func:`recopt.core.dynamics.rates` for scipy's LSODA.

    The Jacobian is analytic except d rho / dh, a central difference over +-1 ft of
    the density model (0 for constant density).
    """
    rates, jacobian = dynamics.rates, dynamics.rates_jacobian

    def rhs(t, y):
        return rates(y[1], y[2], y[3], area_fn(t) + payload, rho_of(y[1]), weight, g,
                     vertical=vertical)

    def jac(t, y):
        h = y[1]
        return jacobian(h, y[2], y[3], area_fn(t) + payload, rho_of(h), _drho_dh(rho_of, h),
                        weight, g, vertical=vertical)

    return rhs, jac


def point_mass_equations(area_fn, payload_drag_area, gravity, weight, density_of,
                         vertical=False):
    """Right-hand side and Jacobian of the simulator's planar point-mass equations.

    Parameters
    ----------
    area_fn : callable
        Canopy drag area at time t [ft^2].
    payload_drag_area : float
        (C_D S)_M/S [ft^2].
    gravity : float
        g. [ft/s^2]
    weight : float
        W_T. [lbf]
    density_of : callable
        rho [slug/ft^3] at altitude h [ft].
    vertical : bool
        Keep the flight vertical exactly (gamma = 90 deg).

    Returns
    -------
    (rhs, jac)
        Functions of (t, y) with y = (x [ft], h [ft], V [ft/s], gamma [rad]), for
        ``scipy.integrate.odeint(..., tfirst=True)``.
    """
    return _equations(area_fn, payload_drag_area, gravity, weight, density_of, vertical)
