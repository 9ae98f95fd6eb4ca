"""The global check: dynamic programming over ln q (recopt.globalcheck).

Reference values come from the closed form (recopt.core.staging: Eqs. 4, 19, 51, 55, 59, 61,
the ideal N -> infinity limit of Sec. IV.B), from an independent local solver (scipy
SLSQP on the closed form, from several starts) and from IPOPT (recopt.optimizer).
"""

import math

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st

from helpers import examples, problem
from recopt.core import staging
from recopt.globalcheck import alpha_starts, certify, dp_optimum, multistart
from recopt.optimizer import optimize

# the low-g physics of Sec. IV.B without its ALT_F (every design of that example loses
# more than ALT_0 - ALT_F = 17,000 ft: the report notes ALT_0 may have to rise)
LOW_G = problem("low_g").with_values(final_altitude=None)
GRID = 1500  # nodes over ln(748/67) = 2.41: h = 1.6e-3


def _args(p):
    return (p.weight, p.shock_factor, p.design_limit_load, p.density, p.gravity)


def _equal_alpha_value(p, n, objective):
    w, xs, dll, rho, g = _args(p)
    a = staging.equal_alpha(p.deployment_q, p.final_q, n, w, xs, dll)  # Eq. (19)
    if objective == "altitude":
        return staging.equal_alpha_altitude_loss(n, p.deployment_q, a, w, xs, dll, rho, g)
    return staging.equal_alpha_total_time(n, p.deployment_q, a, w, xs, dll, rho, g)


def _ideal(p, objective):
    fn = staging.ideal_altitude_loss if objective == "altitude" else staging.ideal_time
    return fn(p.deployment_q, p.final_q, p.weight, p.design_limit_load, p.shock_factor,
              p.density, p.gravity)


class _DPOptima(dict):
    """DP optima of low-g (no DAR block) by (N, objective), each solved when first asked for."""

    def __missing__(self, key):
        n, objective = key
        self[key] = dp_optimum(LOW_G, n, objective, grid=GRID, stages_per_parachute=None)
        return self[key]


@pytest.fixture(scope="module")
def low_g_dp():
    """DP optimum of low-g for N = 4..10, both objectives, no DAR block."""
    return _DPOptima()


@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_one_stage_is_the_closed_form(objective):
    # N = 1: the only design is alpha_1 solved so that q_DR1 = q_F (staging.alpha_for_final_q,
    # Sec. IV.A); the DP's single edge goes from node q_0 to node q_F exactly.
    p = LOW_G.with_values(final_q=500.0)  # reachable in one stage: q0 W X_S/DLL = 400.7 psf
    area = staging.load_limited_drag_area(p.deployment_q, p.design_limit_load, p.shock_factor)
    qt = staging.terminal_q(p.weight, area)
    a = staging.alpha_for_final_q(p.deployment_q, qt, p.final_q)
    expected = (staging.stage_altitude(qt, a, p.density, p.gravity) if objective == "altitude"
                else staging.stage_time(p.deployment_q, qt, a, p.density, p.gravity))
    r = dp_optimum(p, 1, objective, grid=200)
    assert r.success, r.message
    assert r.alphas[0] == pytest.approx(a, rel=1e-12)
    assert r.value == pytest.approx(expected, rel=1e-12)


@pytest.mark.parametrize("objective", ["altitude", "time"])
@pytest.mark.slow
def test_dp_beats_equal_alpha_and_respects_the_ideal_limit(low_g_dp, objective):
    # Eq. (61) / (59) with the exact equal alpha of Eq. (19) is one feasible design, so the
    # global optimum cannot be worse; the N -> infinity limit of Sec. IV.B is a lower bound
    # for every finite N; and one more stage never hurts (a stage with alpha = 0 costs 0).
    ideal = _ideal(LOW_G, objective)
    previous = math.inf
    for n in range(4, 11):
        r = low_g_dp[(n, objective)]
        assert r.success, r.message
        equal = _equal_alpha_value(LOW_G, n, objective)
        assert r.value < equal, f"N = {n}: DP {r.value:.6g} not below equal alpha {equal:.6g}"
        assert r.value < previous, f"N = {n}: DP {r.value:.6g} not below N - 1: {previous:.6g}"
        assert r.lower_bound > ideal, f"N = {n}: lower bound {r.lower_bound} below the ideal"
        assert r.lower_bound <= r.value <= r.grid_value
        previous = r.value
    # the gain over equal alpha at N = 4 (alpha = .9757): several percent for altitude
    r4 = low_g_dp[(4, objective)]
    assert r4.value / _equal_alpha_value(LOW_G, 4, objective) < (0.97 if objective == "altitude"
                                                                 else 0.995)


