"""recopt.procedure.evaluation.float_table: the closed form on Python floats, numpy scalars
where that would divide by zero; recopt.core.backend's scalar log and sqrt.

Reference: the same closed form (recopt.core.staging.stage_sequence) on numpy scalars under
np.errstate, as the table was evaluated before. Both run the same IEEE 754 operations in
the same order and the same logarithms and roots (math.log and np.log's scalar loop call
the C library's log; sqrt is correctly rounded), so the tables must agree bit for bit.
"""

import math
import warnings

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from helpers import examples, problem
from recopt.core import backend, staging
from recopt.procedure.evaluation import float_table

RPV = problem("rpv_class1")
LOW_G = problem("low_g")


def _numpy_table(p, q0, alphas, areas):
    with np.errstate(all="ignore"):
        seq = staging.stage_sequence(np.float64(q0), alphas, p.weight, p.design_limit_load,
                                     p.shock_factors(len(alphas)), p.density, p.gravity,
                                     p.payload_drag_area, areas)
    return {name: [float(v) for v in col] for name, col in vars(seq).items()}


def _same_bits(got, want):
    return all(np.array(got[k]).tobytes() == np.array(want[k]).tobytes() for k in want)


@settings(max_examples=examples(60), deadline=None)
@given(st.lists(st.floats(0.0, 0.9999), min_size=1, max_size=6), st.floats(50.0, 2000.0),
       st.booleans())
def test_the_float_table_is_the_numpy_scalar_table_bit_for_bit(alphas, q0, canopy):
    p = RPV if canopy else LOW_G
    areas = [None] * (len(alphas) - 1) + [p.final_drag_area] if canopy else None
    seq = float_table(p, q0, alphas, areas)
    got = vars(seq)
    assert all(type(v) is float for col in got.values() for v in col)
    assert _same_bits(got, _numpy_table(p, q0, alphas, areas)), (q0, alphas)


def test_a_division_by_zero_gives_numpys_inf_and_nan_without_a_warning():
    # q0 = 0: the load-limited drag area DLL / q0, which raises on Python floats
    p, alphas = LOW_G, [0.5, 0.5]
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        got = vars(float_table(p, 0.0, alphas, None))
    want = _numpy_table(p, 0.0, alphas, None)
    assert math.isinf(got["drag_area"][0])
    assert _same_bits(got, want)
    assert all(type(v) is float for col in got.values() for v in col)


def test_scalar_log_and_sqrt_keep_the_argument_type_and_numpys_bits():
    for x in (1e-300, 0.3, 2.0, 7.5e4, 1e300):
        for f, ref in ((backend.log, np.log), (backend.sqrt, np.sqrt)):
            assert type(f(x)) is float and f(x) == ref(x), (f, x)
            y = np.float64(x)
            assert type(f(y)) is np.float64 and f(y) == ref(y), (f, y)
    # a zero result stays a numpy scalar, so that dividing by it is inf, as before
    assert type(backend.log(1.0)) is np.float64 and backend.log(1.0) == 0.0
    assert type(backend.sqrt(0.0)) is np.float64
    with np.errstate(all="ignore"):
        assert math.isnan(backend.log(-1.0)) and backend.log(0.0) == -math.inf
        assert math.isnan(backend.sqrt(-1.0))
