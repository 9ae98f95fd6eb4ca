"""A dispersed dive angle past vertical is mirrored (180 - theta), not clamped at 90 deg.

A dive at theta > 90 is the dive at 180 - theta flown the other way: the same sin(theta),
so the same descent and q history in the point-mass model without wind. Clamped at 90, a
normal scatter about a vertical nominal put half of its draws exactly on the vertical, and
the flights' mean 90 - theta was sigma / sqrt(2 pi) instead of the folded normal's
sigma sqrt(2 / pi).
"""

import math

import numpy as np

from helpers import problem
from recopt import design
from recopt.montecarlo.dispersions import read_dispersions
from recopt.montecarlo.flight import nominal_from_design
from recopt.montecarlo.sampling import draw

SIGMA = 5.0  # deg
COUNT = 20_000


def test_a_scatter_about_the_vertical_is_folded_at_90_deg():
    nominal = nominal_from_design(design(problem("rpv_class1_affdl")), model="trajectory",
                                  dive_angle=90.0)
    theta = draw(nominal, read_dispersions({"dive_angle": f"{SIGMA} deg"}), seed=0, chunk=0,
                 count=COUNT)["dive_angle"]
    assert theta.max() <= 90.0
    assert np.count_nonzero(theta == 90.0) == 0  # clamped: about half of them
    # the folded (half-)normal's mean, sigma sqrt(2/pi) = 3.99 deg; its standard error
    # sigma sqrt(1 - 2/pi) / sqrt(COUNT) = 0.021 deg, so 5 of them: 0.11 deg
    mean = float(np.mean(90.0 - theta))
    assert abs(mean - SIGMA * math.sqrt(2 / math.pi)) < 5 * SIGMA * math.sqrt(
        1 - 2 / math.pi) / math.sqrt(COUNT)