@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_the_design_is_re_evaluated_and_feasible(low_g_dp, objective):
    r = low_g_dp[(6, objective)]
    d = r.design
    assert d.feasible, d.violations
    assert d.final_q == pytest.approx(LOW_G.final_q, rel=1e-12)  # ends at q_F
    assert max(d.stages.load) == pytest.approx(LOW_G.design_limit_load, rel=1e-12)
    assert r.alphas == list(d.stages.alpha)


def test_grid_refinement_converges():
    # the hardest case (N = 4, alpha near .99): the grid optimum approaches the polished
    # continuous optimum as h^2 (interior optimum); the polished value does not depend on
    # the grid (same basin), and the rounding estimate covers the observed grid error
    values, gaps = [], []
    for points in (250, 500, 1000):
        r = dp_optimum(LOW_G, 4, "altitude", grid=points, stages_per_parachute=None)
        assert r.success
        values.append(r.value)
        gaps.append(r.grid_value - r.value)
        assert r.grid_value - r.value <= r.error_estimate, (points, r.grid_value, r.value,
                                                           r.error_estimate)
    assert gaps[0] > 2.5 * gaps[1] > 0 and gaps[1] > 2.5 * gaps[2] > 0, gaps
    assert max(values) - min(values) <= 1e-7 * values[0], values


@pytest.mark.slow
def test_dar_block_agrees_with_an_independent_local_solver():
    # A binding DAR (0.45 instead of 0.22): parachute stages [3, 3] cannot each take their
    # unconstrained decay. Reference: scipy SLSQP over the alphas on the closed form
    # (recopt.procedure.evaluate) from several random feasible starts; the best converged
    # value is a local optimum, which the global DP must match or beat.
    from scipy.optimize import minimize

    from recopt.procedure import evaluate

    p = LOW_G.with_values(min_drag_area_ratio=0.45)
    spp = [3, 3]
    free = dp_optimum(p, 6, "time", grid=GRID, stages_per_parachute=None)
    r = dp_optimum(p, 6, "time", grid=GRID, stages_per_parachute=spp)
    assert r.success, r.message
    assert r.value > free.value * (1 + 1e-4)  # the DAR binds
    ratios = [r.q_disreef[1] / p.deployment_q, r.q_disreef[4] / r.q_disreef[2]]
    assert min(ratios) == pytest.approx(0.45, rel=1e-6)  # active, within each chute

    def t_n(a):
        return evaluate(p, p.deployment_q, list(a), stages_per_parachute=spp).total_time

    def margins(a):
        d = evaluate(p, p.deployment_q, list(a), stages_per_parachute=spp)
        return np.array([c.margin / max(1.0, abs(c.limit)) for c in d.constraints
                         if c.name in ("min_drag_area_ratio", "final_q")])

    best = math.inf
    for start in alpha_starts(p, 6, count=4, seed=3):
        res = minimize(t_n, start, method="SLSQP", bounds=[(0.0, 0.9999)] * 6,
                       constraints=[{"type": "ineq", "fun": margins}],
                       options={"ftol": 1e-12, "maxiter": 300})
        if res.success and (margins(res.x) >= -1e-9).all():
            best = min(best, res.fun)
    assert math.isfinite(best)
    assert r.value <= best * (1 + 1e-9)
    assert r.value == pytest.approx(best, rel=1e-7)


def test_block_equals_chain_when_the_dar_does_not_bind(low_g_dp):
    # low-g at N = 6 with [3, 3] (the report's choice): DAR .22 is not binding, so the
    # block DP must find the chain's optimum
    r = dp_optimum(LOW_G, 6, "altitude", grid=GRID, stages_per_parachute=[3, 3])
    assert r.success
    assert r.value == pytest.approx(low_g_dp[(6, "altitude")].value, rel=1e-9)


@pytest.mark.parametrize("name, stages, objective, expected", [
    ("crew_escape.toml", 2, "cutter_time", "payload drag"),
    ("rpv_class1.toml", 3, "cutter_time", "final_drag_area"),
    ("low_g.toml", 6, "cutter_time", "not supported"),  # the file's [3, 3]: a max of delays
    ("low_g.toml", 6, "q0", "not supported"),
])
def test_unsupported_cases_are_never_success(name, stages, objective, expected):
    r = dp_optimum(problem(name), stages, objective, grid=200)
    assert not r.success
    assert expected in r.message


