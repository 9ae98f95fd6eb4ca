"""optimize_many's arguments from Python: an objective it does not minimize raised a
bare ValueError, one Problem (not a list) TypeError, and max_iter = 0, -1 or 2.5 was
taken. Each is refused by name."""

import pytest

import recopt
from helpers import problem
from recopt.optimizer import optimize_many


@pytest.fixture(scope="module")
def crew():
    return problem("crew_escape")


@pytest.mark.parametrize("kwargs, match", [
    ({"objective": "q0"}, r"^objective = 'q0': the batch optimizer minimizes altitude or "
                          r"time$"),
    ({"max_iter": 0}, r"^max_iter = 0: a whole number from 1 to 10,000$"),
    ({"max_iter": -1}, r"^max_iter = -1: a whole number from 1 to 10,000$"),
    ({"max_iter": 2.5}, r"^max_iter = 2\.5: a whole number from 1 to 10,000$"),
], ids=["q0", "iter-0", "iter-neg", "iter-float"])
def test_a_bad_argument_is_refused_by_name(crew, kwargs, match):
    kwargs = {"objective": "time", **kwargs}
    with pytest.raises(recopt.ProblemError, match=match):
        optimize_many([crew], kwargs.pop("objective"), **kwargs)


def test_one_problem_is_not_a_list_of_them(crew):
    with pytest.raises(recopt.ProblemError, match=r"^problems = Problem\(.*: a sequence of "
                                                  r"Problem \(one problem: \[problem\]\)$"):
        optimize_many(crew, "time")
