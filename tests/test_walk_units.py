"""Walkthrough: every number a review reads in the text output carries its unit.

Found reading ``recopt montecarlo`` and ``recopt optimize --model trajectory`` as a
design reviewer: the Monte Carlo's limits read "final q <= q_F (50)" and "altitude loss
<= z_N max (7,000)", and the trajectory optimizer's constraint table "opening load,
stage 1   16,800   16,800", with no unit, in either unit system.
"""

import re

import pytest

from helpers import cli, problem_path

RPV = problem_path("rpv_class1.toml")
UNITS = {"report": {"final q": "psf", "altitude": "ft"}, "si": {"final q": "Pa", "altitude": "m"}}


@pytest.mark.parametrize("units", ["report", "si"])
def test_the_monte_carlo_limits_carry_their_units(units):
    done = cli("montecarlo", RPV, "--samples", "32", "--workers", "0", "--no-progress",
               "--units", units)
    assert done.returncode == 0, done.stderr
    limits = done.stdout[done.stdout.index("\nlimits:\n"):].splitlines()[2:5]
    want = UNITS[units]
    assert re.match(rf"  final q <= q_F \([\d,.]+ {want['final q']}\): violated", limits[0])
    for line in limits[1:]:
        assert re.match(rf"  .* \([\d,.]+ {want['altitude']}\): violated", line), line


def test_the_trajectory_optimizers_constraints_carry_their_units():
    done = cli("optimize", RPV, "--model", "trajectory", "--objective", "q0", "--no-check",
               "--units", "si")
    assert done.returncode == 0, done.stderr
    table = done.stdout[done.stdout.index("constraints on the re-flight"):].split("\n\n")[0]
    rows = {line[:40].strip(): line[40:].split() for line in table.splitlines()[1:]}
    assert rows["opening load, stage 1"][2] == "N"
    assert rows["final q"][2] == "Pa"
    assert rows["cutter delay, parachute 1"][2] == "s"
    assert rows["altitude loss"][2] == "m"
    assert rows["DAR, parachute stage 1"][2] == "-"


@pytest.mark.slow  # a trajectory NLP at 25 deg, standard atmosphere: about 0.35 CPU-s
def test_no_met_constraint_reads_as_a_negative_zero_margin():
    # was: "opening load, stage 1  16,800  16,800 lbf  -0.0000 %" for loads at DLL to
    # 1e-12, a minus sign a reviewer reads as a violation (docs/trajectory.md's example)
    done = cli("optimize", RPV, "--model", "trajectory", "--objective", "q0", "--no-check",
               "--dive-angle", "25", "--atmosphere", "standard")
    assert done.returncode == 0, done.stderr
    table = done.stdout[done.stdout.index("constraints on the re-flight"):].split("\n\n")[0]
    assert "-0.0000 %" not in table
    assert table.count("+0.0000 %") >= 4  # the three loads and q_F, each at its limit
