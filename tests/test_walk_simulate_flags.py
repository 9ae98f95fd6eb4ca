"""Walkthrough: ``recopt simulate`` refuses a flag its comparison would ignore.

Found combining the flags of docs/trajectory.md: ``--compare-dive-angles 90,25
--dive-angle 30`` flew 90 and 25 deg and never 30, and ``--compare-atmospheres
--atmosphere standard`` flew both atmospheres, each silently, exit 0 or 1 as the flights
went.
"""

import pytest

from helpers import cli, problem_path

RPV = problem_path("rpv_class1.toml")


@pytest.mark.parametrize("argv,key", [
    (("--compare-dive-angles", "90,25", "--dive-angle", "30"), "--dive-angle = 30"),
    (("--compare-atmospheres", "--atmosphere", "standard"), "--atmosphere = 'standard'"),
])
def test_a_flag_the_comparison_overrides_is_bad_input(argv, key):
    done = cli("simulate", RPV, *argv)
    assert done.returncode == 2 and done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert key in line and "not with --compare" in line


def test_the_comparisons_still_combine_with_the_other_setting():
    # the README's example: both dive angles in the standard atmosphere
    done = cli("simulate", RPV, "--compare-dive-angles", "90,25", "--atmosphere", "standard")
    assert done.returncode == 1, done.stderr  # at 90 deg stage 2 opens above DLL
    assert "theta0 25, standard" in done.stdout
