"""optimize() called from several threads: each call gets its own answer.

The compiled interior point, its certificate and the re-check call cached CasADi Functions
through the buffer interface; their buffers are one set per thread
(recopt.optimizer.graph.BufferedCall). Reference: the same calls made one after another in
one thread (the same Functions, so equal to the last bit).
"""

import concurrent.futures

import pytest

from helpers import problem
from recopt.optimizer import optimize

BASE = problem("low_g").with_values(final_altitude=None)
PROBLEMS = [BASE.with_values(weight=BASE.weight * (0.9 + 0.004 * i)) for i in range(30)]


def _answer(p):
    r = optimize(p, "altitude")
    return r.status, r.certified, tuple(r.design.stages.alpha)


@pytest.mark.slow  # 8 x 30 certified solves
def test_optimize_from_several_threads_gives_each_call_its_own_answer():
    want = [_answer(p) for p in PROBLEMS]
    assert all(w[0] == "optimal" and w[1] for w in want)

    def wrong(_):
        return sum(_answer(p) != w for p, w in zip(PROBLEMS, want))

    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        assert list(pool.map(wrong, range(8))) == [0] * 8
