"""The 1976 U.S. Standard Atmosphere, 0 to 86 km, in the report's units.

One implementation serves floats, numpy arrays and CasADi symbols: every layer's
formula is evaluated on the altitude clipped into that layer and the right one is
selected with :func:`recopt.core.backend.where`, so there is no Python branching on a
symbol. On numbers the layers above the highest altitude given are left out: they would
not be selected; for a symbol whose values stay below a known altitude, ``layers`` (see
:func:`layers_to`) leaves out the layers above it. Altitudes are geometric, in feet; the
layer table is in geopotential metres (U.S. Standard Atmosphere, 1976, NOAA-S/T 76-1562,
Table 4).
"""

from __future__ import annotations

import math

import numpy as np

from recopt.core.backend import exp, fmax, fmin, is_symbolic, sqrt, where

__all__ = [
    "temperature",
    "pressure",
    "density",
    "speed_of_sound",
    "mean_density",
    "layers_to",
    "ALTITUDE_RANGE",
    "FT",
    "SLUG_PER_FT3",
]

FT = 0.3048  #: metres per foot (exact)
SLUG_PER_FT3 = 515.378818  #: kg/m^3 per slug/ft^3
PSF = 47.88025898  #: Pa per lbf/ft^2

_G0 = 9.80665  # m/s^2
_R_STAR = 8.31432  # J/(mol K), the 1976 value
_M0 = 0.0289644  # kg/mol
_R = _R_STAR / _M0  # J/(kg K)
_GAMMA = 1.4
#: the geometric altitudes [ft] the tables cover (-5 to 86 km, rounded inward): outside,
#: a layer's formula is extrapolated and soon overflows
ALTITUDE_RANGE = (-16000.0, 282000.0)
_EARTH_RADIUS = 6356766.0  # m, for geopotential altitude

# base geopotential altitude [m], lapse rate [K/m]
_LAYERS = (
    (0.0, -0.0065),
    (11000.0, 0.0),
    (20000.0, 0.0010),
    (32000.0, 0.0028),
    (47000.0, 0.0),
    (51000.0, -0.0028),
    (71000.0, -0.0020),
    (84852.0, None),
)


def _bases():
    """Base temperature and pressure of each layer, from the sea-level values."""
    temps, pressures = [288.15], [101325.0]
    for (h0, lapse), (h1, _) in zip(_LAYERS[:-1], _LAYERS[1:]):
        t0, p0 = temps[-1], pressures[-1]
        t1 = t0 + lapse * (h1 - h0)
        if lapse == 0.0:
            p1 = p0 * math.exp(-_G0 * (h1 - h0) / (_R * t0))
        else:
            p1 = p0 * (t0 / t1) ** (_G0 / (_R * lapse))
        temps.append(t1)
        pressures.append(p1)
    return temps, pressures


_T_BASE, _P_BASE = _bases()


def _geopotential_m(altitude_ft):
    z = altitude_ft * FT
    return _EARTH_RADIUS * z / (_EARTH_RADIUS + z)


def layers_to(altitude_ft) -> int:
    """How many layers, from the lowest, reach up to a geometric altitude [ft] (a number)."""
    h = _geopotential_m(float(altitude_ft))
    return 1 + sum(h >= h0 for h0, _ in _LAYERS[1:-1])


def _layer_values(altitude_ft, with_pressure=True, layers=None):
    """Temperature [K] and pressure [Pa] (None unless ``with_pressure``) at a geometric
    altitude [ft], from the lowest ``layers`` layers (all by default)."""
    h = _geopotential_m(altitude_ft)
    temp = pres = None
    n = len(_LAYERS) - 1
    numeric = not is_symbolic(h)
    for i in range(n):
        h0, lapse = _LAYERS[i]
        if i > 0 and (layers is not None and i >= layers
                      or numeric and not np.any(h >= h0)):
            break
        top = _LAYERS[i + 1][0]
        # clip into the layer (the first may extend below 0, the last above its top)
        hc = h
        if i > 0:
            hc = fmax(hc, h0)
        if i < n - 1:
            hc = fmin(hc, top)
        t = _T_BASE[i] + lapse * (hc - h0)
        p = _layer_pressure(i, hc, t) if with_pressure else None
        if temp is None:
            temp, pres = t, p
        else:
            temp = where(h >= h0, t, temp)
            if with_pressure:
                pres = where(h >= h0, p, pres)
    return temp, pres


def _layer_pressure(i, hc, t):
    """Pressure [Pa] in layer ``i`` at geopotential altitude ``hc`` [m] with temperature
    ``t`` [K] (hydrostatic, isothermal or constant lapse rate)."""
    h0, lapse = _LAYERS[i]
    t_b, p_b = _T_BASE[i], _P_BASE[i]
    if lapse == 0.0:
        return p_b * exp(-_G0 * (hc - h0) / (_R * t_b))
    return p_b * (t_b / t) ** (_G0 / (_R * lapse))


def temperature(altitude):
    """Air temperature.

    Parameters
    ----------
    altitude : float, array or CasADi symbol
        Geometric altitude. [ft]

    Returns
    -------
    Temperature. [K]
    """
    return _layer_values(altitude, with_pressure=False)[0]


def pressure(altitude):
    """Static pressure at a geometric altitude [ft], in [lbf/ft^2]."""
    return _layer_values(altitude)[1] / PSF


def density(altitude, layers=None):
    """Air density at a geometric altitude [ft], in [slug/ft^3].

    ``layers``: evaluate only the lowest layers, so many (:func:`layers_to`), for altitudes
    known to stay below the top of the last of them (default: every layer).
    """
    t, p = _layer_values(altitude, layers=layers)
    return p / (_R * t) / SLUG_PER_FT3


def speed_of_sound(altitude):
    """Speed of sound at a geometric altitude [ft], in [ft/s]."""
    t = _layer_values(altitude, with_pressure=False)[0]
    return sqrt(_GAMMA * _R * t) / FT


def mean_density(altitude_0, altitude_f):
    """Mean of the standard densities at two altitudes [ft], in [slug/ft^3].

    Notes
    -----
    The report's design density, rho = (rho_0 + rho_F) / 2 (Sec. IV, every example).
    """
    return 0.5 * (density(altitude_0) + density(altitude_f))