def test_infeasible_and_binding_limits_are_not_success():
    # Eq. (20) with alpha = 1: low-g needs N >= 3.86, so 3 stages cannot reach q_F
    r = dp_optimum(LOW_G, 3, "altitude", grid=200)
    assert not r.success and "infeasible" in r.message
    # with ALT_F = 3000 ft of the file the relaxed optimum loses 23,797 ft > 17,000 ft
    full = problem("low_g")
    r = dp_optimum(full, 6, "altitude", grid=GRID)
    assert not r.success and "final altitude" in r.message
    assert dp_optimum(full, 6, "altitude", grid=GRID, check_limits=False).success


def test_certify():
    r = dp_optimum(LOW_G, 5, "time", grid=GRID, stages_per_parachute=None)
    ok, text = certify(r.value, r)
    assert ok, text
    assert not certify(r.value * 1.01, r)[0]  # 1 % worse than a known feasible design
    assert not certify(r.lower_bound * 0.99, r)[0]  # below the global lower bound
    assert "not optimal" in str(certify(r.value * 1.01, r)[1])
    assert "inconsistent" in str(certify(r.lower_bound * 0.99, r)[1])
    # a value that is not a number lies in no bracket (it used to fall through to certified)
    assert not certify(math.nan, r)[0] and not certify(math.inf, r)[0]
    failed = dp_optimum(LOW_G, 3, "time", grid=200)
    assert not certify(1.0, failed)[0]


def test_multistart_and_starts():
    starts = alpha_starts(LOW_G, 5, count=6, seed=1)
    assert len(starts) == 6
    for alphas in starts:  # each start reaches q_F exactly with load-limited stages
        s = staging.stage_sequence(LOW_G.deployment_q, alphas, LOW_G.weight,
                                   LOW_G.design_limit_load, LOW_G.shock_factor, LOW_G.density,
                                   LOW_G.gravity)
        assert s.q_disreef[-1] == pytest.approx(LOW_G.final_q, rel=1e-10)

    class R:
        def __init__(self, v, ok=True):
            self.value, self.success = v, ok

    res = multistart(lambda v: R(v) if v >= 0 else R(v, False), [3.0, 1.0, -5.0, 1.0 + 1e-9])
    assert res.best.value == 1.0 and res.successes == 3 and not res.agree
    res = multistart(lambda v: 1 / 0 if v is None else R(v), [None, 2.0, 2.0])
    assert res.successes == 2 and res.agree and res.best.value == 2.0


@settings(max_examples=examples(8), deadline=None)
@given(weight=st.floats(1000.0, 8000.0), ratio=st.floats(0.02, 0.3),
       stages=st.integers(2, 6), objective=st.sampled_from(["altitude", "time"]))
# found by hypothesis: 4 stages reach q_F with a ln q slack of 0.0051 (Eq. 20 with
# alpha = 1), less than the 4 node steps (h = 0.0054 on 400 nodes) the grid may round away
@example(weight=6514.0, ratio=0.1150009707177871, stages=4, objective="altitude")
def test_random_problems_between_ideal_and_equal_alpha(weight, ratio, stages, objective):
    # invariant: ideal (N -> infinity) < DP optimum <= equal alpha, whenever N stages can
    # reach q_F (Eq. 20 with alpha = 1) on the DP's grid: each stage's drop in ln q must
    # be a whole number of node steps h below ln(1/beta), so up to N h of the slack
    # N ln(1/beta) - ln(q_0/q_F) can be lost to rounding (the DP then says "the grid is
    # too coarse", which is not a wrong answer)
    grid = 400
    p = LOW_G.with_values(weight=weight, final_q=LOW_G.deployment_q * ratio,
                          min_drag_area_ratio=None)
    beta = weight * p.shock_factor / p.design_limit_load
    h = math.log(1.0 / ratio) / (grid - 1)
    assume(stages * math.log(1.0 / beta) - math.log(1.0 / ratio) > stages * h)
    r = dp_optimum(p, stages, objective, grid=grid)
    assert r.success, r.message
    assert _ideal(p, objective) < r.lower_bound
    assert r.value <= _equal_alpha_value(p, stages, objective) * (1 + 1e-12)


