"""run_montecarlo's dispersions are a Dispersions: the [dispersions] table itself, given
as a dict, failed with AttributeError ('builtin_function_or_method' object has no
attribute 'values'); it is refused by name with the reader to use."""

import pytest

import recopt
from helpers import problem
from recopt.montecarlo import run_montecarlo
from recopt.montecarlo.dispersions import read_dispersions


@pytest.fixture(scope="module")
def rpv_design():
    return recopt.design(problem("rpv_class1", ["design.alpha=0.75"]))


@pytest.mark.parametrize("given", [{"weight": 0.01}, [0.01], "generic.toml"], ids=repr)
def test_dispersions_that_are_not_read_are_refused_by_name(rpv_design, given):
    with pytest.raises(recopt.ProblemError, match=r"^dispersions = .*: a Dispersions: .*"
                                                  r"read_dispersions\(table\)"):
        run_montecarlo(rpv_design, given, samples=10, workers=0)


def test_the_read_table_is_flown(rpv_design):
    r = run_montecarlo(rpv_design, read_dispersions({"weight": 0.01}), samples=200, workers=0)
    assert r.samples == 200 and "weight" in r.to_dict()["dispersions"]
