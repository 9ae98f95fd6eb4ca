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
