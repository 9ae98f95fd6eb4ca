"""Pflanz's closed-form opening-load factor X1(A, j) (Knacke NWC TP 6575, Sec. 5).

Under Pflanz's assumptions (no gravity, constant density, drag area growing from zero
as (t/t_f)^j) the deceleration integrates in closed form,
1/V = 1/V0 + rho S_n t_f tau^(j+1) / (2 m (j + 1)); it is shown beside every
integrated load so a user can see which regime each stage is in.
"""

from __future__ import annotations

import math

import numpy as np


def pflanz_x1(ballistic_parameter, exponent):
    """Pflanz's opening-load factor X1(A, j) for drag area growing as (t/t_f)^j [-].

    Parameters
    ----------
    ballistic_parameter : float or array
        A = 2 m / (rho S V t_f). [-]
    exponent : float
        j. [-]

    Notes
    -----
    Without gravity, at constant density and with S = S_n (t/t_f)^j from zero,
    V0/V = 1 + tau^(j+1) / (A (j + 1)), so F / (q0 S_n) = tau^j (V/V0)^2. Its
    maximum lies at tau*^(j+1) = j (j + 1) A / (j + 2) where that is below 1, with
    X1 = tau*^j ((j + 2) / (2 j + 2))^2; otherwise at the end of the fill,
    X1 = (1 + 1 / (A (j + 1)))^-2 (Pflanz's method, Knacke NWC TP 6575 Sec. 5).
    """
    # a float, as every stage of a report gives, skips numpy's ndim (its cost is most of
    # the call's)
    if type(ballistic_parameter) is not float and np.ndim(ballistic_parameter):
        a = np.asarray(ballistic_parameter, dtype=float)
        return np.array([pflanz_x1(v, exponent) for v in a.ravel().tolist()]).reshape(a.shape)
    a, j = float(ballistic_parameter), float(exponent)
    if not a >= 0.0:  # no ballistic parameter below 0 (nor NaN) has an X1
        return math.nan
    inner = j * (j + 1.0) * a / (j + 2.0)
    if inner < 1.0:
        return math.pow(inner, 1.0 / (j + 1.0)) ** j * ((j + 2.0) / (2.0 * j + 2.0)) ** 2
    return (1.0 + 1.0 / (a * (j + 1.0))) ** -2
