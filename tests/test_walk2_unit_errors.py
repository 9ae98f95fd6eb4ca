"""The one line of a quantity given in units of the wrong dimension reads as English."""

from __future__ import annotations

import pytest

from helpers import cli, problem_path

RPV = problem_path("rpv_class1.toml")


@pytest.mark.parametrize("key, value, wanted", [
    ("parachute.final_drag_area", "9 m", "expected an area such as ft^2"),
    ("atmosphere.gravity", "9.81 m/s", "expected an acceleration such as ft/s^2"),
    ("deployment.weight", "2000 kg", "expected a force such as lbf"),
])
def test_the_unit_kind_takes_its_article(key, value, wanted):
    # was: "expected a area such as ft^2", "expected a acceleration such as ft/s^2"
    run = cli("design", RPV, "--set", f"{key}='{value}'")
    lines = run.stderr.strip().splitlines()
    assert run.returncode == 2 and run.stdout == "" and len(lines) == 1, run.stderr
    assert value in lines[0] and wanted in lines[0], lines[0]
