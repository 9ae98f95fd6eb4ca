"""A stage cut mid-fill whose fill share sits at its least (docs/trajectory.md, "Long fills").

The share sigma_end of a fill that a stage cut mid-fill flies is bounded below by
MIN_FILL_SHARE. With t_f = n D / V and D the diameter of the stage's own drag area, a larger
canopy released earlier in its fill grows faster in ft^2/s, so on a very long fill the bound,
not the problem, can end the search: the crew escape at ``--fill-constant 10000`` answered
1,011.4 psf with both shares at 0.001 and its loads 31 % and 60 % under DLL, while the
N = 3,000 optimum's hardware with its drag areas scaled by (10000 / 3000)^2 (the same growth
in ft^2/s) flies 1,514.5 psf within every limit at shares of 2e-4 and 7e-4. Such an answer
is now qualified (``structures["least_share"]`` and its message) instead of passed as the
optimum.
"""

from __future__ import annotations

import pytest
from test_midfill_structures import _reflown, _violations

from helpers import problem
from recopt.trajopt import optimize_trajectory


@pytest.mark.slow  # three trajectory NLPs with fills, built and solved
def test_an_answer_held_by_the_least_fill_share_says_so_and_is_beaten_by_hardware_past_it():
    r = optimize_trajectory(problem("crew_escape"), "q0", fill_constant=10000, check=False)
    assert r.success, r.message
    assert r.structures["cut_mid_fill"] == [1, 2], r.structures
    assert r.structures["least_share"] == [1, 2], r.structures
    assert ("stages 1, 2 end at the least share of their fills the optimizer flies "
            "(sigma_end = 0.001)") in str(r.message), r.message
    assert r.to_dict()["structures"]["least_share"] == [1, 2]
    # the independent evidence that the bound, not the limits, holds the answer: the
    # N = 3,000 optimum's hardware, every drag area scaled by (10000 / 3000)^2 (t_f grows
    # as n sqrt(S): the same ft^2/s), flown by recopt.simulate at N = 10,000
    r3 = optimize_trajectory(problem("crew_escape"), "q0", fill_constant=3000, check=False)
    assert r3.success and r3.structures["least_share"] == [], r3.structures
    scale = (10000 / 3000) ** 2
    r3.drag_areas = [a * scale for a in r3.drag_areas]
    r3.q0 = r3.q0 * (1 - 1e-3)  # q0 0.1 % below the N = 3,000 optimum's, whose loads bind
    p, sim = _reflown("crew_escape", r3, 10000)
    assert _violations(p, r3, sim) == []
    assert r3.q0 > 1.4 * r.q0, f"expected the scaled hardware's {r3.q0:.6g} psf well above " \
                               f"the bounded answer's {r.q0:.6g} psf"
