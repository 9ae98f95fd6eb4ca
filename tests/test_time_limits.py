"""Every solver path has a time limit of its own, and says so when it stops there.

The DP (``recopt.globalcheck.dp``) checks its deadline in its loops, the convex program
passes what is left to Clarabel's ``time_limit``, multi-start begins no start after the
optimize call's deadline, and the diagnosis gives each relaxed solve what is left of the
call's limit. A limit already passed must stop each of them at its first check.
"""

import time

import pytest

from helpers import problem
from recopt.globalcheck import dp_max_deployment_q, dp_optimum
from recopt.globalcheck.convex import convex_optimum
from recopt.optimizer import optimize
from recopt.optimizer.certify import check_value
from recopt.optimizer.diagnose import diagnosis
from recopt.optimizer.formulation import Structure


def test_the_dp_stops_at_its_time_limit_and_says_so():
    p = problem("low_g")
    r = dp_optimum(p, 6, "altitude", time_limit=1e-6)
    assert r.timed_out and not r.success and "time limit" in r.message
    env = dp_max_deployment_q(problem("rpv_class1"), 3, grid=200,
                              time_limit=1e-6)
    assert env.timed_out and not env.success and "time limit" in env.message


@pytest.mark.slow  # cvxpy's import and the program's compilation come first
def test_the_convex_program_stops_at_its_time_limit_and_says_so():
    p = problem("rpv_class1").with_values(final_drag_area=None)
    r = convex_optimum(p, 4, "time", time_limit=1e-6)
    assert r.status == "time_limit" and not r.success and "time limit" in r.message


def test_multistart_begins_no_start_after_the_deadline():
    # free drag areas: neither the duality gap, the convex program nor the DP applies
    p = problem("low_g").with_values(max_altitude_loss=None,
                                                             final_altitude=None)
    r = optimize(p, "altitude", free=("alpha", "drag_area"), stages=6)
    assert r.success and r.check["name"] == "multistart", r.check
    r._context.deadline = time.perf_counter()  # the call's limit has just passed
    certified, chk = check_value(r)
    assert certified is None and chk["timed_out"] and chk["converged_starts"] == 0
    assert "0 of 4 starts run" in chk["note"]


def test_the_diagnosis_stops_at_the_calls_time_limit():
    # the RPV of Sec. IV.A: 3 stages, the 100 ft^2 drogue last, infeasible at q0 = 748 psf
    p = problem("rpv_class1")
    s = Structure(n=3, objective="altitude", free_area=False, free_q0=False, canopy=True,
                  chutes=(3,), cutter=True, tmax=False, zmax=True, dar=True, solver="fatrop",
                  options=())
    t0 = time.perf_counter()
    found = diagnosis(p, s, [], ("alpha",), (1.0, 1.0), True, True, deadline=t0,
                      solve=optimize)
    assert time.perf_counter() - t0 < 5.0
    assert "diagnosis stopped at the time limit" in str(found[-1])
    deep = diagnosis(p, s, [], ("alpha",), (1.0, 1.0), True, True, solve=optimize)
    assert len(deep) > len(found) and "stopped" not in str(deep[-1])


def test_the_ideal_limit_bounds_the_diagnosis_only_where_it_is_a_bound():
    """No N can beat the ideal N -> infinity limit (Sec. IV.B), so the diagnosis skips its
    search for the smallest N when a limit lies below it. With one X_S per stage only the
    ideal at the smallest X_S bounds every design (a stage with X_S = 1 may carry 1.5x the
    drag of one with 1.5): the RPV loses 7,402 ft ideally at X_S = 1.5 (the golden
    diagnosis), 7,402 x 6,700 / 12,300 = 4,032 ft at X_S = 1 (force DLL/X_S - W_T), under
    its 7,000 ft limit, so that search is not skipped."""
    s = Structure(n=3, objective="altitude", free_area=False, free_q0=False, canopy=True,
                  chutes=(3,), cutter=True, tmax=False, zmax=True, dar=True, solver="fatrop",
                  options=())
    beyond = "no N meets the altitude limits"
    one = diagnosis(problem("rpv_class1"), s, [], ("alpha",), (1.0, 1.0), True, True,
                    solve=optimize)
    assert any(beyond in str(x) and "7,402" in str(x) for x in one), one
    mixed = problem("rpv_class1").with_values(shock_factor=(1.5, 1.5, 1.0))
    found = diagnosis(mixed, s, [], ("alpha",), (1.0, 1.0), True, True, solve=optimize)
    assert not any(beyond in str(x) for x in found), found
