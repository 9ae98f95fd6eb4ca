"""``--units si``: no report unit anywhere in the output of any subcommand.

The sentences (violations, procedure notes, diagnoses, solver messages, warnings, cost
units) are :class:`recopt.units.Message` objects rendered at the output boundary; a
report unit left in SI output means a sentence was built as a plain string.
"""

import json
import re

import pytest

from helpers import problem, problem_path
from recopt.cli import main
from recopt.units import Message, Quantity, text

REPORT_UNIT = re.compile(r"\b(ft|psf|lbf|slug)\b")

CASES = [
    ["design", "rpv_class1.toml"],
    ["design", "rpv_both_classes.toml"],
    ["design", "crew_escape.toml"],
    ["design", "low_g.toml", "--stages", "all"],
    ["optimize", "rpv_class1.toml", "--objective", "q0"],
    ["optimize", "rpv_both_classes.toml"],
    ["optimize", "crew_escape.toml", "--objective", "time"],
    ["optimize", "low_g.toml", "--stages", "auto", "--max-stages", "5"],
    ["simulate", "rpv_class1.toml"],
    ["simulate", "low_g.toml"],
    ["envelope", "rpv_class1.toml", "--over", "altitude=9000:12000:2"],
    ["design", "low_g.toml", "--set", "inflation.fill_constant=8"],
    ["simulate", "low_g.toml", "--set", "inflation.fill_constant=8"],
    pytest.param(["optimize", "low_g.toml", "--objective", "q0", "--check", "full"],
                 marks=pytest.mark.slow),
]


@pytest.mark.parametrize("fmt", ["text", "json"])
@pytest.mark.parametrize("argv", CASES, ids=lambda a: " ".join(a))
def test_si_output_has_no_report_unit(argv, fmt, capsys):
    args = [argv[0], str(problem_path(argv[1])), *argv[2:], "--units", "si"]
    if fmt == "json":
        args.append("--json")
    main(args)
    out = capsys.readouterr().out
    if fmt == "json":
        json.loads(out)
    leaks = [line for line in out.splitlines() if REPORT_UNIT.search(line)]
    assert not leaks, f"report units in `recopt {' '.join(args)}`:\n" + "\n".join(leaks[:5])


def test_message_renders_each_system():
    # 1 ft = 0.3048 m and 1 psf = 47.880259 Pa exactly (units._TO_SI)
    m = Message("z_N: {z:.6g} > {lim:.6g} (by {by:.4g}); q0 {q:.2f}; [{a:.1f~}, {b:.1f~}] {b:unit}",
                z=Quantity(7368.93, "length"), lim=Quantity(7000, "length"),
                by=Quantity(368.93, "length"), q=Quantity(384.98, "pressure"),
                a=Quantity(1.0, "area"), b=Quantity(2.0, "area"))
    assert m == "z_N: 7368.93 ft > 7000 ft (by 368.9 ft); q0 384.98 psf; [1.0, 2.0] ft^2"
    assert m.render("si") == ("z_N: 2246.05 m > 2133.6 m (by 112.4 m); q0 18432.94 Pa; "
                              "[0.1, 0.2] m^2")
    assert text("plain", "si") == "plain"


def test_message_survives_pickling():
    import pickle

    m = Message("q0 = {q:.1f}", q=Quantity(100.0, "pressure"))
    assert pickle.loads(pickle.dumps(m)).render("si") == m.render("si") == "q0 = 4788.0 Pa"


def test_si_violation_matches_the_report_unit_one():
    """The SI violation is the report-unit one converted, not another computation."""
    from recopt.procedure import design

    d = design(problem("rpv_class1"))
    report = [v for v in d.violations if v.startswith("altitude loss")][0]
    assert report == "altitude loss z_N: 7368.93 ft > 7000 ft (by 368.9 ft)"
    assert report.render("si") == "altitude loss z_N: 2246.05 m > 2133.6 m (by 112.5 m)"


