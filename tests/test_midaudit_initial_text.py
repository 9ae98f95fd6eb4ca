"""The text's initial-guess line names where the guess's hardware came from.

``recopt optimize --model trajectory --free q0`` on a problem whose ``[design]`` gives
drag_areas and cutter_times holds that hardware fixed and starts from it, yet the line read
"initial guess (closed-form optimum, flown): ... drag areas 3.28, 10.94 ft^2" with the
file's own drag areas.
"""

from __future__ import annotations

import pytest

from recopt.cli.trajopt import render_trajectory
from recopt.trajopt import TrajectoryResult


def _result(given):
    stage = {"drag_area": 1.0, "alpha": 0.5, "q_start": 2.0, "q_end": 1.0, "load": 1.0,
             "dt": 1.0, "t": 1.0, "dz": 1.0, "z": 1.0}
    return TrajectoryResult(
        success=True, status="optimal", message="m", objective="q0", value=2.0, q0=2.0,
        drag_areas=[1.0, 2.0], cutter_times=[1.0], stages=[dict(stage), dict(stage, t=2.0)],
        parachute=[1, 1], settings={"dive_angle": 90.0, "atmosphere": "constant",
                                    "fill": None, "load_model": "step"},
        verification={"max_violation": 0.0, "agreement": 1e-9},
        initial={"q0": 2.0, "drag_areas": [1.0, 2.0], "cutter_times": [1.0], "given": given})


@pytest.mark.parametrize("given, source", [
    ([], "closed-form optimum"),
    (["drag_areas", "cutter_times"], "[design] drag_areas and cutter_times"),
    (["drag_areas"], "[design] drag_areas, the rest the closed-form optimum's"),
])
def test_the_initial_guess_line_names_the_source_of_its_hardware(given, source):
    lines = [x for x in render_trajectory(_result(given)).splitlines()
             if x.startswith("initial guess")]
    assert lines == [f"initial guess ({source}, flown): q0 = 2.00 psf, drag areas 1.00, 2.00 "
                     "ft^2, cutters 1.00 s"], lines
    assert _result(given).to_dict()["initial"]["given"] == given
