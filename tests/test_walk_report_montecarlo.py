"""Walkthrough: the report's Monte Carlo section writes its sample count as every other
count in the report is written, with thousands separators.

Found reading ``recopt report problems/rpv_class1_affdl.toml --montecarlo 20000
--dispersions problems/dispersions/generic.toml``: "20000 samples of the baseline design's
hardware" beside "16,800 lbf" and "7,000 ft".
"""

import pytest

from helpers import cli, problem_path


@pytest.mark.slow  # a whole report with 1,500 dispersed flights: about 0.9 CPU-s
def test_the_sample_count_has_its_thousands_separator(tmp_path):
    out = tmp_path / "review.html"
    done = cli("report", problem_path("rpv_class1_affdl.toml"), "--montecarlo", "1500",
               "--dispersions", problem_path("dispersions/generic.toml"), "--envelope",
               "none", "--no-progress", "-o", out)
    assert done.returncode == 1, done.stderr  # the AFFDL hardware breaks DLL
    page = out.read_text()
    assert "<p>1,500 samples of the baseline design's hardware" in page
