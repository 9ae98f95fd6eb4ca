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
    # the legend said "yes (convex | dp)" above a table of "yes (kkt)"; docs/optimize.md's low-g
    # example (recopt optimize problems/low_g.toml --stages auto)
    import re

    out = cli("optimize", "problems/low_g.toml", "--stages", "auto").stdout
    legend = next(x for x in out.splitlines() if x.startswith("certified: "))
    shown = set(re.findall(r"yes \(([a-z ]+)\)", out.split(legend)[0]))
    assert shown, out
    assert all(name in legend for name in shown), (shown, legend)


def test_a_fill_longer_than_any_flight_is_bad_input():
    # fill_constant = 1e90 (within the file's 1e100 bound) gives a fill of 2e88 s: it was
    # marched into 0 / 0 (the inflation table printed "nan" and a 90-digit fill time, the
    # JSON a bare NaN); no fill that long can be marched to the computed loads' accuracy,
    # so it is refused in one line, with nothing on stdout, JSON or not
    args = ("design", "problems/rpv_class1.toml", "--set", "inflation.fill_constant=1e90")
    for run in (cli(*args), cli(*args, "--json")):
        assert run.returncode == 2 and run.stdout == "", (run.returncode, run.stdout)
        lines = run.stderr.strip().splitlines()
        assert len(lines) == 1 and "[inflation] fill_constant = 1e+90" in lines[0], lines


def test_every_command_writes_its_json_through_one_finite_encoder():
    # a NaN that reached a --json (the inflation table's X1 above) was written as a bare
    # NaN, which JSON readers refuse; montecarlo alone mapped non-finite numbers to null
    from pathlib import Path

    from recopt.cli.common import json_text

    def refuse(constant):
        raise AssertionError(f"{constant} in the JSON")

    text = json_text({"a": [float("nan"), 1.5, {"b": float("-inf")}], "c": (2.0,)})
    assert json.loads(text, parse_constant=refuse) == {"a": [None, 1.5, {"b": None}],
                                                       "c": [2.0]}
    cli_dir = Path(__file__).resolve().parents[1] / "src" / "recopt" / "cli"
    assert not [f.name for f in cli_dir.glob("*.py")
                if f.name != "common.py" and "json.dumps(" in f.read_text()]
