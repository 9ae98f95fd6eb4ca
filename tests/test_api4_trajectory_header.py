"""The trajectory optimum's first line names its density model as every other output does
("constant density", "standard atmosphere"), not "constant atmosphere"."""

import pytest

from helpers import cli, problem_path


@pytest.mark.slow
@pytest.mark.parametrize("atmosphere, words", [("constant", ", constant density, "),
                                               ("standard", ", standard atmosphere, ")])
def test_the_header_names_the_density_model(atmosphere, words):
    run = cli("optimize", problem_path("crew_escape"), "--model", "trajectory",
              "--objective", "q0", "--atmosphere", atmosphere)
    header = run.stdout.splitlines()[0]
    assert words in header and "constant atmosphere" not in header
