"""The batch optimizer (recopt.optimizer.interior) against the NLP and the global checks.

Where it applies (load-limited stages, no payload drag, no existing canopy) it must give
the optimum IPOPT gives and that the convex program and the DP confirm, certify it by the
duality gap, and never call a design feasible that its own stage table, re-evaluated by
``recopt.procedure.evaluate``, does not meet.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from helpers import examples, load_limited_problem, lowest_final_q, parachute_split, problem
from recopt.optimizer import (
    ALPHA_MAX,
    CERTIFY_RTOL,
    graph,
    kkt,
    optimize,
    optimize_columns,
    optimize_many,
)
from recopt.optimizer.result import meets_constraints
from recopt.problem import Problem
from recopt.procedure import evaluate

LOW_G = problem("low_g").with_values(final_altitude=None)
# IPOPT stops at tol 1e-8 on the O(1)-scaled NLP and the interior point at 1e-10 on its
# own scaled program: their optima agree within CERTIFY_RTOL, the tolerance every
# independent check of the optimizer is held to (recopt.optimizer.constants)
AGREE = CERTIFY_RTOL


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_low_g_agrees_with_ipopt_for_every_n(objective):
    # the low-g problem (Sec. IV.B) for N = 4..10: one call, every N its own group
    many = optimize_many([LOW_G.with_design(operating_stages=n) for n in range(4, 11)],
                         objective)
    for i, n in enumerate(range(4, 11)):
        ref = optimize(LOW_G, objective, stages=n, solver="ipopt", diagnose=False)
        assert ref.success and many.success[i] and many.status[i] == "optimal", (n, many.status[i])
        assert many.solver[i] == "interior"
        assert many.value[i] == pytest.approx(ref.value, rel=AGREE), (n, many.value[i], ref.value)
        assert many.certified[i] == 1.0 and many.gap[i] <= CERTIFY_RTOL, (n, many.gap[i])
        alphas = np.asarray(ref.design.stages.alpha)
        assert np.allclose(many.alpha[i, :n], alphas, rtol=0, atol=1e-5), (n, many.alpha[i])


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_agrees_with_the_convex_program_and_the_dp(objective, load_limited_dp):
    # the independent global methods (cvxpy + Clarabel; DP over ln q) on N = 5 and 8
    from recopt.globalcheck.convex import convex_optimum

    for n in (5, 8):
        r = optimize_many([LOW_G], objective, stages=n)
        spp = list(optimize(LOW_G, objective, stages=n, check=False,
                            diagnose=False).design.stages_per_parachute)
        cv = convex_optimum(LOW_G, n, objective, stages_per_parachute=spp, alpha_max=ALPHA_MAX)
        assert cv.success, cv.message
        assert r.value[0] == pytest.approx(cv.value, rel=AGREE), (n, r.value[0], cv.value)
        dp = load_limited_dp(LOW_G, n, objective, spp)
        tol = CERTIFY_RTOL * abs(dp.upper_bound)
        assert dp.lower_bound - tol <= r.value[0] <= dp.upper_bound + tol, (n, r.value[0], dp)


@pytest.mark.slow
def test_bundled_problems_match_optimize():
    # every bundled file, both objectives: the interior point where it applies,
    # optimize() (FATROP/IPOPT) for the rest, and the same verdicts as optimize()
    names = ["low_g", "rpv_class1", "crew_escape", "rpv_class1_affdl"]
    problems = [problem(n) for n in names]
    for objective in ("altitude", "time"):
        many = optimize_many(problems, objective)
        for i, p in enumerate(problems):
            ref = optimize(p, objective, diagnose=False)
            assert many.status[i] == ref.status, (names[i], many.status[i], ref.status)
            assert many.success[i] == ref.success
            # no value where the closed form proves the file infeasible (no solve)
            assert many.value[i] == pytest.approx(ref.value, rel=AGREE, nan_ok=True), names[i]


def test_the_low_g_altitude_limit_is_an_answer():
    # low_g.toml's ALT_F cannot be met at q0 = 748 psf (docs/optimize.md): the smallest altitude
    # loss reachable, certified, misses it: "infeasible", never a feasible design
    p = problem("low_g")
    r = optimize_many([p], "altitude")
    assert r.status[0] == "infeasible" and not r.success[0]
    assert r.certified[0] == 1.0
    assert r.value[0] > p.altitude_limit


def test_unreachable_final_q_is_never_feasible():
    # two stages cannot take low g from 748 to 67 psf (Eq. 20 with alpha = 1 needs 4.33):
    # no strictly feasible start, so nothing is solved and nothing is called feasible
    r = optimize_columns("altitude", (2,), q0=LOW_G.deployment_q, final_q=LOW_G.final_q,
                         weight=LOW_G.weight, design_limit_load=LOW_G.design_limit_load,
                         shock_factor=LOW_G.shock_factor, density=LOW_G.density,
                         gravity=LOW_G.gravity)
    assert r.status[0] == "not_converged" and not r.success[0]
    assert np.isnan(r.value[0]) and np.isnan(r.alpha[0]).all()


def test_iteration_bound_gives_not_converged():
    # one iteration cannot converge: every problem is not_converged, none feasible
    r = optimize_columns("time", (3, 3), q0=[600.0, 748.0], final_q=LOW_G.final_q,
                         weight=LOW_G.weight, design_limit_load=LOW_G.design_limit_load,
                         shock_factor=LOW_G.shock_factor, density=LOW_G.density,
                         gravity=LOW_G.gravity, min_drag_area_ratio=0.22, max_iter=1)
    assert (r.status == "not_converged").all() and not r.success.any()
    assert (r.iterations <= 1).all()


def test_unsupported_structure_is_said():
    # payload drag or an existing canopy: not convex, optimize_columns says so
    r = optimize_columns("altitude", (3,), q0=700.0, final_q=60.0, weight=4000.0,
                         design_limit_load=16000.0, shock_factor=1.5, density=0.002,
                         gravity=32.2, max_time=30.0)
    assert (r.status == "unsupported").all() and not r.success.any()


def test_array_graph_matches_casadi():
    # the numpy evaluation of the CasADi graph gives CasADi's own numbers
    form = kkt.ConvexForm(stages=4, objective="time", space="u", chutes=(2, 2), dar=True,
                          altitude_limit=False, time_limit=False, cutter_limit=True)
    fun = kkt.functions(form).every
    rng = np.random.default_rng(1)
    k = 5
    # q_DRn / q_DR(n-1) between beta = W X_S / DLL = 0.536 and 1: every alpha in (0, 1)
    y = np.sqrt(np.cumprod(rng.uniform(0.6, 0.95, (k, 4)), axis=1))
    lam = rng.uniform(0.0, 2.0, (k, fun.size1_in(1)))
    data = kkt.data_rows({"q_ref": 748.0, "rho": 0.0017, "g": 32.2, "W": 6000.0,
                          "DLL": 16800.0, "qF": 67.0, "DAR": 0.22, "z_lim": 1.0,
                          "t_lim": 1.0, "c_lim": 8.0, "f_ref": 40.0, "alpha_max": ALPHA_MAX},
                         np.full((k, 4), 1.5))
    ours = graph.ArrayFunction(fun)(y, lam, data)
    one = graph.BufferFunction(fun)
    for i in range(k):
        theirs = [np.asarray(o.full()) for o in fun.call([y[i], lam[i], data[i]])]
        mine = one(y[i:i + 1], lam[i:i + 1], data[i:i + 1])
        for a, b, c in zip(ours, theirs, mine):
            assert np.allclose(a[i], b, rtol=1e-13, atol=1e-13)
            assert np.allclose(c[0], b, rtol=1e-13, atol=1e-13)


@st.composite
def _problems(draw):
    p = load_limited_problem(draw, min_drag_area_ratios=(None, 0.2, 0.4),
                             cutter_times=(None, 2.0, 6.0))
    return p, parachute_split(draw, 6)


@pytest.mark.slow
@settings(max_examples=examples(12), deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(_problems(), min_size=1, max_size=4), st.sampled_from(["altitude", "time"]))
def test_random_problems_never_feasible_unless_met(cases, objective):
    # whatever the interior point returns: a success meets every constraint when its
    # alphas are re-evaluated by recopt.procedure.evaluate, with the value reported; a
    # certified success is not beaten by IPOPT from the equal-alpha start
    for p, chutes in cases:
        r = optimize_many([p], objective, stages=sum(chutes), stages_per_parachute=chutes,
                          fallback=False)
        assume(r.status[0] != "unsupported" and r.solver[0] == "interior")
        if not r.success[0]:
            assert np.isnan(r.value[0]) or r.status[0] == "infeasible"
            continue
        n = sum(chutes)
        d = evaluate(p, p.deployment_q, list(r.alpha[0, :n]), None, list(chutes), [])
        assert meets_constraints(d), d.violations
        value = d.altitude_loss if objective == "altitude" else d.total_time
        assert value == pytest.approx(r.value[0], rel=1e-12)
        if r.certified[0] == 1.0:
            ref = optimize(p, objective, stages=n, stages_per_parachute=list(chutes),
                           solver="ipopt", check=False, diagnose=False)
            if ref.success:
                assert r.value[0] <= ref.value * (1 + AGREE), (r.value[0], ref.value)


def test_no_strictly_feasible_start_falls_back_to_optimize():
    # low-g physics, N = 5 in one parachute, minimum time with a 40 s cutter limit: the
    # equal-alpha start breaks the limit (the interior point needs a strictly feasible
    # start), the optimum meets it; optimize_many then answers through optimize()
    physics = dict(final_q=67.0, weight=6000.0, design_limit_load=16800.0, shock_factor=1.5,
                   density=0.001722, gravity=32.2)
    p = Problem(deployment_q=748.0, deployment_altitude=1e6, name="cutter", max_cutter_time=40.0,
                **physics)
    alone = optimize_columns("time", (5,), q0=748.0, max_cutter_time=40.0, **physics)
    assert alone.status[0] == "not_converged" and not alone.success[0]
    many = optimize_many([p], "time", stages=5, stages_per_parachute=(5,))
    ref = optimize(p, "time", stages=5, stages_per_parachute=[5], diagnose=False)
    assert ref.success and many.success[0] and many.solver[0] == ref.solver
    assert many.value[0] == ref.value
    assert many.cutter_time[0] <= 40.0 * (1 + 1e-6)
    unsolved = optimize_many([p], "time", stages=5, stages_per_parachute=(5,), fallback=False)
    assert unsolved.status[0] == "not_converged" and not unsolved.success[0]


@pytest.mark.slow
@pytest.mark.parametrize("objective", ["altitude", "time"])
def test_final_q_barely_reachable_is_solved_in_the_batch(objective):
    # q_F just above the lowest q_DRN reachable with alpha <= ALPHA_MAX (low g, N = 5 at
    # 33.02-33.06 psf, and N = 4 within 1e-6 .. 1e-3 of it): every alpha is near
    # ALPHA_MAX, so the start must lie strictly inside both the final-q and the alpha
    # rows, and stationarity is resolved only down to its rounding floor there. Each
    # answer is the batch's own (no fallback), re-evaluated and certified, and agrees with
    # optimize()'s certified optimum within CERTIFY_RTOL (both within it of a proven
    # lower bound of the same minimum)
    cases = [(5, qf) for qf in (33.02, 33.04, 33.06)] + \
        [(4, lowest_final_q(LOW_G, 4) * (1.0 + s)) for s in (1e-6, 1e-5, 1e-4, 1e-3)]
    for n, qf in cases:
        p = LOW_G.with_values(final_q=qf)
        r = optimize_many([p], objective, stages=n, fallback=False)
        ref = optimize(p, objective, stages=n, diagnose=False)
        assert r.solver[0] == "interior" and r.status[0] == "optimal", (n, qf, r.status[0])
        assert r.certified[0] == 1.0 and r.gap[0] <= CERTIFY_RTOL, (n, qf, r.gap[0])
        assert ref.success and ref.certified is True, ref.message
        chutes = list(ref.design.stages_per_parachute)
        d = evaluate(p, p.deployment_q, list(r.alpha[0, :n]), None, chutes, [])
        assert meets_constraints(d), (n, qf, d.violations)
        assert r.value[0] == pytest.approx(ref.value, rel=CERTIFY_RTOL), \
            (n, qf, r.value[0], ref.value)


@pytest.mark.parametrize("objective, chutes, limits, q0", [
    ("altitude", (6,), {}, [520.0, 600.0, 690.0, 748.0, 810.0]),
    ("time", (3, 3), {"min_drag_area_ratio": 0.22}, [520.0, 600.0, 690.0, 748.0, 810.0]),
    ("time", (2, 2, 2), {"min_drag_area_ratio": 0.3, "max_cutter_time": 8.0},
     [150.0, 300.0, 520.0]),
    ("altitude", (1,), {}, [80.0, 100.0, 120.0])])
def test_batch_agrees_with_each_problem_alone(objective, chutes, limits, q0):
    # many problems are iterated on their stage costs (f, grad f and the tridiagonal
    # Hessian from one stage's traced cost, the rows' constant Jacobian; with a cutter
    # limit, not linear, on the whole program's Function), one problem alone on the
    # whole program's Function: the same program, so both stop within TOLERANCE (1e-10)
    # of the same scaled minimum and their values agree within 1e-9
    physics = dict(final_q=67.0, weight=6000.0, design_limit_load=16800.0, shock_factor=1.5,
                   density=0.001722, gravity=32.2, **limits)
    q0 = np.array(q0)
    many = optimize_columns(objective, chutes, q0=q0, **physics)
    assert (many.status == "optimal").all() and (many.certified == 1.0).all(), many.status
    for i, q in enumerate(q0):
        alone = optimize_columns(objective, chutes, q0=q, **physics)
        assert alone.status[0] == "optimal" and alone.certified[0] == 1.0, (q, alone.status)
        assert many.value[i] == pytest.approx(alone.value[0], rel=1e-9), \
            (q, many.value[i], alone.value[0])
