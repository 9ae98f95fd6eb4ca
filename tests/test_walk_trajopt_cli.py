"""Walkthrough: ``recopt optimize --model trajectory`` on inputs outside the examples.

Found by mutating the flags of docs/trajectory.md's examples:
``--stages abc`` stopped with "internal error (ValueError: invalid literal for int()",
and an optimum whose solve stopped with no flown stages (``--fill-constant 1e9``: IPOPT's
Invalid_Number_Detected) stopped with "internal error (TypeError: unsupported format
string passed to NoneType.__format__)" while printing its stage table.
"""

import pytest

from helpers import cli, problem, problem_path

RPV = problem_path("rpv_class1.toml")


@pytest.mark.parametrize("stages", ["abc", "2.5", "-3"])
def test_stages_that_are_no_whole_number_are_bad_input(stages):
    done = cli("optimize", RPV, "--model", "trajectory", "--objective", "q0",
               "--stages", stages)
    assert done.returncode == 2 and done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert f"--stages = '{stages}'" in line and "whole number" in line


@pytest.mark.slow  # a trajectory NLP built and solved: about 1 CPU-s
def test_a_solve_that_stops_with_no_flown_stages_prints_its_table():
    # from the closed-form start --fill-constant 1e9 is now refused as too long for the
    # shooting's steps (tests/test_trajfix_long_fill.py); a start given, as the multi-start
    # gives its own, is still flown: the closed-form optimum's hardware (docs/trajectory.md)
    from recopt.cli.trajopt import render_trajectory
    from recopt.trajopt import optimize_trajectory

    start = {"q0": 374.47, "drag_areas": [29.91, 52.34, 100.0], "cutter_times": [5.69, 11.30]}
    r = optimize_trajectory(problem("rpv_class1"), "q0", fill_constant=1e9, check=False,
                            start=start)
    text = render_trajectory(r)  # not converged: an answer, not a crash
    assert "status: not_converged" in text
    table = text[text.index("stage chute"):].split("\n\n")[0]
    assert " - " in table  # the values the stopped solve has not flown


@pytest.mark.parametrize("extra,why", [
    ((), "without it the drag areas are steps"),
    (("--set", "inflation.fill_constant=8"), "[inflation] table's fills have their own"),
])
def test_a_fill_exponent_without_a_fill_constant_is_bad_input(extra, why):
    # was: accepted and ignored, the optimum flown with step drag (or the [inflation]
    # fills), exit 0, as if the exponent had shaped it
    done = cli("optimize", RPV, "--model", "trajectory", "--objective", "q0",
               "--fill-exponent", "2", *extra)
    assert done.returncode == 2 and done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert "--fill-exponent = 2" in line and why in line
