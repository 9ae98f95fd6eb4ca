"""The fill model and computed loads in the trajectory optimizer (--fill-constant, [inflation])."""

import json

import pytest

from helpers import problem
from recopt.trajopt import FEASIBILITY_RTOL, REFLIGHT_RTOL, optimize_trajectory


@pytest.mark.slow
def test_a_vanishing_fill_is_the_step_model():
    # n -> 0: the fill lasts t_f = n D / V -> 0 and its peak load tends to the step load
    # X_S q (C_D S) + q (C_D S)_M/S; at n = 1e-4 the fill's deceleration changes q by
    # about (fill distance) / (stage length), ~1e-7, so the optima agree to 1e-6
    p = problem("rpv_class1")
    step = optimize_trajectory(p, "q0", dive_angle=25.0, check=False)
    fill = optimize_trajectory(p, "q0", dive_angle=25.0, fill_constant=1e-4, check=False)
    assert step.success and fill.success, fill.message
    assert fill.q0 == pytest.approx(step.q0, rel=1e-6)
    assert fill.drag_areas == pytest.approx(step.drag_areas, rel=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("exponent", [1.0, 0.5])
def test_fill_optimum_reflies_within_limits(exponent):
    # the re-flight is recopt simulate --fill-constant 8 --fill-exponent j: its exact peak
    # loads (refined between samples) are at most DLL within 1e-6, and its trajectory
    # agrees with the optimizer's within 1e-6
    p = problem("rpv_class1")
    step = optimize_trajectory(p, "q0", dive_angle=25.0, check=False)
    r = optimize_trajectory(p, "q0", dive_angle=25.0, fill_constant=8.0,
                            fill_exponent=exponent, check=False)
    assert r.success, r.message
    assert r.verification["agreement"] <= REFLIGHT_RTOL
    assert r.verification["max_violation"] <= FEASIBILITY_RTOL
    sim = r.simulation
    assert sim.settings["fill_constant"] == 8.0 and sim.settings["fill_exponent"] == exponent
    for st in sim.stages:  # P = 0 for the RPV: X_S times the simulator's own peak
        assert 1.5 * st.peak_load <= p.design_limit_load * (1 + FEASIBILITY_RTOL)
    # the fill's deceleration lowers the opening loads: a higher q0 than the step model
    assert r.q0 > step.q0
    assert all(s["fill_time"] > 0 for s in r.stages)
    json.dumps(r.to_dict(), allow_nan=False)


@pytest.mark.slow
def test_multistart_flies_the_same_fill():
    # the multi-start's other starts solve the same fill model: their values are the fill
    # optimum's (a start on step drag would report a different optimum)
    p = problem("crew_escape")
    r = optimize_trajectory(p, "time", fill_constant=8.0)
    assert r.success, r.message
    assert r.check["converged"] >= 1 and r.certified is None, r.check
    assert r.check["message"] == "multi-start agreement", r.check


@pytest.mark.slow
def test_computed_loads_on_the_trajectory():
    # shock_factor = "computed": each stage's load is the peak of q ((C_D S)(t) + P) of the
    # [inflation] fill flown (defaults: n = 14, j = 1, C_k = 1); the re-flight with the same
    # inflation model has every peak load <= DLL within 1e-6
    p = problem("crew_escape", ['parachute.shock_factor="computed"'])
    r = optimize_trajectory(p, "time", dive_angle=25.0, atmosphere="standard", check=False)
    assert r.success, r.message
    assert r.simulation.settings["inflation"] is not None
    for st in r.simulation.stages:
        assert st.peak_load <= p.design_limit_load * (1 + 1e-6)
    d = r.to_dict()
    assert "computed" in d["load_model"] and d["fill"]["model"] == "inflation"
    assert all("computed" in s["load_model"] for s in d["stages"])


def test_fill_exponent_out_of_range_is_refused():
    from recopt.errors import ProblemError

    with pytest.raises(ProblemError, match="--fill-exponent"):
        optimize_trajectory(problem("crew_escape"), "time", fill_constant=8.0,
                            fill_exponent=0.0, check=False)
