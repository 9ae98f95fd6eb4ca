"""Hardware held fixed (``--free q0``) whose flight cuts its fills below the least share a
design may choose (docs/trajectory.md, "Long fills").

A stage cut mid-fill flies the share sigma_end >= MIN_FILL_SHARE (0.001) of its fill. With
the hardware fixed the shares are the flight's, not choices: the crew escape's N = 3,000
optimum with its drag areas scaled by (10,000 / 3,000)^2 (3,307 and 11,023 ft^2, cutter at
0.182 s) flies, at N = 10,000, shares of 2.4e-4 and 7.2e-4, so the NLP could not hold its
own start, IPOPT pushed the shares in from their bound to about 0.01, its RK4 steps
overflowed and ``--free q0`` answered ``not_converged`` with no reason. A share that the
start's flight flies below MIN_FILL_SHARE is now scaled by that share, its least being
MIN_FILL_SHARE of it.
"""

from __future__ import annotations

import pytest
from test_midaudit_fixed_hardware import CREW_3000
from test_midfill_structures import _cut_during_fill, _reflown, _violations

from helpers import problem
from recopt.trajopt import FEASIBILITY_RTOL, optimize_trajectory
from recopt.trajopt.constants import MIN_FILL_SHARE

#: docs/trajectory.md, "Long fills": that hardware flown by recopt.simulate at N = 10,000
#: within every limit at q0 = 0.999 times the N = 3,000 optimum's [psf]
FLOWN_Q0 = CREW_3000["q0"] * (1 - 1e-3)


@pytest.mark.slow  # a trajectory NLP with fills, built and solved
def test_fixed_hardware_whose_shares_fall_below_the_least_finds_its_largest_q0():
    scale = (10000 / 3000) ** 2
    areas = [a * scale for a in CREW_3000["drag_areas"]]
    p = problem("crew_escape", [f"design.drag_areas={areas}",
                                f"design.cutter_times={CREW_3000['cutter_times']}"])
    r = optimize_trajectory(p, "q0", free="q0", fill_constant=10000, check=False)
    assert r.success and r.status == "optimal", r.message
    assert r.structures["cut_mid_fill"] == [1, 2] and r.structures["least_share"] == [], \
        r.structures
    assert r.drag_areas == areas and r.cutter_times == CREW_3000["cutter_times"]
    # hardware that flies FLOWN_Q0 within every limit: its largest q0 is at least that,
    # within the re-flight's feasibility tolerance
    assert r.q0 >= FLOWN_Q0 * (1 - FEASIBILITY_RTOL), \
        f"expected q0 >= {FLOWN_Q0:.6g} psf within {FEASIBILITY_RTOL:g}, got {r.q0:.10g}"
    q, sim = _reflown("crew_escape", r, 10000)
    assert _violations(q, r, sim) == []
    assert _cut_during_fill(sim) == [1, 2]
    shares = [(st.t_end - st.t_start) / st.fill_time for st in sim.stages]  # j = 1: r = 1
    assert max(shares) < MIN_FILL_SHARE, shares
