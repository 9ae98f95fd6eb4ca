"""The Monte Carlo's counts given as numpy whole numbers (a sample count off an array)
were refused as "--samples = np.int64(200): a whole number >= 1", which they are; they
are now the same run as the Python numbers, and its JSON holds Python numbers."""

import json

import numpy as np
import pytest

import recopt
from helpers import problem
from recopt.montecarlo import run_montecarlo
from recopt.montecarlo.robust import robust_optimize


@pytest.fixture(scope="module")
def rpv_design():
    return recopt.design(problem("rpv_class1", ["design.alpha=0.75"]))


def test_numpy_counts_run_the_same_monte_carlo(rpv_design):
    plain = run_montecarlo(rpv_design, samples=200, seed=3, chunk_size=100, workers=0)
    given = run_montecarlo(rpv_design, samples=np.int64(200), seed=np.uint32(3),
                           chunk_size=np.int32(100), workers=np.int64(0))
    plain, given = plain.to_dict(), given.to_dict()
    for run in (plain, given):
        run.pop("seconds")
    assert json.dumps(given, allow_nan=False) == json.dumps(plain, allow_nan=False)


def test_robust_optimize_takes_numpy_counts_too():
    # the argument check only: the samples and the seed pass, the bound on iterations next
    with pytest.raises(recopt.ProblemError, match=r"^max_iterations = 0: a whole number >= 1"):
        robust_optimize(problem("rpv_class1"), 0.99, samples=np.int64(6000), seed=np.int64(1),
                        max_iterations=0)
