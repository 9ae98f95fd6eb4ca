"""The unit of a row's cost, d objective / d bound: a ratio's unit is no word, so a DAR
bound's cost reads "ft per unit" and the weighted objective's "per psf", never "- per"."""

import pytest

from helpers import cli, problem_path
from recopt.optimizer.constants import cost_unit
from recopt.units import text


@pytest.mark.parametrize("kind, limit, report, si", [
    ("length", "pressure", "ft per psf", "m per Pa"),
    ("length", "dimensionless", "ft per unit", "m per unit"),
    ("dimensionless", "pressure", "per psf", "per Pa"),
    ("dimensionless", "dimensionless", "per unit", "per unit"),
])
def test_cost_unit(kind, limit, report, si):
    assert (text(cost_unit(kind, limit)), text(cost_unit(kind, limit), "si")) == (report, si)


def test_the_dar_rows_cost_in_optimize():
    run = cli("optimize", problem_path("crew_escape"), "--objective", "altitude")
    row = next(line for line in run.stdout.splitlines() if line.startswith("drag area ratio"))
    assert row.endswith(" ft per unit") and "per -" not in run.stdout
