"""recopt optimize does not title a solver's infeasible stopping point "optimal design".

The walk's air-launched store with --stages 1 (one stage cannot reach q_F = 12 psf from
205 psf: its terminal q is 36.3 psf) printed "status: INFEASIBLE", then "optimal design:
q0 = 205.00 psf" over the point where IPOPT stopped, while the gain line below it said
"no feasible optimum; the table above is where the solver stopped".
"""

from __future__ import annotations

from test_walk8_montecarlo_inflation import STORE  # the walk's air-launched store


def _render(tmp_path, stages):
    import recopt
    from recopt.cli.optimize import render_result

    path = tmp_path / "store.toml"
    path.write_text(STORE)
    r = recopt.optimize(recopt.load_problem(path), "time", stages=stages, check=False,
                        diagnose=False)
    return r, render_result(r).splitlines()


def test_an_infeasible_point_is_titled_as_what_it_is(tmp_path):
    r, lines = _render(tmp_path, 1)
    assert r.status == "infeasible" and not r.success and not r.limit_only
    # the load-limited stage's terminal q, W_T / ((C_D S) + (C_D S)_M/S) with (C_D S) =
    # (DLL / q0 - (C_D S)_M/S) / X_S (Eq. 13 / Appendix): above q_F, so no N = 1 design
    area = (4000 / 205 - 0.22) / 1.4
    assert 508 / (area + 0.22) > 12
    assert "the point where the solver stopped (not a design to fly): q0 = 205.00 psf" \
        in lines, lines
    assert not [x for x in lines if x.startswith("optimal design")], lines


def test_an_optimum_keeps_its_title(tmp_path):
    r, lines = _render(tmp_path, 2)
    assert r.success
    assert [x for x in lines if x.startswith("optimal design: q0 = 205.00 psf")], lines


def test_the_report_titles_it_as_the_text_does(tmp_path):
    """The review report's comparison gave the stopping point the column "optimal" and a
    gain over the baseline (altitude loss +83.81 %) that recopt optimize does not give."""
    from recopt.output.report import _optimum_context

    r, _ = _render(tmp_path, 1)
    context = _optimum_context(r, "time", "report")
    assert context["column"] == "where the solver stopped (not a design to fly)"
    assert context["gain_note"] == ("no feasible optimum; the table below is where the "
                                    "solver stopped")
    r, _ = _render(tmp_path, 2)
    context = _optimum_context(r, "time", "report")
    assert (context["column"], context["gain_note"]) == ("optimal", None)


def test_the_template_shows_the_gain_note_in_place_of_the_gain():
    from importlib.resources import files

    import jinja2

    source = (files("recopt.output") / "templates" / "report.html.j2").read_text()
    start = source.index("<h2>4. Optimal design beside the baseline</h2>")
    section = source[start:source.index("<h2>", start + 1)]
    optimum = {"objective": "total time", "status": "infeasible", "message": "m",
               "certified": "not certified", "baseline": "baseline (equal alpha)",
               "column": "where the solver stopped (not a design to fly)",
               "gain_note": "no feasible optimum; the table below is where the solver "
                            "stopped", "gain": {}, "comparison": [],
               "stages": [["stage"], []], "active": [], "dll_slope": None}
    html = jinja2.Environment(autoescape=True).from_string(section).render(optimum=optimum)
    assert "<th>where the solver stopped (not a design to fly)</th>" in html, html
    assert ("Gain over the baseline (equal alpha): - (no feasible optimum; the table below "
            "is where the solver stopped).") in html, html
    assert "positive = better" not in html
