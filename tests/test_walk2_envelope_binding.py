"""The envelope's optimal column names the altitude limit that binds, as the equal-alpha
column does.

The optimizer has one altitude row, z_N <= the tighter of max_altitude_loss and
ALT_0 - ALT_F, which it names max_altitude_loss; at a low deployment altitude it is the
final altitude that binds, and the envelope said max_altitude_loss beside an equal-alpha
column saying final_altitude.
"""

from __future__ import annotations

import json

from helpers import cli, problem_path

RPV = problem_path("rpv_class1.toml")  # ALT_F = 3,000 ft, max_altitude_loss = 7,000 ft


def _row(altitude):
    run = cli("envelope", RPV, "--over", f"altitude={altitude}:{altitude}:1", "--json",
              "--no-progress")
    assert run.returncode == 0, run.stderr
    (row,) = json.loads(run.stdout)["rows"]
    return row


def test_a_low_deployment_binds_the_final_altitude():
    # ALT_0 - ALT_F = 2,000 ft < 7,000 ft: the final altitude is the tighter limit
    row = _row(5000)
    assert row["equal_alpha_binding"] == "final_altitude"
    names = row["optimal_binding"].split(",")
    assert "final_altitude" in names and "max_altitude_loss" not in names, row
