"""The compiled interior point of ``optimize()``'s default path (recopt.optimizer.compiled).

Where it applies (load-limited stages, no payload drag, no canopy, every row of the convex
program linear) the default call answers through it: it must give IPOPT's optimum to the
solver tolerance, certify it only by a valid duality gap, and hand every call it cannot
finish (no convergence, a wrong point, a gap that does not certify) to the general path.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from helpers import examples, load_limited_problem, lowest_final_q, parachute_split, problem
from recopt.optimizer import ALPHA_MAX, CERTIFY_RTOL, compiled, kkt, optimize
from recopt.optimizer.certify import check_value, objective_scale
from recopt.optimizer.result import meets_constraints
from recopt.problem import Problem
from recopt.procedure import evaluate

LOW_G = problem("low_g").with_values(final_altitude=None)
# IPOPT stops at tol 1e-8 on the O(1)-scaled NLP, the compiled interior point at 1e-10 on
# its scaled program: their optima agree within CERTIFY_RTOL (recopt.optimizer.constants)
AGREE = CERTIFY_RTOL


def _clear_programs(monkeypatch):
    """``compiled.clear_cache()`` for the rest of the test: the programs the process holds
    are set aside and back after it, so that the tests after it do not build them again."""
    from recopt.optimizer import linear

    monkeypatch.setattr(compiled, "_CACHE", {})
    monkeypatch.setattr(linear, "_FORMS", {})
    compiled.clear_cache()


@pytest.mark.parametrize("objective", ["altitude", "time"])
@pytest.mark.parametrize("n", [4, 7, 10])
def test_low_g_default_call_is_compiled_and_agrees_with_ipopt(objective, n):
    r = optimize(LOW_G, objective, stages=n, diagnose=False)
    ref = optimize(LOW_G, objective, stages=n, solver="ipopt", check=False, diagnose=False)
    assert r.solver == "interior" and r.success and r.status == "optimal"
    assert r.certified is True and r.certified_by == "kkt"
    assert 0.0 <= r.check["gap"] <= CERTIFY_RTOL
    assert r.value == pytest.approx(ref.value, rel=AGREE), (r.value, ref.value)
    assert np.allclose(r.design.stages.alpha, ref.design.stages.alpha, rtol=0, atol=1e-5)
    # the cost of q_F by the envelope theorem is IPOPT's (multipliers at tolerance 1e-8)
    cost = {a["key"]: a["cost"] for a in r.active}
    ref_cost = {a["key"]: a["cost"] for a in ref.active}
    assert cost["final_q"] == pytest.approx(ref_cost["final_q"], rel=1e-5)
    # the certificate of the general path agrees on the same design
    ok, chk = check_value(r)
    assert ok is True and chk["name"] == "kkt"


def test_no_check_call_is_compiled_and_not_certified():
    r = optimize(LOW_G, "altitude", stages=6, check=False, diagnose=False)
    assert r.solver == "interior" and r.success and r.certified is None and r.check == {}


def test_non_convergence_falls_back(monkeypatch):
    # one chunk of iterations cannot converge: the general path (FATROP) answers
    monkeypatch.setattr(compiled, "MAX_CHUNKS", 1)
    sol = compiled.solve(*_form_and_data(LOW_G, "altitude", 8))
    assert not sol.converged and sol.iterations <= compiled.FIRST
    r = optimize(LOW_G, "altitude", stages=8, diagnose=False)
    assert r.solver == "fatrop" and r.success and r.certified is True


def test_a_wrong_point_is_never_certified(monkeypatch):
    # a "converged" answer that is not the optimum (the reefed stages' alphas 2 % higher,
    # the last one kept: a feasible design that ends below q_F): the duality gap with its
    # multipliers refuses it, and the general path gives the right optimum
    real = compiled.solve
    ref = optimize(LOW_G, "altitude", stages=6, solver="ipopt", check=False, diagnose=False)
    wrong_alphas = [a * 1.02 for a in ref.design.stages.alpha[:-1]] + \
        [ref.design.stages.alpha[-1]]
    wrong_design = evaluate(LOW_G, LOW_G.deployment_q, wrong_alphas, None,
                            ref.design.stages_per_parachute)
    assert meets_constraints(wrong_design)  # the point is feasible: the gap must refuse it

    def wrong(form, data):
        sol = real(form, data)
        sol.alphas = wrong_alphas
        return sol

    monkeypatch.setattr(compiled, "solve", wrong)
    r = optimize(LOW_G, "altitude", stages=6, diagnose=False)
    assert r.solver == "fatrop" and r.certified is True
    assert r.value == pytest.approx(ref.value, rel=AGREE)


def test_the_bound_is_below_every_feasible_value():
    # weak duality: at any point, with any lam >= 0, the bound is below the optimum, and a
    # suboptimal feasible design's value is not certified by it
    form, data = _form_and_data(LOW_G, "time", 6)
    sol = compiled.solve(form, data)
    assert sol.converged
    f_ref = data[kkt.data_names().index("f_ref")]
    optimum = optimize(LOW_G, "time", stages=6, solver="ipopt", check=False,
                       diagnose=False).value
    rng = np.random.default_rng(3)
    for _ in range(20):
        y = sol.y * rng.uniform(0.97, 1.0, sol.y.shape)
        lam = sol.lam * rng.uniform(0.0, 2.0, sol.lam.shape)
        lower = compiled.bound(form, data, y, lam)[0] * f_ref
        assert lower <= optimum * (1 + 1e-12), (lower, optimum)
    cert = kkt.verdict("time", optimum * 1.001, optimum * 1.001,
                       compiled.bound(form, data, sol.y, sol.lam)[0] * f_ref, CERTIFY_RTOL,
                       f_ref, "u", 0.0, {})
    assert cert.certified is not True


def test_outside_the_linear_forms_the_general_path_answers():
    # payload drag (crew escape), an existing canopy (RPV), a limit of the other kind
    crew = optimize(problem("crew_escape"), "altitude", diagnose=False)
    assert crew.certified_by != "kkt" and "recopt.optimizer.compiled" not in crew.design.notes[0]
    timed = optimize(LOW_G.with_values(max_time=60.0), "altitude", stages=6, diagnose=False)
    assert timed.solver != "interior" and timed.success


@st.composite
def _problems(draw):
    p = load_limited_problem(draw, min_drag_area_ratios=(None, 0.2, 0.4))
    return p, parachute_split(draw, 7)


@settings(max_examples=examples(15), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(_problems(), st.sampled_from(["altitude", "time"]))
# q0/q_F 27 with 3 stages: reached only with every alpha near 1, the last at ALPHA_MAX; the
# optimum (34212.6976 ft, a 1-D search along both active bounds in 40-digit arithmetic) is
# so sensitive to q_F that FATROP's back-off cost 1.4e-6 of z_N (34212.7453): IPOPT re-solves
@example((Problem(deployment_q=539.375, weight=500.0, deployment_altitude=1e6, final_q=20.0,
                  design_limit_load=3000.0, density=0.001953125, gravity=32.2,
                  shock_factor=2.0, name="hypothesis"), (3,)), "altitude")
# the same back-off with the last alpha free (0.99989): FATROP 34799.805 ft, 5.3e-6 above
# IPOPT's 34799.621, which the duality gap certifies
@example((Problem(deployment_q=645.46875, weight=500.0, deployment_altitude=1e6, final_q=20.0,
                  design_limit_load=2225.6654895495412, density=0.001953125, gravity=32.2,
                  min_drag_area_ratio=0.2, shock_factor=1.75, name="hypothesis"), (1, 3)),
         "altitude")
@pytest.mark.slow
def test_random_load_limited_problems_agree_with_ipopt(case, objective):
    p, chutes = case
    n = sum(chutes)
    ref = optimize(p, objective, stages=n, stages_per_parachute=list(chutes), solver="ipopt",
                   check=False, diagnose=False)
    assume(ref.success)
    r = optimize(p, objective, stages=n, stages_per_parachute=list(chutes), diagnose=False)
    assert r.success and meets_constraints(r.design)
    assert r.value == pytest.approx(ref.value, rel=AGREE), (r.solver, r.value, ref.value)
    if r.solver == "interior":
        assert r.certified is True and r.check["gap"] <= CERTIFY_RTOL


def _form_and_data(p, objective, n):
    """The compiled program of the default call's structure, and its data row."""
    from recopt.optimizer.interior import supported_form

    base = optimize(p, objective, stages=n, check=False, diagnose=False).baseline
    form = supported_form(objective, base.stages_per_parachute,
                          dar=p.min_drag_area_ratio is not None, altitude_limit=False,
                          time_limit=False, cutter_limit=False)
    f_ref = base.altitude_loss if objective == "altitude" else base.total_time
    return form, kkt.problem_data(p, form, p.deployment_q, f_ref, ALPHA_MAX)


