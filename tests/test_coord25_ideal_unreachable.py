"""The ideal altitude loss of a q_F that no design reaches is infinite, without a warning.

Found by tests/test_verdict_property.py (hypothesis seed 25): W_T = DLL = 1 lbf, X_S = 2 and
1 ft^2 of payload drag, from 1 to 0.999 psf. The largest decelerating force at q_F,
a + b q_F = (DLL/X_S - W_T) + (C_D S)_M/S (X_S - 1)/X_S q_F, is -0.0005 lbf (Sec. IV.B and
core.staging), so the ideal's logarithm had the argument 0 and numpy warned of a divide by
zero on the way to the right answer.
"""

import math
import warnings

from recopt.core import staging


def test_an_unreachable_final_q_is_infinite_without_a_numpy_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        z = staging.ideal_altitude_loss(1.0, 0.999, 1.0, 1.0, 2.0, 0.001953125, 32.2, 1.0)
    assert z == math.inf


def test_a_reachable_final_q_keeps_its_closed_form():
    # DLL = 10 lbf: a + b q_F = 4 + 0.4995 > 0; W_T/(rho g b) ln[(a + b q0)/(a + b qF)]
    a, b = 10.0 / 2.0 - 1.0, 1.0 * (2.0 - 1.0) / 2.0
    expected = 1.0 / (0.001953125 * 32.2 * b) * math.log((a + b * 1.0) / (a + b * 0.999))
    z = staging.ideal_altitude_loss(1.0, 0.999, 1.0, 10.0, 2.0, 0.001953125, 32.2, 1.0)
    # the reference's log of a ratio 1 + 1.1e-4 keeps some 12 digits (2.2e-16 / 1.1e-4)
    assert math.isclose(z, expected, rel_tol=1e-10)
