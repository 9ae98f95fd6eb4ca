"""The wording of a trajectory optimum whose stage is held by a rule (docs/trajectory.md,
"Long fills"), as an engineer reads it: stages from 1, and what the designer can do.

The full-open stage of a parachute but the last is never cut mid-fill: when its completed
fill still asks for a cut, no hardware of that split may cut it, so the message must not
promise that "hardware with a cutter firing during its fill may beat" the answer. On low g at
``--fill-constant 300`` (objective q0, 08:16 UTC) the file's split [3, 3] answers 535.81 psf
with stage 3 held, the split [6] 555.96 psf: the split is what the designer can change.
"""

from __future__ import annotations

import pytest
from test_midaudit_fixed_hardware import CREW_3000

from helpers import problem
from recopt.trajopt import TrajectoryResult, optimize_trajectory
from recopt.trajopt.verdicts import solve_verdict


def _optimum(structures, parachute):
    n = len(parachute)
    stages = [{"dt": 1.0, "fill_time": 1.0, "cut_mid_fill": k + 1 in structures["cut_mid_fill"]}
              for k in range(n)]
    return TrajectoryResult(success=False, status="optimal", message="", objective="q0",
                            value=1.0, q0=1.0, drag_areas=[1.0] * n, cutter_times=[1.0] * (n - 1),
                            stages=stages, parachute=parachute, settings={},
                            verification={"max_violation": 0.0, "agreement": 1e-9},
                            structures=structures)


def test_a_held_full_open_stage_names_its_parachute_and_the_split_to_change():
    r = _optimum({"cut_mid_fill": [1, 2], "held": [3]}, [1, 1, 1, 2, 2, 2])
    solve_verdict(r, True, "Solve_Succeeded")
    assert r.success
    assert str(r.message).endswith(
        "; the cutters of stages 1, 2 fire during their fills; stage 3, the full-open stage of "
        "parachute 1, is flown to the end of its fill (a parachute released before its canopy "
        "has filled never opens full), and the answer would gain from releasing parachute 1 "
        "earlier: another split of the stages into parachutes ([design] "
        "stages_per_parachute) may do better"), r.message
    assert "may beat" not in str(r.message), r.message


def test_a_held_reefed_stage_beside_a_held_full_open_one_keeps_its_own_wording():
    r = _optimum({"cut_mid_fill": [], "held": [2, 3]}, [1, 1, 1, 2, 2, 2])
    solve_verdict(r, True, "Solve_Succeeded")
    message = str(r.message)
    assert "stage 3, the full-open stage of parachute 1, is flown to the end of its fill" \
        in message, message
    assert message.endswith(
        "; the fill of stage 2 lasts the whole stage, so this is the best hardware whose "
        "fills complete before their cutters fire, which hardware with a cutter firing "
        "during its fill may beat"), message


def test_the_verdict_of_each_structure_tried_names_the_hardware_it_is_about():
    # low g at --fill-constant 300, objective altitude (08:20 UTC): both structures tried
    # converge to hardware whose re-flight misses ALT_F, and the second verdict did not say
    # it was the structure with stage 6 reaching q_F during its fill
    from types import SimpleNamespace

    from recopt.trajopt.verdicts import structures_tried_verdict

    first = SimpleNamespace(status="infeasible", structures={"cut_mid_fill": []},
                            message="IPOPT: Solve_Succeeded, but the re-flight violates final "
                                    "altitude (2923.79 ft against 3000 ft)")
    other = _optimum({"cut_mid_fill": [6], "held": []}, [1, 1, 1, 2, 2, 2])
    other.status = "infeasible"
    other.message = ("IPOPT: Solve_Succeeded, but the re-flight violates final altitude "
                     "(2930.39 ft against 3000 ft)")
    structures_tried_verdict(first, [other])
    assert first.status == "infeasible"
    assert str(first.message).endswith(
        "; then infeasible for hardware in which stage 6 reaches q_F during its fill (the "
        "other fills complete): IPOPT: Solve_Succeeded, but the re-flight violates final "
        "altitude (2930.39 ft against 3000 ft)"), first.message


def test_a_solve_stopped_short_of_an_optimum_with_the_limits_met_says_so():
    r = _optimum({"cut_mid_fill": [], "held": []}, [1, 1, 1])
    r.status = "not_converged"
    solve_verdict(r, False, "Maximum_Iterations_Exceeded")
    assert not r.success and r.status == "not_converged"
    assert str(r.message) == (
        "IPOPT: Maximum_Iterations_Exceeded: stopped before an optimum, although its "
        "minimum-violation solve met every limit: hardware within the limits exists, the best "
        "of it was not found"), r.message


@pytest.mark.slow  # two trajectory NLPs with fills, built, each stopped at its start
def test_a_minimum_violation_solve_that_fails_too_settles_nothing():
    # a fill constant of 100,000 makes the start's whole fills overflow the flight: the solve
    # and its minimum-violation solve both stop at their first iterate, whose slacks, still 0,
    # were read as "the limits can be met", and the message was IPOPT's status alone. From
    # the closed-form start that fill constant is now refused (tests/test_trajfix_long_fill.py);
    # a start given, as the multi-start gives its own, still flies it: the crew escape's
    # N = 3,000 optimum (test_midaudit_fixed_hardware.py)
    r = optimize_trajectory(problem("crew_escape"), "q0", fill_constant=1e5, check=False,
                            start=CREW_3000)
    assert not r.success and r.status == "not_converged", (r.status, r.message)
    assert str(r.message).startswith(
        "IPOPT stopped (IPOPT: Invalid_Number_Detected) and the minimum-violation solve did "
        "not settle whether the limits can be met"), r.message
