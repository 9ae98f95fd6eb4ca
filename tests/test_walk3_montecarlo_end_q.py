"""The q that ends every Monte Carlo flight, given from Python, is a finite dynamic
pressure above 0: NaN, 0 or -1 used to give a result whose to_dict() holds NaN, inf one
whose every flight ended at deployment, and 'x' a bare ValueError."""

import pytest

import recopt
from helpers import problem
from recopt.montecarlo import nominal_from_design, run_montecarlo


@pytest.fixture(scope="module")
def rpv_design():
    return recopt.design(problem("rpv_class1", ["design.alpha=0.75"]))


@pytest.mark.parametrize("end_q", [float("nan"), float("inf"), 0.0, -1.0, "x"], ids=repr)
def test_a_bad_end_q_is_refused_by_name(rpv_design, end_q):
    for call in (lambda: run_montecarlo(rpv_design, samples=10, workers=0, end_q=end_q),
                 lambda: nominal_from_design(rpv_design, end_q=end_q)):
        with pytest.raises(recopt.ProblemError,
                           match=r"^end_q = .*: a finite dynamic pressure > 0 psf$"):
            call()


def test_a_given_end_q_ends_the_nominal_flight(rpv_design):
    assert nominal_from_design(rpv_design, end_q=60.0).end_q == 60.0
