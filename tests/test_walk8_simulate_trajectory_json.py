"""recopt simulate --design FILE.json says how to fly a trajectory optimum.

`recopt optimize --model trajectory --json > opt.json; recopt simulate --design opt.json`
was refused as "a number q0 and stages with alpha, drag_area and parachute": true (the
trajectory JSON's stages name no parachute), but no help to the walk's engineer, whose
answer is hardware that a problem file gives as [design] drag_areas and cutter_times.
"""

from __future__ import annotations

import json

from helpers import refused

STORE = """\
[problem]
name = "air-launched store"

[deployment]
dynamic_pressure = 205
weight = 508
altitude = 3000

[final]
dynamic_pressure = 12
altitude = 0

[limits]
design_limit_load = 4000

[parachute]
shock_factor = 1.4
payload_drag_area = 0.22
"""

#: the keys of a `recopt optimize --model trajectory --json` answer that matter here (the
#: store's level-release q0 optimum, rounded)
TRAJECTORY = {"model": "trajectory", "q0": 1982.08, "drag_areas": [1.28, 2.87, 6.78, 42.67],
              "cutter_times": [3.28, 6.0, 14.63], "parachute": [1, 1, 1, 2],
              "stages": [{"drag_area": 1.28, "alpha": 0.63, "q_start": 1982.08}]}


def test_a_trajectory_answer_is_refused_with_the_way_to_fly_it(tmp_path):
    from helpers import cli

    problem = tmp_path / "store.toml"
    problem.write_text(STORE)
    answer = tmp_path / "opt.json"
    answer.write_text(json.dumps(TRAJECTORY))
    run = cli("simulate", str(problem), "--design", str(answer))
    refused(run, "--design", "a trajectory optimum is hardware")
    assert "--set design.drag_areas=[...] --set design.cutter_times=[...] --set " \
           "design.stages_per_parachute=[...]" in run.stderr, run.stderr
