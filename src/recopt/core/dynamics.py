"""Planar point-mass dynamics of a descending recovery system, written once.

The equations of the trajectory simulator (:mod:`recopt.simulator`) and of the
trajectory optimizer (:mod:`recopt.trajopt`): a point mass in a vertical plane over a
flat Earth, no lift, no wind, gravity and drag along the velocity from the canopy's
current drag area plus the payload's. gamma is the flight-path angle below the
horizontal (90 deg = straight down)::

    dx/dt     = V cos(gamma)
    dh/dt     = -V sin(gamma)
    dV/dt     = g sin(gamma) - g D / W_T,   D = q [(C_D S)(t) + (C_D S)_M/S],  q = rho V^2 / 2
    dgamma/dt = g cos(gamma) / V

With gamma = 90 deg, constant rho and a constant drag area these are the report's
Eq. (35), whose solution is Eqs. (43)-(45).

Every function takes plain arithmetic and its elementary functions from
:mod:`recopt.core.backend`, so the same code serves floats, numpy arrays and CasADi
symbols. The density is an argument (a value, not a model): the caller evaluates
:func:`density` (constant, or the 1976 standard atmosphere of
:mod:`recopt.core.atmosphere`) at the current altitude. No units are converted here: every
quantity is in the report's units (ft, s, lbf, slug/ft^3).
"""

from __future__ import annotations

import math

from recopt.core import atmosphere as _atm
from recopt.core.backend import cos, fmax, fmin, sin, sqrt

__all__ = [
    "ATMOSPHERES",
    "DEFAULT_DRAG_COEFFICIENT",
    "dynamic_pressure",
    "density",
    "rates",
    "rates_jacobian",
    "fill_fraction",
    "filling_drag_area",
    "fill_diameter",
    "fill_time",
    "FILL_EXPONENT_RANGE",
]

ATMOSPHERES = ("constant", "standard")  #: density models

#: the exponents j of (t/t_f)^j accepted everywhere: Knacke's tabulated canopies lie in
#: 1/2..6; far below 0.1 the growth is a step in all but name, and sigma^(j-1) of the
#: fill's time transform leaves the floats
FILL_EXPONENT_RANGE = (0.1, 10.0)

#: C_D of the canopy, to turn a drag area into a diameter: the report's existing
#: 100 ft^2 drogue is a 15.3 ft ribbon parachute (Sec. IV.A), C_D0 = 100 / (pi 15.3^2 / 4).
DEFAULT_DRAG_COEFFICIENT = 100.0 / (math.pi * 15.3**2 / 4.0)


def dynamic_pressure(rho, speed):
    """q = rho V^2 / 2 [psf] from the density [slug/ft^3] and the speed [ft/s]."""
    return 0.5 * rho * speed**2


def density(altitude, atmosphere, constant_density, layers=None):
    """Air density of a density model at an altitude.

    Parameters
    ----------
    altitude : float, array or CasADi symbol
        Geometric altitude. [ft]
    atmosphere : {"constant", "standard"}
        "constant": ``constant_density`` everywhere (the report's model); "standard":
        the 1976 U.S. Standard Atmosphere (:func:`recopt.core.atmosphere.density`).
    constant_density : float
        rho of the constant model. [slug/ft^3]
    layers : int, optional
        "standard" only: the standard atmosphere's layers evaluated, from the lowest
        (:func:`recopt.core.atmosphere.layers_to`), for altitudes that stay below the top
        of the last of them (default: every layer).

    Returns
    -------
    Density. [slug/ft^3]
    """
    if atmosphere == "constant":
        if isinstance(altitude, float):
            # not 0 * altitude: an overflowing iterate's infinite altitude would make it NaN
            return constant_density
        return constant_density + 0.0 * altitude  # the shape of an array, a CasADi symbol
    return _atm.density(altitude, layers)


