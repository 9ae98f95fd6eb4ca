"""The convex parts (recopt.globalcheck.convex): staging LP in ln q, altitude convex in q, time
in sqrt q.

Reference values: Eq. (19), (20) and (33a) of the report with alpha = 1 (the LP's
closure), the RPV final canopy of Sec. IV.A (Eq. 1 and the DAR), numerical Hessians of
the closed form (recopt.core.staging), and the dynamic-programming optimum
(recopt.globalcheck), an independent global method.
"""

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from helpers import examples, problem
from recopt.core import staging
from recopt.globalcheck import convex, dp_optimum

# every test here builds a cvxpy program, and importing cvxpy alone costs a worker more than
# the slow threshold (helpers.SLOW_SECONDS): the convex check is the full run's
pytestmark = pytest.mark.slow

LOW_G = problem("low_g").with_values(final_altitude=None)
RPV = problem("rpv_class1")
BETA_LOW_G = LOW_G.weight * LOW_G.shock_factor / LOW_G.design_limit_load  # 0.5357


def test_feasibility_is_eq_20():
    # Eq. (20) with alpha = 1: N_real = ln(67/748)/ln(.5357) = 3.86, so N = 3 is impossible
    # and N = 4 possible (the report's low-g table starts at N = 4, Sec. IV.B)
    n_real = staging.operating_stages(LOW_G.deployment_q, LOW_G.final_q, 1.0, LOW_G.weight,
                                      LOW_G.shock_factor, LOW_G.design_limit_load)
    assert 3 < n_real < 4
    assert not convex.staging_feasibility(LOW_G, 3).success
    r = convex.staging_feasibility(LOW_G, 4)
    assert r.success
    # the max-margin staging is equal alpha: margin (ln(q_F/q_0) - N ln beta)/N
    expected = (math.log(LOW_G.final_q / LOW_G.deployment_q) - 4 * math.log(BETA_LOW_G)) / 4
    assert r.value == pytest.approx(expected, rel=1e-6)
    a = staging.equal_alpha(LOW_G.deployment_q, LOW_G.final_q, 4, LOW_G.weight,
                            LOW_G.shock_factor, LOW_G.design_limit_load)  # Eq. (19): .9757
    assert np.allclose(r.alphas, a, rtol=1e-6)


@pytest.mark.parametrize("stages", [4, 6, 9])
def test_q0_bound_without_parachute_limits_is_eq_19_with_alpha_one(stages):
    # Eq. (19) solved for q_0 with every alpha = 1: q_0 = q_F / beta^N
    expected = staging.deployment_q_for_alphas(LOW_G.final_q, [1.0] * stages, LOW_G.weight,
                                               LOW_G.shock_factor, LOW_G.design_limit_load)
    r = convex.max_deployment_q_bound(LOW_G, stages, stages_per_parachute=None)
    assert r.success
    assert r.value == pytest.approx(expected, rel=1e-7)


def test_rpv_envelope_bound_from_the_final_canopy():
    # Sec. IV.A: one parachute stage (M = 1), DAR .22, the existing 100 ft^2 canopy last.
    # Its opening load (Eq. 1) caps q_DR(N-1) at DLL/(X_S A_F) = 16800/150 = 112 psf and its
    # DAR caps q_0 at DLL/(X_S A_F DAR) = 509.09 psf; with N = 2 the first stage's decay
    # (beta = .4018) caps q_0 at 112/beta = 278.76 psf.
    beta = RPV.weight * RPV.shock_factor / RPV.design_limit_load
    q_open = RPV.design_limit_load / (RPV.shock_factor * RPV.final_drag_area)
    assert convex.max_deployment_q_bound(RPV, 1).value == pytest.approx(q_open, rel=1e-7)
    assert convex.max_deployment_q_bound(RPV, 2).value == pytest.approx(q_open / beta, rel=1e-7)
    r3 = convex.max_deployment_q_bound(RPV, 3)
    assert r3.value == pytest.approx(q_open / RPV.min_drag_area_ratio, rel=1e-7)
    best = convex.max_deployment_q_bound(RPV)  # N up to max_operating_stages = 3
    assert best.stages == 3 and best.value == pytest.approx(r3.value, rel=1e-9)
    # q_0 = 748 psf is beyond the bound for every N, as the report found by hand; its final
    # design at q_0 = 384.98 psf (Sec. IV.A final table) is inside it
    assert not convex.min_stages(RPV, max_stages=6).success
    assert convex.staging_feasibility(RPV, 3, [3], q0=384.98).success


