"""The review report's envelope table shows every grid key, each with its digits.

With two grids (``--envelope altitude=... --envelope weight=...``) the table showed the
altitude alone, each altitude twice with two different q0 and nothing to tell the curves
apart; and a grid value was printed with no decimals, so a grid of DAR 0.05 and 0.3 read
"0" and "0".
"""

from __future__ import annotations

import re

import jinja2


def _result(keys, points):
    """An envelope of the walk's air-launched store as recopt.batch.envelope gives it, in
    report units (its q0 values as the command printed them: they are not checked here)."""
    from recopt.batch.envelope import EnvelopeResult

    rows = [{**dict(zip(keys, p)), "density": 0.00227, "equal_alpha_q0": 466.2,
             "equal_alpha_N": 4, "equal_alpha_binding": "max_altitude_loss",
             "optimal_q0": 500.1, "optimal_N": 4, "optimal_binding": "max_altitude_loss",
             "optimal_status": "optimal"} for p in points]
    return EnvelopeResult(problem="air-launched store", keys=list(keys), rows=rows)


def test_two_grids_give_a_column_each():
    from recopt.output.report import _envelope_table

    res = _result(["deployment.altitude", "deployment.weight"],
                  [(3000.0, 40.0), (3000.0, 508.0)]).in_units("si")
    table = _envelope_table(res)
    assert table["labels"] == ["deployment altitude ALT_0 [m]", "weight W_T [N]"]
    # 3,000 ft = 914.4 m (1 ft = 0.3048 m); 40 lbf = 177.929 N and 508 lbf = 2,259.70 N
    # (1 lbf = 4.4482216152605 N)
    assert [r["keys"] for r in table["rows"]] == [["914.4", "177.929"], ["914.4", "2,259.7"]]


def test_a_ratio_grid_keeps_its_decimals():
    from recopt.output.report import _envelope_table

    table = _envelope_table(_result(["limits.min_drag_area_ratio"], [(0.05,), (0.3,)]))
    assert table["labels"] == ["limits.min_drag_area_ratio"]
    assert [r["keys"] for r in table["rows"]] == [["0.05"], ["0.3"]]


def test_the_template_writes_every_key():
    """The template's envelope section alone, rendered with the table of two grids."""
    from importlib.resources import files

    from recopt.output.report import _envelope_table

    source = (files("recopt.output") / "templates" / "report.html.j2").read_text()
    start = source.index("<h2>7. Deployment envelope</h2>")
    section = source[start:source.index("<h2>", start + 1)]
    table = _envelope_table(_result(["deployment.altitude", "deployment.weight"],
                                    [(3000.0, 40.0), (3000.0, 508.0)]))
    env = jinja2.Environment(autoescape=True)
    html = env.from_string(section).render(
        envelope={**table, "svg": "", "notes": []}, Markup=jinja2.utils.markupsafe.Markup)
    rows = [[re.sub(r"<[^>]+>", "", c).strip()
             for c in re.findall(r"<t[hd][^>]*>.*?</t[hd]>", row, re.S)]
            for row in re.findall(r"<tr>(.*?)</tr>", html, re.S)]
    header, *cells = rows
    assert header[:3] == ["deployment altitude ALT_0 [ft]", "weight W_T [lbf]",
                          "equal-alpha q0 [psf]"]
    assert [r[:3] for r in cells] == [["3,000", "40", "466.20"], ["3,000", "508", "466.20"]]
