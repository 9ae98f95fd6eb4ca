"""robust_optimize given a non-Problem, or the [dispersions] table as a dict, failed with
AttributeError ('NoneType' object has no attribute 'max_altitude_loss'; 'builtin_function_or_
method' object has no attribute 'values'); both are refused by name, as run_montecarlo
refuses them."""

import pytest

import recopt
from helpers import problem
from recopt.montecarlo.robust import robust_optimize


def test_a_non_problem_is_refused():
    with pytest.raises(recopt.ProblemError, match=r"^problem = None: a Problem"):
        robust_optimize(None, 0.99)


def test_dispersions_given_as_their_table_are_refused():
    with pytest.raises(recopt.ProblemError, match=r"^dispersions = \{'weight': 0\.01\}: a "
                                                  r"Dispersions: .*read_dispersions\(table\)"):
        robust_optimize(problem("rpv_class1"), 0.99, {"weight": 0.01})