@pytest.mark.slow
def test_min_stages_and_eq_33a():
    # without a parachute limit: floor(N_real) + 1 = 4 (Eq. 20)
    assert convex.min_stages(LOW_G).stages == 4
    # Eq. (33a) with alpha = 1: M >= ln(q_F/q_0)/(ln DAR + ln beta) = 1.13, so one parachute
    # stage can never do it and two can
    m_min = staging.min_parachute_stages_from_q(LOW_G.deployment_q, LOW_G.final_q,
                                                LOW_G.min_drag_area_ratio, 1.0, LOW_G.weight,
                                                LOW_G.shock_factor, LOW_G.design_limit_load)
    assert 1 < m_min < 2
    one = LOW_G.with_values(max_parachute_stages=1).with_design(stages_per_parachute=None)
    assert not convex.min_stages(one, max_stages=12).success
    # ... also with as many stages as wanted in that one parachute: the LP at N = 30
    assert not convex.staging_feasibility(one, 30, [30]).success
    two = LOW_G.with_values(max_parachute_stages=2).with_design(stages_per_parachute=None)
    r = convex.min_stages(two)
    assert r.success and r.stages == 4  # e.g. [2, 2]: 2 (ln 1/beta) <= ln 1/DAR in each


@pytest.mark.parametrize("objective", ["altitude", "time"])
@pytest.mark.parametrize("stages", [4, 7, 10])
def test_convex_optimum_equals_the_dp(objective, stages):
    # two independent global methods: the exponential-cone program (Clarabel, tolerances
    # 1e-8) and the DP polished by SLSQP; both values are closed-form re-evaluations of
    # feasible designs, so they agree to the solvers' accuracy (1e-7 relative)
    c = convex.convex_optimum(LOW_G, stages, objective)
    assert c.success, c.message
    assert c.design.feasible
    dp = dp_optimum(LOW_G, stages, objective, grid=1500,
                    stages_per_parachute=c.stages_per_parachute)
    assert c.value == pytest.approx(dp.value, rel=1e-7)
    assert dp.lower_bound * (1 - 1e-7) <= c.value <= dp.grid_value


def test_the_limit_in_the_same_variables_is_a_constraint():
    # the file's ALT_F = 3000 ft allows 17,000 ft, below the 23,797 ft minimum at N = 6
    full = problem("low_g")
    r = convex.convex_optimum(full, 6, "altitude")
    assert not r.success and r.status == "infeasible"
    # a time limit just above the minimum t_N = 41.342 s (DP, N = 6) is met with equality
    t_min = convex.convex_optimum(LOW_G, 6, "time").value
    r = convex.convex_optimum(LOW_G.with_values(max_time=t_min * 1.001), 6, "time")
    assert r.success and r.value == pytest.approx(t_min, rel=1e-7)


@pytest.mark.parametrize("problem, objective, text", [
    (problem("crew_escape"), "altitude", "payload drag"),
    (RPV, "altitude", "final canopy"),
    (LOW_G, "weighted", "not convex"),
])
def test_non_convex_cases_are_unsupported(problem, objective, text):
    r = convex.convex_optimum(problem, 3, objective)
    assert r.status == "unsupported" and not r.success and text in r.message


