"""simulate's problem= given a path, a dict or a number failed with AttributeError ('str'
object has no attribute 'weight'), and montecarlo.nominal_from_design took any model
name (model='bogus' made a Nominal flown as the closed form). Both are refused by name."""

import pytest

import recopt
from helpers import problem
from recopt.montecarlo import nominal_from_design


@pytest.fixture(scope="module")
def rpv_design():
    return recopt.design(problem("rpv_class1"))


@pytest.mark.parametrize("given", ["problems/rpv_class1.toml", {}, 5], ids=repr)
def test_simulate_refuses_a_problem_that_is_not_one(rpv_design, given):
    with pytest.raises(recopt.ProblemError, match=r"^problem = .*: a Problem"):
        recopt.simulate(rpv_design, problem=given)


def test_simulate_takes_the_same_problem_read_again(rpv_design):
    assert recopt.simulate(rpv_design, problem=problem("rpv_class1")).success


@pytest.mark.parametrize("model", ["bogus", None], ids=repr)
def test_nominal_from_design_refuses_an_unknown_model(rpv_design, model):
    with pytest.raises(recopt.ProblemError, match=r"^--model = .*: one of closed-form, "
                                                  r"trajectory$"):
        nominal_from_design(rpv_design, model=model)
