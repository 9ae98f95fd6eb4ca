"""With a given X_S the closed-form optimizer does not fly the [inflation]'s fills, so its
answer, baseline and gain are those of the same problem without the [inflation].

The walkthrough's air-launched store with an [inflation] table: the optimum (the step
timeline) was compared with an equal-alpha design flown with its fills (the baseline at the
file's q0 came from recopt design), and the gain read +16.88 % where the like-for-like gain
is +5.25 %.
"""

import tomllib

import pytest
from test_walk8_montecarlo_inflation import STORE

from recopt.optimizer import optimize
from recopt.problem import problem_from_dict

FILLS = """
[inflation]
fill_constant = { reefed = 8, disreef = 4 }
fill_exponent = 1
overinflation = 1.1
overinflation_time = "50 ms"
deployment_time = 0.3
"""


@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_a_given_shock_factor_optimum_is_the_same_with_or_without_the_fills(objective):
    plain = problem_from_dict(tomllib.loads(STORE))
    fills = problem_from_dict(tomllib.loads(STORE + FILLS))
    a = optimize(plain, objective, check=False)
    b = optimize(fills, objective, check=False)
    assert a.success and b.success
    # the same NLP on the same data: the same floats
    assert b.value == a.value
    assert b.baseline.altitude_loss == a.baseline.altitude_loss
    assert b.gain == a.gain
    assert any("fills are not flown here" in n for n in b.baseline.notes)


def test_the_note_is_not_the_plain_problems():
    # both problems share one cached baseline: the note belongs to the call with fills
    fills = problem_from_dict(tomllib.loads(STORE + FILLS))
    plain = problem_from_dict(tomllib.loads(STORE))
    assert any("fills are not flown" in n for n in optimize(fills, check=False).baseline.notes)
    assert not any("fills are not flown" in n
                   for n in optimize(plain, check=False).baseline.notes)
