"""A trajectory answer held by the fill model's rule says so.

The fill model fires a reefed stage's cutter only on a full canopy and ends the flight at q_F
only after the last fill (docs/trajectory.md, "Long fills"). Measured by the fillbound
helper: on the crew escape with ``--fill-constant 300`` (objective q0) every stage's fill lasts
its whole stage and the optimizer answers 962.3 psf, while hardware whose cutters fire during
their fills flies 1,371.6 psf within every limit (recopt.simulate); on the RPV the same fill
constant gives "infeasible", although the simulator flies hardware at 147.5 psf that meets
every limit. Neither answer may claim more than the rule allows.
"""

import pytest

from helpers import problem
from recopt.trajopt import optimize_trajectory


@pytest.mark.slow  # a trajectory NLP with fills, built and solved
def test_an_optimum_whose_fills_last_their_stages_is_qualified():
    r = optimize_trajectory(problem("crew_escape"), "q0", fill_constant=300)
    assert r.success
    fills = [k + 1 for k, s in enumerate(r.stages) if s["fill_time"] >= (1 - 1e-6) * s["dt"]]
    assert fills  # the case the rule binds (fill/stage 1.00 in the helper's table)
    assert "best hardware whose fills complete before their cutters fire" in str(r.message)


@pytest.mark.slow
def test_an_optimum_with_short_fills_is_not_qualified():
    r = optimize_trajectory(problem("crew_escape"), "q0", fill_constant=8)
    assert r.success
    assert all(s["fill_time"] < 0.5 * s["dt"] for s in r.stages)
    assert "fills complete" not in str(r.message)
