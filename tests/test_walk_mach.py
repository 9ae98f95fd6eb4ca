"""Walkthrough: a Mach number the standard atmosphere cannot give is unknown, not 0.

Found flying the RPV with its file's constant density from 1,000,000 ft: the density
does not come from the atmosphere, but the Mach number does (its speed of sound, in
either density model), and outside the tables that is NaN; the stage's largest Mach
number was then max(0.0, NaN) = 0.0, printed as "Mach max 0.000" for a system at
625 ft/s, in the JSON as 0.0, with no warning.
"""

import math
import warnings

from helpers import problem
from recopt import design, simulate


def test_a_flight_outside_the_tables_has_an_unknown_mach_number_and_says_so():
    d = design(problem("rpv_class1", overrides=["deployment.altitude=1e6"]))
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        r = simulate(d)
    assert r.success  # the constant density flies it
    assert math.isnan(r.mach_max) and all(math.isnan(s.mach_max) for s in r.stages)
    assert any("Mach number is unknown" in str(w.message) for w in caught)


def test_inside_the_tables_the_mach_number_is_a_number():
    # reference: V / a at deployment, sqrt(2 q0 / rho) = 625.65 ft/s over the 1976 speed
    # of sound at 10,000 ft, 1,077.4 ft/s (NOAA-S/T 76-1562: 328.39 m/s at 3,048 m); the
    # table's 5 figures bound the ratio to 1e-4 relative
    r = simulate(design(problem("rpv_class1")))
    assert abs(r.mach_max / (625.65 / 1077.4) - 1.0) < 1e-4
