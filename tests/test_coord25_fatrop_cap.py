"""FATROP's own cap: a solve is given at most FATROP_SECONDS, whatever the call's limit.

A FATROP solve of the staging NLP that answers takes milliseconds (docs/theory.md,
"FATROP's unbounded loop"). Well-scaled data can still reach FATROP's unbounded inertia
correction late, inside its restoration phase; without the cap such a call waited half of
the default 60 s limit before IPOPT answered.
"""

import time
from types import SimpleNamespace

import pytest

from recopt import design
from recopt.optimizer import engine, optimize
from recopt.problem import problem_from_dict

# Found by tests/test_verdict_property.py: deployment and final q nearly equal and a
# 5 ms time limit, so no design meets it; FATROP enters its restoration phase and, at its
# 49th iteration there, loops (FATROP 1.1.8 of the CasADi wheel)
_STALL = {
    "deployment": {"dynamic_pressure": 14.105897917725196, "weight": 1.0, "altitude": 1000.0},
    "final": {"dynamic_pressure": 14.101911675365411},
    "limits": {"design_limit_load": 1.6304063667284001,
               "min_drag_area_ratio": 0.0003208623272956613, "max_cutter_time": 1.0,
               "max_time": 0.005033590595577473},
    "parachute": {"shock_factor": 1.6304226709551095,
                  "payload_drag_area": 0.22794229643881203},
    "atmosphere": {"density": 0.0003844955719875082, "gravity": 32.2},
    "design": {"deployment_q": "given", "stages_per_parachute": [2, 1]},
}


@pytest.mark.parametrize("limit, left, expected", [
    (60.0, None, engine.FATROP_SECONDS),  # the default limit: the cap, not 30 s
    (60.0, 1.0, 0.5),  # little left: FATROP_SHARE of it
    (2.0, None, 1.0),  # a short limit of the call: FATROP_SHARE of it
])
def test_fatrop_is_given_its_share_at_most_the_cap(limit, left, expected):
    s = SimpleNamespace(solver="fatrop", options=(("ipopt.max_wall_time", limit),))
    deadline = None if left is None else time.perf_counter() + left
    assert engine._timeout(s, deadline) == pytest.approx(expected, abs=0.01)


@pytest.mark.slow
def test_a_fatrop_stall_on_well_scaled_data_costs_the_cap_not_half_the_limit():
    p = problem_from_dict(_STALL)
    d = design(p)
    t0 = time.perf_counter()
    r = optimize(p, "altitude", stages=d.operating_stages, check=False, diagnose=False)
    elapsed = time.perf_counter() - t0
    # the cap and IPOPT's answer (0.2 s), with room for the worker's fork and the builds
    # on a loaded machine; without the cap the call took 30 s
    assert elapsed < engine.FATROP_SECONDS + 6.0, elapsed
    assert r.solver == "ipopt" and r.status == "infeasible"
    assert any(f"FATROP returned time limit: no answer within {engine.FATROP_SECONDS:g} s"
               in str(n) for n in r.design.notes), r.design.notes
