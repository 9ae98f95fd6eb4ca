"""recopt report: one self-contained HTML file with everything a review board reads."""

import hashlib
import re

import pytest

from helpers import problem, problem_path
from recopt.cli import main
from recopt.output.report import build_report

# Report, Sec. IV.A final preliminary design (README "The report's examples"): drag areas
# 29.09, 53.94, 100 ft^2, cutters at 6.87 and 11.91 s, z_N = 7,369 ft; printed to 2 decimals
STAGE_NUMBERS = ["29.09", "53.94", "100.00", "6.87", "11.91", "7,369"]


@pytest.fixture(scope="module")
def rpv_report():
    return build_report(problem_path("rpv_class1"), ["limits.max_time=60"],
                        objective="q0", envelope_over=[("deployment.altitude",
                                                        [8000.0, 12000.0])],
                        command="recopt report rpv_class1.toml --optimize q0")


def _text(html):
    """The page's text outside the inline SVG figures."""
    return re.sub(r"<[^>]+>", " ", re.sub(r"<svg.*?</svg>", "", html, flags=re.S))


@pytest.mark.slow
def test_report_holds_every_section(rpv_report):
    html, ctx = rpv_report.html, rpv_report.context
    assert not rpv_report.feasible  # 7,369 ft > 7,000 ft
    for number in STAGE_NUMBERS:
        assert number in _text(html), number
    for section in ("Inputs", "Constraints", "Stage table", "Optimal design beside",
                    "Simulated flight", "Opening forces", "Deployment envelope", "Monte Carlo",
                    "Reproducibility", "Ideal N"):
        assert section in html, section
    sources = {(r["table"], r["key"]): r["source"] for r in ctx["inputs"]}
    assert sources[("limits", "max_time")] == "--set"
    assert sources[("deployment", "weight")] == "file"
    assert sources[("atmosphere", "gravity")] == "file"
    assert sources[("parachute", "payload_drag_area")] == "default"
    verdicts = {c["description"]: c["verdict"] for c in ctx["constraints"]}
    assert verdicts["altitude loss z_N"] == "VIOLATED"
    assert verdicts["total time t_N"] == "ok"  # the --set limit is checked
    assert html.count("<svg") == 2 + (ctx["opening_forces"] is not None)  # flight, envelope
    raw = problem_path("rpv_class1").read_bytes()
    assert hashlib.sha256(raw).hexdigest() in html
    assert "recopt report rpv_class1.toml --optimize q0" in html
    # the optimum's slope in the DLL, not one opening-load row's cost (tests/test_dll_slope.py)
    assert "row's bound alone" in html and "d objective / d DLL = +" in _text(html)


@pytest.mark.slow
def test_report_is_self_contained(rpv_report):
    html = rpv_report.html
    assert "<script" not in html and "@import" not in html and "@font-face" not in html
    assert not re.search(r"(src|href)\s*=\s*[\"'](https?:)?//", html)
    assert not re.search(r"url\(\s*['\"]?(https?:)?//", html)
    assert "<text" not in html  # figure glyphs are paths: no font is needed


@pytest.mark.slow
def test_cli_report_exit_code_and_si(tmp_path, capsys):
    out = tmp_path / "r.html"
    code = main(["report", str(problem_path("rpv_class1")), "-o", str(out), "--units",
                 "si", "--envelope", "none", "--simulate", "dive_angle=60"])
    assert code == 1 and "INFEASIBLE" in capsys.readouterr().out  # as recopt design
    text = _text(out.read_text())
    leaks = re.findall(r".{30}\b(?:ft|psf|lbf|slug)\b.{10}", text)
    assert not leaks, leaks[:3]
    assert "2,246" in text  # z_N = 7,369 ft = 2,246 m
    assert "dive_angle = 60" in text


@pytest.mark.parametrize("argv, key", [
    (["--simulate", "speed=3"], "--simulate"),
    (["--simulate", "dive_angle=steep"], "--simulate"),
    (["--montecarlo", "0"], "--montecarlo"),
    (["--envelope", "height=1:2:3"], "--envelope"),
    # -o is checked after the report is built
    pytest.param(["-o", "report.txt"], "-o", marks=pytest.mark.slow),
])
def test_cli_report_bad_input(argv, key, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code = main(["report", str(problem_path("rpv_class1")), *argv])
    cap = capsys.readouterr()
    assert code == 2 and cap.out == "" and key in cap.err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_report_montecarlo_percentiles_are_the_runs():
    from recopt.cli.montecarlo import load_dispersions_file
    from recopt.montecarlo import run_montecarlo
    from recopt.procedure import design

    disp = load_dispersions_file(str(problem_path("dispersions/generic")))
    rep = build_report(problem_path("rpv_class1"), envelope_over=None, montecarlo=400,
                       seed=5, dispersions=disp)
    mc = rep.context["montecarlo"]
    again = run_montecarlo(design(problem("rpv_class1")), disp,
                           samples=400, seed=5, workers=0).to_dict()
    row = {r["what"]: r["values"] for r in mc["rows"]}["altitude loss z_N [ft]"]
    assert row[mc["columns"].index("P50")] == f"{again['altitude_loss']['p50']:,.0f}"
    assert mc["samples"] == 400 and "cutter_time" in mc["dispersed"]
    assert "montecarlo-exceed" in rep.html and "seed" in rep.html


@pytest.mark.slow
def test_report_draws_the_opening_force_chart_with_an_inflation_table(tmp_path, capsys):
    out = tmp_path / "r.html"
    code = main(["report", str(problem_path("low_g")), "-o", str(out), "--envelope",
                 "none", "--set", "inflation.fill_constant=8"])
    html = out.read_text()
    assert code in (0, 1) and 'id="opening-forces"' in html
    assert html.count("<svg") == 2  # flight and opening forces
