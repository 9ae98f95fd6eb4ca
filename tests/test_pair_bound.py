"""The two-stage bound (recopt.globalcheck.pair) against the DP and a dense sampling.

A proven lower bound must lie at or below the DP's optimum (a feasible design, re-checked
by the DP) and below the smallest cost of a dense sampling of the disreef q (the closed
form of recopt.core.staging, evaluated independently of the bound's interval code); the
optimizer's value certified by it must lie within CERTIFY_RTOL of it and agree with the
DP (``check="full"`` runs both).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from helpers import BOUND_ROUND, certified_by_bound, examples, problem
from recopt import optimize
from recopt.core import staging
from recopt.globalcheck import dp_optimum, pair
from recopt.optimizer.certify import canopy_plan, check_value, pair_plan
from recopt.optimizer.constants import ALPHA_MAX, CERTIFY_RTOL


def _sampled_minimum(p, objective, dar, points=200_001):
    """Smallest f(x) over ``points`` disreef q from the bound's domain (the first stage's
    terminal q, the DAR, q_0, the canopy's opening load) by recopt.core.staging: an upper
    estimate of the relaxed minimum."""
    x1, x2 = p.shock_factors(2)
    w, dll, am, q0, qf = (p.weight, p.design_limit_load, p.payload_drag_area,
                          p.deployment_q, p.final_q)
    a1 = staging.load_limited_drag_area(q0, dll, x1, am)
    qt1 = staging.terminal_q(w, a1, am)
    canopy = p.final_drag_area
    lo = qt1 * (1 + 1e-9)
    if dar is not None:
        lo = max(lo, dll / (x2 * a1 / dar + am))
    hi = q0 if canopy is None else min(q0, dll / (x2 * canopy + am))
    if hi <= lo:
        return math.inf
    x = np.linspace(lo, hi, points)
    area = (np.full_like(x, canopy) if canopy is not None
            else staging.load_limited_drag_area(x, dll, x2, am))
    qt2 = staging.terminal_q(w, area, am)

    def cost(qs, qe, qt):
        alpha = staging.alpha_from_q(qs, qt, qe)
        if objective == "altitude":
            return staging.stage_altitude(qt, alpha, p.density, p.gravity)
        return staging.stage_time(qs, qt, alpha, p.density, p.gravity)

    with np.errstate(all="ignore"):
        first = cost(q0, x, qt1)
        second = np.where(x > qf, np.where(qt2 < qf, cost(x, qf, qt2), np.inf), 0.0)
    total = first + second
    total[~np.isfinite(total)] = np.inf
    return float(np.min(total))


def _two_stage_problem(q0, weight, dll, payload, shock, qf, dar, canopy):
    values = dict(deployment_q=q0, weight=weight, design_limit_load=dll,
                  payload_drag_area=payload, shock_factor=shock, final_q=qf,
                  min_drag_area_ratio=dar, max_time=None, max_altitude_loss=None,
                  final_altitude=None, max_operating_stages=2)
    if canopy is not None:
        values["final_drag_area"] = canopy
    return problem("crew_escape").with_values(**values)


@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_the_crew_escape_is_certified_by_the_bound(objective):
    # Sec. IV.C: the DAR binds (stage 2 opens where its area is (C_D S)_R1 / DAR)
    p = problem("crew_escape")
    certified_by_bound(p, 2, objective, [2])
    full = optimize(p, objective, check="full", diagnose=False)
    assert full.certified is True and full.certified_by == "bound", full.check["message"]
    assert [x["name"] for x in full.check["independent"]] == ["dp"]


@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_an_interior_optimum_is_certified_by_the_bound(objective):
    # a random problem of the generator below whose optimum lies inside the disreef q's
    # domain, far from q_F: intervals of about sqrt(CERTIFY_RTOL) relative width are
    # needed at it, which bisection from the whole domain reached only beyond the
    # bound's MAX_NODES for the time (the DP then certified it)
    p = _two_stage_problem(2432.12416156814, 424.8927368913828, 11106.375118051186,
                           3.279270712084967, 1.8881183206591798, 167.76082852519733,
                           None, None)
    r = certified_by_bound(p, 2, objective, [2])
    found = pair.pair_bound(p, objective, r.value, CERTIFY_RTOL,
                            start=float(r.design.stages.q_disreef[0]))
    assert found.nodes <= pair.MAX_NODES // 2, found


@pytest.mark.slow
@settings(max_examples=examples(30), deadline=None)
@given(q0=st.floats(500.0, 2500.0), weight=st.floats(200.0, 600.0),
       dll=st.floats(8000.0, 20000.0), payload=st.floats(0.5, 12.0),
       shock=st.floats(1.0, 2.0), qf=st.floats(100.0, 400.0),
       dar=st.one_of(st.none(), st.floats(0.1, 0.6)),
       canopy=st.one_of(st.none(), st.floats(3.0, 30.0)),
       objective=st.sampled_from(["altitude", "time"]))
def test_random_two_stage_problems_agree_with_the_dp(q0, weight, dll, payload, shock, qf,
                                                      dar, canopy, objective):
    assume(dll / q0 > payload * (1 + 1e-6))  # the first stage has a positive area
    p = _two_stage_problem(q0, weight, dll, payload, shock, qf, dar, canopy)
    sampled = _sampled_minimum(p, objective, dar if canopy is None else None)
    ref = dp_optimum(p, 2, objective, stages_per_parachute=[2], alpha_max=ALPHA_MAX,
                     compiled=False)
    # feasible or not, the bound proven for the sampled minimum lies below it
    if math.isfinite(sampled):
        found = pair.pair_bound(p, objective, sampled, CERTIFY_RTOL,
                                dar if canopy is None else None)
        assert found.bound <= sampled * (1 + BOUND_ROUND), (
            f"proven lower bound {found.bound!r} above the sampled {sampled!r}")
    assume(ref.success)
    full = optimize(p, objective, stages=2, check="full", diagnose=False)
    assume(full.success)
    s = full._context.structure
    plan = pair_plan(full._context.problem, s, objective)
    assume(plan is not None)
    found = pair.pair_bound(plan[0], objective, ref.value, CERTIFY_RTOL, plan[2])
    assert found.bound <= ref.value * (1 + BOUND_ROUND), (
        f"proven lower bound {found.bound!r} above the DP's feasible {ref.value!r}")
    if full.certified_by == "bound":
        assert full.certified is True, full.check["message"]
        assert full.value == pytest.approx(ref.value, rel=2 * CERTIFY_RTOL)
        assert [x["certified"] for x in full.check["independent"]] == [True]


@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_a_value_below_the_bound_is_inconsistent(objective):
    # 1e-4 below the optimum is 100 CERTIFY_RTOL below the proven lower bound
    r = optimize(problem("crew_escape"), objective, diagnose=False)
    certified, chk = check_value(r, r.value * (1 - 1e-4))
    assert certified is False and chk["name"] == "bound", chk["message"]
    assert "inconsistent" in str(chk["message"])


def test_a_value_above_the_optimum_is_left_to_the_dp():
    # no interval's bound comes within rtol of a value 1e-4 above the optimum: the bound
    # proves nothing and says so, and the DP finds the better design
    r = optimize(problem("crew_escape"), "altitude", diagnose=False)
    certified, chk = check_value(r, r.value * (1 + 1e-4))
    assert certified is False and chk["name"] == "dp", chk["message"]
    assert any("two-stage bound: no lower bound" in str(x) for x in chk["notes"]), chk


def test_where_the_two_stage_bound_applies():
    p = problem("crew_escape")
    s = optimize(p, "altitude", diagnose=False)._context.structure
    assert pair_plan(p, s, "altitude") == (p, "altitude", 0.3)
    assert pair_plan(p, s, "weighted") is None
    assert not pair.applies(p, 3, "altitude")
    # an existing canopy without payload drag: the canopy bound serves first
    rpv = problem("rpv_class1").with_values(deployment_q=200.0, max_operating_stages=2)
    r = optimize(rpv, "altitude", stages=2, diagnose=False)
    s2 = r._context.structure
    assert s2.canopy and canopy_plan(rpv, s2, "altitude") is not None
    assert pair_plan(rpv, s2, "altitude") is None
    with_payload = rpv.with_values(payload_drag_area=2.0)
    assert pair_plan(with_payload, s2, "altitude") == (with_payload, "altitude", None)


def _second_cost(p, objective, x):
    """h(x), the second stage's cost from x to q_F, by recopt.core.staging (independent of
    the bound's interval code)."""
    x1, x2 = p.shock_factors(2)
    am = p.payload_drag_area
    area = (p.final_drag_area if p.final_drag_area is not None
            else staging.load_limited_drag_area(x, p.design_limit_load, x2, am))
    qt = staging.terminal_q(p.weight, area, am)
    alpha = staging.alpha_from_q(x, qt, p.final_q)
    if objective == "altitude":
        return staging.stage_altitude(qt, alpha, p.density, p.gravity)
    return staging.stage_time(x, qt, alpha, p.density, p.gravity)


