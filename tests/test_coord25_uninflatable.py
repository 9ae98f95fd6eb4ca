"""Computed loads of a design with a stage that cannot be inflated: an answer, not a crash.

Found by the walkthrough's random runs: `recopt envelope` of an air-launched store with
computed loads scans q0 up to where the equal alpha reaches 1, 1.37e27 psf for N = 1.
There the payload's drag alone, 0.22 ft^2 x q0, is far above the DLL, the load-limited
drag area is negative, and the iteration flew that stage's fill: a square root of a
negative rate, and an internal error (TypeError, exit 3). With a given X_S the procedure
answers such a design with its verdict and a note; so it does with computed loads.
"""

import tomllib

from test_coord25_inflation_baseline import FILLS

from recopt import design
from recopt.problem import problem_from_dict

STORE = """
[deployment]
dynamic_pressure = 205
weight = 1000
altitude = 3000
[final]
dynamic_pressure = 12
altitude = 0
[limits]
design_limit_load = 16800
max_operating_stages = 4
min_drag_area_ratio = 0.1
max_cutter_time = 6
max_altitude_loss = 2500
[parachute]
shock_factor = "computed"
payload_drag_area = 0.22
[atmosphere]
density = "mean"
""" + FILLS  # the walkthrough's [inflation] table


def test_a_negative_load_limited_area_is_a_verdict_with_computed_loads():
    p = problem_from_dict(tomllib.loads(STORE)).with_report_procedure()
    # 0.22 ft^2 x 1e27 psf against DLL = 16,800 lbf: no canopy area is left
    d = design(p.with_values(deployment_q=1e27), stages=1)
    assert not d.feasible
    assert any(v.startswith("drag area, stage 1") for v in d.violations), d.violations
    assert any("opening loads of the [inflation] not computed" in str(n) for n in d.notes)
    assert d.problem.computed_shock_factor
