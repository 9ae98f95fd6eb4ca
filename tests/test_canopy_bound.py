"""The canopy branch and bound (recopt.globalcheck.canopy) against the DP.

Reference: the numpy passes of the dynamic program over ln q
(:func:`recopt.globalcheck.dp_optimum`, ``compiled=False``), an independent search of the
whole problem. Its design meets every constraint, so its value is an upper bound of the
optimum: a proven lower bound may not exceed it beyond round-off (1e-12 relative: both
evaluate the same closed form). Its bracket's lower end is an estimate, not a proof; the
optimizer's certified value lies within CERTIFY_RTOL of the canopy bound and within the
DP's bracket (CERTIFY_RTOL as well), so the two agree to 2 CERTIFY_RTOL.
"""

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from helpers import BOUND_ROUND, certified_by_bound, examples, problem
from recopt.globalcheck import canopy, dp_optimum
from recopt.optimizer import check_value, optimize
from recopt.optimizer.certify import canopy_plan
from recopt.optimizer.constants import ALPHA_MAX, CERTIFY_RTOL


def _canopy_problem(n, q_scale, size, limits):
    # the RPV (Sec. IV.A) with a 100-115 ft^2 canopy at 250-400 psf (N = 3) or 180-240
    # psf (N = 2: one reefed stage reaches the canopy's opening q only from there), with
    # or without its altitude and cutter limits (which the bound leaves out)
    q0 = 250.0 + 150.0 * q_scale if n == 3 else 180.0 + 60.0 * q_scale
    values = dict(deployment_q=q0, final_drag_area=100.0 + 15.0 * size,
                  max_operating_stages=n)
    if not limits:
        values.update(max_altitude_loss=None, max_cutter_time=None, final_altitude=None)
    return problem("rpv_class1").with_values(**values)


def _bound(result):
    ctx = result._context
    plan = canopy_plan(ctx.problem, ctx.structure, ctx.objective)
    assert plan is not None, "the canopy bound does not apply"
    return canopy.canopy_bound(plan[0], plan[1], plan[2], result.value, CERTIFY_RTOL,
                               plan[3], plan[4])


@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_the_benchmark_case_is_certified_by_the_bound(objective):
    certified_by_bound(problem("rpv_class1").with_values(deployment_q=360.0), 3, objective, [3])


@pytest.mark.slow
@settings(max_examples=examples(20), deadline=None)
@given(n=st.integers(2, 3), q_scale=st.floats(0.0, 1.0), size=st.floats(0.0, 1.0),
       limits=st.booleans(), objective=st.sampled_from(["altitude", "time"]))
def test_random_canopy_problems_agree_with_the_dp(n, q_scale, size, limits, objective):
    p = _canopy_problem(n, q_scale, size, limits)
    ref = dp_optimum(p, n, objective, stages_per_parachute=[n], alpha_max=ALPHA_MAX,
                     compiled=False)
    assume(ref.success)  # a design of N stages exists (the DP finds and re-checks it)
    full = optimize(p, objective, stages=n, check="full", diagnose=False)
    assert full.success, full.message
    found = _bound(full)
    assert found.bound <= ref.value * (1 + BOUND_ROUND), (
        f"proven lower bound {found.bound!r} above the DP's feasible {ref.value!r}")
    assert full.certified is True, full.check["message"]
    assert full.value == pytest.approx(ref.value, rel=2 * CERTIFY_RTOL)
    names = {full.check["name"]} | {x["name"] for x in full.check["independent"]}
    assert {"bound", "dp"} <= names, names


@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_a_value_below_the_bound_is_inconsistent(objective):
    # 1e-4 below the optimum is 100 CERTIFY_RTOL below the proven lower bound
    r = optimize(problem("rpv_class1").with_values(deployment_q=360.0), objective, stages=3,
                 diagnose=False)
    certified, chk = check_value(r, r.value * (1 - 1e-4))
    assert certified is False and chk["name"] == "bound", chk["message"]
    assert "inconsistent" in str(chk["message"])


def test_a_value_above_the_optimum_is_left_to_the_dp():
    # no interval's bound comes within rtol of a value 1e-4 above the optimum: the bound
    # proves nothing and says so, and the DP finds the better design
    r = optimize(problem("rpv_class1").with_values(deployment_q=360.0), "altitude",
                 stages=3, diagnose=False)
    certified, chk = check_value(r, r.value * (1 + 1e-4))
    assert certified is False and chk["name"] == "dp", chk["message"]
    assert any("canopy bound: no lower bound" in str(x) for x in chk["notes"]), chk


def test_payload_drag_and_four_stages_are_left_to_the_dp():
    # payload drag breaks the homogeneity the convexity rests on; N = 4 has two reefed
    # q between the first and the canopy
    p = problem("rpv_class1").with_values(deployment_q=360.0)
    s = optimize(p, "altitude", stages=3, diagnose=False)._context.structure
    assert canopy_plan(p, s, "altitude") is not None
    assert canopy_plan(p.with_values(payload_drag_area=2.0), s, "altitude") is None
    assert not canopy.applies(p, 4, "altitude")
    assert not canopy.applies(p, 3, "weighted")
