"""Review: the order statistic ``--robust P`` bounds each limit kind's quantile with.

docs/montecarlo.md, "Robust designs": "The quantile used is an upper 97.5 % confidence bound
(an order statistic)". Of n flights, the number below the true q-quantile is binomial(n, q), so the
order statistic of rank r lies above that quantile with probability
P(Binomial(n, q) <= r - 1); the largest of n flights with probability 1 - q^n.
"""

import math

import pytest

from helpers import cli, problem_path
from recopt.montecarlo.robust import BOUND_CONFIDENCE, bound_rank, minimum_samples

# P = 0.99865 over the two limit kinds of the RPV (loads; altitude) and of most problems:
# each kind's level 1 - (1 - P)/2 (Bonferroni, docs/montecarlo.md)
LEVEL_RPV = 1.0 - (1.0 - 0.99865) / 2.0


@pytest.mark.parametrize("n, level", [
    (20_000, LEVEL_RPV), (5_464, LEVEL_RPV), (100_000, LEVEL_RPV),
    (500, 0.975), (2_000, 0.995), (5_000, 0.995), (100_000, 0.95), (40, 0.9)])
def test_bound_rank_is_the_smallest_rank_with_97_5_percent_coverage(n, level):
    # reference: scipy.stats.binom's CDF (the coverage of rank r is
    # P(Binomial(n, level) <= r - 1)); ranks are whole numbers, so they agree exactly
    from scipy.stats import binom  # here: at module level every worker's collection pays it

    r = bound_rank(n, level)
    assert r is not None and 1 <= r <= n
    assert binom.cdf(r - 1, n, level) >= BOUND_CONFIDENCE, (n, level, r)
    assert r == 1 or binom.cdf(r - 2, n, level) < BOUND_CONFIDENCE, (n, level, r)


def test_too_few_flights_have_no_bounding_order_statistic():
    # was: the rank n level + 1.96 sqrt(n level (1 - level)) clipped to n, so the largest
    # of the trajectory default of 4,000 flights was taken as a 97.5 % bound at
    # P = 0.99865: it covers that quantile with probability 1 - level^4000 = 0.933 only
    # (0.065 for the 100 flights --robust-samples accepted)
    for n in (100, 4_000, 5_463):
        assert 1.0 - LEVEL_RPV**n < BOUND_CONFIDENCE
        assert bound_rank(n, LEVEL_RPV) is None
    need = minimum_samples(LEVEL_RPV)
    assert need == 5_464, need
    assert 1.0 - LEVEL_RPV**need >= BOUND_CONFIDENCE > 1.0 - LEVEL_RPV ** (need - 1)
    assert minimum_samples(0.9) == math.ceil(math.log(0.025) / math.log(0.9)) == 36


def test_robust_samples_too_few_to_bound_the_quantile_are_bad_input():
    run = cli("optimize", problem_path("rpv_class1.toml"), "--objective", "q0",
              "--robust", "0.99865", "--dispersions",
              problem_path("dispersions/generic.toml"), "--robust-samples", "4000")
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and run.stdout == "", (run.returncode, run.stdout[:300])
    assert len(lines) == 1 and "--robust-samples" in lines[0] and "4000" in lines[0], lines
    assert "5,464" in lines[0], lines
