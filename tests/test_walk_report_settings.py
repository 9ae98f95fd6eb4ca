"""Walkthrough: ``recopt report --simulate`` takes each setting once.

Found with ``--simulate dive_angle=25 --simulate dive_angle=30``: the report flew 30 deg
and ignored the 25 without a word.
"""

from helpers import cli, problem_path


def test_a_setting_given_twice_is_bad_input(tmp_path):
    out = tmp_path / "r.html"
    done = cli("report", problem_path("rpv_class1.toml"), "--simulate", "dive_angle=25",
               "--simulate", "dive_angle=30", "--envelope", "none", "--no-progress", "-o", out)
    assert done.returncode == 2 and done.stdout == "" and not out.exists()
    line, = done.stderr.strip().splitlines()
    assert "--simulate = 'dive_angle=30'" in line and "dive_angle is given twice" in line