@pytest.mark.slow
def test_the_compiled_programs_are_a_bounded_cache(monkeypatch):
    # a sweep over many structures keeps at most CACHE_SIZE programs, the newest ones
    monkeypatch.setattr(compiled, "CACHE_SIZE", 2)
    _clear_programs(monkeypatch)
    for n in (4, 5, 6):
        r = optimize(LOW_G, "altitude", stages=n, diagnose=False)
        assert r.solver == "interior" and r.certified is True
    assert [form.stages for form in compiled.cached_forms()] == [5, 6]


def test_a_non_finite_data_row_is_not_converged():
    # a NaN in any datum the program reads (the shock factors follow the names) makes y,
    # lam or the residual non-finite: no answer
    form, data = _form_and_data(LOW_G, "altitude", 5)
    names = kkt.data_names()
    used = [names.index(k) for k in ("q_ref", "qF", "W", "DLL", "rho", "g", "f_ref")]
    for i in used + list(range(len(names), len(data))):
        bad = data.copy()
        bad[i] = np.nan
        assert not compiled.solve(form, bad).converged, i


@pytest.mark.slow
def test_low_g_converges_within_the_start_call_or_two_more_iterations():
    # the start's multipliers (-lam g = 1e-3 on every row) reach the tolerance in at most
    # FIRST + 2 iterations on low g N = 4..10 (measured 6-9)
    for objective in ("altitude", "time"):
        for n in range(4, 11):
            sol = compiled.solve(*_form_and_data(LOW_G, objective, n))
            assert sol.converged and sol.iterations <= compiled.FIRST + 2, (objective, n)


