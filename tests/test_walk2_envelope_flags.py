"""``recopt envelope`` options that were ignored without a word.

Found by walking through the envelope as a new user: each printed an envelope (exit 0)
as if the option had not been given. Each must be refused up front: exit 2, nothing on
stdout, one line on stderr naming the option and its value.
"""

from __future__ import annotations

from helpers import cli, problem_path, refused

RPV = problem_path("rpv_class1.toml")


def test_free_variables_without_the_optimal_design():
    # was: the equal-alpha envelope, --free drag_area ignored
    refused(cli("envelope", RPV, "--over", "altitude=5000:10000:2", "--no-optimal",
                "--free", "drag_area"), "--free", "drag_area")


def test_a_grid_of_the_deployment_q_the_envelope_answers():
    # was: one row per q0 of the grid, each the same largest q0 (the grid value unread)
    refused(cli("envelope", RPV, "--over", "deployment.dynamic_pressure=100:200:2",
                "--no-optimal"), "--over", "deployment.dynamic_pressure=100:200:2")
