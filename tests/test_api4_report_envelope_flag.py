"""recopt report's --envelope takes recopt envelope's grid: a bad one is refused under the
report's own flag, which the user typed, not under envelope's --over."""

import pytest

from helpers import cli, problem_path, refused


@pytest.mark.parametrize("grid", ["deployment.dynamic_pressure=800:1400:5", "altitude=1:2",
                                  "nokey"])
def test_a_bad_envelope_grid_names_envelope(grid, tmp_path):
    run = cli("report", str(problem_path("crew_escape")), "-o", str(tmp_path / "r.html"),
              "--envelope", grid)
    refused(run, "--envelope")
    assert "--over" not in run.stderr
