"""The table over N: N_m and M are the real bounds of Eqs. (30) and (33a) only where
those equations apply (a DAR given, no payload drag, Sec. IV.A); elsewhere they are the
designs' own whole counts, shown and returned as such, and the ideal row has no M."""

import json
import math

import recopt
from helpers import problem
from recopt.output.text import render_stage_count_table, stage_count_table_to_list


def test_with_payload_drag_the_columns_are_the_designs_counts():
    p = problem("crew_escape")  # payload drag 7 ft^2 and a DAR
    rows = recopt.stage_count_table(p)
    for r in rows[:-1]:
        assert not r["closed_form"]
        assert (r["N_m"], r["M"]) == (max(r["design"].stages_per_parachute),
                                      r["design"].parachute_stages)
    ideal = rows[-1]
    assert ideal["M"] is None and ideal["N_m"] is None
    text = render_stage_count_table(p, rows)
    table = text.split("\n\n")[1].splitlines()  # its header, rule and rows
    assert "Eq." not in table[0]
    assert not any("> " in row or "< " in row for row in table[2:])
    assert "here with payload drag" in text
    json.dumps(stage_count_table_to_list(rows), allow_nan=False)


def test_without_a_dar_the_ideal_row_has_no_bound():
    p = problem("low_g").with_values(min_drag_area_ratio=None)
    rows = recopt.stage_count_table(p)
    ideal = rows[-1]
    assert not ideal["closed_form"] and ideal["M"] is None and math.isinf(ideal["N_m"])
    assert "without a minimum drag area ratio" in render_stage_count_table(p, rows)


def test_with_a_dar_and_no_payload_drag_the_bounds_of_eqs_30_and_33a():
    rows = recopt.stage_count_table(problem("low_g"))
    assert all(r["closed_form"] for r in rows)
    assert isinstance(rows[-1]["M"], float) and math.isfinite(rows[-1]["M"])
