"""recopt montecarlo says that it does not fly the problem's [inflation].

The walk's air-launched store with an [inflation] table (fills n = 8 reefed, 4 disreef,
C_k = 1.1, a 0.3 s deployment time): its design's cutter time comes from the fills
(4.769 s from line stretch), but both Monte Carlo models open each stage as a step at that
time. The nominal flight's stage 2 then opens at 3,927 lbf against the design table's
4,000 lbf, while the docs said "the nominal flight is the design's table", and the output
said nothing of the [inflation].
"""

from __future__ import annotations

import json

import pytest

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
max_operating_stages = 4
min_drag_area_ratio = 0.1
max_cutter_time = 6
max_altitude_loss = 2500

[parachute]
shock_factor = 1.4
payload_drag_area = 0.22

[atmosphere]
density = 0.002276
"""

INFLATION = """
[inflation]
fill_constant = { reefed = 8, disreef = 4 }
overinflation = 1.1
overinflation_time = 0.05
deployment_time = 0.3
"""


def _run(tmp_path, capsys, text):
    from recopt.cli import main

    path = tmp_path / "store.toml"
    path.write_text(text)
    capsys.readouterr()
    code = main(["montecarlo", str(path), "--samples", "4", "--json"])
    assert code == 0
    return json.loads(capsys.readouterr().out)


def test_the_note_names_the_stage_whose_nominal_load_is_not_the_tables(tmp_path, capsys):
    import recopt

    data = _run(tmp_path, capsys, STORE + INFLATION)
    design = recopt.design(recopt.load_problem(tmp_path / "store.toml"))
    (cutter,) = data["design"]["cutter_times"]
    # the design's cutter time is its stage 1's duration on the fills' timeline
    assert cutter == pytest.approx(float(design.stages.t[0]), rel=1e-12)
    # an independent flight of that hardware with step openings: the simulator (cvodes,
    # vertical, constant density) of the same drag areas and cutter time without the
    # [inflation]; its stage 2 opening load X_S q (C_D S) + q (C_D S)_M/S
    areas = ", ".join(repr(float(a)) for a in design.stages.drag_area)
    step = STORE + f"\n[design]\ndrag_areas = [{areas}]\ncutter_times = [{cutter!r}]\n"
    path = tmp_path / "step.toml"
    path.write_text(step)
    flight = recopt.simulate(recopt.design(recopt.load_problem(path)))
    q2 = flight.stages[1].q_start
    load = q2 * (1.4 * float(design.stages.drag_area[1]) + 0.22)
    # the simulator's accuracy (docs/trajectory.md: the closed form to 1e-6)
    assert data["nominal"]["loads"][1] == pytest.approx(load, rel=1e-6)
    assert float(design.stages.load[1]) == pytest.approx(4000.0, rel=1e-12)
    assert abs(load - 4000.0) > 50.0  # the fills move the opening by far more than 1e-6
    (note,) = [n for n in data["notes"] if "[inflation]" in n]
    assert note.startswith("the problem's [inflation] is not flown: each stage opens as a "
                           "step"), note
    assert f"stage 2 opens at {load:,.0f} lbf, the table's load is 4,000 lbf" in note, note


def test_no_note_without_an_inflation_table(tmp_path, capsys):
    data = _run(tmp_path, capsys, STORE)
    assert not [n for n in data["notes"] if "[inflation]" in n], data["notes"]