@pytest.mark.parametrize("objective", ["altitude", "time"])
@pytest.mark.slow
def test_ipopt_agrees_with_the_dp_on_low_g(low_g_dp, objective):
    # Issue 3, "Done when": the global check agrees with IPOPT on the low-g problem for each
    # N from 4 to 10 for both objectives. IPOPT uses the parachute assignment of its own
    # design (the file's [3, 3] at N = 6, else the equal-alpha design's); the DP is run
    # with the same assignment and the DAR (.22 does not bind here: the values equal the
    # chain's). Tolerance: IPOPT must lie in the DP bracket [lower, upper] widened by the
    # optimizer's CERTIFY_RTOL = 1e-6 (IPOPT's converged tolerance is far smaller; the
    # bracket width itself is set by the grid step h = 1.6e-3: O(h^2) ~ 1e-5 relative), and
    # never be worse than the raw grid design (a feasible point of the same problem).
    for n in range(4, 11):
        res = optimize(LOW_G, objective, stages=n, check=False)
        assert res.success, (n, res.status if hasattr(res, "status") else res)
        spp = res.design.stages_per_parachute
        dp = dp_optimum(LOW_G, n, objective, grid=GRID, stages_per_parachute=spp)
        assert dp.success, dp.message
        tol = 1e-6 * dp.value
        assert dp.lower_bound - tol <= res.value <= dp.upper_bound + tol, (
            f"N = {n}: IPOPT {res.value:.10g} outside the DP bracket "
            f"[{dp.lower_bound:.10g}, {dp.upper_bound:.10g}]")
        assert res.value <= dp.grid_value * (1 + 1e-9)
        assert dp.value == pytest.approx(low_g_dp[(n, objective)].value, rel=1e-7)
        assert np.allclose(res.design.stages.alpha, dp.alphas, atol=1e-4), (n, dp.alphas)


@pytest.mark.slow
def test_cutter_time_agrees_with_ipopt():
    # Minimum reefing cutter time t_DR(N-1) of one parachute stage (no DAR): N - 1 stages to
    # q_cap = q_F / (1 + alpha_max (beta - 1)), then alpha_N = alpha_max. Reference: IPOPT
    # (recopt.optimizer, same alpha bound 1 - 1e-4); tolerance: the DP bracket widened by
    # the optimizer's CERTIFY_RTOL = 1e-6, as in test_ipopt_agrees_with_the_dp_on_low_g.
    p = LOW_G.with_values(min_drag_area_ratio=None).with_design(stages_per_parachute=None)
    time_only = dp_optimum(p, 6, "time", grid=GRID)
    for n in (4, 7):
        dp = dp_optimum(p, n, "cutter_time", grid=GRID)
        assert dp.success, dp.message
        assert dp.alphas[-1] == pytest.approx(1 - 1e-4, rel=1e-12)
        assert dp.value == pytest.approx(dp.design.cutter_time, rel=1e-12)
        res = optimize(p, "cutter_time", stages=n, check=False)
        assert res.success
        tol = 1e-6 * dp.value
        assert dp.lower_bound - tol <= res.value <= dp.upper_bound + tol
    # one parachute stage with the DAR .22 of the file: q_DR5 >= .22 q_0 = 164.6 psf, but
    # the last stage reaches q_F = 67 psf only from q_DR5 <= 125.1 psf (alpha_N <= .9999)
    r = dp_optimum(LOW_G, 6, "cutter_time", grid=200, stages_per_parachute=[6])
    assert not r.success and "infeasible" in r.message
    # the cutter time of N = 6 is below its t_N-optimal design's total time
    assert dp_optimum(p, 6, "cutter_time", grid=GRID).value < time_only.value


