"""The relaxed altitude minimum of load-limited stages (recopt.optimizer.relaxed) and the
diagnosis statements it proves, checked against IPOPT and against designs drawn at random."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, example, given, settings
from hypothesis import strategies as st

from helpers import examples, load_limited_problem, problem
from recopt.optimizer import optimize
from recopt.optimizer.relaxed import relaxed_altitude
from recopt.problem import Problem
from recopt.procedure import evaluate

#: IPOPT's optimum agrees with the relaxed minimum to its tolerance (tol 1e-8 on the
#: scaled objective) where no DAR or alpha bound binds
AGREE = 1e-7


@pytest.mark.slow
@pytest.mark.parametrize("n", range(4, 11))
def test_low_g_relaxed_minimum_is_ipopts_optimum(n):
    # low g without its altitude limit: no DAR binds at the optimum for N = 4..10, so the
    # relaxed minimum is the optimum, and its bound lies below IPOPT's value
    p = problem("low_g").with_values(final_altitude=None)
    r = relaxed_altitude(p, n)
    ref = optimize(p, "altitude", stages=n, solver="ipopt", check=False, diagnose=False)
    assert ref.success, ref.message
    assert r.converged and r.value == pytest.approx(ref.value, rel=AGREE), (n, r, ref.value)
    assert r.lower <= ref.value and r.value - r.lower <= 1e-9 * r.value, (n, r)
    assert all(0.0 <= a < 1.0 for a in r.alphas)


@st.composite
def _problem_and_design(draw):
    p = load_limited_problem(draw, q0_ratio=(2.0, 30.0))
    n = draw(st.integers(1, 8))
    alphas = [draw(st.floats(0.0, 0.999)) for _ in range(n - 1)]
    return p, n, alphas


@settings(max_examples=examples(60), deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(_problem_and_design())
def test_no_design_loses_less_than_the_lower_bound(case):
    # any design of N load-limited stages from q0 that reaches q_F (the last alpha solved
    # for it, Sec. IV.A) loses at least the lower bound, by the procedure's own stage table
    from recopt.core import staging

    p, n, alphas = case
    beta = p.weight * p.shock_factor / p.design_limit_load
    q = p.deployment_q
    for a in alphas:
        q = staging.disreef_q(q, beta * q, a)
    last = float(staging.alpha_for_final_q(q, beta * q, p.final_q))
    assume(0.0 <= last < 1.0)
    d = evaluate(p, p.deployment_q, alphas + [last], None, [n], [])
    r = relaxed_altitude(p, n)
    assert r is not None
    assert d.altitude_loss >= r.lower - 1e-9 * abs(d.altitude_loss), (d.altitude_loss, r)


def test_no_bound_where_the_stages_cannot_reach_q_f():
    # fewer stages than Eq. (20) allows: no stage sequence inside the relaxed set reaches q_F
    p = problem("low_g")
    assert relaxed_altitude(p, 3) is None


@pytest.mark.slow
def test_low_g_diagnosis_q0_is_ipopts_envelope():
    # the largest q0 the diagnosis states from the closed form (altitude limit alone
    # binding) is IPOPT's envelope optimum with N = 6 (its own re-checked answer)
    from recopt.optimizer.diagnose import _largest_q0_below_altitude_limit

    p = problem("low_g")
    r = optimize(p, "altitude", check=False, diagnose=False)
    ref = optimize(p, "q0", ("alpha", "q0"), stages=6, stages_per_parachute=(3, 3),
                   solver="ipopt", check=False, diagnose=False)
    assert ref.success, ref.message
    q = _largest_q0_below_altitude_limit(p, r_structure(r, p))
    assert q == pytest.approx(ref.value, rel=1e-7), (q, ref.value)


def r_structure(result, p):
    """The Structure of the N = 6 altitude call on ``p`` (what the diagnosis is given)."""
    from recopt.optimizer.formulation import Structure

    return Structure(n=result.stages, objective="altitude", free_area=False, free_q0=False,
                     canopy=False, chutes=tuple(result.design.stages_per_parachute),
                     cutter=False, tmax=False, zmax=True, dar=True, solver="fatrop", options=())


def test_the_closed_form_q0_refuses_where_the_dar_binds():
    # with a DAR of 0.9 the relaxed minimizer's drag areas grow faster than the DAR allows:
    # it is no design, so the closed form gives no q0 (IPOPT's relaxation answers instead)
    from recopt.optimizer.diagnose import _largest_q0_below_altitude_limit

    p = problem("low_g").with_values(min_drag_area_ratio=0.9)
    r = optimize(p.with_values(min_drag_area_ratio=0.22), "altitude", check=False,
                 diagnose=False)
    assert _largest_q0_below_altitude_limit(p, r_structure(r, p)) is None


def test_the_closed_form_q0_is_not_used_with_a_time_limit():
    from recopt.optimizer.diagnose import _largest_q0_below_altitude_limit

    p = problem("low_g")
    r = optimize(p, "altitude", check=False, diagnose=False)
    assert _largest_q0_below_altitude_limit(p.with_values(max_time=100.0),
                                            r_structure(r, p)) is None


@pytest.mark.slow
def test_low_g_no_stage_count_up_to_ten_reaches_alt_f():
    # the bound proves "no N from 4 to 10": IPOPT's N = 10 optimum misses ALT_F too
    p = problem("low_g")
    r = relaxed_altitude(p, 10)
    z_lim = p.deployment_altitude - p.final_altitude
    assert r.lower > z_lim
    ref = optimize(p.with_values(final_altitude=None), "altitude", stages=10, solver="ipopt",
                   check=False, diagnose=False)
    assert ref.value == pytest.approx(r.value, rel=AGREE) and ref.value > z_lim
    out = optimize(p, "altitude")
    assert "no N from 4 to 10 meets every constraint at q0 = 748 psf" in out.diagnosis, \
        out.diagnosis
    assert np.isfinite(r.dz_dq0) and r.dz_dq0 > 0.0


def test_low_g_as_bundled_is_answered_by_the_relaxed_minimum():
    # ALT_F out of reach with N = 6: the relaxed minimum is a design meeting every other
    # constraint, hence the NLP's optimum; the certificate (the duality gap, kkt) agrees,
    # and IPOPT on the same problem finds the same value and the same violated limit
    p = problem("low_g")
    r = optimize(p, "altitude", diagnose=False)
    assert r.solver == "closed form" and r.status == "infeasible" and r.limit_only
    assert r.certified is True and r.certified_by == "kkt", r.check
    ref = optimize(p, "altitude", solver="ipopt", check=False, diagnose=False)
    assert ref.limit_only and ref.value == pytest.approx(r.value, rel=AGREE)
    assert [c.name for c in r.design.constraints if not c.met] == \
        [c.name for c in ref.design.constraints if not c.met]


def test_a_relaxed_minimum_that_is_no_design_is_left_to_the_solvers():
    # a DAR of 0.6 on low g: the relaxed minimizer's drag areas within a parachute stage
    # grow by more than the DAR allows, so it is no design, and FATROP / IPOPT answer
    p = problem("low_g").with_values(min_drag_area_ratio=0.6)
    r = optimize(p, "altitude", diagnose=False)
    assert r.solver != "closed form", r.solver


#: a hypothesis draw with every alpha near 1 (0.979-0.998), where Newton's last steps
#: lower z_N by less than its rounding (~1e-14 relative) while the gradient bound is still
#: 1.4e-6 of z_N: the gradient, not z_N, has to judge them
NEAR_ONE = Problem(deployment_q=2348.5255215256784, weight=500.0, deployment_altitude=1e6,
                   final_q=111.6389727906234, design_limit_load=2165.8311865573414,
                   density=0.002347089153229524, gravity=32.2, shock_factor=2.0,
                   name="hypothesis")


def test_newton_converges_where_its_decrease_is_below_rounding():
    r = relaxed_altitude(NEAR_ONE, 4)
    assert r.converged, r
    # converged: the gradient bound is within TOLERANCE (1e-10) of z_N
    assert 0.0 <= r.value - r.lower <= 1e-10 * r.value, r
    assert all(0.97 < a < 1.0 for a in r.alphas), r.alphas


@st.composite
def _unreachable_limit(draw):
    p = load_limited_problem(draw, q0_ratio=(2.0, 30.0))
    n = draw(st.integers(2, 6))
    r = relaxed_altitude(p, n)
    assume(r is not None and all(0.0 <= a < 0.999 for a in r.alphas))
    return p.with_values(max_altitude_loss=r.value * draw(st.floats(0.5, 0.99))), n


@pytest.mark.slow
@settings(max_examples=examples(20), deadline=None,
          suppress_health_check=[HealthCheck.filter_too_much, HealthCheck.too_slow])
@given(_unreachable_limit())
@example((NEAR_ONE.with_values(max_altitude_loss=56026.0970970716), 4))
def test_random_out_of_reach_altitude_limits_agree_with_ipopt(case):
    # a limit below the least altitude loss of N stages: the closed form answers (its
    # relaxed minimum, or the proof of the ideal limit where the limit lies below that
    # too), and IPOPT's optimum without the limit has the same value (the same verdict)
    p, n = case
    r = optimize(p, "altitude", stages=n, stages_per_parachute=(n,), diagnose=False)
    ref = optimize(p, "altitude", stages=n, stages_per_parachute=(n,), solver="ipopt",
                   check=False, diagnose=False)
    assert r.status == ref.status == "infeasible" and r.solver == "closed form"
    if r.limit_only:
        assert ref.limit_only and r.value == pytest.approx(ref.value, rel=1e-6), \
            (r.value, ref.value)
    else:
        assert "even the ideal N -> infinity limit" in str(r.message), r.message