def rates(altitude, speed, flight_path_angle, drag_area, rho, weight, gravity, *,
          vertical=False):
    """Time derivatives of the planar point-mass state.

    Parameters
    ----------
    altitude : float, array or CasADi symbol
        h; enters only through ``rho`` (kept for a uniform signature). [ft]
    speed : float, array or CasADi symbol
        V. [ft/s]
    flight_path_angle : float, array or CasADi symbol
        gamma below the horizontal. [rad]
    drag_area : float, array or CasADi symbol
        Canopy plus payload drag area at this instant, (C_D S)(t) + (C_D S)_M/S. [ft^2]
    rho : float, array or CasADi symbol
        Air density at ``altitude``. [slug/ft^3]
    weight : float
        W_T. [lbf]
    gravity : float
        g. [ft/s^2]
    vertical : bool
        Take sin(gamma) = 1 and cos(gamma) = 0 exactly: cos(pi/2) is 6e-17 in floating
        point, which would make a vertical flight drift downrange.

    Returns
    -------
    tuple
        (dx/dt [ft/s], dh/dt [ft/s], dV/dt [ft/s^2], dgamma/dt [rad/s]).

    Notes
    -----
    The report's Eq. (35) for gamma = 90 deg: dV/dt = g (1 - q (C_D S) / W_T).
    """
    del altitude
    decel = gravity / weight * 0.5 * rho * speed * speed * drag_area  # g q (C_D S) / W_T
    if vertical:
        zero = 0.0 * speed
        return zero, -speed, gravity - decel, zero
    s, c = sin(flight_path_angle), cos(flight_path_angle)
    return speed * c, -speed * s, gravity * s - decel, gravity * c / speed


def rates_jacobian(altitude, speed, flight_path_angle, drag_area, rho, drho_dh, weight,
                   gravity, *, vertical=False):
    """Jacobian of :func:`rates` with respect to the state (x, h, V, gamma).

    Parameters
    ----------
    drho_dh : float
        d rho / dh at ``altitude`` [slug/ft^4] (0 for constant density).

    The other parameters are those of :func:`rates`.

    Returns
    -------
    list of list
        4 x 4 rows d(rate_i)/d(state_j), for floats (the stiff integrator's Dfun).
    """
    del altitude
    dv_dh = -(gravity / weight) * 0.5 * drho_dh * speed * speed * drag_area
    dv_dv = -(gravity / weight) * rho * speed * drag_area
    if vertical:
        return [[0.0, 0.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0],
                [0.0, dv_dh, dv_dv, 0.0], [0.0, 0.0, 0.0, 0.0]]
    s, c = sin(flight_path_angle), cos(flight_path_angle)
    return [
        [0.0, 0.0, c, -speed * s],
        [0.0, 0.0, -s, -speed * c],
        [0.0, dv_dh, dv_dv, gravity * c],
        [0.0, 0.0, -gravity * c / (speed * speed), -gravity * s / speed],
    ]


def fill_fraction(elapsed, fill_time_, exponent):
    """Fraction (t / t_f)^j of the drag-area growth reached after ``elapsed`` [s].

    Clipped to [0, 1]: 0 before the opening, 1 once the canopy has filled.

    Notes
    -----
    The filling model of Recommendation 2 of the report; the step model is t_f -> 0.
    """
    s = fmin(fmax(elapsed / fill_time_, 0.0), 1.0)
    return s**exponent


def filling_drag_area(elapsed, fill_time_, exponent, previous_area, area):
    """Drag area A_prev + (A_n - A_prev) (t / t_f)^j of a filling stage. [ft^2]

    Parameters
    ----------
    elapsed : float or CasADi symbol
        Time since the stage opened. [s]
    fill_time_ : float or CasADi symbol
        t_f of the stage. [s]
    exponent : float
        j. [-]
    previous_area, area : float or CasADi symbol
        Drag area when the stage opens (the previous stage's) and of the stage. [ft^2]
    """
    return previous_area + (area - previous_area) * fill_fraction(elapsed, fill_time_,
                                                                   exponent)


def fill_diameter(drag_area, drag_coefficient=DEFAULT_DRAG_COEFFICIENT):
    """Diameter of a canopy of drag area ``drag_area`` [ft].

    Parameters
    ----------
    drag_area : float, array or CasADi symbol
        Drag area C_D S. [ft^2]
    drag_coefficient : float
        Assumed C_D based on the nominal area. [-]

    Notes
    -----
    D = sqrt(4 C_D S / (pi C_D)): the nominal diameter of the canopy whose full-open
    drag area is ``drag_area``; for a reefed stage the diameter of an equivalent
    canopy with the stage's drag area.
    """
    return sqrt(4.0 * drag_area / (math.pi * drag_coefficient))


def fill_time(fill_constant, diameter, speed):
    """Canopy filling time t_f = n D / V [s].

    Parameters
    ----------
    fill_constant : float
        Fill constant n. [-]
    diameter : float or CasADi symbol
        Canopy (or reefed) diameter D. [ft]
    speed : float or CasADi symbol
        Speed at the start of the stage. [ft/s]

    Notes
    -----
    The usual constant-fill-distance model (Knacke, Parachute Recovery Systems
    Design Manual, NWC TP 6575, Sec. 5); the report's step model is n -> 0.
    """
    return fill_constant * diameter / speed