@pytest.mark.slow
def test_weighted_objective_between_the_pure_optima(low_g_dp):
    # w_z z_N + w_t t_N: its optimum scores no worse than the z-optimal and the t-optimal
    # designs (both feasible); the DAR .22 of [3, 3] does not bind, so the DP (which solves
    # the weighted case without the DAR and then checks it) applies. Reference: IPOPT's
    # weighted objective w_t t/t_ref + w_z z/z_ref (t_ref, z_ref of its baseline).
    from recopt.optimizer import baseline_refs

    res = optimize(LOW_G, "weighted", stages=6, weights=(1.0, 1.0), check=False)
    assert res.success
    t_ref, z_ref = baseline_refs(res.baseline)
    w = (1.0 / z_ref, 1.0 / t_ref)
    dp = dp_optimum(LOW_G, 6, "weighted", grid=GRID, weights=w,
                    stages_per_parachute=res.design.stages_per_parachute)
    assert dp.success, dp.message
    for obj in ("altitude", "time"):
        d = low_g_dp[(6, obj)].design
        assert dp.value <= w[0] * d.altitude_loss + w[1] * d.total_time
    tol = 1e-6 * dp.value
    assert dp.lower_bound - tol <= res.value <= dp.upper_bound + tol
    # with a binding DAR (.45) the relaxation violates it: not success, never a false answer
    tight = dp_optimum(LOW_G.with_values(min_drag_area_ratio=0.45), 6, "weighted", grid=GRID,
                       weights=w, stages_per_parachute=[3, 3])
    assert not tight.success and "DAR binds" in tight.message


@pytest.mark.parametrize("name, values, stages", [
    ("crew_escape.toml", {}, 2),  # payload drag 7 ft^2; DAR .3 binds (Sec. IV.C)
    ("crew_escape.toml", {"max_operating_stages": 3}, 3),
    ("rpv_class1.toml", {"deployment_q": 360.0}, 3),  # canopy 100 ft^2, inside the envelope
])
@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_payload_and_canopy_chain_agrees_with_ipopt(name, values, stages, objective):
    # Without the Sec. II-III scaling: every edge straight from the closed form, the DAR of
    # the one parachute stage and the canopy's opening load as node bounds. Reference:
    # IPOPT; tolerance as in test_ipopt_agrees_with_the_dp_on_low_g.
    p = problem(name).with_values(**values)
    res = optimize(p, objective, stages=stages, check=False)
    assert res.success
    dp = dp_optimum(p, stages, objective, grid=GRID,
                    stages_per_parachute=res.design.stages_per_parachute)
    assert dp.success, dp.message
    assert dp.design.feasible
    tol = 1e-6 * dp.value
    assert dp.lower_bound - tol <= res.value <= dp.upper_bound + tol
    if name == "crew_escape.toml" and stages == 2 and objective == "altitude":
        # Sec. IV.C: 786 ft with the DAR-limited areas; the optimum is no worse
        assert dp.value <= 786.0


@settings(max_examples=examples(12), deadline=None)
@given(st.sampled_from(["crew_escape", "rpv_class1"]), st.floats(0.85, 1.0),
       st.floats(0.6, 1.3), st.sampled_from(["altitude", "time"]))
@pytest.mark.slow
def test_payload_and_canopy_dp_is_never_beaten_by_ipopt(name, q_scale, size, objective):
    # the banded DP (a global search on the coarse grid, then two bands of denser nodes
    # near its path) on random payload-drag (crew escape, 2 stages) and canopy (RPV at
    # 300-380 psf, 3 stages) problems: its re-evaluated design is feasible, no worse than
    # IPOPT's local optimum beyond the certificate's 1e-6, and its bracket holds its value
    base = problem(name)
    if name == "crew_escape":
        p, n = base.with_values(deployment_q=1200.0 * q_scale,
                                payload_drag_area=7.0 * size), 2
    else:
        p, n = base.with_values(deployment_q=380.0 * q_scale,
                                final_drag_area=100.0 * size, max_altitude_loss=None,
                                max_cutter_time=None, final_altitude=None), 3
    res = optimize(p, objective, stages=n, check=False, diagnose=False)
    assume(res.success)
    dp = dp_optimum(p, n, objective, stages_per_parachute=res.design.stages_per_parachute,
                    alpha_max=staging.ALPHA_MAX)
    assert dp.success, dp.message
    assert dp.design.feasible
    assert dp.value <= res.value * (1 + 1e-6), (dp.value, res.value)
    assert dp.lower_bound <= dp.value <= dp.upper_bound


def test_rpv_envelope_is_certified():
    # Sec. IV.A: the Class I RPV misses its 7000 ft limit at q_0 = 384.98 psf with the
    # report's alphas (7369 ft, ERRATA.md); with the best alphas the DP's smallest altitude
    # loss there is still above 7000 ft, so q_0 must come down. At the optimizer's largest
    # q_0 the DP reaches 7000 ft, and 0.2 % higher (about 14 ft more, far outside the DP
    # bracket of about 1.5 ft) its lower bound is above 7000 ft: the envelope is certified.
    p = problem("rpv_class1")
    at_report = dp_optimum(p.with_values(deployment_q=384.98), 3, "altitude", grid=GRID,
                           check_limits=False)
    assert 7000.0 < at_report.lower_bound and at_report.value < 7369.0
    res = optimize(p, "q0", stages=3, check=False)
    assert res.success
    q0 = res.value
    at = dp_optimum(p.with_values(deployment_q=q0), 3, "altitude", grid=GRID)
    assert at.success and at.value <= 7000.0 * (1 + 1e-6)
    above = dp_optimum(p.with_values(deployment_q=q0 * 1.002), 3, "altitude", grid=GRID,
                       check_limits=False)
    assert above.lower_bound > 7000.0


