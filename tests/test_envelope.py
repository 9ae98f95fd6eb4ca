"""Deployment envelopes (Sec. IV.A): the largest feasible q0 over altitude (and weight).

Reference values: none of the report's envelope figure survives as numbers in the text,
so each envelope point is checked against independent methods: a plain scan of q0 with
``recopt.procedure.design`` (the bisection's answer must lie between the last feasible and
the first infeasible scanned q0), the definition (feasible at q0, infeasible just above),
and the optimizer's guarantee that optimal alphas never do worse than equal alphas.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from helpers import cli, problem, problem_path
from recopt.batch.envelope import envelope, largest_q0_equal_alpha, parse_over
from recopt.core.atmosphere import mean_density
from recopt.problem import ProblemError
from recopt.procedure import design

RPV = problem_path("rpv_class1")


@pytest.fixture(scope="module")
def rpv():
    return problem("rpv_class1")


@pytest.fixture(scope="module")
def rpv_envelope(rpv):
    return envelope(rpv, [("deployment.altitude", [5000.0, 10000.0, 20000.0])])


def _defaults(p):
    return p.with_design(operating_stages=None, alpha=None, last_alpha=None,
                         deployment_q="given", drag_areas="load", stages_per_parachute=None)


def test_parse_over():
    assert parse_over("altitude=5000:15000:3") == ("deployment.altitude",
                                                   [5000.0, 10000.0, 15000.0])
    assert parse_over("weight=4500:6000:2")[0] == "deployment.weight"
    assert parse_over("limits.design_limit_load=1:2:2")[0] == "limits.design_limit_load"
    for bad in ("altitude", "altitude=1:2", "altitude=a:2:3", "height=1:2:3",
                "altitude=1:2:0"):
        with pytest.raises(ProblemError) as info:
            parse_over(bad)
        assert info.value.key == "--over"


def test_equal_alpha_edge_is_feasible_below_and_infeasible_above(rpv):
    p = _defaults(rpv)
    best = largest_q0_equal_alpha(p)
    q0, n = best["q0"], best["N"]
    assert best["design"].feasible
    assert design(p.with_values(deployment_q=q0), stages=n).feasible
    # just above the edge no N up to max_operating_stages = 3 is feasible
    for k in range(1, 4):
        if q0 * (1 + 1e-5) >= 50.0 / (4500 * 1.5 / 16800.0) ** k:
            continue  # k stages cannot reach q_F at all (alpha >= 1, Eq. 20)
        assert not design(p.with_values(deployment_q=q0 * (1 + 1e-5)), stages=k).feasible


def test_equal_alpha_edge_agrees_with_an_independent_scan(rpv):
    # Independent method: scan q0 on a fine grid with design() at every N, take the
    # largest feasible q0. The bisection's q0 must lie within one grid step above it.
    p = _defaults(rpv)
    best = largest_q0_equal_alpha(p)["q0"]
    grid = np.arange(51.0, 748.0, 0.5)
    feasible = [q for q in grid
                if any(design(p.with_values(deployment_q=float(q)), stages=n).feasible
                       for n in range(1, 4)
                       if q < 50.0 / (4500 * 1.5 / 16800.0) ** n)]  # alpha < 1 (Eq. 20)
    assert feasible, "the scan found no feasible q0"
    assert max(feasible) <= best < max(feasible) + 0.5


@pytest.mark.slow
def test_envelope_density_is_the_standard_mean_at_each_altitude(rpv_envelope):
    for row in rpv_envelope.rows:
        # the report's design density rule (Sec. IV): (rho(ALT_0) + rho(ALT_F)) / 2
        assert row["density"] == pytest.approx(
            float(mean_density(row["deployment.altitude"], 3000.0)), rel=1e-12)
    assert any("fixed density" in n for n in rpv_envelope.notes)


def test_optimal_envelope_is_never_below_the_equal_alpha_one(rpv_envelope):
    for row in rpv_envelope.rows:
        assert row["optimal_status"] == "optimal"
        assert row["optimal_q0"] >= row["equal_alpha_q0"] * (1 - 1e-6), row


def test_problem_density_keeps_the_files_value(rpv):
    res = envelope(rpv, [("deployment.altitude", [10000.0, 15000.0])], optimal=False,
                   density="problem")
    # the file's density, the report's (0.001756 + 0.002177) / 2 (Sec. IV.A)
    assert [r["density"] for r in res.rows] == [0.001967, 0.001967]
    # with a fixed density only the final-altitude constraint depends on ALT_0: a
    # higher deployment never lowers the largest q0
    assert res.rows[1]["equal_alpha_q0"] >= res.rows[0]["equal_alpha_q0"] * (1 - 1e-9)


@pytest.mark.slow
def test_cli_envelope_writes_table_plot_and_json(tmp_path, monkeypatch):
    png, csv = tmp_path / "env.png", tmp_path / "env.csv"
    monkeypatch.chdir(tmp_path)
    proc = cli("envelope", RPV, "--over", "altitude=8000:12000:2", "--over",
               "weight=4500:5000:2", "--plot", png, "--csv", csv, "--json", "--no-optimal")
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert len(data["rows"]) == 4 and data["keys"] == ["deployment.altitude",
                                                       "deployment.weight"]
    import matplotlib.image

    image = matplotlib.image.imread(png)
    assert image.shape[0] > 300 and image.shape[1] > 400
    assert csv.read_text().splitlines()[0].startswith("deployment.altitude,deployment.weight")
    assert not list(tmp_path.glob("*.tmp*"))  # atomic writes leave no temporary file


def test_write_atomic_replaces_whole_or_leaves_the_old_file(tmp_path):
    # recopt.cli.write_atomic, used for --csv, --plot and the batch part files
    from recopt.cli import write_atomic

    target = tmp_path / "t.csv"
    seen = []

    def writer(tmp):
        seen.append(tmp)
        Path(tmp).write_text("new\n")

    assert write_atomic(target, writer) == str(target)
    assert target.read_text() == "new\n" and seen[0].endswith(".csv")  # keeps the extension

    def fails(tmp):
        Path(tmp).write_text("half")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        write_atomic(target, fails)
    assert target.read_text() == "new\n"  # the old file stays whole
    assert [p.name for p in tmp_path.iterdir()] == ["t.csv"]  # the temporary is removed


def test_comma_list_reads_commas_and_separate_words():
    # the --free lists of recopt simulate, batch and envelope
    from recopt.cli import comma_list

    assert comma_list(None) == ()
    assert comma_list("alpha, drag_area,") == ("alpha", "drag_area")
    assert comma_list(["alpha,q0", " drag_area "]) == ("alpha", "q0", "drag_area")


def test_cli_envelope_bad_over_exits_2(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    run = cli("envelope", RPV, "--over", "altitude=1:2")
    assert run.returncode == 2 and "--over" in run.stderr and run.stdout == ""
    assert list(tmp_path.iterdir()) == []


@pytest.mark.slow
def test_batch_plot_reads_the_envelope_off_the_sweep_table(tmp_path, monkeypatch):
    from recopt.batch.envelope import envelope_from_table

    sweep = tmp_path / "s.toml"
    sweep.write_text(f"""
