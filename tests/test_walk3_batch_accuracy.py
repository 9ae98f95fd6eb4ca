"""simulate_batch's accuracy as its docstring states it: the reefed stages to about 1e-8
relative, and a last stage that opens far above its terminal q (the crew escape's opens
at 1,132 psf over a q_T of 43 psf) to about 1e-6 only, whatever the substeps, against
the closed form's stage table (exact for a vertical step-drag flight at constant
density). The docstring claimed 1e-8 for every stage."""

import numpy as np
import pytest

import recopt
from helpers import problem


@pytest.mark.parametrize("name", ["crew_escape", "rpv_class1"])
def test_the_batch_flight_meets_the_closed_form_to_the_stated_accuracy(name):
    p = problem(name)
    d = recopt.design(p)
    r = recopt.simulate_batch(np.array([d.q0]), np.array([d.stages.drag_area]),
                              np.array([d.stages.t[:-1]]), p.weight, p.gravity,
                              d.stages.q_disreef[-1], density=p.density,
                              payload_drag_area=p.payload_drag_area)
    z, t = np.array(d.stages.z), np.array(d.stages.t)
    reefed = np.abs(r.altitude_loss[0, :-1] / z[:-1] - 1.0)
    assert np.all(reefed < 1e-8), f"reefed stages' altitude loss off by {reefed.max():.2g}"
    last = max(abs(r.final_altitude_loss[0] / z[-1] - 1.0), abs(r.final_time[0] / t[-1] - 1.0))
    assert last < 2e-6, f"last stage off by {last:.2g} (docstring: about 1e-6)"