@pytest.mark.slow
def test_envelope_bracket_contains_the_optimizers_q0():
    # Issue 3, item 5: the largest q_0 that meets every constraint. The DP brackets it by
    # bisection (feasible: the DP design meets everything; infeasible: the DP lower bound
    # is above the limit); IPOPT's answer (objective "q0") must lie inside. The bracket is
    # as narrow as the DP's resolution: 1000 nodes give ~2e-3 (RPV) and ~1e-4 (low-g).
    from recopt.globalcheck import dp_max_deployment_q

    for name, stages, width in (("rpv_class1.toml", 3, 3e-3), ("low_g.toml", 6, 3e-4)):
        p = problem(name)
        env = dp_max_deployment_q(p, stages, grid=1000)
        assert env.success, env.message
        assert env.design.feasible and env.design.q0 == env.feasible_q0
        assert env.infeasible_q0 / env.feasible_q0 - 1 < width
        res = optimize(p, "q0", stages=stages, check=False)
        assert res.success
        assert env.contains(res.value, rtol=1e-6), (res.value, env.message)
    # Sec. IV.A: the report's q_0 = 384.98 psf is outside the RPV envelope
    assert dp_max_deployment_q(problem("rpv_class1"), 3,
                               grid=1000).infeasible_q0 < 384.98


def test_envelope_bracket_from_a_good_start_takes_two_dp_solves():
    # recopt.optimizer's envelope certificate: started just below IPOPT's largest q_0 with a
    # step of about 1e-3, the walk brackets it with one feasible and one proven-infeasible
    # DP solve (one limit kind, the altitude, Sec. IV.A); a budget stops the search
    from recopt.globalcheck import dp_max_deployment_q

    p = problem("rpv_class1")
    res = optimize(p, "q0", stages=3, check=False)
    w = 5e-4
    step = (1 + w) ** 2 - 1
    env = dp_max_deployment_q(p, 3, grid=2000, q_start=res.value / (1 + w), step=step,
                              rtol=step * (1 + 1e-9))
    assert env.success and env.evaluations == 2, env.message
    assert env.contains(res.value) and env.infeasible_q0 <= res.value * (1 + w) * (1 + 1e-9)
    stopped = dp_max_deployment_q(p, 3, grid=200, max_evaluations=1)
    assert not stopped.success and "max_evaluations" in stopped.message


def test_the_old_name_of_the_bracket_warns_and_still_works():
    # recopt.globalcheck.EnvelopeResult was renamed DeploymentQBracket (recopt.envelope's
    # result is the other EnvelopeResult); the old name stays as a deprecated alias
    import recopt.globalcheck as gc

    with pytest.warns(DeprecationWarning, match="DeploymentQBracket"):
        assert gc.EnvelopeResult is gc.DeploymentQBracket


@settings(max_examples=examples(200), deadline=None)
@given(st.lists(st.sampled_from([0.0, -1.5, 2.0, 1e-300, 7.25, 3.0e5]), min_size=1,
                max_size=40))
def test_distinct_sorted_equals_numpy_unique(values):
    # the banded DP pass takes its layers' nodes from distinct_sorted instead of np.unique
    from recopt.globalcheck.grid import distinct_sorted

    x = np.array(values)
    assert np.array_equal(distinct_sorted(x), np.unique(x))


@pytest.mark.slow
def test_the_dp_with_payload_drag_imports_no_masked_arrays():
    # the default certificate of crew_escape is the DP: its banded pass needs no numpy.ma
    import subprocess
    import sys

    code = ("import sys; sys.path.insert(0, 'tests'); from helpers import problem; "
            "from recopt.globalcheck import dp_optimum; "
            "r = dp_optimum(problem('crew_escape'), 2, 'altitude'); "
            "print(r.success, 'numpy.ma' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["True", "False"], out.stdout + out.stderr
