"""recopt optimize --stages auto shows no "nan" where a design has no ideal-limit ratio.

The walk's air-launched store with computed loads (fuzzed: --set parachute.shock_factor=
"computed" --set inflation.overinflation=1.1): each optimum's own ideal time is not a
number, and the table printed t/t_min "nan" where the one-N text says "none (the limit is
0)".
"""

from __future__ import annotations

import math
import warnings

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
max_operating_stages = 2
min_drag_area_ratio = 0.1
max_cutter_time = 6
max_altitude_loss = 2500

[parachute]
shock_factor = "computed"
payload_drag_area = 0.22

[atmosphere]
density = 0.002276

[inflation]
overinflation = 1.1
"""


def test_the_table_says_none_for_a_ratio_that_is_no_number(tmp_path):
    import recopt
    from recopt.cli.optimize import render_stages_table
    from recopt.optimizer import ideal_row, optimize_stages

    path = tmp_path / "store.toml"
    path.write_text(STORE)
    p = recopt.load_problem(path)
    with warnings.catch_warnings():
        # the ideal time's square root of a negative number (the core's, reported apart)
        warnings.simplefilter("ignore", RuntimeWarning)
        (r,) = optimize_stages(p, "altitude", ["alpha"], None)
    assert r.success
    assert not math.isfinite(r.ideal_ratio["total_time"])
    text = render_stages_table(p, [r], ideal_row(p), "altitude")
    (row,) = [x for x in text.splitlines() if x.lstrip().startswith("2 ")]
    cells = row.split()
    assert "nan" not in cells, row
    # t/t_min, then z/z_min: the finite ratio as the one-N text gives it
    z = r.ideal_ratio["altitude_loss"]
    assert cells[cells.index("none") + 1] == f"{z:.3f}", row
