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


def test_a_guess_of_the_root_changes_nothing_but_the_evaluations():
    # monotone_root's answer is the plain bisection's whatever the guess (exactly: the
    # guess only moves where the Illinois steps start), with fewer evaluations near it
    from recopt.core.bisection import bisect
    from recopt.procedure.roots import monotone_root

    for root in (1e-6, 0.013, 0.3, 0.4928, 0.77, 1.0 - 1e-9):
        def fn(a, calls, root=root):
            calls.append(a)
            return math.log((a + 0.1) / (root + 0.1)) + 3.0 * (a - root) ** 3

        plain = bisect(lambda a: fn(a, []) < 0.0, 0.0, 1.0 - 1e-15, xtol=1e-13,
                       rtol=1e-13).middle
        without = []
        found = monotone_root(lambda a: fn(a, without), 0.0, 1.0 - 1e-15)
        assert found == plain, (root, found, plain)
        for guess in (root, root * (1.0 + 3e-7), root * (1.0 - 5e-7), root * 1.01, 0.5, 2.0,
                      -1.0, math.nan):
            calls = []
            assert monotone_root(lambda a: fn(a, calls), 0.0, 1.0 - 1e-15,
                                 near=guess) == plain, (root, guess)
            if abs(guess - root) <= 5e-7 * root and root < 0.99:  # NEAR of it inside [0, 1)
                assert len(calls) < len(without), (root, guess, len(calls), len(without))
