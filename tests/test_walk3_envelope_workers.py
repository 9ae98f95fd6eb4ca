"""envelope()'s workers: with the closed form (which runs in this process) they were taken
and ignored; with the trajectory model any number was handed to a fork pool, which
starts all its processes at once (workers=10**6 would fork without end), and -1 or 2.5
were taken. Each is refused by name; the bound is every command's --workers bound."""

import pytest

import recopt
from helpers import problem

GRID = [("deployment.altitude", [10000.0])]


@pytest.fixture(scope="module")
def rpv():
    return problem("rpv_class1")


def test_workers_without_the_trajectory_model_are_refused(rpv):
    with pytest.raises(recopt.ProblemError, match=r"^workers = 2: only with "
                                                  r"model='trajectory'"):
        recopt.envelope(rpv, GRID, optimal=False, workers=2)


@pytest.mark.parametrize("workers", [0, -1, 2.5, 10**6, "2"], ids=repr)
def test_trajectory_workers_are_a_bounded_whole_number(rpv, workers):
    with pytest.raises(recopt.ProblemError, match=r"^workers = .*: a whole number from 1 to "
                                                  r"1,024 \(1: in this process\)$"):
        recopt.envelope(rpv, GRID, optimal=False, model="trajectory", workers=workers)
