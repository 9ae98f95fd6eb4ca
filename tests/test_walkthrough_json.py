"""JSON keys of ``recopt optimize`` that disagreed with ``recopt design``'s for one problem.

Found running every command on every bundled problem and comparing the keys the two
commands share.
"""

from __future__ import annotations

import json

import pytest

from helpers import bundled_problems, cli


@pytest.mark.parametrize("path", bundled_problems(), ids=lambda p: p.stem)
def test_optimize_json_has_the_problems_stage_count(path):
    # optimize --json gave "minimum_operating_stages": 0 and "required_operating_stages":
    # null for every problem (its optimum's Design is evaluated, not designed); the
    # problem's count of Eq. (20) is design's
    design = json.loads(cli("design", path, "--json").stdout)
    optimum = json.loads(cli("optimize", path, "--json").stdout)
    assert design["minimum_operating_stages"] >= 1
    for key in ("minimum_operating_stages", "required_operating_stages"):
        assert optimum[key] == design[key], (key, optimum[key], design[key])


def test_stages_auto_legend_names_every_certificate_in_its_table():
    # the legend said "yes (convex | dp)" above a table of "yes (kkt)"; README's low-g
    # example (recopt optimize problems/low_g.toml --stages auto)
    import re

    out = cli("optimize", "problems/low_g.toml", "--stages", "auto").stdout
    legend = next(x for x in out.splitlines() if x.startswith("certified: "))
    shown = set(re.findall(r"yes \(([a-z ]+)\)", out.split(legend)[0]))
    assert shown, out
    assert all(name in legend for name in shown), (shown, legend)
