"""The vectorized simulator's last stage stays stable where it opens far above its
terminal q.

Found by a random CLI run: the walkthrough's CPAS-like capsule at W_T = 1 lbf under its
348.72 ft^2 drogue opens at 150 psf against a terminal q of 0.0029 psf (52,000 q_T). The
step V_T / g / 50 was some 10 times the deceleration time scale (V_T / g) sqrt(q_T / q)
at the opening, RK4 blew up to NaN, and the march went on to its 600 s horizon in 1 ms
steps: `recopt montecarlo --model trajectory` ran for minutes. The scipy simulator, an
independent integrator (LSODA, adaptive), flies the same stage to q_F in milliseconds.
"""

import math

from recopt import design, simulate
from recopt.problem import problem_from_dict
from recopt.simulator.batch import batch_inputs, simulate_batch

# one drogue stage of the capsule (docs/tutorial-like figures: 150 psf at 22,000 ft)
_LIGHT = {
    "deployment": {"dynamic_pressure": 150.0, "weight": 1.0, "altitude": 22000.0},
    "final": {"dynamic_pressure": 0.8, "altitude": 2000.0},
    "limits": {"design_limit_load": 80000.0, "max_operating_stages": 1},
    "parachute": {"shock_factor": 1.3},
    "atmosphere": {"density": 0.0010},
}


def test_a_stage_far_above_its_terminal_q_reaches_q_f_as_the_scipy_flight_does():
    d = design(problem_from_dict(_LIGHT))
    out = simulate_batch(**batch_inputs([d]))
    ref = simulate(d)
    assert bool(out.reached[0]) and ref.success
    # a flight of microseconds: the fixed-step RK4 (a fifth of the time scale at the
    # opening) against LSODA's adaptive steps, 1e-3 relative
    assert math.isclose(float(out.final_time[0]), float(ref.time[-1]), rel_tol=1e-3)
