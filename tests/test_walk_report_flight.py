"""Walkthrough: the review report flies a design with its [inflation] fills, as
``recopt simulate`` does and as its cutter times were timed.

Found comparing ``recopt report problems/rpv_class1.toml --set inflation.fill_constant=14``
with ``recopt simulate`` of the same problem: the report's flight opened every canopy as a
step at the fill-model cutter times, so its stage ends (204.89 psf, 110.26 psf; 2,466 ft
at the end) disagreed with the design's table and with ``recopt simulate`` (207.65 psf,
112.00 psf; 2,287 ft), and ``--simulate fill_exponent=2`` alone was accepted and ignored.
"""

import re
import warnings

import pytest

from helpers import cli, problem, problem_path
from recopt import design, simulate

RPV = problem_path("rpv_class1.toml")
FILLS = "inflation.fill_constant=14"


def _events(page):
    """(t [s], q [psf]) of each stage end of the report's event table."""
    table = page[page.index("5. Simulated flight"):page.index("6. Opening forces")]
    return [(float(t), float(q.replace(",", "")))
            for t, q in re.findall(r"<td[^>]*>([\d.]+)</td>\s*<td[^>]*>[\d,]+ ft</td>\s*"
                                   r"<td[^>]*>([\d,.]+) psf</td>", table)]


@pytest.mark.slow  # a whole report (design, flight, its figure): about 0.5 CPU-s
def test_the_reports_flight_is_the_simulators_with_the_fills(tmp_path):
    out = tmp_path / "review.html"
    done = cli("report", RPV, "--set", FILLS, "--envelope", "none", "--no-progress", "-o", out)
    assert done.returncode == 1, done.stderr  # the file's design is infeasible by altitude
    page = out.read_text()
    # reference: recopt simulate's flight of the same design with the same fills
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # its final altitude is below ALT_F, as the page says
        flight = simulate(design(problem("rpv_class1", overrides=[FILLS])), inflation=True)
    want = [(round(s.t_end, 3), round(s.q_end, 2)) for s in flight.stages]
    assert _events(page) == want
    assert want[0][1] == 207.65  # the design's own disreef q, met by the fills' timeline
    # every setting that has a unit says it (was: "dive_angle = 90", "deployment_time = 0")
    assert "dive_angle = 90 deg," in page and "deployment_time = 0 s)" in page


@pytest.mark.parametrize("setting,key", [
    ("fill_constant=8", "--simulate fill_constant = 8"),
    ("fill_exponent=2", "--simulate fill_exponent = 2"),
])
def test_a_fill_setting_the_flight_would_ignore_is_bad_input(tmp_path, setting, key):
    done = cli("report", RPV, "--set", FILLS, "--simulate", setting, "--envelope", "none",
               "--no-progress", "-o", tmp_path / "r.html")
    assert done.returncode == 2 and done.stdout == ""
    line, = done.stderr.strip().splitlines()
    assert key in line and "[inflation]" in line
    assert not (tmp_path / "r.html").exists()
