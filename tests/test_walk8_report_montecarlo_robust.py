"""recopt report --montecarlo of a design whose samples break no limit writes the report.

The walk's air-launched store (feasible, no [dispersions]: every sample is the nominal
flight) with `recopt report FILE --montecarlo 200` stopped with "internal error
(UndefinedError: 'dict object' has no attribute 'robust')", exit 3: the template asks for
the robust-design command, which was set only where a sample breaks a limit.
"""

from __future__ import annotations

from importlib.resources import files

import jinja2
from test_walk8_montecarlo_inflation import STORE  # the walk's air-launched store


def test_the_montecarlo_section_renders_without_a_robust_command(tmp_path):
    import recopt
    from recopt.output.report import _montecarlo

    path = tmp_path / "store.toml"
    path.write_text(STORE)
    d = recopt.design(recopt.load_problem(path))
    assert d.feasible
    section = _montecarlo(d, 10, None, 0, "report")
    assert section["exceeds"] is False and section["robust"] is None
    # the report's own environment is strict: an undefined field is an error, not ""
    source = (files("recopt.output") / "templates" / "report.html.j2").read_text()
    start = source.index("<h2>8. Monte Carlo</h2>")
    env = jinja2.Environment(autoescape=True, undefined=jinja2.StrictUndefined)
    # the section runs to the notes that follow it
    html = env.from_string(source[start:source.index("{% if notes %}", start)]).render(
        montecarlo=section, flight={"which": "baseline"})
    assert "10 samples of the baseline design's hardware" in html, html
    assert "Dispersed samples break a limit" not in html