[base]
file = "{RPV}"
drop = ["design", "parachute.final_drag_area"]
[base.atmosphere]
density = "mean"
[base.design]
operating_stages = 3
[sweep]
"deployment.weight" = [4500.0, 6000.0]
"deployment.altitude" = [10000.0, 20000.0]
"deployment.dynamic_pressure" = {{ start = 100.0, stop = 500.0, num = 9 }}
""")
    out, png = tmp_path / "s.csv", tmp_path / "s.png"
    monkeypatch.chdir(tmp_path)
    proc = cli("batch", sweep, "--out", out, "--plot", png, "--workers", "0", "--no-progress")
    assert proc.returncode == 0, proc.stderr
    assert "cases/s" in proc.stdout and png.exists()
    res = envelope_from_table(out)
    assert len(res.rows) == 4
    for row in res.rows:
        # the grid's largest feasible q0 (step 50 psf) lies within one step below the
        # exact equal-alpha edge with N = 3 found by bisection at the same point
        p = problem("rpv_class1", [("atmosphere", "density", "mean"),
                                   ("deployment", "altitude", row["deployment.altitude"]),
                                   ("deployment", "weight", row["deployment.weight"])])
        exact = largest_q0_equal_alpha(p, stages=3)["q0"]
        assert exact - 50.0 < row["equal_alpha_q0"] <= exact, (row, exact)


@pytest.mark.slow
def test_batch_plot_in_si_reads_the_si_table_back(tmp_path):
    # the same sweep written with --units si (SI numbers, each header with its unit) gives
    # the report table's envelope, and the plot is drawn in SI
    from recopt.batch.envelope import envelope_from_table

    sweep = tmp_path / "s.toml"
    sweep.write_text(f"""
[base]
file = "{RPV}"
drop = ["design", "parachute.final_drag_area"]
[base.design]
operating_stages = 3
[sweep]
"deployment.altitude" = [10000.0, 20000.0]
"deployment.dynamic_pressure" = {{ start = 100.0, stop = 500.0, num = 5 }}
""")
    tables = {}
    for units in ("report", "si"):
        out, png = tmp_path / f"{units}.csv", tmp_path / f"{units}.png"
        r = cli("batch", str(sweep), "--units", units, "--out", str(out), "--plot", str(png),
                "--workers", "0", "--no-progress")
        assert r.returncode == 0, r.stderr
        assert png.exists()
        tables[units] = envelope_from_table(out, units=units)
    report, si = tables["report"], tables["si"]
    assert "Pa)" in si.title and "psf)" in report.title
    assert len(si.rows) == len(report.rows) == 2
    for a, b in zip(report.rows, si.rows):
        assert a.keys() == b.keys()
        # read back through 1 ft = 0.3048 m and 1 psf = 47.880259 Pa (exact factors)
        for key in a:
            assert b[key] == pytest.approx(a[key], rel=1e-12)


def test_envelope_in_si_units_is_the_report_envelope_converted():
    # 1 psf = 47.880259 Pa, 1 ft = 0.3048 m (exact), 1 slug/ft^3 = 515.3788 kg/m^3
    from recopt.batch.envelope import envelope

    p = problem("rpv_class1")
    rep = envelope(p, [("deployment.altitude", [10000.0])], optimal=False)
    si = rep.in_units("si")
    assert si.units == "si" and rep.units == "report"
    r, s = rep.rows[0], si.rows[0]
    assert s["deployment.altitude"] == pytest.approx(3048.0, rel=1e-12)
    assert s["equal_alpha_q0"] == pytest.approx(r["equal_alpha_q0"] * 47.880259, rel=1e-7)
    assert s["density"] == pytest.approx(r["density"] * 515.378818, rel=1e-7)
    assert si.to_dict()["units"]["q0"] == "Pa"
