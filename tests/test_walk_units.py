"""Walkthrough: every number a review reads in the text output carries its unit.

Found reading ``recopt montecarlo`` as a design reviewer: its limits read "final q <=
q_F (50)" and "altitude loss <= z_N max (7,000)", with no unit, in either unit system.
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