#: the interior problem above, without and with an existing canopy (q_T' = 0), and the crew
#: escape (its DAR bounds x below)
_SLOPE_CASES = [
    ("interior", (2432.12416156814, 424.8927368913828, 11106.375118051186, 3.279270712084967,
                  1.8881183206591798, 167.76082852519733, None, None)),
    ("canopy", (2432.12416156814, 424.8927368913828, 11106.375118051186, 3.279270712084967,
                1.8881183206591798, 167.76082852519733, None, 10.0)),
    ("crew_escape", None),
]


@pytest.mark.parametrize("objective", ["altitude", "time"])
@pytest.mark.parametrize("name, values", _SLOPE_CASES)
def test_the_second_stage_slope_bounds_enclose_its_slope(name, values, objective):
    # second_slope_lo and second_slope_hi bound h' on [a, b] from both sides: by the mean
    # value theorem every difference quotient of h inside [a, b] is a value of h' there
    p = problem("crew_escape") if values is None else _two_stage_problem(*values)
    dar = p.min_drag_area_ratio if p.final_drag_area is None else None
    m = pair.model(p, objective, dar)
    lo, hi = m.domain
    start = max(lo, p.final_q) + 0.05 * (hi - max(lo, p.final_q))  # away from h's kink
    ends = np.linspace(start, hi, 9)
    informative = 0
    for a, b in zip(ends[:-1], ends[1:]):
        a, b = float(a), float(b)
        below = m.second_slope_lo(a, b, m.point(a), m.point(b))
        above = m.second_slope_hi(a, b, m.point(a), m.point(b))
        assert 0.0 <= below <= above, (a, b, below, above)
        xs = np.linspace(a, b, 5)
        h = np.array([_second_cost(p, objective, x) for x in xs])
        # h to about 1e-13 relative (a few dozen roundings of double precision and one
        # log): 1e-12 of max |h| over the step covers the quotient's error many times
        tol = 1e-12 * np.max(np.abs(h)) / (xs[1] - xs[0])
        for i in range(len(xs)):
            for k in range(i + 1, len(xs)):
                slope = (h[k] - h[i]) / (xs[k] - xs[i])
                assert below - tol <= slope <= above + tol, (a, b, below, slope, above)
        informative += 0.0 < below and above < math.inf
    # bounds that say something: most intervals have a positive lower and a finite upper
    assert informative >= len(ends) // 2, informative
