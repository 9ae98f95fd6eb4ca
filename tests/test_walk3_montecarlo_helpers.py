"""The Monte Carlo's public helpers on bad input: wilson_interval with more successes
than trials, or fewer than none, raised "math domain error", z <= 0 gave an interval
whose ends were swapped; chunk_size_for of an unknown model raised KeyError."""

import pytest

import recopt
from recopt.montecarlo import chunk_size_for, wilson_interval


@pytest.mark.parametrize("args", [(-5, 10), (15, 10), (float("nan"), 10), (5, 10, -1.0),
                                  (5, 10, 0.0), (5, 10, float("nan"))], ids=repr)
def test_wilson_interval_refuses_what_is_no_proportion(args):
    with pytest.raises(recopt.ProblemError, match=r"^\(successes, trials, z\) = .*: "
                                                  r"successes from 0 to the trials, and z > 0"):
        wilson_interval(*args)


def test_wilson_interval_of_a_proportion():
    # Wilson (1927) at 5 of 10, z = 1.96, by hand: centre 0.5, half-width 1.96 sqrt(0.025 +
    # 0.0096) / 1.3842 = 0.2634; 4 digits
    low, high = wilson_interval(5, 10)
    assert low == pytest.approx(0.2366, abs=5e-5) and high == pytest.approx(0.7634, abs=5e-5)
    assert wilson_interval(0, 0) == (0.0, 1.0)


def test_chunk_size_for_an_unknown_model_names_the_models():
    with pytest.raises(recopt.ProblemError, match=r"^--model = 'bogus': one of closed-form, "
                                                  r"trajectory$"):
        chunk_size_for("bogus")
