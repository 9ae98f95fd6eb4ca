"""Walkthrough: an envelope point with no q0 shows why, not a mangled binding constraint.

Found with ``recopt report problems/rpv_class1.toml --envelope altitude=5000:1e9:3``:
a point the problem reader refuses carries the reason, a sentence, in its binding
column; the report and the plot split it on its commas as a list of constraint names,
so the report read "within the standard atmosphere's -16 + 000 to 282 + 000 ft" and the
plot's legend listed each refusal as a binding-constraint marker no point had.
"""

import pytest

from helpers import cli, problem, problem_path

REASON = "-16,000 to 282,000 ft"  # the problem reader's refusal of ALT_0 = 1e6 ft
OVER = [("deployment.altitude", [5000.0, 1e6])]


@pytest.fixture(scope="module")
def envelope_result():
    from recopt.batch.envelope import envelope

    return envelope(problem("rpv_class1"), OVER)


@pytest.mark.slow  # the quick loop's only user of matplotlib
def test_the_plot_legend_names_only_the_constraints_of_plotted_points(envelope_result):
    from recopt.output.plots import envelope_figure

    refused = envelope_result.rows[1]
    assert refused["equal_alpha_q0"] != refused["equal_alpha_q0"]  # NaN: no q0
    assert REASON in refused["equal_alpha_binding"]
    fig = envelope_figure(envelope_result)
    texts = [t.get_text() for legend in fig.legends + [a.get_legend() for a in fig.axes]
             if legend is not None for t in legend.get_texts()]
    assert "altitude (z_N, ALT_F)" in texts  # what binds at 5,000 ft
    assert not any("standard atmosphere" in t for t in texts), texts


@pytest.mark.slow  # a whole report: its flight and its envelope, about 1.3 s
def test_the_report_shows_the_reason_as_written(tmp_path):
    out = tmp_path / "review.html"
    done = cli("report", problem_path("rpv_class1.toml"), "--envelope",
               "altitude=5000:1000000:2", "--no-progress", "-o", out)
    assert done.returncode == 1, done.stderr  # the file's design is infeasible by altitude
    page = out.read_text()
    section = page[page.index("Deployment envelope"):]
    assert REASON in section
    assert "-16 + 000" not in section