def test_meets_constraints_is_no_violated_constraint():
    from recopt.optimizer.result import violated

    ok = evaluate(LOW_G, LOW_G.deployment_q, [0.9] * 5)
    never = evaluate(LOW_G, LOW_G.deployment_q, [0.5, 1.0, 0.5])  # stage 2 never disreefs
    over = evaluate(LOW_G, LOW_G.deployment_q, [0.1, 0.1])  # ends above q_F
    for d in (ok, never, over):
        assert meets_constraints(d) is (not violated(d)), d.constraints
    assert meets_constraints(ok) and not meets_constraints(never) \
        and not meets_constraints(over)
    assert any(c.name == "final_q" for c in violated(over))


def _answer(r):
    return (r.solver, r.status, r.value, list(r.design.stages.alpha), r.certified,
            [str(m) for m in r.diagnosis])


@pytest.mark.slow
def test_a_start_missing_the_own_limit_is_solved_before_the_program_is_built(monkeypatch):
    # low g as bundled: the equal-alpha design (z_N 24,815 ft) and the optimum (23,797
    # ft) both miss ALT_0 - ALT_F = 17,000 ft: the closed form's relaxed minimum (a
    # design, recopt.optimizer.relaxed) answers and the compiled program is never built;
    # the answer is the one given with the program built first
    p = problem("low_g")
    form = _form_and_data(LOW_G, "altitude", 6)[0]
    _clear_programs(monkeypatch)
    r = optimize(p, "altitude")
    assert r.solver == "closed form" and r.status == "infeasible" and r.limit_only
    assert r.certified is True
    assert not compiled.is_built(form)
    compiled.program(form)
    assert _answer(optimize(p, "altitude")) == _answer(r)


@pytest.mark.slow
def test_a_start_missing_the_own_limit_with_a_feasible_optimum_is_compiled(monkeypatch):
    # a limit of 24,300 ft lies between the optimum (23,797 ft) and the equal-alpha
    # design (24,815 ft): the solve runs first, meets it, and the compiled program answers
    p = LOW_G.with_values(max_altitude_loss=24300.0)
    _clear_programs(monkeypatch)
    r = optimize(p, "altitude", diagnose=False)
    assert r.solver == "interior" and r.success and r.certified is True
    assert _answer(optimize(p, "altitude", diagnose=False)) == _answer(r)


