"""Walkthrough: ``recopt optimize --model trajectory`` on inputs outside the examples.

Found by mutating the flags of docs/trajectory.md's examples:
``--stages abc`` stopped with "internal error (ValueError: invalid literal for int()".
"""

import pytest

from helpers import cli, problem_path

RPV = problem_path("rpv_class1.toml")


@pytest.mark.parametrize("stages", ["abc", "2.5", "-3"])
def test_stages_that_are_no_whole_number_are_bad_input(stages):
    done = cli("optimize", RPV, "--model", "trajectory", "--objective", "q0",
               "--stages", stages)
    assert done.returncode == 2 and done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert f"--stages = '{stages}'" in line and "whole number" in line