def _stage(beta, qs, qe, what):
    dll, w, rho, g = 16800.0, 16800.0 * beta / 1.5, 0.002, 32.2
    area = staging.load_limited_drag_area(qs, dll, 1.5)
    qt = staging.terminal_q(w, area)
    a = staging.alpha_from_q(qs, qt, qe)
    if what == "z":
        return staging.stage_altitude(qt, a, rho, g)
    return staging.stage_time(qs, qt, a, rho, g)


def _hessian(f, point, step):
    point = np.asarray(point, dtype=float)
    h = np.zeros((2, 2))
    for i in range(2):
        for j in range(2):
            ei, ej = np.eye(2)[i] * step[i], np.eye(2)[j] * step[j]
            h[i, j] = (f(*(point + ei + ej)) - f(*(point + ei - ej)) - f(*(point - ei + ej))
                       + f(*(point - ei - ej))) / (4 * step[i] * step[j])
    return np.linalg.eigvalsh(h)


@settings(max_examples=30, deadline=None)
@given(beta=st.floats(0.1, 0.8), alpha=st.floats(0.02, 0.97))
def test_convexity_in_q_and_sqrt_q(beta, alpha):
    # numerical Hessians of the closed-form stage costs (Eqs. 51, 55): z is convex in
    # (q_s, q_e), t in (u_s, u_e) = sqrt(2 q / rho); both are homogeneous (degree 1 in
    # those variables), so one eigenvalue is ~0 and the other positive
    qs = 500.0
    qe = qs * (1.0 - alpha * (1.0 - beta))
    rho = 0.002
    ez = _hessian(lambda a, b: _stage(beta, a, b, "z"), [qs, qe], [1e-3 * qs, 1e-3 * qe])
    assert ez[0] >= -1e-4 * ez[1] and ez[1] > 0, ez
    us, ue = math.sqrt(2 * qs / rho), math.sqrt(2 * qe / rho)
    et = _hessian(lambda a, b: _stage(beta, rho * a * a / 2, rho * b * b / 2, "t"), [us, ue],
                  [1e-3 * us, 1e-3 * ue])
    assert et[0] >= -1e-4 * et[1] and et[1] > 0, et


def test_not_convex_in_ln_q_nor_time_in_q():
    # the brief's candidate, ln q, fails at small alpha: a negative Hessian eigenvalue of
    # z in (ln q_s, ln q_e) at alpha = .2 (beta = .5357, low-g), and t is not convex in q
    beta, qs = BETA_LOW_G, 500.0
    qe = qs * (1.0 - 0.2 * (1.0 - beta))
    ez = _hessian(lambda a, b: _stage(beta, math.exp(a), math.exp(b), "z"),
                  [math.log(qs), math.log(qe)], [1e-3, 1e-3])
    assert ez[0] < -1e-2 * ez[1], ez
    et = _hessian(lambda a, b: _stage(beta, a, b, "t"), [qs, qe], [1e-3 * qs, 1e-3 * qe])
    assert et[0] < -1e-3 * et[1], et


@settings(max_examples=examples(6), deadline=None)
@given(weight=st.floats(1500.0, 8000.0), ratio=st.floats(0.03, 0.3), stages=st.integers(2, 6),
       objective=st.sampled_from(["altitude", "time"]))
