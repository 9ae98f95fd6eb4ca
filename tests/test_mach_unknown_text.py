"""A Mach number the standard atmosphere cannot give is shown as '-', not 'nan'.

Outside the atmosphere's tables the simulator leaves the largest Mach number NaN
(tests/test_walk_mach.py); every number recopt shows is finite, so the text tables of
``recopt simulate`` (its stage table and the comparison of cases) and the report's event
table write '-' there.
"""

import pytest

from helpers import cli, problem, problem_path
from recopt import design
from recopt.output.report import _flight


def test_simulate_text_shows_an_unknown_mach_number_as_a_dash():
    done = cli("simulate", str(problem_path("rpv_class1")), "--set", "deployment.altitude=1e6",
               "--compare-dive-angles", "90,60")
    assert done.returncode == 0, done.stderr
    assert "nan" not in done.stdout.lower()
    header, *stages = [line for line in done.stdout.splitlines()
                       if line.lstrip().startswith(("stage ", "1 ", "2 ", "3 "))][:4]
    assert header.split()[-2:] == ["Mach", "max"]
    assert stages and all(line.split()[-1] == "-" for line in stages)


@pytest.mark.slow  # the report's whole flight section: a flight and its SVG figure
def test_the_report_event_table_shows_an_unknown_mach_number_as_a_dash():
    d = design(problem("rpv_class1", overrides=["deployment.altitude=1e6"]))
    events = _flight(d, {}, "report")["events"]
    assert [e["mach"] for e in events] == ["-"] * 3