@settings(max_examples=examples(12), deadline=None,
          suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(3, 8), st.sampled_from(["altitude", "time"]),
       st.floats(-6.0, math.log10(3e-3)))
# low g N = 5, q_F = 33.04 psf: every alpha within 6e-4 of ALPHA_MAX, the last two at it
@example(5, "altitude", math.log10(33.04 / lowest_final_q(LOW_G, 5) - 1.0))
@example(5, "time", math.log10(33.02 / lowest_final_q(LOW_G, 5) - 1.0))
@example(7, "time", -2.658203125)
# FATROP's optimum certified at a gap of 9.9e-7 of the scale, 1.03e-6 of its own value
@example(5, "altitude", -3.1171875)
@pytest.mark.slow
def test_final_q_barely_reachable_is_certified(n, objective, log_slack):
    # q_F just above the lowest q_DRN reachable within alpha <= ALPHA_MAX (relative slack
    # 1e-6 .. 3e-3): every alpha is near ALPHA_MAX and the stage costs are steep there. The
    # default call must give a certified optimum, and it must agree with the general
    # path's IPOPT optimum: both lie within CERTIFY_RTOL of a proven lower bound of the
    # same minimum (each by its duality gap, relative to the larger of the value and the
    # objective's unit in the NLP, certify.objective_scale: here the baseline's altitude
    # loss, above the optimum's), so they differ by at most CERTIFY_RTOL of that scale.
    # --check full may decline to certify the reference here: Clarabel's "optimal" value
    # can lie above IPOPT's feasible point by more than CERTIFY_RTOL (N = 7, time, slack
    # 2.2e-3: by 2.1e-6), and a disagreement withholds the certificate. No independent
    # method may find a better point than the reference, though
    p = LOW_G.with_values(final_q=lowest_final_q(LOW_G, n) * (1.0 + 10.0 ** log_slack))
    r = optimize(p, objective, stages=n, diagnose=False)
    ref = optimize(p, objective, stages=n, solver="ipopt", check="full", diagnose=False)
    assert r.success and r.status == "optimal" and meets_constraints(r.design)
    assert r.certified is True and r.certified_by == "kkt", r.check.get("message")
    scale = max(abs(r.value), objective_scale(objective, r.baseline))
    assert ref.success and ref.check["gap"] <= CERTIFY_RTOL, ref.check.get("message")
    for other in ref.check.get("independent", []):
        assert not str(other["message"]).startswith("not optimal"), other["message"]
    assert r.check["gap"] <= CERTIFY_RTOL
    assert ref.value >= r.check["bound"] - CERTIFY_RTOL * scale, (r.check["bound"], ref.value)
    assert abs(r.value - ref.value) <= CERTIFY_RTOL * scale, (r.solver, r.value, ref.value)


@settings(max_examples=examples(40), deadline=None)
@given(st.integers(1, 8), st.floats(1e-4, 1.0), st.floats(0.0, 1.0), st.data())
def test_the_box_holds_every_feasible_point(n, beta, slack, data):
    # kkt.box must hold every point of the convex program that meets the final-q and the
    # alpha rows (the bound is a minimum over it): alphas in [0, ALPHA_MAX] whose q_DRN
    # is at most q_F, q_F anywhere from q_DRN up to q_0
    for space in ("q", "u"):
        form = kkt.ConvexForm(stages=n, objective="altitude" if space == "q" else "time",
                              space=space, chutes=(n,), dar=False, altitude_limit=False,
                              time_limit=False, cutter_limit=False)
        alphas = np.array(data.draw(st.lists(st.floats(0.0, ALPHA_MAX), min_size=n,
                                             max_size=n)))
        q = np.cumprod(beta + (1.0 - alphas) * (1.0 - beta))  # q_DRn / q_0
        qf = q[-1] + slack * (1.0 - q[-1])
        y = q ** form.power
        lo, hi = kkt.box(form, y, 1.0, qf, ALPHA_MAX, np.full(n, beta))
        assert (lo <= y * (1 + 1e-12)).all() and (y <= hi * (1 + 1e-12)).all(), (lo, y, hi)
