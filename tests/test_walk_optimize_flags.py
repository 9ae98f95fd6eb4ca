"""Walkthrough: ``recopt optimize`` refuses the robust search's options without ``--robust``.

Found combining the flags of docs/montecarlo.md: ``recopt optimize problems/rpv_class1.toml
--objective q0 --dispersions problems/dispersions/generic.toml`` (``--robust`` forgotten)
printed the nominal optimum, exit 0, as if the dispersions had been taken into account;
``--robust-samples`` and ``--seed`` were ignored the same way.
"""

import pytest

from helpers import cli, problem_path


@pytest.mark.parametrize("flag,value", [
    ("--dispersions", problem_path("dispersions/generic.toml")),
    ("--robust-samples", "6000"),
    ("--seed", "5"),
])
def test_a_robust_option_without_robust_is_bad_input(flag, value):
    done = cli("optimize", problem_path("rpv_class1.toml"), "--objective", "q0", flag, value)
    assert done.returncode == 2 and done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert line.startswith(f"recopt: error: {flag} = ") and "only with --robust P" in line


def test_the_help_of_free_names_every_variable_of_the_trajectory_model():
    # was: "--free alpha,drag_area,q0 ... default alpha" only, while --model trajectory
    # takes drag_area, cutter_time and q0 (README's synopsis names cutter_time)
    from recopt.trajopt.constants import FREE_VARIABLES

    done = cli("optimize", "--help")
    assert done.returncode == 0
    text = " ".join(done.stdout.split())
    start = text.index("--free alpha,drag_area,q0 decision")
    free = text[start:text.index("--stages N|auto operating")]
    for name in FREE_VARIABLES:
        assert name in free, (name, free)