@example(weight=2435.0, ratio=0.14350863247064555, stages=2, objective="altitude")
# Clarabel ran out of iterations here at 1e-10 and at its defaults (convex.FALLBACK_OPTIONS)
@pytest.mark.slow
@example(weight=2201.089528583735, ratio=0.13577752589865916, stages=3, objective="time")
def test_convex_equals_dp_on_random_problems(weight, ratio, stages, objective):
    # two independent global methods on random load-limited problems (no DAR): equal to
    # the solvers' accuracy; the DP on 800 nodes brackets the convex optimum
    # (skipped where the N stages' ln q slack N ln(1/beta) - ln(q_0/q_F) (Eq. 20 with
    # alpha = 1) is below 2%, or below the N node steps the DP's grid may round away:
    # tests/test_globalcheck.py::test_random_problems_between_ideal_and_equal_alpha)
    grid = 800
    p = LOW_G.with_values(weight=weight, final_q=LOW_G.deployment_q * ratio,
                          min_drag_area_ratio=None)
    beta = weight * p.shock_factor / p.design_limit_load
    slack = stages * math.log(1.0 / beta) - math.log(1.0 / ratio)
    assume(beta**stages < ratio * 0.98 and slack > stages * math.log(1.0 / ratio) / (grid - 1))
    c = convex.convex_optimum(p, stages, objective)
    dp = dp_optimum(p, stages, objective, grid=grid)
    assert c.success and dp.success, (c.message, dp.message)
    assert c.value == pytest.approx(dp.value, rel=1e-6)
    # upper end: the grid design is feasible, so the global optimum is below it; the
    # convex value may lie above the true optimum by Clarabel's relative gap tolerance
    # (1e-8, its default), and a grid node can land within 1e-9 of the optimum (found by
    # hypothesis: weight 2435, ratio .1435, N = 2: convex 1.4e-9 above the grid design)
    assert dp.lower_bound * (1 - 1e-6) <= c.value <= dp.grid_value * (1 + 1e-8)


def test_largest_q0_under_the_altitude_limit():
    # low-g with its ALT_F (z_N <= 20000 - 3000 = 17,000 ft, Sec. IV.B): at q_0 = 748 psf no
    # design meets it; the largest q_0 that does is a convex program in q (maximise q_0,
    # z_N convex). Independent check: the DP's minimum z_N at that q_0 is the limit itself.
    full = problem("low_g")
    r = convex.convex_optimum(full, 6, "q0")
    assert r.success, r.message
    assert r.stages_per_parachute == [3, 3] and r.value < full.deployment_q
    assert r.design.altitude_loss == pytest.approx(17000.0, rel=1e-6)
    dp = dp_optimum(full.with_values(deployment_q=r.value), 6, "altitude", grid=1500,
                    stages_per_parachute=[3, 3], check_limits=False)
    assert dp.value == pytest.approx(17000.0, rel=1e-6)
    # a time limit as well (40 s): each kind of limit is a relaxation in its own variables;
    # here the altitude one binds and its design meets the time limit
    both = convex.convex_optimum(full.with_values(max_time=40.0), 6, "q0")
    assert both.success and both.value == pytest.approx(r.value, rel=1e-9)
    assert both.design.total_time <= 40.0 and "relaxations" in both.message


def test_cutter_time_is_convex_in_sqrt_q():
    # one parachute stage, no DAR: the cutter delay is the time of the first N - 1 stages
    # (convex in u); reference: the DP (recopt.globalcheck) with the same alpha bound
    # 1 - 1e-4; both re-evaluated, agreement to the solvers' accuracy
    p = LOW_G.with_values(min_drag_area_ratio=None).with_design(stages_per_parachute=None)
    for n in (4, 7):
        c = convex.convex_optimum(p, n, "cutter_time")
        dp = dp_optimum(p, n, "cutter_time", grid=1500)
        assert c.success and dp.success
        assert c.value == pytest.approx(dp.value, rel=1e-6)
        assert c.alphas[-1] == pytest.approx(convex.DEFAULT_ALPHA_MAX, rel=1e-6)


def test_q0_agrees_with_ipopt():
    from recopt.optimizer import optimize

    full = problem("low_g")
    for n, limits in ((4, {}), (8, {"final_altitude": None, "max_time": 40.0,
                                    "max_cutter_time": 25.0})):
        p = full.with_values(**limits)
        res = optimize(p, "q0", stages=n, check=False, diagnose=False)
        assert res.success
        c = convex.convex_optimum(p, n, "q0", stages_per_parachute=res.design.stages_per_parachute)
        assert c.success, c.message
        # IPOPT is local; the convex optimum is global: they agree to IPOPT's tolerance
        assert c.value == pytest.approx(res.value, rel=1e-6)
