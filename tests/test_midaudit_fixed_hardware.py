"""Hardware held fixed (``--free q0``) whose cutters fire during long fills
(docs/trajectory.md, "Long fills").

The solve of fixed hardware started in the structure with every fill complete, flying each
fill whole: the crew escape's own N = 3,000 optimum (objective q0, 1,516.01 psf; fills of
69 s and 142 s, stages of 0.18 s and 1.15 s) held fixed made that start outlast the flight,
IPOPT stopped at its first iterate (Invalid_Number_Detected), and ``--free q0`` answered
``not_converged`` for hardware that flies 1,516 psf within every limit. Fixed hardware now
starts in the structure its own flight has.
"""

from __future__ import annotations

import pytest
from test_midfill_structures import _reflown, _violations

from helpers import problem
from recopt.trajopt import FEASIBILITY_RTOL, optimize_trajectory

#: the crew escape's optimum at --fill-constant 3000, objective q0 (optimize_trajectory,
#: check=False, at 4ab815a): the hardware held fixed here and the q0 it reached [ft^2, s, psf]
CREW_3000 = {"drag_areas": [297.6277136254857, 992.0923782859985],
             "cutter_times": [0.1816289293305518], "q0": 1516.014251989902}


@pytest.mark.slow  # a trajectory NLP with fills, built and solved
def test_fixed_hardware_cut_mid_fill_by_a_long_fill_finds_its_largest_q0():
    p = problem("crew_escape", [f"design.drag_areas={CREW_3000['drag_areas']}",
                                f"design.cutter_times={CREW_3000['cutter_times']}"])
    r = optimize_trajectory(p, "q0", free="q0", fill_constant=3000, check=False)
    assert r.success, r.message
    assert r.structures["cut_mid_fill"] == [1, 2], r.structures
    assert r.drag_areas == CREW_3000["drag_areas"]
    assert r.cutter_times == CREW_3000["cutter_times"]
    # the free-hardware optimum's q0 is feasible for its own hardware: the largest q0 of
    # that hardware is at least it, within the re-flight's feasibility tolerance
    assert r.q0 >= CREW_3000["q0"] * (1 - FEASIBILITY_RTOL), \
        f"expected q0 >= {CREW_3000['q0']} psf within {FEASIBILITY_RTOL:g}, got {r.q0:.10g}"
    q, sim = _reflown("crew_escape", r, 3000)
    assert _violations(q, r, sim) == []
