"""A stage count given from Python (design's and optimize's ``stages``, a loop's
``max_stages``) is a whole number: a float, a string, a bool or a count below 1 is refused
by name, as the CLI's --stages is, instead of an IndexError, a TypeError, a design without
stages or a silently truncated N."""

import numpy as np
import pytest

import recopt
from helpers import problem
from recopt.optimizer import optimize_many

BAD = [0, -1, 3.0, 2.5, "3", True, float("nan")]


@pytest.fixture(scope="module")
def rpv():
    return problem("rpv_class1")


@pytest.mark.parametrize("stages", BAD, ids=repr)
def test_design_refuses_a_stage_count_that_is_not_a_whole_number(rpv, stages):
    with pytest.raises(recopt.ProblemError, match=r"--stages = .*: a whole number from 1 to "
                                                  r"200$"):
        recopt.design(rpv, stages)


@pytest.mark.parametrize("stages", BAD, ids=repr)
def test_optimize_refuses_a_stage_count_that_is_not_a_whole_number(rpv, stages):
    with pytest.raises(recopt.ProblemError, match=r"--stages = .*: a whole number from 1 to "
                                                  r"200$"):
        recopt.optimize(rpv, "altitude", stages=stages)


def test_optimize_many_refuses_a_stage_count_that_is_not_a_whole_number(rpv):
    with pytest.raises(recopt.ProblemError, match=r"^stages = 2\.5: a whole number"):
        optimize_many([rpv], "altitude", stages=2.5)


@pytest.mark.parametrize("call", [recopt.stage_count_table, recopt.optimize_stages],
                         ids=["stage_count_table", "optimize_stages"])
@pytest.mark.parametrize("max_stages", [0, -1, 2.5, "5"], ids=repr)
def test_a_loops_largest_stage_count_is_a_whole_number(rpv, call, max_stages):
    with pytest.raises(recopt.ProblemError, match=r"^max_stages = .*: a whole number >= 1"):
        call(rpv, max_stages=max_stages)


def test_numpy_whole_numbers_are_stage_counts(rpv):
    # a count read from a numpy array or a DataFrame is the same N
    assert recopt.design(rpv, np.int64(2)).operating_stages == 2
    assert recopt.design(rpv, 2).stages == recopt.design(rpv, np.int64(2)).stages
    rows = recopt.stage_count_table(rpv, np.int64(4))
    assert [r["N"] for r in rows[:-1]] == [3, 4]
