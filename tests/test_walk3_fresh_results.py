"""Two optimize() calls of the same problem handed out designs that shared the cached
baseline's lists: on the RPV (infeasible by the closed form's proof, answered from the
cached baseline), a caller's change to one result's stage table, parachute stages or
constraints showed in the other result and in the next call's."""

import pytest

import recopt
from helpers import problem


@pytest.mark.parametrize("objective", ["altitude", "q0"])
def test_a_change_to_one_result_shows_in_no_other(objective):
    p = problem("rpv_class1")
    first = recopt.optimize(p, objective)
    alpha, parachute = list(first.design.stages.alpha), list(first.design.parachute)
    count = len(first.design.constraints)
    second = recopt.optimize(p, objective)
    for d in (second.design, second.baseline):
        d.stages.alpha[0] = -9.0
        d.parachute.append(99)
        d.constraints.clear()
    third = recopt.optimize(p, objective)
    for d in (first.design, third.design):
        assert d.stages.alpha == alpha and d.parachute == parachute
        assert len(d.constraints) == count
    assert third.baseline.stages.alpha[0] != -9.0 and 99 not in third.baseline.parachute
