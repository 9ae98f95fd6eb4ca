"""The duality-gap certificate (recopt.optimizer.kkt) against the independent global methods.

Where the problem is convex (load-limited stages, no payload drag, no existing canopy) the
default check of ``optimize`` is the duality gap of the NLP's own point in the convex
coordinates. It must agree with the exponential-cone program (recopt.globalcheck.convex, cvxpy +
Clarabel) and the dynamic programme (recopt.globalcheck) on the cases docs/optimize.md lists,
and it must refuse a wrong point.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from helpers import load_limited_problem, problem
from recopt.core import staging
from recopt.optimizer import ALPHA_MAX, CERTIFY_RTOL, check_value, kkt, optimize
from recopt.procedure import evaluate

LOW_G = problem("low_g").with_values(final_altitude=None)


def _certificate(problem, result, value=None):
    d = result.design
    return kkt.kkt_certificate(problem, d, result.objective, d.stages_per_parachute,
                               ALPHA_MAX, value=value, rtol=CERTIFY_RTOL)


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_low_g_certificate_agrees_with_the_convex_program_and_the_dp(objective,
                                                                      load_limited_dp):
    # docs/optimize.md, "Global check": the low-g problem for every N from 4 to 10, altitude and
    # time; the three methods agree to CERTIFY_RTOL (the certificate's own tolerance)
    from recopt.globalcheck.convex import convex_optimum

    for n in range(4, 11):
        r = optimize(LOW_G, objective, stages=n, diagnose=False)
        assert r.success and r.certified is True and r.certified_by == "kkt", (n, r.check)
        assert r.check["gap"] <= CERTIFY_RTOL
        spp = r.design.stages_per_parachute
        cv = convex_optimum(LOW_G, n, objective, stages_per_parachute=spp,
                            alpha_max=ALPHA_MAX)
        assert cv.success, cv.message
        assert r.value == pytest.approx(cv.value, rel=CERTIFY_RTOL), (n, r.value, cv.value)
        # the proven bound is below the convex program's optimum (up to its tolerance)
        assert r.check["bound"] <= cv.value * (1 + CERTIFY_RTOL)
        dp = load_limited_dp(LOW_G, n, objective, spp)
        assert dp.success, dp.message
        tol = CERTIFY_RTOL * abs(dp.upper_bound)
        assert dp.lower_bound - tol <= r.value <= dp.upper_bound + tol, (n, r.value, dp)


@pytest.mark.slow
def test_full_check_runs_the_independent_methods():
    # check="full": the certificate decides, the convex program and the DP run beside it
    r = optimize(LOW_G, "altitude", stages=6, diagnose=False, check="full")
    assert r.certified is True and r.certified_by == "kkt"
    names = {x["name"]: x["certified"] for x in r.check["independent"]}
    assert names == {"convex": True, "dp": True}, r.check


def _suboptimal_feasible(problem, result, shift):
    """The optimum with alpha_1 moved by ``shift`` and alpha_N re-solved to end at q_F."""
    d = result.design
    alphas = list(d.stages.alpha)
    alphas[0] = min(max(alphas[0] + shift, 0.0), ALPHA_MAX)
    n = len(alphas)
    seq = staging.stage_sequence(problem.deployment_q, alphas, problem.weight,
                                 problem.design_limit_load, problem.shock_factors(n),
                                 problem.density, problem.gravity)
    alphas[-1] = float(staging.alpha_for_final_q(seq.q_start[-1], seq.q_terminal[-1],
                                                 problem.final_q))
    return evaluate(problem, problem.deployment_q, alphas, None, d.stages_per_parachute, [])


@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_a_wrong_point_is_refused(objective):
    # a feasible design 1e-3 .. 1e-2 of alpha_1 away from the optimum: worse than the
    # optimum, so its duality gap exceeds CERTIFY_RTOL and it is not certified
    r = optimize(LOW_G, objective, stages=6, diagnose=False)
    for shift in (-0.01, -0.002, 0.002):
        d = _suboptimal_feasible(LOW_G, r, shift)
        assert d.feasible, (shift, d.violations)
        fake = dataclasses.replace(r, design=d)
        c = _certificate(LOW_G, fake)
        assert c.certified is None, (shift, c)
        assert c.gap > CERTIFY_RTOL, (shift, c.gap)
        assert "not certified" in c.message


def test_an_infeasible_point_is_inconsistent():
    # alpha_1 lowered, nothing re-solved: the design misses q_F (infeasible), and its
    # altitude is below the proven minimum: the certificate says so (False)
    r = optimize(LOW_G, "altitude", stages=6, diagnose=False)
    alphas = list(r.design.stages.alpha)
    alphas[0] -= 0.01
    d = evaluate(LOW_G, LOW_G.deployment_q, alphas, None, r.design.stages_per_parachute, [])
    assert not d.feasible
    fake = dataclasses.replace(r, design=d)
    c = _certificate(LOW_G, fake)
    assert c.certified is False and "inconsistent" in c.message, c


@pytest.mark.parametrize("objective", ["altitude", "time", "cutter_time"])
def test_a_wrong_value_is_refused(objective):
    r = optimize(LOW_G, objective, stages=6, diagnose=False)
    assert r.certified_by == "kkt"
    for factor, word in ((0.999, "inconsistent"), (1.001, "not optimal")):
        ok, chk = check_value(r, r.value * factor)
        assert ok is False and word in chk["message"], (factor, chk)


@st.composite
def _convex_problems(draw):
    return load_limited_problem(draw, q0_ratio=(2.0, 40.0)), draw(st.integers(0, 2))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(_convex_problems(), st.sampled_from(["altitude", "time", "cutter_time", "q0"]))
@pytest.mark.slow
def test_certificate_never_contradicts_the_convex_program(case, objective):
    # a certified value is the convex program's optimum to CERTIFY_RTOL; the certificate
    # never says False for a converged, feasible optimum of the NLP
    from recopt.globalcheck.convex import convex_optimum
    from recopt.procedure import minimum_operating_stages

    problem, extra = case
    _, n_min, _ = minimum_operating_stages(problem)
    n = max(n_min + extra, 2 if objective == "cutter_time" else 1)
    r = optimize(problem, objective, stages=n, diagnose=False, check=False)
    assume(r.success)
    c = _certificate(problem, r)
    assert c.certified is not False, c
    if c.certified:
        cv = convex_optimum(problem, n, objective, stages_per_parachute=r.design.
                            stages_per_parachute, alpha_max=ALPHA_MAX)
        assume(cv.success)
        # Clarabel may leave alpha <= ALPHA_MAX by its tolerance at an active bound; its
        # value is then not the bounded program's optimum (recopt.optimizer.certify's
        # convex_check refuses to compare it, by this measure of the excess decay)
        xs = problem.shock_factors(n)
        excess = sum(abs(math.log(staging.decay_ratio(a, problem.weight, x,
                                                      problem.design_limit_load)
                                  / staging.decay_ratio(ALPHA_MAX, problem.weight, x,
                                                        problem.design_limit_load)))
                     for a, x in zip(cv.alphas, xs) if a > ALPHA_MAX)
        assume(excess <= 0.01 * CERTIFY_RTOL)
        scale = max(abs(cv.value), 1e-12)
        if objective == "q0":  # the bound is an upper bound of the largest q0
            assert c.bound >= cv.value * (1 - CERTIFY_RTOL), (c, cv.value)
        else:
            assert c.bound <= cv.value + CERTIFY_RTOL * scale, (c, cv.value)
        assert math.isfinite(c.gap)
