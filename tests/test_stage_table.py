"""recopt.optimizer.table: the closed form's stage table by one cached CasADi Function, the
re-evaluation of every optimum.

Reference: the same closed form on Python floats (recopt.core.staging.stage_sequence); the
two differ only by the order of floating-point operations, hence a relative 1e-12.
"""

import concurrent.futures

import pytest

from helpers import problem
from recopt.core import staging
from recopt.optimizer.table import COLUMNS, stage_table

LOW_G = problem("low_g")
CASES = [(700.0 + 5.0 * i, [0.3 + 0.01 * (i % 40)] * 6) for i in range(200)]


def test_the_table_is_the_closed_form_on_floats():
    p = LOW_G
    for q0, alphas in CASES[::20]:
        got = stage_table(p, q0, alphas)
        want = staging.stage_sequence(q0, alphas, p.weight, p.design_limit_load,
                                      p.shock_factors(6), p.density, p.gravity,
                                      p.payload_drag_area, None)
        for name in COLUMNS:
            assert getattr(got, name) == pytest.approx(getattr(want, name), rel=1e-12), name


def test_calls_from_several_threads_get_their_own_answers():
    # buffers shared between threads would let one thread's inputs overwrite another's, and
    # a re-check judge another problem's numbers
    want = [stage_table(LOW_G, q0, alphas).z for q0, alphas in CASES]

    def same(_):
        return all(stage_table(LOW_G, q0, alphas).z == w for (q0, alphas), w in zip(CASES, want))

    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        assert all(pool.map(same, range(16)))
