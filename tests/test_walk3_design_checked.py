"""design()'s checked takes True, False or "deferred": any other value was taken by its
truth (checked="no" made the constraints, checked=None did not), and is now refused."""

import pytest

import recopt
from helpers import problem


@pytest.mark.parametrize("checked", ["no", None, "full"], ids=repr)
def test_checked_outside_its_three_values_is_refused(checked):
    with pytest.raises(recopt.ProblemError, match=r"^checked = .*: True, False or "
                                                  r"\"deferred\"$"):
        recopt.design(problem("rpv_class1"), checked=checked)


def test_deferred_makes_the_same_verdict():
    p = problem("rpv_class1")
    assert recopt.design(p, checked="deferred").violations == recopt.design(p).violations
