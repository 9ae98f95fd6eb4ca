"""recopt optimize --stages auto shows no "nan" where a design has no ideal-limit ratio.

The walk's air-launched store with computed loads (fuzzed: --set parachute.shock_factor=
"computed" --set inflation.overinflation=1.1): each optimum's own ideal time was not a
number (the ideal time's closed form below X_S = 1, since fixed:
tests/test_coord25_ideal_time_low_shock.py), and the table printed t/t_min "nan" where the
one-N text says "none (the limit is 0)". The table's cell of a ratio that is no number is
tested on its own; the store's ratios are now numbers, shown as the one-N text gives them.
"""

from __future__ import annotations

import math
import warnings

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
        warnings.simplefilter("error", RuntimeWarning)
        (r,) = optimize_stages(p, "altitude", ["alpha"], None)
    assert r.success
    text = render_stages_table(p, [r], ideal_row(p), "altitude")
    (row,) = [x for x in text.splitlines() if x.lstrip().startswith("2 ")]
    cells = row.split()
    assert "nan" not in cells, row
    # t/t_min, then z/z_min, as the one-N text gives them
    t, z = r.ideal_ratio["total_time"], r.ideal_ratio["altitude_loss"]
    assert math.isfinite(t) and math.isfinite(z)
    # t/t_min and z/z_min stand just before the status
    at = cells.index(r.status)
    assert cells[at - 2:at] == [f"{t:.3f}", f"{z:.3f}"], row


@pytest.mark.parametrize("ratio", [math.nan, math.inf, None])
def test_a_ratio_that_is_no_number_is_none(ratio):
    from recopt.cli.optimize import _ratio_cell

    assert _ratio_cell(ratio) == "none"
    assert _ratio_cell(1.23456) == "1.235"
