"""The review report's comparison shows a stage shrunk to no canopy as its stage table does.

The walk's Electron-like first stage (2,205 lbf, 4 ft^2 of payload drag, DLL 17,985 lbf):
its q0 optimum has stage 1 at 1.03e-08 ft^2, the payload's drag alone nearly at DLL. The
optimal stage table showed "1.03e-08", the comparison above it "0.00".
"""

from __future__ import annotations

STAGE = """\
[problem]
name = "orbital first stage"

[deployment]
dynamic_pressure = 292.4
weight = 2204.62
altitude = 40000

[final]
dynamic_pressure = 1.2531
altitude = 5000

[limits]
design_limit_load = 17984.7
max_operating_stages = 6
min_drag_area_ratio = 0.06
max_cutter_time = 40
max_altitude_loss = 36089.24

[parachute]
shock_factor = 1.3
payload_drag_area = 4.0

[atmosphere]
density = 0.00131772
"""


def test_the_comparison_shows_the_tiny_drag_area(tmp_path):
    import recopt
    from recopt.output.report import _comparison

    path = tmp_path / "stage.toml"
    path.write_text(STAGE)
    r = recopt.optimize(recopt.load_problem(path), "q0", check=False, diagnose=False)
    assert r.success
    first = float(r.design.stages.drag_area[0])
    # the load-limited area (DLL / q0 - (C_D S)_M/S) / X_S with q0 at the payload's own
    # bound DLL / (C_D S)_M/S = 4,496.18 psf: far below the 0.005 ft^2 that rounds to 0.00
    assert 0.0 < first < 0.005
    row = {x["what"]: x for x in _comparison(r.baseline, r.design, "report")}
    areas = row["drag areas [ft^2]"]["optimum"].split(", ")
    assert areas[0] == f"{first:.3g}", areas
    assert areas[1:] == [f"{float(a):,.2f}" for a in r.design.stages.drag_area[1:]]
