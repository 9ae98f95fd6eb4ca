"""recopt.core.bisection: the one bisection, checked against exact answers."""

import math

from recopt.core.bisection import MAX_ITERATIONS, bisect


def test_root_of_a_monotone_function_within_the_tolerance():
    # exact answer sqrt(2); the bracket must close to the asked absolute tolerance
    b = bisect(lambda x: x * x < 2.0, 0.0, 2.0, xtol=1e-12)
    assert b.closed and b.lo <= math.sqrt(2.0) <= b.hi and b.hi - b.lo <= 1e-12, b
    assert abs(b.middle - math.sqrt(2.0)) <= 1e-12


def test_geometric_halving_meets_a_ratio_tolerance():
    # the boundary at 1000 on [1, 1e6]: hi / lo - 1 <= rtol at the end
    b = bisect(lambda q: q <= 1000.0, 1.0, 1e6, rtol=1e-9, geometric=True)
    assert b.closed and b.lo <= 1000.0 <= b.hi and b.hi / b.lo - 1.0 <= 1e-9, b
    assert abs(b.middle - 1000.0) <= 1e-6


def test_an_undecided_trial_stops_the_search_there():
    b = bisect(lambda x: None if x > 0.6 else x < 0.7, 0.0, 1.0, xtol=1e-9)
    assert b.undecided == 0.75 and not b.closed and (b.lo, b.hi) == (0.5, 1.0), b


def test_zero_tolerance_stops_at_adjacent_floats():
    b = bisect(lambda x: x < 0.3, 0.0, 1.0)
    assert b.hi == math.nextafter(b.lo, 1.0) and b.lo < 0.3 <= b.hi, b
    assert b.steps <= MAX_ITERATIONS


def test_iterations_bound_the_trials():
    calls = []
    b = bisect(lambda x: calls.append(x) or True, 0.0, 1.0, iterations=5)
    assert len(calls) == b.steps == 5 and b.lo == 1.0 - 2.0 ** -5 and b.hi == 1.0
