"""A fill or deployment phase too long to be marched names the file it came from.

Every other [inflation] error starts with its problem file (ProblemError's source); the
refusals of recopt.inflation.fill's marching bound did not (their wording is tested in
tests/test_tidy2_long_fills.py).
"""

from __future__ import annotations

import pytest

from helpers import cli, problem_path
from recopt.util.labels import shorten

COMPUTED = 'parachute.shock_factor="computed"'


def _refusal(args):
    out = cli(*args)
    assert out.returncode == 2 and out.stdout == "", (out.returncode, out.stdout, out.stderr)
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1, lines
    return lines[0]


@pytest.mark.parametrize("name, override, key", [
    ("rpv_class1", "inflation.fill_constant=[14, 100000, 14]", "fill_constant = 100000.0"),
    ("rpv_class1", "inflation.overinflation_time=[0.2, 0.2, 5000]",
     "overinflation_time = 5000.0"),
    ("crew_escape", "inflation.deployment_time=1000", "deployment_time = 1000.0"),
])
def test_the_refusal_names_the_problem_file(name, override, key):
    path = problem_path(name)
    extra = ["--set", "inflation.overinflation=1.3"] if "overinflation" in override else []
    line = _refusal(["design", str(path), "--set", COMPUTED, "--set", override, *extra])
    expected = f"recopt: error: {shorten(str(path))}: [inflation] {key}: "
    assert line.startswith(expected), f"expected the line to start {expected!r}, got {line!r}"


def test_the_snatch_loads_deployment_time_refusal_names_the_problem_file(tmp_path):
    # the snatch load's deployment flights (recopt.inflation.loads.snatch_load), with the
    # designer's shock factor: no computed fills fly the deployment phase before them
    path = tmp_path / "snatch.toml"
    text = problem_path("crew_escape").read_text()
    path.write_text(text + "\n[inflation]\ncanopy_weight = 10.0\nline_stiffness = 2000.0\n"
                    "pilot_drag_area = 3.0\ndeployment_time = 1000.0\n")
    line = _refusal(["design", str(path), "--set", "limits.max_snatch_load=1e6"])
    # a long temporary path is shortened as every label is (recopt.util.labels.shorten)
    expected = f"recopt: error: {shorten(str(path))}: [inflation] deployment_time = 1000.0: "
    assert line.startswith(expected), f"expected the line to start {expected!r}, got {line!r}"
