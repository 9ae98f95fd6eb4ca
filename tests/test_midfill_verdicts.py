"""The verdicts of a trajectory answer over the structures it tried (docs/trajectory.md,
"Long fills"): which stages end during their fills, and "infeasible" only once every
structure tried is."""

from __future__ import annotations

from types import SimpleNamespace

import pytest

from helpers import problem
from recopt.trajopt import optimize_trajectory
from recopt.trajopt.verdicts import cut_text, structures_tried_verdict


@pytest.mark.parametrize("cut, n, expected", [
    ([1], 3, "the cutter of stage 1 fires during its fill"),
    ([1, 2], 3, "the cutters of stages 1, 2 fire during their fills"),
    ([3], 3, "stage 3 reaches q_F during its fill"),
    ([1, 2], 2, "the cutter of stage 1 fires during its fill and stage 2 reaches q_F during "
                "its fill"),
])
def test_the_message_names_the_stages_cut_mid_fill(cut, n, expected):
    assert cut_text(cut, n) == expected


def _answer(status, message):
    return SimpleNamespace(status=status, message=message, structures={})


def test_infeasible_only_when_every_structure_tried_is():
    first = _answer("infeasible", "no hardware whose fills complete meets every constraint")
    structures_tried_verdict(first, [_answer("infeasible", "nor with stage 1 cut")])
    assert first.status == "infeasible"
    assert str(first.message) == ("no hardware whose fills complete meets every constraint; "
                                  "then infeasible: nor with stage 1 cut")
    first = _answer("infeasible", "no hardware whose fills complete meets every constraint")
    structures_tried_verdict(first, [_answer("not_converged", "IPOPT: Maximum_Iterations")])
    assert first.status == "not_converged"
    assert str(first.message).endswith("so whether any structure meets the limits is not "
                                       "settled"), first.message


@pytest.mark.slow  # two trajectory NLPs with fills, built and solved
def test_the_rpv_at_fill_constant_1000_is_infeasible_after_the_structures_tried():
    # docs/trajectory.md, "Long fills": IPOPT finds both the NLP with complete fills and the
    # one with all three stages cut mid-fill infeasible
    r = optimize_trajectory(problem("rpv_class1"), "q0", fill_constant=1000, check=False)
    assert r.status == "infeasible" and not r.success
    assert r.structures["tried"] == [[], [1, 2, 3]], r.structures
    assert ("then infeasible: IPOPT: Infeasible_Problem_Detected: no hardware in which the "
            "cutters of stages 1, 2 fire during their fills and stage 3 reaches q_F during its "
            "fill meets every constraint") in str(r.message), r.message


def _optimum(structures):
    from recopt.trajopt import TrajectoryResult

    stages = [{"dt": 1.0, "fill_time": 2.0, "cut_mid_fill": True},
              {"dt": 1.0, "fill_time": 1.0, "cut_mid_fill": False},
              {"dt": 5.0, "fill_time": 1.0, "cut_mid_fill": False}]
    return TrajectoryResult(success=False, status="optimal", message="", objective="q0",
                            value=1.0, q0=1.0, drag_areas=[1.0, 2.0, 3.0],
                            cutter_times=[1.0, 2.0], stages=stages, parachute=[1, 1, 1],
                            settings={}, verification={"max_violation": 0.0,
                                                       "agreement": 1e-9},
                            structures=structures)


def test_a_completed_fill_that_still_asks_for_a_cut_qualifies_the_optimum():
    from recopt.trajopt.verdicts import solve_verdict

    r = _optimum({"cut_mid_fill": [1], "held": [2]})
    solve_verdict(r, True, "Solve_Succeeded")
    assert r.success
    assert str(r.message).endswith(
        "; the cutter of stage 1 fires during its fill; the fill of stage 2 lasts the whole "
        "stage, so this is the best hardware in which the cutter of stage 1 fires during its "
        "fill (the other fills complete), which hardware with a cutter firing during its fill "
        "may beat"), r.message
    r = _optimum({"cut_mid_fill": [1], "held": []})
    solve_verdict(r, True, "Solve_Succeeded")
    assert str(r.message).endswith("; the cutter of stage 1 fires during its fill"), r.message
