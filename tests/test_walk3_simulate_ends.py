"""What ends a simulated flight, given from Python, is checked like every other setting:
a NaN or infinite final q used to fly to the horizon and hand out NaN (a to_dict() that
json.dumps(allow_nan=False) refuses), a horizon of 0, -1 or NaN was taken, and a ground
or an inflation of the wrong type failed inside with ValueError or AttributeError."""

import pytest

import recopt
from helpers import problem


@pytest.fixture(scope="module")
def rpv_design():
    return recopt.design(problem("rpv_class1"))


@pytest.mark.parametrize("key, value, allowed", [
    ("final_q", float("nan"), "a finite number"),
    ("final_q", float("inf"), "a finite number"),
    ("final_q", 0.0, "a dynamic pressure > 0 psf"),
    ("max_last_stage_time", 0.0, "a time > 0 s"),
    ("max_last_stage_time", -1.0, "a time > 0 s"),
    ("max_last_stage_time", float("nan"), "a finite number"),
    ("max_last_stage_time", float("inf"), "a finite number"),
    ("max_last_stage_time", "x", "a number"),
    ("ground", float("nan"), "a finite number"),
    ("ground", "x", "a number"),
    ("inflation", "x", r"None, True \(the problem's \[inflation\]\) or an InflationModel"),
    ("inflation", 5, r"None, True \(the problem's \[inflation\]\) or an InflationModel"),
])
def test_a_bad_end_of_the_flight_is_refused_by_name(rpv_design, key, value, allowed):
    with pytest.raises(recopt.ProblemError, match=rf"^{key} = .*: {allowed}$"):
        recopt.simulate(rpv_design, **{key: value})


def test_a_given_final_q_still_ends_the_flight(rpv_design):
    # the RPV's stage 3 ends at q_F = 50 psf by default; asked for 60 psf it ends there,
    # on the event q = final_q, which the integrator locates to round-off
    r = recopt.simulate(rpv_design, final_q=60.0)
    assert r.success and r.stages[-1].q_end == pytest.approx(60.0, rel=1e-9)
