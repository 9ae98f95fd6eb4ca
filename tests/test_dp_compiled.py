"""The compiled DP chain (recopt.globalcheck.dp_compiled) against the numpy passes.

Reference: the numpy passes of recopt.globalcheck.dp_general (``compiled=False``), the
independent implementation of the same DP. The two run the same passes on nodes that
agree up to the last bits of their logarithms (the compiled bands are c exp(o), the numpy
ones exp(ln c + o)), so their re-evaluated optima agree to round-off of the objective
(~1e-15 relative; 1e-10 allows for a tie between two nodes broken the other way, whose
costs then agree to round-off too), and their brackets' lower ends, which take that
round-off through central differences of step 1e-4 (1e-16 / 1e-8 of the Hessian,
times (h/2)^2 ~ 1e-9), to 1e-10 relative as well.
"""

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from helpers import examples, problem, without_pair_bound
from recopt.globalcheck import dp_compiled, dp_optimum
from recopt.optimizer import optimize
from recopt.optimizer.constants import ALPHA_MAX
from recopt.util import native

#: agreement of the two implementations (module docstring)
_RTOL = 1e-10


def _both(p, n, objective, weights=None):
    args = dict(stages_per_parachute="auto", alpha_max=ALPHA_MAX, weights=weights)
    return (dp_optimum(p, n, objective, compiled="now", **args),
            dp_optimum(p, n, objective, compiled=False, **args))


def _assert_same(fast, ref):
    assert fast.success == ref.success, (fast.message, ref.message)
    if not ref.success:
        return
    assert fast.value == pytest.approx(ref.value, rel=_RTOL), (
        f"compiled DP optimum {fast.value!r}, numpy {ref.value!r}")
    if math.isnan(ref.lower_bound):
        assert math.isnan(fast.lower_bound)
    else:
        assert fast.lower_bound == pytest.approx(ref.lower_bound, rel=_RTOL), (
            f"compiled DP bracket from {fast.lower_bound!r}, numpy {ref.lower_bound!r}")
    assert fast.grid_points == ref.grid_points and fast.resolution == ref.resolution
    assert fast.design.feasible == ref.design.feasible


@pytest.mark.parametrize("name, values, n", [
    ("rpv_class1", {"deployment_q": 360.0}, 3),  # the benchmark's canopy case
    ("crew_escape", {}, 2),  # payload drag, DAR active
])
@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_bundled_problems_agree_with_the_numpy_passes(name, values, n, objective):
    _assert_same(*_both(problem(name).with_values(**values), n, objective))


@pytest.mark.slow
@settings(max_examples=examples(10), deadline=None)
@given(kind=st.sampled_from(["canopy", "payload", "both"]), n=st.integers(2, 4),
       q_scale=st.floats(0.7, 1.3), size=st.floats(0.7, 1.3),
       objective=st.sampled_from(["altitude", "time", "weighted"]))
def test_random_problems_agree_with_the_numpy_passes(kind, n, q_scale, size, objective):
    # canopy: the RPV at 250-470 psf with a 70-130 ft^2 canopy and N = 2..4 (middle
    # stages by homogeneity); payload: the crew escape drogue (N = 2, payload 5-9 ft^2);
    # both: the RPV with payload drag and its canopy (N = 2)
    if kind == "payload":
        p = problem("crew_escape").with_values(deployment_q=1200.0 * q_scale,
                                               payload_drag_area=7.0 * size)
        n = 2
    else:
        values = dict(deployment_q=360.0 * q_scale, final_drag_area=100.0 * size,
                      max_operating_stages=n)
        if kind == "both":
            values["payload_drag_area"] = 3.0 * size
            n = 2
        p = problem("rpv_class1").with_values(**values)
    weights = (1.0 / 6000.0, 1.0 / 17.0) if objective == "weighted" else None
    _assert_same(*_both(p, n, objective, weights))


@pytest.mark.slow
def test_six_stages_agree_with_the_numpy_passes():
    # the largest N the compiled chain takes: four middle stages
    p = problem("rpv_class1").with_values(deployment_q=420.0, max_operating_stages=6)
    _assert_same(*_both(p, 6, "altitude"))


def test_payload_drag_with_middle_stages_stays_with_numpy():
    # payload drag makes a middle stage's cost depend on q_s itself: no homogeneity
    p = problem("crew_escape").with_values(max_operating_stages=3)
    assert not dp_compiled.applies(p, 3, [20, 10])
    assert dp_compiled.applies(p, 2, [20, 10])


@pytest.mark.slow
def test_the_default_call_uses_the_compiled_chain_once_its_code_is_in(monkeypatch):
    # before BUILD_AFTER requests nothing is built; then the Function is built and counts
    # towards its compilation, and once its C code is in the default check runs it; the
    # certificate is the same as the numpy passes'
    if native.compiler() is None or not native.enabled():
        pytest.skip("no C compiler, or compiled code turned off")
    without_pair_bound(monkeypatch)  # it would answer first
    dp_compiled.clear_cache()
    p = problem("crew_escape").with_values(deployment_q=1150.0)
    ref = optimize(p, "altitude", stages=2, check="full", diagnose=False)
    assert ref.certified, ref.check["message"]
    calls = []
    real = dp_compiled.solve_chain
    monkeypatch.setattr(dp_compiled, "solve_chain", lambda *a: calls.append(1) or real(*a))
    for _ in range(dp_compiled.BUILD_AFTER):
        res = optimize(p, "altitude", stages=2, diagnose=False)
    assert not calls and len(dp_compiled._CACHE) == 1
    fun = next(iter(dp_compiled._CACHE.values()))
    assert fun.native.ready(wait=True), fun.native.reason
    res = optimize(p, "altitude", stages=2, diagnose=False)
    assert calls and fun.native.state == "native"
    assert res.certified and res.certified_by == "dp"
    assert res.check["lower_bound"] == pytest.approx(ref.check["lower_bound"], rel=_RTOL)
    assert res.check["upper_bound"] == pytest.approx(ref.check["upper_bound"], rel=_RTOL)


def test_nothing_is_built_without_compiled_code(monkeypatch):
    # with compiled code turned off the VM would serve for good, no faster than the
    # numpy passes: the Function is never built, and the numpy passes answer
    monkeypatch.setenv("RECOPT_NATIVE", "0")
    dp_compiled.clear_cache()
    p = problem("crew_escape")
    for _ in range(dp_compiled.BUILD_AFTER + 1):
        r = dp_optimum(p, 2, "altitude", alpha_max=ALPHA_MAX)
    assert r.success and not dp_compiled._CACHE
    _assert_same(r, dp_optimum(p, 2, "altitude", alpha_max=ALPHA_MAX, compiled=False))
