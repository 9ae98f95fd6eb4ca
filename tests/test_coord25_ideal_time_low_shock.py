"""The ideal time (N -> infinity, Sec. IV.B) where X_S < 1, as computed loads can give.

With payload drag the net force at the load limit is a + b q, b = (C_D S)_M/S (X_S - 1)/X_S:
below X_S = 1 it falls as q grows, and the closed form's arctangent took the square root
of a negative number. `recopt design` of the walkthrough's store with computed loads
(effective X_S 0.57-0.8) printed "t_min = none, z_min = 375 ft (q_F is out of reach)".
"""

import math

import pytest

from recopt.core import staging

# the store's figures with X_S = 0.8 (report units)
Q0, QF, W, DLL, XS, RHO, G, PAYLOAD = 205.0, 12.0, 508.0, 4000.0, 0.8, 0.002276, 32.2, 0.22


def test_the_ideal_time_below_x_s_1_is_the_integral_of_its_deceleration():
    from scipy.integrate import quad

    a = DLL / XS - W
    b = PAYLOAD * (XS - 1.0) / XS

    # dt = W_T du / (g (a + b rho u^2 / 2)), from u_F up to u_0: an independent quadrature
    def seconds_per_speed(u):
        return W / (G * (a + b * RHO * u * u / 2.0))

    expected, _ = quad(seconds_per_speed, math.sqrt(2 * QF / RHO), math.sqrt(2 * Q0 / RHO),
                       epsabs=0.0, epsrel=1e-12)
    t = staging.ideal_time(Q0, QF, W, DLL, XS, RHO, G, PAYLOAD)
    assert t == pytest.approx(expected, rel=1e-9)  # quad's 1e-12 and the closed form's rounding


def test_a_force_that_does_not_hold_the_weight_at_q0_is_unbounded():
    # 4,000 ft^2 of payload drag at X_S = 0.1: a + b q0 = 39,492 - 36,000 x 205 lbf < 0
    assert staging.ideal_time(Q0, QF, W, DLL, 0.1, RHO, G, 4000.0) == math.inf