@pytest.mark.slow
def test_batch_si_table_headers_texts_and_json(tmp_path, capsys):
    """``recopt batch --units si``: numbers in SI, each header with its unit, the texts
    (reasons, simulator warnings) rendered in SI, the JSON summary says so."""
    import csv

    sweep = tmp_path / "sweep.toml"
    sweep.write_text(f'[base]\nfile = "{problem_path("rpv_class1.toml").as_posix()}"\n'
                     'drop = ["design"]\n[sweep]\n'
                     '"deployment.dynamic_pressure" = {start = 100, stop = 800, num = 3}\n')
    out = tmp_path / "si.csv"
    assert main(["batch", str(sweep), "--simulate", "--optimize", "altitude", "--units", "si",
                 "--out", str(out), "--workers", "0", "--no-progress", "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["units"] == "si"
    raw = out.read_text()
    leaks = [line for line in raw.splitlines() if REPORT_UNIT.search(line)]
    assert not leaks, leaks[:3]
    rows = list(csv.DictReader(raw.splitlines()))
    assert "design_q0 [Pa]" in rows[0] and "deployment.dynamic_pressure [Pa]" in rows[0]
    # 1 psf = 47.880259 Pa exactly (units._TO_SI): the swept q0 = 100 psf
    assert float(rows[0]["deployment.dynamic_pressure [Pa]"]) == pytest.approx(4788.0259, 1e-9)
    assert any(r["reason"] for r in rows)  # the infeasible rows say why, in SI


def test_envelope_error_rows_render_in_si():
    from recopt.batch.envelope import EnvelopeResult, _error_text
    from recopt.errors import ProblemError

    allowed = Message("DLL must exceed W_T X_S = {w:.0f}", w=Quantity(6750.0, "force"))
    why = _error_text(ProblemError("[limits] design_limit_load", 6000.0, allowed))
    assert "lbf" in str(why) and REPORT_UNIT.search(text(why, "si")) is None
    r = EnvelopeResult(problem="p", keys=["deployment.altitude"], density="standard",
                       rows=[{"deployment.altitude": 4000.0, "equal_alpha_binding": why,
                              "equal_alpha_q0": float("nan")}])
    row = r.in_units("si").rows[0]
    # 6750 lbf x 4.4482216152605 N/lbf (exact, units._TO_SI) = 30025.496 N
    assert "30025 N" in row["equal_alpha_binding"], row


def _si_leaks(message):
    rendered = text(message, "si")
    assert rendered == str(message) or isinstance(message, Message)
    return REPORT_UNIT.findall(rendered)


@pytest.mark.slow
def test_global_check_messages_render_in_si():
    # the DP's and the convex program's sentences reach `optimize --check full` notes and
    # failures; each is a Message (quantities with units), joined as Messages
    from recopt.globalcheck import dp_max_deployment_q, dp_optimum
    from recopt.globalcheck.convex import convex_optimum, min_stages

    crew = problem("crew_escape")  # payload drag: the DP's note names its area
    dp = dp_optimum(crew, crew.design.operating_stages, "time")
    assert "ft^2" in dp.message and not _si_leaks(dp.message)
    rpv = problem("rpv_class1").with_values(final_drag_area=None)
    env = dp_max_deployment_q(rpv, 3)
    assert "psf" in env.message and not _si_leaks(env.message)
    cut = dp_optimum(rpv, 3, "cutter_time")
    assert "psf" in cut.message and not _si_leaks(cut.message)
    # too few stages for q_F: the convex program says why, with the staging bound in psf
    few = rpv.with_values(max_operating_stages=None).with_design(operating_stages=None)
    few = few.with_values(design_limit_load=few.weight * few.max_shock_factor * 1.01)
    r = min_stages(few, max_stages=3)
    assert not r.success and not _si_leaks(r.message)
    lp = convex_optimum(rpv, 3, "q0")
    assert "psf" in lp.message and not _si_leaks(lp.message)


# a failure kind as well, so the failure-case lines and JSON are covered too
MC_DISPERSIONS = ('[dispersions]\ncutter_time = 0.05\nshock_factor = 0.03\nweight = "20 lbf"\n'
                  'dynamic_pressure = "10 psf"\nstage_skipped = 0.01\n')
MC_CASES = [
    ["montecarlo", "rpv_class1.toml", "--samples", "2000", "--no-progress"],
    ["optimize", "rpv_class1.toml", "--objective", "q0", "--robust", "0.99",
     "--robust-samples", "2000", "--check", "none"],
    pytest.param(["montecarlo", "rpv_class1.toml", "--samples", "400", "--model", "trajectory",
                  "--no-progress"], marks=pytest.mark.slow),
]


def _si_run(argv, tmp_path, capsys, units="si", fmt="text"):
    disp = tmp_path / "d.toml"
    disp.write_text(MC_DISPERSIONS)
    args = [argv[0], str(problem_path(argv[1])), *argv[2:], "--dispersions", str(disp),
            "--units", units]
    if fmt == "json":
        args.append("--json")
    assert main(args) == 0
    return args, capsys.readouterr().out


@pytest.mark.parametrize("fmt", ["text", "json"])
@pytest.mark.parametrize("argv", MC_CASES, ids=lambda a: " ".join(a[:1] + a[3:5]))
def test_monte_carlo_and_robust_si_output_has_no_report_unit(argv, fmt, tmp_path, capsys):
    args, out = _si_run(argv, tmp_path, capsys, fmt=fmt)
    if fmt == "json":
        assert json.loads(out)["units"] == "si"
    leaks = [line for line in out.splitlines() if REPORT_UNIT.search(line)]
    assert not leaks, f"report units in `recopt {' '.join(args)}`:\n" + "\n".join(leaks[:5])


def test_monte_carlo_si_json_is_the_report_json_converted(tmp_path, capsys):
    # the same seed draws the same samples: each SI number is the report one times the
    # exact factor (1 lbf = 4.4482216152605 N, 1 psf = 47.880258980 Pa, 1 ft = 0.3048 m)
    argv = MC_CASES[0]
    report = json.loads(_si_run(argv, tmp_path, capsys, "report", "json")[1])
    si = json.loads(_si_run(argv, tmp_path, capsys, "si", "json")[1])
    lbf, psf, ft = 4.4482216152605, 47.880258980, 0.3048
    assert si["design_limit_load"] == pytest.approx(report["design_limit_load"] * lbf, 1e-12)
    for a, b in zip(si["stages"], report["stages"]):
        assert a["load"]["p99"] == pytest.approx(b["load"]["p99"] * lbf, 1e-12)
        assert a["p_exceed"] == b["p_exceed"]
    assert si["altitude_loss"]["p50"] == pytest.approx(report["altitude_loss"]["p50"] * ft, 1e-12)
    assert si["final_q"]["mean"] == pytest.approx(report["final_q"]["mean"] * psf, 1e-9)
    assert si["total_time"] == report["total_time"]
    assert si["design"]["q0"] == pytest.approx(report["design"]["q0"] * psf, 1e-9)
    assert si["dispersions"]["weight"]["sigma_abs"] == pytest.approx(20 * lbf, 1e-12)
    assert si["failures"][0]["p99_load"][0] == pytest.approx(
        report["failures"][0]["p99_load"][0] * lbf, 1e-12)


def test_robust_si_json_is_the_report_json_converted(tmp_path, capsys):
    argv = MC_CASES[1]
    report = json.loads(_si_run(argv, tmp_path, capsys, "report", "json")[1])
    si = json.loads(_si_run(argv, tmp_path, capsys, "si", "json")[1])
    lbf, psf = 4.4482216152605, 47.880258980
    assert si["robust"]["limits"]["design_limit_load"] == pytest.approx(
        report["robust"]["limits"]["design_limit_load"] * lbf, 1e-12)
    assert si["robust"]["price"]["q0"]["robust"] == pytest.approx(
        report["robust"]["price"]["q0"]["robust"] * psf, 1e-9)
    # the objective is q0: each iteration's value is a pressure
    assert si["robust"]["iterations"][-1]["value"] == pytest.approx(
        report["robust"]["iterations"][-1]["value"] * psf, 1e-9)
    assert si["robust"]["status"] == report["robust"]["status"] == "robust"


@pytest.mark.slow
def test_monte_carlo_plot_in_si(tmp_path):
    from recopt.montecarlo import run_montecarlo
    from recopt.montecarlo.dispersions import read_dispersions
    from recopt.output.plots import montecarlo_figure
    from recopt.procedure import design

    d = design(problem("rpv_class1"))
    r = run_montecarlo(d, read_dispersions({"weight": 0.01}), samples=500, seed=0,
                       progress=False, keep_plot_data=True)
    fig = montecarlo_figure(r, units="si")
    labels = [ax.get_xlabel() for ax in fig.axes] + [ax.get_ylabel() for ax in fig.axes]
    legends = [s for ax in fig.axes for s in ax.get_legend_handles_labels()[1]]
    assert "opening load [N]" in labels and "dynamic pressure q [Pa]" in labels
    assert "altitude loss [m]" in labels
    dll = d.problem.design_limit_load * 4.4482216152605
    assert f"DLL {dll:,.0f} N" in legends
    assert fig.axes[0].lines[0].get_xdata()[0] == pytest.approx(dll, 1e-12)
    assert not [s for s in labels + legends + [fig._suptitle.get_text()]
                if REPORT_UNIT.search(s)]


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_infeasible_robust_si_output_has_no_report_unit(fmt, capsys):
    # rpv_class1 with the generic dispersions: the nominal altitude optimum does not exist;
    # the answer (exit 1) and the nominal optimizer's diagnosis are rendered in SI
    args = ["optimize", str(problem_path("rpv_class1.toml")), "--robust", "0.99",
            "--robust-samples", "2000", "--dispersions",
            str(problem_path("dispersions/generic.toml")), "--units", "si"]
    assert main(args + (["--json"] if fmt == "json" else [])) == 1
    out = capsys.readouterr().out
    assert "no optimum" in out
    leaks = [line for line in out.splitlines() if REPORT_UNIT.search(line)]
    assert not leaks, "\n".join(leaks[:5])


def test_montecarlo_dispersion_lines_name_their_units(capsys):
    # a width given as a quantity ("10 psf" = 478.8 Pa) and the absolute widths of fractions
    # carry the unit of the system shown
    args = ["montecarlo", str(problem_path("rpv_class1_affdl")), "--design", "hardware",
            "--samples", "200", "--no-progress", "--dispersions",
            str(problem_path("dispersions/generic"))]
    main([*args, "--units", "si"])
    si = capsys.readouterr().out
    assert "1-sigma 478.8 Pa = 478.8 Pa" in si and " = 200.2 N" in si
    main(args)
    report = capsys.readouterr().out
    assert "1-sigma 10 psf = 10 psf" in report and " = 45 lbf" in report
